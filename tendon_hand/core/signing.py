"""Fingerspelled text and hand commands as tendon-driven animation: per-frame tendon values.

:func:`plan_signing` spells a text (``fingerspell.spell``: letters, holds, transitions, in
frames), resolves each letter's pose (``handshapes.resolve``) and fills every frame:

* **Holds.** From a letter's ``hold_start`` to its ``hold_end`` the digits hold the letter's
  resolved pose exactly. A letter with a traced path (J, Z) plays it on the wrist during the
  hold (``LetterPath.sample``, mirrored for a left hand).
* **Transitions** (from one letter's ``hold_end`` to the next letter's ``hold_start``) are
  driven through the tendons, never blended in joint angles. For each digit the AHNN gives the
  activations from the transition's start state toward the next letter's pose
  (``AHNN.activations``); a share ``s`` of them applied through the cascade solver
  (``ahnn.apply_activations`` with the activations times ``s``, flexor and extensor networks
  in the order ``AHNN.step`` uses) is an in-between, so the in-betweens follow the cascades
  (the FDP bends the DIP before the PIP and the MCP). At ``s = 1`` that is exactly one AHNN
  step.

  The networks are approximate, and the letters use shapes beyond their training (contacts,
  placements), so when a digit ends more than ``ahnn.REACHED_DEG`` (0.5 degrees) from the
  goal, further AHNN steps (``ahnn.drive``) follow, kept while each ends closer to the goal;
  if they do not reach it, the last resort moves every tendon's length the rest of the way
  to the goal's, through the pure pose function (``set_lengths`` in the log). (The solver's
  one-tendon moves of ``cases.plan`` finished a transition before: they pulled and released
  the same joints in turn, and a digit moved back and forth; docs/motion.md.)

  Frame ``j`` of ``n`` is where the first network step's joints have gone
  ``u = smoothstep(j / n)`` of the way along its path, measured in shares of each joint's
  range (the share ``s`` of its activations is found by sampling the path,
  ``_Step.measure``: a cascade moves its stages one after another, so equal shares of ``s``
  stalled a joint and then snapped it across its range; where a step jumps, the frames show
  a move between its two sides), plus ``u`` of the rest of the way to the goal in tendon
  lengths (what the further steps and the last resort make up): the correction runs during
  the movement instead of after it (one after another, a correction that turned a joint back
  was a second movement). The last frame of every transition is the next letter's exact
  pose. ``Timeline.transitions`` records, per transition and digit, which phases ran;
  ``Timeline.network_reached`` says per transition whether the networks alone reached the
  goal, ``Timeline.phase_counts`` how every digit's move was made.
* **Wrist.** Between letters the hand frame's rotation is interpolated by quaternion slerp and
  its offset linearly, both with the same smoothstep easing. The second of a doubled letter
  (``LetterTiming.double``) is shown by ``timing.double_letter``: ``slide`` moves the hand
  ``timing.double_distance_mm`` toward the signer's dominant side while it forms the letter
  again, holds it there and slides back during the next transition; ``bounce`` lifts it by that
  height and back while it re-forms; ``none`` shows nothing.

The animation starts (frame ``start_frame``) from the hand's current joint angles
(``hand.q``) with the first letter's wrist, and ends after the last letter's ``end`` back at
those angles. A left hand (``Hand(spec, "L")``) gets the mirror image of the whole timeline:
the same joint angles and tendon values, mirrored wrist rotations, paths and slides.

Units: frames (integers), degrees, normalised tendon lengths, millimetres in the world frame
of ``handshapes`` (Z up, the viewer at -Y).
"""

import math
from dataclasses import dataclass

import numpy as np

from . import motion
from .ahnn import AHNN, REACHED_DEG, drive
from .anatomy import DIGITS
from .errors import InputError
from .fingerspell import FPS_RANGE, spell
from .handshapes import SIGNER_TO_WORLD, resolve, wrist_matrix
from .rotations import (
    matrix_from_quaternion,
    quaternion_from_matrix,
    quaternion_slerp,
    smoothstep,
)
from .solver import model_memo
from .timeline import Timeline

DRIVE_STEPS = 6  # further AHNN steps tried when one step does not reach the goal
EXACT_DEG = 1e-6  # a digit this close to its goal has reached it exactly
JUMP_DEG = 2.0  # a joint-path step between two samples of a step that may hide a jump
# Shares sampled to measure the network step's joint path: as many as the transition has
# frames, within these bounds (more frames show more of the path between samples).
SAMPLES = (2, 24)
PACE_SAMPLES = 8  # per frame interval, a transition's own path sampled to pace it by


# --------------------------------------------------------------------------------------------
# Tendon-driven transitions of one digit


def network_inbetween(ahnn, model, q, activations, share):
    """Joint angles after pulling ``share`` of each network activation from ``q``.

    ``activations`` is ``AHNN.activations``'s dict; with share 1 this is ``AHNN.step``.
    """
    return ahnn.pull(model, q, activations, share)


@dataclass
class _Step:
    """The network's step of a transition: ``at(s)``, its in-between at share s in [0, 1]."""

    start: np.ndarray
    end: np.ndarray  # joint angles at s = 1
    activations: dict
    nodes: tuple = ()  # (shares, joint angles, path length up to each, jump after each)

    def at(self, ahnn, model, s):
        return network_inbetween(ahnn, model, self.start, self.activations, s)

    def measure(self, ahnn, model, samples):
        """Sample the step's joint path at ``samples`` + 1 shares and find its jumps (for
        :meth:`point`).

        A step can jump where its joints do not follow the activation continuously (a slack
        tendon did before its antagonist paid out, ``ahnn``). An interval between two samples
        that moves more than ``JUMP_DEG`` and twice the other intervals' mean, and does not
        shrink when halved ten times, holds such a jump; the frames show it as a joint-space
        move between its two sides.
        """
        shares = np.linspace(0.0, 1.0, samples + 1)
        q = [self.start] + [self.at(ahnn, model, x) for x in shares[1:-1]] + [self.end]
        steps = np.linalg.norm(np.diff(np.array(q), axis=0), axis=1)
        others = (steps.sum() - steps) / max(samples - 1, 1)  # the mean of the other steps
        s_nodes, q_nodes, jumps = [0.0], [q[0]], []
        for k in range(samples):
            step = float(steps[k])
            if step > JUMP_DEG and step > 2.0 * others[k]:
                lo, hi, q_lo, q_hi = shares[k], shares[k + 1], q[k], q[k + 1]
                for _ in range(10):
                    mid = 0.5 * (lo + hi)
                    q_mid = self.at(ahnn, model, mid)
                    if np.linalg.norm(q_mid - q_lo) >= np.linalg.norm(q_hi - q_mid):
                        hi, q_hi = mid, q_mid
                    else:
                        lo, q_lo = mid, q_mid
                if np.linalg.norm(q_hi - q_lo) > 0.5 * step:
                    s_nodes += [lo, hi]
                    q_nodes += [q_lo, q_hi]
                    jumps += [False, True]
            s_nodes.append(shares[k + 1])
            q_nodes.append(q[k + 1])
            jumps.append(False)
        # The path is measured in shares of each joint's range: how fast a joint may go
        # scales with its range (docs/motion.md), so a small joint moving alone (the
        # thumb's CMC, 21 degrees) gets as much time per share as a large one.
        path = _path_length(np.array(q_nodes), _ranges(model))
        self.nodes = (np.array(s_nodes), q_nodes, path, jumps)

    def point(self, ahnn, model, r, samples):
        """(joint angles, share s) where the joints have gone ``r`` (0-1) of the path (in
        shares of their ranges; measured with ``samples`` the first time)."""
        if not self.nodes:
            self.measure(ahnn, model, samples)
        shares, q_nodes, path, jumps = self.nodes
        if path[-1] <= 0.0:
            return self.at(ahnn, model, r), r
        length = r * path[-1]
        k = min(int(np.searchsorted(path, length, side="right")) - 1, len(jumps) - 1)
        f = (length - path[k]) / (path[k + 1] - path[k]) if path[k + 1] > path[k] else 1.0
        if jumps[k]:
            return q_nodes[k] + f * (q_nodes[k + 1] - q_nodes[k]), float(shares[k])
        s = float(shares[k] + f * (shares[k + 1] - shares[k]))
        return self.at(ahnn, model, s), s


def _path_length(points, unit):
    """The length of the path through ``points`` (k, n_dofs) up to each point (k,), the
    joints' changes measured in ``unit`` (per joint)."""
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points / unit, axis=0),
                                                            axis=1))])


def _ranges(model):
    """Each joint's range in degrees (1 for a joint without one), the unit paths are
    measured in."""
    span = np.asarray(model.hi, dtype=float) - np.asarray(model.lo, dtype=float)
    span[span <= 0.0] = 1.0
    return span


def _digit_plan(ahnn, model, q0, goal, acts):
    """The network's step from ``q0`` toward ``goal`` (a ``_Step``), and the report of how
    the digit reaches the goal: by that step; by further network steps (``ahnn.drive``,
    kept while each ends closer); or with the last resort, every tendon's length moved to
    the goal's (the pure pose function). The report is the log's: the frames
    (``_digit_frames``) follow the step, with the rest of the way to the goal, what those
    phases make up, added as it goes.

    ``acts``: the AHNN's activations from ``q0`` toward ``goal`` (``AHNN.activations``).
    """
    q = network_inbetween(ahnn, model, q0, acts, 1.0)
    step = _Step(q0, q, acts)
    error = float(np.max(np.abs(q - goal)))
    report = {"network": error <= REACHED_DEG, "error_deg": error, "drive_steps": 0,
              "set_lengths": False}
    travel = [float(np.linalg.norm(q - q0))]  # each phase's joint change, end to end
    if not report["network"]:
        path, reached = drive(ahnn, model, q, goal, max_steps=DRIVE_STEPS)
        if not reached:
            path = _closer_steps(q, path, goal)
        for new in path:
            travel.append(float(np.linalg.norm(new - q)))
            q = new
        report["drive_steps"] = len(path)
        if not reached and np.max(np.abs(q - goal)) > EXACT_DEG:
            report["set_lengths"] = True
            travel.append(float(np.linalg.norm(goal - q)))
    total = sum(travel)
    report["network_motion_share"] = travel[0] / total if total > 0.0 else 1.0
    return step, report


def _closer_steps(q, path, goal):
    """The leading steps of ``path`` (from ``q``) each of which ends closer to ``goal`` (in
    all joints together: a step that swings one joint past the goal while another creeps
    on is not kept, so steps that see-saw do not count as the networks' progress)."""
    kept, error = [], float(np.linalg.norm(q - goal))
    for new in path:
        e = float(np.linalg.norm(new - goal))
        if e >= error:
            break
        kept.append(new)
        error = e
    return kept


def _digit_frames(ahnn, model, step, goal, n, acts_out=None, samples=SAMPLES[0], fps=None):
    """Joint angles of frames 1..n of a transition (frame n is ``goal`` exactly), and their
    pace: "step", or "range" / "degrees" for the path's own length measured so.

    The network's step paces the transition: frame j is where its joints have gone
    u = smoothstep(j / n) of its joint path, in shares of each joint's range
    (``_Step.point``: a cascade moves its stages one after another, so equal shares of a
    pull stalled a joint and then snapped it across its range in a frame). The rest of the
    way to the goal, the tendon-length changes of the further network steps and of the last
    resort (together ``lengths(goal)`` minus the lengths where the step ends), is added u
    of the way at the same frame: the correction runs during the movement instead of as a
    second movement after it (shown one after another, a correction that turned a joint
    back made a second velocity peak; docs/motion.md).

    Where the step's pace does not suit the correction (the frames, at ``fps``, move a
    joint faster than its human bound or have more than one velocity peak: a large
    correction through the pose function's stages), the same path is paced by its own
    length instead (``_even_pace``), measured in shares of the joints' ranges and in
    degrees; the pace that moves best (``_motion_faults``) is kept.

    ``acts_out`` (n, n_tendons), when given, receives per frame the network step's
    activations times the share of it applied so far (frame n: in full); the correction is
    in the tendon values, not in the activations.
    """
    if n == 0:
        return [], "step"
    correction = model.lengths(goal) - model.lengths(step.end)
    frames = [_along(ahnn, model, step, correction, smoothstep(j / n), samples)
              for j in range(1, n)]
    pace = "step"
    if fps is not None and n > 2 and np.any(correction):
        faults = _motion_faults(model, step.start, [q for q, _ in frames], goal, fps)
        if faults[:2] > (False, 1):
            span = _ranges(model)
            path = _sampled_path(ahnn, model, step, correction, goal, n, samples)
            for name, unit in (("range", span), ("degrees", np.ones_like(span))):
                even = [_along(ahnn, model, step, correction, u, samples) for u in
                        _even_pace(*path, n, unit)]
                found = _motion_faults(model, step.start, [q for q, _ in even], goal, fps)
                if found < faults:
                    frames, faults, pace = even, found, name
    frames.append((np.array(goal, dtype=float), 1.0))
    if acts_out is not None:
        for j, (_, s) in enumerate(frames):
            acts_out[j] = [step.activations.get(t, 0.0) * s for t in model.tendons]
    return [q for q, _ in frames], pace


def _along(ahnn, model, step, correction, u, samples):
    """(joint angles, the step's share s) at u (0-1) of a transition: the network step's
    point u of its path plus u of the correction, in tendon lengths."""
    q, s = step.point(ahnn, model, u, samples)
    return model.pose(model.lengths(q) + u * correction), s


def _sampled_path(ahnn, model, step, correction, goal, n, samples):
    """(u, joint angles) of a transition's own path (``_along``) at PACE_SAMPLES points per
    frame interval, at least 48: sparser samples miss its turns (at 2 per interval 17 of the
    thumb's transitions at 120 fps kept two velocity peaks, at 8 eight)."""
    us = np.linspace(0.0, 1.0, max(PACE_SAMPLES * n, 48) + 1)
    return us, np.array([np.asarray(step.start, dtype=float)]
                        + [_along(ahnn, model, step, correction, u, samples)[0]
                           for u in us[1:-1]]
                        + [np.asarray(goal, dtype=float)])


def _even_pace(us, path, n, unit):
    """The u of frames 1..n-1 where the sampled path (``_sampled_path``) has gone
    smoothstep(j / n) of its length, the joints' changes measured in ``unit`` (per joint:
    its range, or 1 for degrees)."""
    length = _path_length(path, unit)
    return np.interp([smoothstep(j / n) * length[-1] for j in range(1, n)], length, us)


def _motion_faults(model, start, frames, goal, fps):
    """(a joint goes faster than its human bound, velocity peaks, the fastest joint over
    its bound) of a digit's transition frames at ``fps``: lower is more natural."""
    q = np.vstack([start, *frames, goal])
    share = np.max(motion.joint_speeds(q, fps).max(axis=0) / motion.human_peak_deg_s(model))
    return (bool(share > 1.0), motion.velocity_peaks(motion.speed_profile(q, fps)),
            float(share))


# --------------------------------------------------------------------------------------------
# Building a timeline


class _Builder:
    """Per-frame arrays of one timeline, filled span by span."""

    def __init__(self, hand, fps, start_frame, n_frames, ahnn):
        self.hand = hand
        self.models = hand.models
        self.ahnn = ahnn
        self.fps = fps
        self.start_frame = start_frame
        self.n = n_frames
        self.q = {d: np.zeros((n_frames, len(self.models[d].dofs))) for d in DIGITS}
        self.acts = {d: np.zeros((n_frames, len(self.models[d].tendons))) for d in DIGITS}
        self.rot = np.tile(np.eye(3), (n_frames, 1, 1))
        self.off = np.zeros((n_frames, 3))
        self.transitions = []

    def set_pose(self, i, q):
        for d in DIGITS:
            self.q[d][i] = q[d]

    def hold(self, a, b, q):
        for i in range(a, b + 1):
            self.set_pose(i, q)

    def transition(self, a, b, q0, goal, labels):
        """Digits from ``q0`` (frame a) to ``goal`` (frame b), tendon-driven; frame b = goal."""
        n = b - a
        info = {"start": a + self.start_frame, "end": b + self.start_frame, "from": labels[0],
                "to": labels[1], "digits": {}}
        acts = None
        samples = min(max(SAMPLES[0], n), SAMPLES[1])
        for d in DIGITS:
            model = self.models[d]
            start, end = np.asarray(q0[d], float), np.asarray(goal[d], float)
            if np.max(np.abs(start - end)) <= EXACT_DEG:
                for i in range(a + 1, b + 1):
                    self.q[d][i] = goal[d]
                continue
            # A digit's transition is a pure function of its start, goal, frame count, frame
            # rate (the motion check) and networks' weights and noise floor; a text repeats
            # most of them (in 1000 random letters, 931 distinct of 3980), so each is
            # planned once.
            nets = self.ahnn.nets[d]
            memo = model_memo(model, "digit_transition")
            key = (nets.flex.stamp, nets.abd.stamp, self.ahnn.noise, start.tobytes(),
                   end.tobytes(), n, self.fps)
            found = memo.get(key)
            if found is None:
                if acts is None:  # the whole hand's first activations in one go
                    acts = self.ahnn.hand_activations(
                        {e: self.models[e].lengths(q0[e]) for e in DIGITS},
                        {e: self.models[e].lengths(goal[e]) for e in DIGITS})
                step, report = _digit_plan(self.ahnn, model, start, end, acts[d])
                applied = np.zeros((n, len(model.tendons)))
                frames, pace = _digit_frames(self.ahnn, model, step, end, n, applied,
                                             samples, self.fps)
                found = memo[key] = ({**report, "pace": pace},
                                     np.array(frames).reshape(n, len(start)), applied)
            report, frames, applied = found
            info["digits"][d] = dict(report)
            self.q[d][a + 1:b + 1] = frames
            self.acts[d][a + 1:b + 1] = applied
            if n == 0:
                self.q[d][b] = goal[d]
        moved = info["digits"]
        info["network_reached"] = (all(r["network"] for r in moved.values()) if moved
                                   else None)
        self.transitions.append(info)

    def wrist_blend(self, a, b, rot_a, off_a, rot_b, off_b):
        """Frames a+1 .. b-1 eased from the wrist state at a to the one at b."""
        n = b - a
        same = np.array_equal(rot_a, rot_b)  # most letters share the wrist's rotation
        if not same and n > 1:
            qa, qb = quaternion_from_matrix(rot_a), quaternion_from_matrix(rot_b)
        for j in range(1, n):
            u = smoothstep(j / n)
            self.rot[a + j] = rot_a if same else matrix_from_quaternion(
                quaternion_slerp(qa, qb, u))
            self.off[a + j] = off_a + u * (off_b - off_a)

    def finish(self, letters, markers):
        lengths, q = {}, {}
        for d in DIGITS:
            model = self.models[d]
            lengths[d] = np.array([model.lengths(row) for row in self.q[d]])
            # The keyed state is the tendon values; the angles are what they pose.
            q[d] = np.array([model.pose(row) for row in lengths[d]])
        frames = list(range(self.start_frame, self.start_frame + self.n))
        return Timeline(self.fps, self.hand.side, frames, lengths, q, self.rot, self.off,
                        letters, markers, self.transitions, self.acts)


def _check_start_frame(start_frame):
    if isinstance(start_frame, bool) or not isinstance(start_frame, (int, np.integer)):
        raise InputError(f"start_frame: expected a whole number, got {start_frame!r}")
    return int(start_frame)


def _check_fps(fps):
    low, high = FPS_RANGE
    if (isinstance(fps, bool) or not isinstance(fps, (int, float, np.number))
            or not low <= fps <= high):
        raise InputError(f"fps: expected a number in {low:g}-{high:g}, got {fps!r}")
    return float(fps)


def _path_state(pose, command, path, side, t):
    """(rotation, offset in the world in mm) of a letter at time t in [0, 1] of its hold."""
    if path is None:
        return pose.wrist, np.zeros(3)
    key = path.sample(t, side)
    rot = wrist_matrix(command.wrist, side, key.flex, key.deviation, key.rotation)
    return rot, SIGNER_TO_WORLD @ np.array(key.offset, dtype=float)


def _dominant(side):
    """World direction of the signer's dominant side for a hand of ``side``."""
    return SIGNER_TO_WORLD @ np.array([1.0 if side == "R" else -1.0, 0.0, 0.0])


def plan_signing(text, database, hand, *, rate=None, hold=None, fps=24, ahnn=None,
                 start_frame=1, progress=None):
    """The timeline of fingerspelling ``text``.

    Parameters
    ----------
    text : str, spelled with the letters and digits of ``database`` (fingerspell.spell)
    database : commands.CommandDatabase (its timing and paths are used)
    hand : solver.Hand (spec and side; its current angles are the start and end pose)
    rate, hold : letters per second and hold share, None for the database's timing
    fps : frames per second
    ahnn : ahnn.AHNN, or None to load the shipped weights (``AHNN.load()``)
    start_frame : frame number of the first frame
    progress : called with the finished share (0..1] after each distinct letter's handshape
        is resolved, after each letter's transition and after the closing one. It may raise
        (to cancel): the exception ends the planning.

    Returns
    -------
    Timeline. Raises InputError (before any work) for text that cannot be spelled and for
    invalid rate, hold, fps or start_frame; SpecError if the weights cannot be loaded.
    """
    timings = spell(text, database, rate=rate, hold=hold, fps=fps)
    start_frame = _check_start_frame(start_frame)
    side = hand.side
    commands = {t.char: database.get(t.char) for t in timings}
    steps = len(commands) + len(timings) + 1
    poses = {}
    for k, (c, cmd) in enumerate(commands.items()):
        poses[c] = resolve(cmd, hand)
        if progress is not None:
            progress((k + 1) / steps)
    ahnn = AHNN.load() if ahnn is None else ahnn
    n_frames = timings[-1].end_frame + 1
    b = _Builder(hand, timings[0].fps, start_frame, n_frames, ahnn)
    start_q = {d: np.array(hand.q[d], dtype=float) for d in DIGITS}
    timing = database.timing

    # Wrist state at the first and last frame of each letter's hold.
    states = []
    for t in timings:
        command, path = commands[t.char], database.path_of(t.char)
        states.append((_path_state(poses[t.char], command, path, side, 0.0),
                       _path_state(poses[t.char], command, path, side, 1.0)))

    b.set_pose(0, start_q)
    b.rot[0], b.off[0] = states[0][0]
    previous_q, previous_label = start_q, None
    prev_frame = 0
    prev_state = states[0][0]
    letters, markers = [], []
    for i, t in enumerate(timings):
        pose = poses[t.char]
        command, path = commands[t.char], database.path_of(t.char)
        hs, he = t.hold_start_frame, t.hold_end_frame
        b.transition(prev_frame, hs, previous_q, pose.q, (previous_label, t.char))
        b.wrist_blend(prev_frame, hs, *prev_state, *states[i][0])
        b.hold(hs, he, pose.q)
        for f in range(hs, he + 1):
            u = 0.0 if he == hs else (f - hs) / (he - hs)
            b.rot[f], b.off[f] = _path_state(pose, command, path, side, u)
        letters.append({"char": t.char, "start": t.start_frame + start_frame,
                        "hold_start": hs + start_frame, "hold_end": he + start_frame,
                        "end": t.end_frame + start_frame, "double": t.double})
        markers.append((hs + start_frame, t.char))
        previous_q, previous_label, prev_frame, prev_state = pose.q, t.char, he, states[i][1]
        if progress is not None:
            progress((len(commands) + i + 1) / steps)
    # Back to the starting pose, the wrist where the last letter left it, the offset home.
    last = timings[-1]
    rot_end, off_end = prev_state
    b.transition(prev_frame, last.end_frame, previous_q, start_q, (previous_label, None))
    b.wrist_blend(prev_frame, last.end_frame, rot_end, off_end, rot_end, np.zeros(3))
    b.rot[last.end_frame], b.off[last.end_frame] = rot_end, np.zeros(3)
    _double_letters(b, timings, timing, side)
    timeline = b.finish(letters, markers)
    if progress is not None:
        progress(1.0)
    return timeline


def _double_letters(b, timings, timing, side):
    """Add the slide or bounce of every doubled letter to the wrist offsets."""
    d = timing.double_distance_mm
    if timing.double_letter == "none" or d == 0.0:
        return
    for t in timings:
        if not t.double:
            continue
        s0, hs, he, e = t.start_frame, t.hold_start_frame, t.hold_end_frame, t.end_frame
        for f in range(s0, e + 1):
            if timing.double_letter == "slide":
                if f < hs:
                    p = smoothstep((f - s0) / (hs - s0))
                elif f <= he:
                    p = 1.0
                else:
                    p = 1.0 - smoothstep((f - he) / (e - he))
                b.off[f] += d * p * _dominant(side)
            elif s0 < f < hs:  # bounce: up and back down while the letter re-forms
                b.off[f] += d * math.sin(math.pi * (f - s0) / (hs - s0)) * np.array(
                    [0.0, 0.0, 1.0])


def plan_command(name, database, hand, *, frames=12, ahnn=None, start_frame=1, fps=24,
                 start_wrist=None):
    """The timeline of moving from the hand's current pose into hand command ``name``.

    ``frames`` frames of tendon-driven transition (as between letters) end at the command's
    exact pose; a command with a traced path then plays it over ``frames * duration`` more
    frames. The wrist turns from ``start_wrist`` (a (3, 3) world rotation; None: the command's
    own orientation throughout) to the command's.
    """
    if isinstance(frames, bool) or not isinstance(frames, (int, np.integer)) or frames < 1:
        raise InputError(f"frames: expected a whole number of at least 1, got {frames!r}")
    start_frame = _check_start_frame(start_frame)
    fps = _check_fps(fps)
    command = database.get(name)
    path = database.path_of(name)
    pose = resolve(command, hand)
    ahnn = AHNN.load() if ahnn is None else ahnn
    frames = int(frames)
    extra = max(1, round(frames * path.duration)) if path is not None else 0
    n = frames + extra + 1
    b = _Builder(hand, fps, start_frame, n, ahnn)
    start_q = {d: np.array(hand.q[d], dtype=float) for d in DIGITS}
    side = hand.side
    first = _path_state(pose, command, path, side, 0.0)
    rot0 = first[0] if start_wrist is None else np.asarray(start_wrist, dtype=float)
    b.set_pose(0, start_q)
    b.rot[0], b.off[0] = rot0, np.zeros(3)
    b.transition(0, frames, start_q, pose.q, (None, command.name))
    b.wrist_blend(0, frames, rot0, np.zeros(3), *first)
    b.hold(frames, n - 1, pose.q)
    for f in range(frames, n):
        u = 0.0 if extra == 0 else (f - frames) / extra
        b.rot[f], b.off[f] = _path_state(pose, command, path, side, u)
    letters = [{"char": command.name, "start": start_frame, "hold_start": frames + start_frame,
                "hold_end": n - 1 + start_frame, "end": n - 1 + start_frame, "double": False}]
    return b.finish(letters, [(frames + start_frame, command.name)])


__all__ = ["network_inbetween", "plan_command", "plan_signing"]
