"""App handlers that pose every tendon hand from its tendon values (Blender layer).

The pose of a hand depends only on the current frame's tendon values, so each handler just
re-derives it: ``q = {digit: model.pose(values)}``, Euler angles from
``core.solver.euler_angles``, written to the pose bones where they differ.

``frame_change_pre``
    predicts: a frame already seen (the animation looping, scrubbing back) gets the values
    key the post handler read at that frame last time; a frame not seen yet gets the values
    its rig's F-curves give there, read ahead for the next frames of the scene's range too,
    with their poses solved at once. The hand is posed from the prediction before Blender
    evaluates the frame, so the pose is taken in by the frame's one evaluation pass. A
    prediction is never trusted: the post handler checks it (below). The F-curves are not
    read where they may not tell the values (NLA, drivers, a blended action), nor for a hand
    they predicted wrong twice in a row, until an Action changes.
``frame_change_post``
    reads a frame's values from the *evaluated* armature of the depsgraph it is given. That
    is right for every depsgraph: for the viewport the evaluated values are also flushed to
    the original datablock, but a render (``render.render(animation=True)``) evaluates its
    own depsgraph and leaves the original on the viewport's frame. The rotations go to the
    original pose bones; the object is tagged, and Blender's frame update runs a second,
    short evaluation pass that takes them in (for the viewport and for a render alike).
    When the values (and the model) are those the pre handler posed the hand with, the
    bones already hold their pose and nothing is written, so there is no second pass. A
    wrong prediction (keys edited, drivers, NLA) is corrected here and that hand's
    predictions are dropped.
``depsgraph_update_post``
    re-poses after edits that change values without a frame change: keyframes edited in the
    Graph Editor, undo, drivers, collections brought back into the view layer. Our own bone
    writes show up here as object updates; they find the pose unchanged and write nothing,
    which ends the feedback loop.
``load_post``, ``undo_post``, ``redo_post``
    drop cached state (names may now mean other datablocks) and re-pose.

A re-entry flag in :class:`HandlerState` keeps a handler from running inside another.
A rig that cannot be posed (lost bones, unreadable measurements) is skipped with one logged
warning per problem.

Speed (bench/bench_frames.py): per hand and frame the handlers read only the 24 values the
pose reads, take the pose from a per-rig memo (a pure function of the values; solved once
per distinct set of values) and write the 57 rotations with one ``foreach_set``. The write
tags the object with a transform update (``ID_RECALC_TRANSFORM``), which makes Blender sync
and re-evaluate the pose without the pose rebuild a geometry update (what a pose bone's RNA
update sends) costs. Written in the post handler, the pose needs a second evaluation pass
(about 20 us for a hand without a mesh, more with its skin); the pre handler's predictions
save that pass. Reading the F-curves ahead costs about 13 us per frame (``FCurve.evaluate``
per determining tendon); solving those poses together (``DigitModel.pose_many``) about 10 us.
"""

import logging
from dataclasses import dataclass, field

import bpy
from bpy.app.handlers import persistent

from . import posing, rigdata

logger = logging.getLogger(__name__)

_SEEN_SIZE = 4096  # frames remembered per hand for the pre handler's predictions
_AHEAD = 240  # frames (that one and the next) read off the F-curves when one is not seen
_EDITED_TYPES = (bpy.types.Armature, bpy.types.Object, bpy.types.Action, bpy.types.Scene,
                 bpy.types.Collection)


@dataclass
class HandlerState:
    """What the handlers remember between calls: numbers and names only."""

    busy: bool = False  # a handler is running (re-entry guard)
    evaluations: int = 0  # hands posed (counters for tests and the benchmark)
    writes: int = 0  # poses written after an evaluation (each needs another pass)
    predicted: int = 0  # hands posed ahead of a frame by the pre handler
    sampled: int = 0  # frames whose values were read off F-curves ahead
    hands: int = 0  # hands the post handler found last time (0: the pre handler idles)
    # (object name_full, armature name_full) -> {(frame, subframe): values key there}
    seen: dict = field(default_factory=dict)
    # object name_full -> (values key, RigModel) the pre handler posed it with this frame
    ahead: dict = field(default_factory=dict)
    misses: dict = field(default_factory=dict)  # hand -> wrong predictions in a row
    # hands whose F-curves may not tell their values (NLA, drivers ...) or told them wrong
    # twice in a row: not read ahead until an Action changes
    unsampled: set = field(default_factory=set)

    def reset(self):
        self.busy = False
        self.evaluations = self.writes = self.predicted = self.sampled = self.hands = 0
        self.seen.clear()
        self.ahead.clear()
        self.misses.clear()
        self.unsampled.clear()


STATE = HandlerState()


def _pose_evaluated(depsgraph, frame=None):
    """Pose every hand of the depsgraph's view layer from its evaluated tendon values.

    ``frame``: ``(frame, subframe)`` when called for a frame change; the values read are
    remembered for the pre handler, and a hand it posed from the same values with the same
    model is left as is. Objects of collections excluded from the view layer are not
    evaluated, so not posed (they are when the collection comes back: a depsgraph update).
    """
    viewport = depsgraph.mode == "VIEWPORT"
    ahead, STATE.ahead = STATE.ahead, {}
    hands = rigdata.hand_objects(depsgraph.view_layer)
    STATE.hands = len(hands)
    for obj, source in hands:
        arm = obj.data
        if source[2] and rigdata.adopt_raw(arm):
            logger.info("%s: adopted rig data stored by the rig builder", arm.name)
        name = obj.name_full
        try:
            rig = rigdata.rig_model(arm, source)
            key = rig.read_key(arm.evaluated_get(depsgraph))
            predicted, used = ahead.get(name, (None, None))
            if used is not rig:
                predicted = None  # posed with another model (measurements changed since)
            changed = predicted != key and posing.pose_object(obj, key, rig)
        except rigdata.RigError as error:
            posing.warn_once(obj, f"{error}; the handler skips it")
            continue
        if frame is not None:
            hand = (name, arm.name_full)
            seen = STATE.seen.setdefault(hand, {})
            if predicted is None:
                pass
            elif predicted != key:
                seen.clear()  # keys were edited: predictions from before are stale
                misses = STATE.misses[hand] = STATE.misses.get(hand, 0) + 1
                if misses > 1:  # wrong again, though read off the edited curves
                    STATE.unsampled.add(hand)
            elif STATE.misses:
                STATE.misses.pop(hand, None)
            if len(seen) >= _SEEN_SIZE:
                seen.clear()
            seen[frame] = key
        if viewport:  # a render's frame is not the state the next slider move starts from
            posing.remember(arm, key)
        STATE.evaluations += 1
        STATE.writes += changed


def _read_ahead(scene, arm, rig, hand, frame):
    """The values key of ``hand`` at ``frame`` from its F-curves, or None.

    Also reads the next frames of the scene's (preview) range not seen yet, up to _AHEAD,
    and solves their poses at once, so a first playback is predicted like a replay.
    """
    if hand in STATE.unsampled or bpy.app.is_job_running("RENDER"):
        # (a render job's thread must not read curves the interface may be editing)
        return None
    curves = rigdata.readable_curves(arm, scene)
    if curves is None:
        STATE.unsampled.add(hand)
        return None
    seen = STATE.seen.setdefault(hand, {})
    if len(seen) + _AHEAD > _SEEN_SIZE:
        seen.clear()
    frames = [frame]
    if scene.use_preview_range:
        start, end = scene.frame_preview_start, scene.frame_preview_end
    else:
        start, end = scene.frame_start, scene.frame_end
    if start <= frame[0] <= end:
        frames += [(f, 0.0) for f in range(frame[0] + 1, min(frame[0] + _AHEAD, end + 1))
                   if (f, 0.0) not in seen]
    keys = rigdata.curve_keys(arm, rig, curves, [f + sub for f, sub in frames])
    rig.solve_ahead(keys)
    seen.update(zip(frames, keys, strict=True))
    STATE.sampled += len(frames)
    return keys[0]


def _pose_ahead(view_layer, scene, frame):
    """Pose the hands of ``view_layer`` whose values at ``frame`` are known ahead.

    Known: read at that frame before, or read off the F-curves (:func:`_read_ahead`). The
    same hands, with the same checks, as the post handler poses (see the module doc).
    """
    for obj, source in rigdata.hand_objects(view_layer):
        arm = obj.data
        hand = (obj.name_full, arm.name_full)
        seen = STATE.seen.get(hand)
        key = None if seen is None else seen.get(frame)
        try:
            rig = rigdata.rig_model(arm, source)
            if key is None:
                key = _read_ahead(scene, arm, rig, hand, frame)
                if key is None:
                    continue
            posing.pose_object(obj, key, rig)
        except rigdata.RigError:
            continue  # the post handler reports it
        STATE.ahead[obj.name_full] = (key, rig)
        STATE.predicted += 1


def _guarded(work, *args):
    if STATE.busy:
        return
    STATE.busy = True
    try:
        work(*args)
    finally:
        STATE.busy = False


def _frame(scene):
    return scene.frame_current, scene.frame_subframe


@persistent
def on_frame_change_pre(scene, *_args):
    # Blender passes no depsgraph here: the hands predicted are those of the context's view
    # layer, when that is the scene changing frame (the post handler poses the others).
    if STATE.hands and scene == bpy.context.scene and bpy.context.view_layer is not None:
        _guarded(_pose_ahead, bpy.context.view_layer, scene, _frame(scene))


@persistent
def on_frame_change_post(scene, depsgraph=None):
    _guarded(_pose_evaluated, depsgraph or bpy.context.evaluated_depsgraph_get(),
             _frame(scene))


@persistent
def on_depsgraph_update_post(_scene, depsgraph):
    if posing.STATE.writing:
        return
    edited = [u.id for u in depsgraph.updates if isinstance(u.id, _EDITED_TYPES)]
    if STATE.unsampled and any(isinstance(id_, bpy.types.Action) for id_ in edited):
        STATE.unsampled.clear()  # curves edited: they may tell the values now
        STATE.misses.clear()
    if edited:
        _guarded(_pose_evaluated, depsgraph)


def _repose_all():
    if bpy.context.view_layer is not None:
        _guarded(_pose_evaluated, bpy.context.evaluated_depsgraph_get())


@persistent
def on_load_post(*_args):
    posing.reset()
    STATE.reset()
    _repose_all()


@persistent
def on_undo_redo_post(*_args):
    posing.STATE.forget_data()
    STATE.reset()
    _repose_all()


_HANDLERS = (
    ("frame_change_pre", on_frame_change_pre),
    ("frame_change_post", on_frame_change_post),
    ("depsgraph_update_post", on_depsgraph_update_post),
    ("load_post", on_load_post),
    ("undo_post", on_undo_redo_post),
    ("redo_post", on_undo_redo_post),
)


def _remove_all():
    # By name too: a reloaded module's functions are new objects, the old ones must go.
    for list_name, fn in _HANDLERS:
        handlers = getattr(bpy.app.handlers, list_name)
        for h in list(handlers):
            if h is fn or (getattr(h, "__module__", None) == fn.__module__
                           and getattr(h, "__name__", None) == fn.__name__):
                handlers.remove(h)


def register():
    _remove_all()
    for list_name, fn in _HANDLERS:
        getattr(bpy.app.handlers, list_name).append(fn)


def unregister():
    _remove_all()
    STATE.reset()
    posing.reset()


__all__ = ["STATE", "HandlerState", "on_depsgraph_update_post", "on_frame_change_post",
           "on_frame_change_pre", "on_load_post", "on_undo_redo_post", "register", "unregister"]
