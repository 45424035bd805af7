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
import operator
from dataclasses import dataclass, field

import numpy as np

from .anatomy import DIGITS, FINGERS, dofs, segments
from .errors import InputError
from .rotations import matrix_from_euler_yxz_rolled
from .skeleton import build_skeleton, forward_kinematics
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

    A pure function of its arguments, so its results are remembered per model
    (:func:`model_memo`): planning asks for the same moves again and again.
    """
    memo = model_memo(model, "cascade")
    key = (tuple(q.tolist() if isinstance(q, np.ndarray) else q), tendon, value)
    found = memo.get(key)
    if found is not None:
        return found.copy()
    out = _cascade(model, q, tendon, value)
    memo[key] = out.copy()
    return out


MEMO_LIMIT = 1 << 14  # entries per model and function; past it the memo starts afresh


def model_memo(model, name):
    """The dict remembering results of function ``name`` for ``model`` (a DigitModel:
    its limits and routing never change after it is built)."""
    try:
        memo = model.memos[name]
    except (AttributeError, KeyError):
        memo = model.__dict__.setdefault("memos", {}).setdefault(name, {})
    if len(memo) >= MEMO_LIMIT:
        memo.clear()
    return memo


def _cascade(model, q, tendon, value):
    i = model.tendon_index(tendon)
    d = model.defs[i]
    q = model.clamp_list(q)
    current = model.length(i, q)
    if abs(value - current) < 1e-12:
        return np.array(q)
    flexing = value < current
    sign = 1.0 if flexing else -1.0
    pulling = flexing == (d.kind == "flexor")
    before = (current - value) * sign  # the signed excess at the stage's start (> 0)
    order = list(enumerate(d.cascade))
    if not pulling:
        order.reverse()
    clamp = model.clamp_list
    for stage_index, stage in order:
        if pulling and _blocked(model, d, stage_index, q):
            continue
        target = _stage_target(model, stage, q, flexing)
        step = [t - a for t, a in zip(target, q, strict=True)]
        end = clamp([a + b for a, b in zip(q, step, strict=True)])  # at(1.0): 1.0 * b is b
        beyond = (model.length(i, end) - value) * sign
        if beyond >= 0:
            q, before = end, beyond  # the whole stage is not enough: go on to the next one
            continue

        def at(s, start=q, step=step):
            return clamp([a + s * b for a, b in zip(start, step, strict=True)])

        def short(s):  # the tendon still longer than asked (shorter, extending)
            return (model.length(i, at(s)) - value) * sign > 0

        s = _bisection_result(short, *_stage_crossing(model, i, q, step, value, sign,
                                                      (before, beyond)))
        return np.array(at(s))
    return np.array(q)


_GRID = 2.0 ** _BISECTIONS
_NEAR = 4  # grid steps the exact crossing may be off the bisection's answer by rounding
_ROUNDING = 1e-14  # bound on the rounding of a tendon length (about 1e-16) with a margin
_LONG_SEGMENT = 1e-9  # shortest straight piece of a stage whose slope the shortcut trusts


def _bisection_result(short, crossing, slope=0.0):
    """The ``hi`` that ``_BISECTIONS`` halvings of [0, 1] end with, ``short`` being the
    test that keeps the lower half; exactly, and from a few tests when ``crossing`` (the
    exact point where ``short`` turns false, or None) is known; none when ``slope`` (of
    the tendon's signed excess per share of the stage there) says it is well inside a step.

    The halvings only visit multiples of 2**-_BISECTIONS (sums of halves are exact in
    floating point), and with one crossing they end at the first such multiple where
    ``short`` is false: checking it and the one before gives the same joint angles, to the
    last bit, as running them. Anything unexpected (no crossing known, the check failing)
    runs the halvings themselves.
    """
    if crossing is not None:
        x = crossing * _GRID
        k = min(max(math.ceil(x), 1), int(_GRID))
        # Rounding moves the computed crossing, and the point where the computed ``short``
        # turns, by at most _ROUNDING / slope: both inside one grid step, k is the answer
        # (``slope`` is 0 where a kink lies next to the crossing: then check).
        if slope > 0.0 and min(k - x, 1.0 - (k - x)) > _ROUNDING / slope * _GRID:
            return k / _GRID
        for _ in range(_NEAR):
            if k > 1 and not short((k - 1) / _GRID):
                k -= 1
            elif k < _GRID and short(k / _GRID):
                k += 1
            else:
                return k / _GRID
    lo, hi = 0.0, 1.0
    for _ in range(_BISECTIONS):
        mid = 0.5 * (lo + hi)
        if short(mid):
            lo = mid
        else:
            hi = mid
    return hi


def _linear_roots(xs, values, out):
    """Add to ``out`` the points strictly inside each [xs[k], xs[k+1]] where the linear
    interpolation of ``values`` changes sign."""
    for k in range(len(xs) - 1):
        a, b = values[k], values[k + 1]
        if (a < 0.0 < b) or (b < 0.0 < a):
            out.append(xs[k] + (xs[k + 1] - xs[k]) * a / (a - b))


def _stage_crossing(model, i, q, step, value, sign, ends):
    """Where in one stage tendon ``i`` reaches ``value``: the share s in [0, 1] of ``step``.

    Along a stage the clamped angles, the parts and so the tendon's length are piecewise
    linear in s: its kinks are where a DOF meets a limit, where the abduction meets its
    flexion-dependent bound (fingers) and where it crosses zero. Between kinks the length is
    a straight line, so the crossing is found exactly, not by bisection. ``ends``: the
    signed excess ``(length - value) * sign`` at s = 0 and at s = 1 (negative there).
    Returns (s, the slope of the signed excess there per unit of s, or 0 when a kink lies
    within two grid steps of s or its straight piece is shorter than _LONG_SEGMENT). s is
    None unless the length crosses ``value`` once (then the bisection's answer is
    unambiguous), and for values outside [0, 1], where the clipped length would differ from
    the straight lines. Only a hint: :func:`_bisection_result` checks it where rounding
    could matter.
    """
    if not 0.0 <= value <= 1.0:
        return None, 0.0
    lo, hi = model._lo, model._hi
    inner = []
    for a, b, low, high in zip(q, step, lo, hi, strict=True):
        if b != 0.0:
            for bound in (low, high):
                s = (bound - a) / b
                if 0.0 < s < 1.0:
                    inner.append(s)
    if not model.thumb and (step[3] != 0.0 or (step[0] != 0.0 and q[3] != 0.0)):
        # The abduction's bound shrinks with the MCP's flexion: between the kinks above
        # both are straight lines, so their meeting points (and zero) are roots of lines.
        # (An abduction of 0 stays 0: the bound never reaches it, 1 - loss * MCP > 0.)
        kinks = [0.0, *sorted(set(inner)), 1.0]
        loss, a_lo, a_hi = model._abduction_loss, lo[3], hi[3]
        mcp, abd = [], []
        for s in kinks:
            m, a = q[0] + s * step[0], q[3] + s * step[3]
            mcp.append(lo[0] if m < lo[0] else hi[0] if m > hi[0] else m)
            abd.append(a_lo if a < a_lo else a_hi if a > a_hi else a)
        _linear_roots(kinks, abd, inner)
        for bound in (a_hi, a_lo):
            _linear_roots(kinks, [a - bound * (1.0 - loss * m) for a, m in zip(abd, mcp,
                                                                               strict=True)],
                          inner)
    kinks = [0.0, *sorted(set(inner)), 1.0]
    weights = model._W[i]
    g = [ends[0]]
    for s in kinks[1:-1]:
        parts = model.parts_of(model.clamp_list([a + s * b for a, b in zip(q, step,
                                                                             strict=True)]))
        g.append((1.0 - sum(map(operator.mul, weights, parts)) - value) * sign)
    g.append(ends[1])
    # One crossing: positive, then never again positive (g(1) < 0 is known).
    k = 0
    while g[k] > 0.0:
        k += 1
    if any(v > 0.0 for v in g[k + 1:]):
        return None, 0.0
    if k == 0:
        return 0.0, 0.0
    a, b = g[k - 1], g[k]
    span = kinks[k] - kinks[k - 1]
    s = kinks[k - 1] + span * a / (a - b)
    # The slope vouches for the grid points next to s only where no kink lies between them
    # and s, and the segment is long enough for its two ends' rounding not to matter.
    clear = span >= _LONG_SEGMENT and min(s - kinks[k - 1], kinks[k] - s) >= 2.0 / _GRID
    return s, (a - b) / span if clear else 0.0


def slack(model, q, tendon):
    """True when every part ``tendon`` pulls lies on the far side of its joint."""
    d = model.defs[model.tendon_index(tendon)]
    sides = [model.part_dof[model.parts.index(p)] for p in d.moment_arms]
    return all(side * q[dof] < -1e-9 for dof, side in sides)


def antagonist(model, tendon):
    """The tendon pulling ``tendon``'s joint the other way (DI and PI), or None."""
    memo = model_memo(model, "antagonist")
    if tendon not in memo:
        def sides(name):
            d = model.defs[model.tendon_index(name)]
            return {model.part_dof[model.parts.index(p)] for p in d.moment_arms}

        opposite = {(dof, -side) for dof, side in sides(tendon)}
        memo[tendon] = next((t for t in model.tendons if sides(t) == opposite), None)
    return memo[tendon]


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
# is -z. The only place this mapping is written down: the bone rotation limits
# (euler_limits) and the reading of joint angles off bones (angles_from_euler) derive from it.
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


@functools.cache
def _readers(digit, side):
    """((bone offset, axis, dof, radians per degree), ...): the Euler angle each DOF is read
    from. The thumb's roll follows its CMC flexion and is not read."""
    every = _factors(digit, side, 0.0)  # the pronation given is that of the entry left out
    return tuple(entry for entry, (*_, factor) in zip(every, EULER_MAP[digit], strict=True)
                 if factor != PRONATION)


def euler_limits(skeleton, model):
    """Per bone of ``model``'s digit, the Euler (min, max) of x, y and z: floats, radians.

    The joint limits (``model.lo``, ``model.hi``, degrees) mapped through :data:`EULER_MAP`:
    every pose within the joint limits has its Euler angles within these, and the limits of
    each DOF reach the ends of the range. An axis no DOF drives is (0.0, 0.0).
    """
    digit = model.digit
    out = [[(0.0, 0.0)] * 3 for _ in segments(digit)]
    for bone, axis, dof, f in _factors(digit, skeleton.side, skeleton.opposition_pronation):
        out[bone][axis] = tuple(sorted((float(model.lo[dof] * f), float(model.hi[dof] * f))))
    return [tuple(axes) for axes in out]


def angles_from_euler(skeleton, digit, euler):
    """Joint angles in degrees (unclamped) of one digit from its bones' Euler angles.

    ``euler`` has shape (n_bones, 3), radians, the digit's bones proximal first: the inverse
    of :func:`digit_euler` for one pose.
    """
    euler = np.asarray(euler, dtype=float)
    q = np.zeros(len(dofs(digit)))
    for bone, axis, dof, f in _readers(digit, skeleton.side):
        q[dof] = euler[bone, axis] / f
    return q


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
    return matrix_from_euler_yxz_rolled(euler_angles(skeleton, q), _ROLLED)


def pose_from_lengths(models, skeleton, lengths):
    """Pose matrices from tendon lengths alone: a pure function of one frame's values.

    ``lengths`` maps digit -> normalised tendon lengths (anatomy order).
    """
    q = {d: models[d].pose_list(lengths[d]) for d in DIGITS}
    return forward_kinematics(skeleton, bases(skeleton, q)), q
