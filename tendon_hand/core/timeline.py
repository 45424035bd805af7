"""A timeline: per-frame animation data (tendon values, joint angles, wrist) of a hand.

``signing.plan_signing`` and ``signing.plan_command`` make timelines; ``bake.py`` keys them
onto a rig, ``landmarks`` turns them into MediaPipe points. :func:`timeline_problem` says
whether a timeline can be keyed onto a hand of a given side.

Units: frames (integers), degrees, normalised tendon lengths, millimetres.
"""

from dataclasses import dataclass, field

import numpy as np

from .anatomy import DIGITS, tendons
from .errors import InputError


@dataclass
class Timeline:
    """Per-frame animation data of a signed text or a hand command.

    Attributes
    ----------
    fps : frames per second
    side : "R" or "L"
    frames : frame numbers, consecutive integers from ``start_frame``
    lengths : {digit: ndarray (n_frames, n_tendons)}, the normalised tendon values to key at
        every frame (anatomy.tendons order); the rig's pure pose function turns them into
        bone rotations
    q : {digit: ndarray (n_frames, n_dofs)}, joint angles in degrees, ``models[d].pose`` of
        ``lengths`` at every frame (for checks and previews)
    wrist_rotation : ndarray (n_frames, 3, 3), the hand frame's rotation in the world
    wrist_offset : ndarray (n_frames, 3), the hand's displacement in the world, mm (paths and
        double letters)
    letters : [{"char", "start", "hold_start", "hold_end", "end", "double"}] in frames
    markers : [(frame, label)], one per letter at its hold_start
    transitions : one dict per transition: "start", "end" (frames), "from", "to" (letters, or
        None for the hand's starting pose), "network_reached" (True / False; None when no
        digit had to move) and "digits": {digit: {"network": reached alone, "error_deg":
        after the network's step, "network_motion_share" (the network step's share of the
        digit's joint change, phase by phase end to end), "drive_steps" (the further network
        steps kept), "set_lengths" (the last resort ran), "pace" (what spaced the frames:
        "step", the network step's path; "range" or "degrees", the transition's own path
        measured in shares of the joints' ranges or in degrees)}} for the digits that moved
    activations : {digit: ndarray (n_frames, n_tendons)}, per frame the first network
        step's activations times its applied share (zero in holds; the further steps' and
        the last resort's correction is in the tendon values), ``anatomy.tendons`` order
    """

    fps: float
    side: str
    frames: list
    lengths: dict
    q: dict
    wrist_rotation: np.ndarray
    wrist_offset: np.ndarray
    letters: list
    markers: list
    transitions: list = field(default_factory=list)
    activations: dict | None = None

    @property
    def network_reached(self):
        """Per transition that moved a digit: did the networks alone reach the next pose?"""
        return [t["network_reached"] for t in self.transitions
                if t["network_reached"] is not None]

    @property
    def network_share(self):
        """Share of those transitions the networks reached alone (None if there are none)."""
        reached = self.network_reached
        return sum(reached) / len(reached) if reached else None

    @property
    def phase_counts(self):
        """How the digits' moves of all transitions were made: {"network": one network step
        reached the goal, "drive": further network steps did, "lengths": the last resort set
        the tendon lengths} (:func:`digit_phase`)."""
        counts = dict.fromkeys(PHASES, 0)
        for t in self.transitions:
            for report in t["digits"].values():
                counts[digit_phase(report)] += 1
        return counts

    def index(self, frame):
        """Row of ``frame`` in the per-frame arrays."""
        i = int(frame) - self.frames[0]
        if not 0 <= i < len(self.frames):
            raise InputError(f"frame {frame} is outside the timeline "
                             f"({self.frames[0]}-{self.frames[-1]})")
        return i


PHASES = ("network", "drive", "lengths")


def timeline_how(timeline):
    """One line for a log: how the networks made a timeline's transitions, the last resort
    counted."""
    reached, counts = timeline.network_reached, timeline.phase_counts
    return (f"the networks alone reached {sum(reached)} of {len(reached)} transitions; of "
            f"{sum(counts.values())} digit moves, {counts['network']} by one network step, "
            f"{counts['drive']} by more, {counts['lengths']} by the last resort (tendon "
            f"lengths set)")


def digit_phase(report):
    """The last phase a digit's move needed (``PHASES``), from its report in
    ``Timeline.transitions``; None without one."""
    if not report:
        return None
    if report.get("set_lengths"):
        return "lengths"
    return "network" if report.get("network") else "drive"


_VALUE_SLACK = 1e-5  # tendon values this far outside [0, 1], rotations this far off orthonormal


def timeline_problem(timeline, side, joint_angles=False):
    """What makes ``timeline`` unfit to key onto a ``side`` hand, or None when it is fit.

    Checks the frames (consecutive whole numbers), the side, the shapes and ranges of the
    tendon values, the wrist (proper rotations, finite offsets) and the markers (within the
    frames); ``joint_angles``: ``timeline.q`` is keyed too, so it needs a row per frame.
    """
    frames = np.asarray(timeline.frames)
    n = len(frames)
    if n == 0:
        return "the timeline has no frames"
    if not np.array_equal(frames, np.arange(frames[0], frames[0] + n)):
        return "the timeline's frames are not consecutive whole numbers"
    if timeline.side != side:
        hands = {"R": "right", "L": "left"}
        return (f"the timeline is for a {hands[timeline.side]} hand, the rig is a "
                f"{hands[side]} hand")
    for digit in DIGITS:
        values = np.asarray(timeline.lengths[digit], dtype=float)
        if values.shape != (n, len(tendons(digit))):
            return (f"{digit} tendon values: expected shape {(n, len(tendons(digit)))}, "
                    f"got {values.shape}")
        if not np.all(np.isfinite(values)) or values.min() < -_VALUE_SLACK \
                or values.max() > 1.0 + _VALUE_SLACK:
            return f"{digit} tendon values must be finite and within [0, 1]"
        if joint_angles and np.shape(timeline.q[digit])[0] != n:
            return f"{digit} joint angles: expected {n} frames"
    rot = np.asarray(timeline.wrist_rotation, dtype=float)
    off = np.asarray(timeline.wrist_offset, dtype=float)
    if rot.shape != (n, 3, 3) or off.shape != (n, 3):
        return (f"wrist: expected rotations ({n}, 3, 3) and offsets ({n}, 3), got "
                f"{rot.shape} and {off.shape}")
    if not (np.all(np.isfinite(rot)) and np.all(np.isfinite(off))):
        return "wrist rotations and offsets must be finite"
    gram = np.einsum("nji,njk->nik", rot, rot)
    if np.abs(gram - np.eye(3)).max() > _VALUE_SLACK or np.linalg.det(rot).min() <= 0.0:
        return "wrist rotations must be proper rotation matrices"
    first, last = int(frames[0]), int(frames[-1])
    for frame, label in timeline.markers:
        if not first <= frame <= last:
            return (f"marker {label!r} at frame {frame} is outside the timeline "
                    f"({first}-{last})")
    return None


__all__ = ["PHASES", "Timeline", "digit_phase", "timeline_how", "timeline_problem"]
