"""Tendon moves and their cascades (thesis section 4.5), the move log, and whole-hand posing.

A move sets one tendon's normalised length. The joints the tendon crosses turn, stage by stage
in the order of its cascade (``data/tendons.toml``), until its length is the one asked for or
every stage is at its limit; then the other tendons' lengths are re-derived from the new
geometry. Moves do not commute: the same moves in another order may end elsewhere, which the
move log makes visible.

Shortening a tendon's normalised length always flexes the parts it crosses, lengthening it
extends them. For a flexor, shortening is its pull and runs the cascade forward; for an
extensor, lengthening is its pull. The opposite direction (a released flexor, a stretched
extensor) runs the stages in reverse, so a slider dragged back retraces its path.

Animation does not go through moves: :func:`pose_from_lengths` is a pure function of a
frame's tendon values.
"""

import functools
import math
from dataclasses import dataclass, field

import numpy as np

from .anatomy import DIGITS, FINGERS, segments
from .errors import InputError
from .skeleton import build_skeleton, euler_xz_then_y, forward_kinematics
from .tendons import hand_models

_BISECTIONS = 40  # 2**-40 of a stage: far below any visible angle


def _blocked(model, tendon_def, stage_index, q):
    if not tendon_def.blocked or tendon_def.blocked[0] != stage_index:
        return False
    parts = model.parts_of(q)
    for part, degrees in tendon_def.blocked[1]:
        k = model.parts.index(part)
        if parts[k] < min(degrees, model.part_max[k]) - 1e-9:
            return False
    return True


def _stage_target(model, stage, q, flexing):
    """Joint angles at the end of ``stage`` moving its parts to their limits or to rest."""
    target = list(q)
    for part in stage:
        k = model.parts.index(part)
        dof, side = model.part_dof[k]
        if flexing:
            target[dof] = side * model.part_max[k]
        elif q[dof] * side > 0:
            target[dof] = 0.0
    return target


def cascade(model, q, tendon, value):
    """Joint angles after setting ``tendon`` to normalised length ``value``.

    Parameters
    ----------
    model : DigitModel
    q : sequence of joint angles in degrees (not modified)
    tendon : str, e.g. "FDP"
    value : float in [0, 1]

    Returns
    -------
    ndarray: the new joint angles. If the tendon cannot reach ``value`` (all stages at their
    limits, or blocked), the angles stop where the cascade ends.
    """
    i = model.tendon_index(tendon)
    d = model.defs[i]
    q = model.clamp_list(q)
    current = model.length(i, q)
    if abs(value - current) < 1e-12:
        return np.array(q)
    flexing = value < current
    sign = 1.0 if flexing else -1.0
    pulling = flexing == (d.kind == "flexor")
    order = list(enumerate(d.cascade))
    if not pulling:
        order.reverse()
    for stage_index, stage in order:
        if pulling and _blocked(model, d, stage_index, q):
            continue
        target = _stage_target(model, stage, q, flexing)
        step = [t - a for t, a in zip(target, q, strict=True)]

        def at(s, start=q, step=step):
            return model.clamp_list([a + s * b for a, b in zip(start, step, strict=True)])

        if (model.length(i, at(1.0)) - value) * sign >= 0:
            q = at(1.0)  # the whole stage is not enough: go on to the next one
            continue
        lo, hi = 0.0, 1.0
        for _ in range(_BISECTIONS):
            mid = 0.5 * (lo + hi)
            if (model.length(i, at(mid)) - value) * sign > 0:
                lo = mid
            else:
                hi = mid
        return np.array(at(hi))
    return np.array(q)


@dataclass
class Move:
    """One entry of the move log."""

    digit: str
    tendon: str
    before: float  # normalised length before the move
    asked: float  # the value asked for
    after: float  # the value reached (may differ when the cascade ran out)

    def __str__(self):
        reached = "" if abs(self.after - self.asked) < 5e-4 else f" (stopped at {self.after:.3f})"
        return f"{self.digit} {self.tendon}: {self.before:.3f} -> {self.asked:.3f}{reached}"


def _check_value(digit, tendon, value):
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)):
        raise InputError(f"{digit} {tendon}: expected a number, got {value!r}")
    if not math.isfinite(value):
        raise InputError(f"{digit} {tendon}: tendon length must be finite, got {value}")
    return min(max(float(value), 0.0), 1.0)


@dataclass
class Hand:
    """A hand being posed: its models, skeleton, current joint angles and move log.

    ``q[digit]`` holds the joint angles; tendon lengths are always derived from them, so
    after any move every tendon agrees with the geometry.
    """

    spec: object
    side: str = "R"
    q: dict = field(default_factory=dict)
    log: list = field(default_factory=list)

    def __post_init__(self):
        self.models = hand_models(self.spec)
        self.skeleton = build_skeleton(self.spec, self.side)
        for digit in DIGITS:
            self.q.setdefault(digit, np.zeros(len(self.models[digit].dofs)))

    def lengths(self, digit):
        return self.models[digit].lengths(self.q[digit])

    def length(self, digit, tendon):
        model = self.models[digit]
        return float(model.lengths(self.q[digit])[model.tendon_index(tendon)])

    def all_lengths(self):
        """{digit: {tendon: normalised length}}."""
        return {d: dict(zip(self.models[d].tendons, self.lengths(d).tolist(), strict=True))
                for d in DIGITS}

    def move(self, digit, tendon, value):
        """Set one tendon (clamped to [0, 1]; NaN and infinity refused) and log the move."""
        if digit not in self.models:
            raise InputError(f"no digit {digit!r} (expected one of {', '.join(DIGITS)})")
        model = self.models[digit]
        model.tendon_index(tendon)
        value = _check_value(digit, tendon, value)
        before = self.length(digit, tendon)
        self.q[digit] = cascade(model, self.q[digit], tendon, value)
        move = Move(digit, tendon, before, value, self.length(digit, tendon))
        self.log.append(move)
        return move

    def set_lengths(self, digit, values):
        """Pose ``digit`` from a full set of tendon values (the pure pose function)."""
        self.q[digit] = self.models[digit].pose(values)

    def set_angles(self, digit, q):
        self.q[digit] = self.models[digit].clamp(q)

    def reset(self, digit=None):
        """Straighten one digit, or the whole hand; the log records it."""
        for d in (DIGITS if digit is None else (digit,)):
            self.q[d] = np.zeros(len(self.models[d].dofs))
        self.log.append(Move(digit or "hand", "reset", float("nan"), 1.0, 1.0))

    def bases(self):
        return bases(self.skeleton, self.q)

    def pose_matrices(self):
        """Pose matrices of the 19 bones in the hand frame, mm."""
        return forward_kinematics(self.skeleton, self.bases())


# Sign of the Euler z that abducts each finger of a right hand (see skeleton.py): Euler z turns
# a bone's tip toward -X_local, which is the ulnar side (+X) of a right hand.
ABDUCTION_SIGN = {"index": -1.0, "middle": -1.0, "ring": 1.0, "pinky": 1.0}
PRONATION = "pronation"  # factor: the skeleton's opposition_pronation

# Which joint angle drives which Euler angle: (bone of the digit, axis 0/1/2 = x/y/z, DOF,
# factor). Euler z turns the thumb's metacarpal toward its dorsal side, so palmar abduction
# is -z. The only place this mapping is written down.
EULER_MAP = {"thumb": ((0, 0, 0, 1.0), (0, 1, 0, PRONATION), (0, 2, 1, -1.0),
                       (1, 0, 2, 1.0), (1, 2, 3, 1.0), (2, 0, 4, 1.0))}
EULER_MAP.update({f: ((1, 0, 0, 1.0), (1, 2, 3, ABDUCTION_SIGN[f]), (2, 0, 1, 1.0),
                      (3, 0, 2, 1.0)) for f in FINGERS})


@functools.cache
def _factors(digit, side, pronation):
    """((bone offset, axis, dof, radians per degree), ...) of a digit, mirrored for "L"."""
    rad = math.pi / 180.0
    out = []
    for bone, axis, dof, factor in EULER_MAP[digit]:
        f = pronation if factor == PRONATION else factor
        if axis and side == "L":
            f = -f  # mirror_frames: y and z change sign on a left hand
        out.append((bone, axis, dof, f * rad))
    return tuple(out)


def euler_angles(skeleton, q):
    """Per-bone Euler angles (x, y, z) in radians, shape (19, 3), for joint angles ``q``.

    ``q`` maps digit -> joint angles in degrees.
    """
    e = [0.0] * (3 * len(skeleton.names))
    for digit in DIGITS:
        first = 3 * skeleton.index[(digit, "metacarpal")]
        angles = q[digit]
        for bone, axis, dof, f in _factors(digit, skeleton.side, skeleton.opposition_pronation):
            e[first + 3 * bone + axis] = angles[dof] * f
    return np.array(e).reshape(-1, 3)


def digit_euler(skeleton, digit, Q):
    """Euler angles (N, n_bones, 3) in radians of one digit for joint-angle sets Q (N, n_dofs).

    The same mapping as :func:`euler_angles`, for many poses at once.
    """
    Q = np.asarray(Q, dtype=float)
    e = np.zeros((len(Q), len(segments(digit)), 3))
    for bone, axis, dof, f in _factors(digit, skeleton.side, skeleton.opposition_pronation):
        e[:, bone, axis] = Q[:, dof] * f
    return e


def hand_euler(skeleton, Q):
    """Euler angles (N, 19, 3) in radians for N poses; ``Q`` maps digit -> (N, n_dofs).

    :func:`euler_angles` for many poses (the same values).
    """
    e = np.zeros((len(next(iter(Q.values()))), len(skeleton.names), 3))
    for digit in DIGITS:
        first = skeleton.index[(digit, "metacarpal")]
        e[:, first:first + len(segments(digit))] = digit_euler(skeleton, digit, Q[digit])
    return e


_ROLLED = (0,)  # only the thumb's metacarpal rolls (conjunct pronation); see euler_angles


def bases(skeleton, q):
    """Rotation of every bone in its own frame, shape (19, 3, 3)."""
    return euler_xz_then_y(euler_angles(skeleton, q), _ROLLED)


def pose_from_lengths(models, skeleton, lengths):
    """Pose matrices from tendon lengths alone: a pure function of one frame's values.

    ``lengths`` maps digit -> normalised tendon lengths (anatomy order).
    """
    q = {d: models[d].pose_list(lengths[d]) for d in DIGITS}
    return forward_kinematics(skeleton, bases(skeleton, q)), q
