"""Signing text and applying hand commands: what the bake writes, plays and leaves on errors."""

import bpy
import mathutils
import numpy as np
import pytest
from th_helpers import euler_of, matrices

import tendon_hand
from tendon_hand import anim, bake, commanddb, stage
from tendon_hand.core import handshapes as hs
from tendon_hand.core.anatomy import DIGITS, tendons
from tendon_hand.core.commands import WristPose
from tendon_hand.core.handshapes import resolve
from tendon_hand.core.signing import plan_signing
from tendon_hand.core.skeleton import forward_kinematics
from tendon_hand.core.solver import Hand, bases
from tendon_hand.panels import commands as commands_panel

TEXT = "hi"  # short: every sign_text plans it (about a second)


@pytest.fixture(autouse=True)
def user_dir(tmp_path, monkeypatch):
    """The user's hand commands file in a temporary folder, never the real config."""
    folder = tmp_path / "user"
    monkeypatch.setenv(commanddb.USER_DIR_ENV, str(folder))
    commanddb.forget()
    yield folder
    commanddb.forget()


def tendon_curves(arm):
    curves = anim.fcurve_map(arm)
    return {(d, t): curves.get((f"tendon_hand.{d}.{t}", 0)) for d in DIGITS for t in tendons(d)}


def keys_of(fc):
    return np.array([tuple(k.co) for k in fc.keyframe_points])


def expected_timeline(obj, text, start_frame):
    """The core's plan of what sign_text bakes (the rig open, the scene's 24 fps)."""
    db, _ = commanddb.database()
    return plan_signing(text, db, commanddb.current_hand(obj), start_frame=start_frame)


def letter_fk(obj, char):
    """Core pose matrices (metres) of letter ``char`` resolved for the rig's hand."""
    hand = commanddb.current_hand(obj)
    db, _ = commanddb.database()
    pose = resolve(db.get(char), Hand(hand.spec, hand.side))
    fk = forward_kinematics(hand.skeleton, bases(hand.skeleton, pose.q))
    fk[:, :3, 3] /= 1000.0
    return fk, pose


@pytest.fixture
def signed(add_hand):
    """A right hand that signed TEXT from frame 5."""
    obj = add_hand()
    bpy.context.scene.frame_set(5)
    assert bpy.ops.tendon_hand.sign_text(text=TEXT) == {"FINISHED"}
    return obj, expected_timeline(obj, TEXT, 5)


def test_sign_text_keys_every_tendon_at_every_frame(signed):
    obj, timeline = signed
    frames = np.array(timeline.frames, dtype=float)
    assert frames[0] == 5
    for (digit, tendon), fc in tendon_curves(obj.data).items():
        assert fc is not None and fc.group.name == digit.capitalize()
        keys = keys_of(fc)
        assert np.array_equal(keys[:, 0], frames)
        k = tendons(digit).index(tendon)
        assert keys[:, 1] == pytest.approx(timeline.lengths[digit][:, k], abs=1e-6)
    wrist = anim.fcurve_map(obj)
    assert obj.rotation_mode == "QUATERNION"
    assert {("rotation_quaternion", i) for i in range(4)} | {("location", i) for i in range(3)} \
        == set(wrist)
    scene = bpy.context.scene
    assert scene.frame_start <= 5 and scene.frame_end >= timeline.frames[-1]


def test_markers_name_the_letters_at_their_hold_starts(signed):
    _obj, timeline = signed
    markers = sorted((m.frame, m.name) for m in bpy.context.scene.timeline_markers)
    assert markers == [(letter["hold_start"], letter["char"]) for letter in timeline.letters]
    assert [name for _, name in markers] == ["H", "I"]


def test_the_pose_at_a_hold_frame_is_the_letters_pose(signed):
    obj, timeline = signed
    letter = timeline.letters[1]  # I
    frame = (letter["hold_start"] + letter["hold_end"]) // 2
    bpy.context.scene.frame_set(frame)
    fk, pose = letter_fk(obj, letter["char"])
    got = matrices(obj)
    assert got[:, :3, 3] == pytest.approx(fk[:, :3, 3], abs=2e-5)
    assert got[:, :3, :3] == pytest.approx(fk[:, :3, :3], abs=1e-3)
    assert np.array(obj.matrix_world.to_3x3()) == pytest.approx(pose.wrist, abs=1e-5)


def test_baked_bones_play_without_the_extension(add_hand):
    obj = add_hand()
    scene = bpy.context.scene
    assert bpy.ops.tendon_hand.sign_text(text=TEXT, bake_bones=True) == {"FINISHED"}
    timeline = expected_timeline(obj, TEXT, 1)
    curves = anim.fcurve_map(obj)
    bone_curves = [fc for (path, _), fc in curves.items() if path.startswith("pose.bones")]
    assert len(bone_curves) == 19 * 3
    assert all(len(fc.keyframe_points) == len(timeline.frames) for fc in bone_curves)
    frames = [letter["hold_start"] for letter in timeline.letters]
    with_extension = {}
    for frame in frames:
        scene.frame_set(frame)
        with_extension[frame] = matrices(obj), np.array(obj.matrix_world)
    tendon_hand.unregister()
    for frame in reversed(frames):
        scene.frame_set(frame)
        bones, world = with_extension[frame]
        assert matrices(obj) == pytest.approx(bones, abs=1e-5)
        assert np.array(obj.matrix_world) == pytest.approx(world, abs=1e-6)
    assert not np.allclose(*(with_extension[f][0] for f in frames), atol=1e-3)


def test_unsupported_characters_bake_nothing_and_are_all_named(add_hand):
    obj = add_hand()
    assert bpy.ops.tendon_hand.key_hand() == {"FINISHED"}
    before = {k: keys_of(fc) for k, fc in tendon_curves(obj.data).items()}
    with pytest.raises(RuntimeError) as error:
        bpy.ops.tendon_hand.sign_text(text="h\u20acllo \u2603 ok")
    assert "\u20ac" in str(error.value) and "\u2603" in str(error.value)
    assert "2 characters" in str(error.value)
    after = tendon_curves(obj.data)
    assert set(after) == set(before)
    assert all(np.array_equal(keys_of(after[k]), before[k]) for k in before)
    assert obj.animation_data is None and len(bpy.context.scene.timeline_markers) == 0


def test_lowercase_and_accents_are_spelled(add_hand):
    add_hand()
    assert bpy.ops.tendon_hand.sign_text(text="\u00e9a") == {"FINISHED"}
    assert [m.name for m in bpy.context.scene.timeline_markers] == ["E", "A"]


def test_a_bake_failing_midway_leaves_nothing(add_hand, monkeypatch):
    obj = add_hand()
    scene = bpy.context.scene
    for frame in (1, 8):
        scene.frame_set(frame)
        obj.data.tendon_hand.index.FDP = 0.5 if frame == 8 else 1.0
        assert bpy.ops.tendon_hand.key_hand() == {"FINISHED"}
    before = {k: anim.read_keys(fc) for k, fc in tendon_curves(obj.data).items()}
    action = anim.action_of(obj.data)
    frame_range = scene.frame_start, scene.frame_end
    timeline = expected_timeline(obj, TEXT, 1)
    real, calls = anim.set_keys, []

    def failing(*args, **kwargs):
        calls.append(1)
        if len(calls) == 40:  # after every tendon, in the middle of the wrist
            raise RuntimeError("simulated failure")
        return real(*args, **kwargs)

    monkeypatch.setattr(anim, "set_keys", failing)
    with pytest.raises(RuntimeError, match="simulated"):
        bake.bake_timeline(obj, timeline, bake_bones=True)
    after = tendon_curves(obj.data)
    assert anim.action_of(obj.data) == action and len(anim.fcurves(obj.data)) == 36
    for k, keys in before.items():
        got = anim.read_keys(after[k])
        assert all(np.array_equal(got[name], keys[name]) for name in keys), k
    assert obj.animation_data is None and obj.rotation_mode == "XYZ"
    assert len(scene.timeline_markers) == 0 and (scene.frame_start, scene.frame_end) == frame_range
    assert len(bpy.data.actions) == 1


def test_a_rebake_replaces_keys_inside_its_range_only(add_hand):
    obj = add_hand()
    scene = bpy.context.scene
    scene.frame_set(200)
    obj.data.tendon_hand.index.FDP = 0.25
    assert bpy.ops.tendon_hand.key_hand() == {"FINISHED"}
    for _ in range(2):
        scene.frame_set(1)
        assert bpy.ops.tendon_hand.sign_text(text=TEXT) == {"FINISHED"}
    timeline = expected_timeline(obj, TEXT, 1)
    keys = keys_of(tendon_curves(obj.data)[("index", "FDP")])
    assert list(keys[:, 0]) == [*timeline.frames, 200]
    assert keys[-1, 1] == pytest.approx(0.25, abs=1e-6)
    assert len(scene.timeline_markers) == len(timeline.letters)


def test_apply_hand_command_keys_fist(add_hand):
    obj = add_hand()
    scene = bpy.context.scene
    scene.frame_set(10)
    assert bpy.ops.tendon_hand.apply_hand_command(command="FIST", frames=6) == {"FINISHED"}
    for fc in tendon_curves(obj.data).values():
        assert list(keys_of(fc)[:, 0]) == list(range(10, 17))
    assert anim.fcurves(obj) == []  # the wrist is left alone unless asked
    scene.frame_set(16)
    fk, _pose = letter_fk(obj, "FIST")
    assert matrices(obj)[:, :3, 3] == pytest.approx(fk[:, :3, 3], abs=2e-5)


def test_save_pose_command_round_trip(add_hand, user_dir):
    obj = add_hand()
    arm = obj.data.tendon_hand
    arm.index.FDP = 0.4
    arm.ring.FDS = 0.3
    arm.thumb.OP = 0.5
    saved = euler_of(obj)
    assert bpy.ops.tendon_hand.save_pose_command(name="my_pose") == {"FINISHED"}
    assert (user_dir / commanddb.USER_FILE_NAME).is_file()
    names = [item[0] for item in commanddb.command_items(None, bpy.context)]
    assert "MY_POSE" in names and "FIST" in names
    assert bpy.ops.tendon_hand.reset_hand() == {"FINISHED"}
    scene = bpy.context.scene
    scene.frame_set(1)
    assert bpy.ops.tendon_hand.apply_hand_command(command="MY_POSE", frames=4) == {"FINISHED"}
    scene.frame_set(5)
    assert euler_of(obj) == pytest.approx(saved, abs=2e-4)


@pytest.mark.parametrize("side", ["R", "L"])
def test_save_pose_command_keeps_the_wrist(add_hand, user_dir, side):
    obj = add_hand(side)
    scene = bpy.context.scene
    scene.frame_set(1)
    assert bpy.ops.tendon_hand.apply_hand_command(command="P", frames=4,
                                                  use_wrist=True) == {"FINISHED"}
    scene.frame_set(5)
    obj.rotation_quaternion.rotate(mathutils.Euler((0.1, -0.2, 0.15)))  # and a bit more
    turned = np.array(obj.matrix_basis.to_3x3())
    assert bpy.ops.tendon_hand.save_pose_command(name="turned") == {"FINISHED"}
    assert bpy.ops.tendon_hand.save_pose_command(name="upright", use_wrist=False) == {
        "FINISHED"}
    other = add_hand(side, location=(0.4, 0.0, 0.0))
    for name, expected in (("TURNED", turned),
                           ("UPRIGHT", hs.wrist_matrix(WristPose(), side))):
        scene.frame_set(20)
        assert bpy.ops.tendon_hand.apply_hand_command(command=name, frames=4,
                                                      use_wrist=True) == {"FINISHED"}
        scene.frame_set(24)
        np.testing.assert_allclose(np.array(other.matrix_basis.to_3x3()), expected, atol=1e-4)


def test_a_malformed_user_entry_is_reported_and_the_rest_loads(add_hand, user_dir):
    user_dir.mkdir(parents=True)
    (user_dir / commanddb.USER_FILE_NAME).write_text(
        'format = 1\n\n[GOOD]\nindex = "CLOSE"\n\n[BAD]\nindex = "BENDY"\n', encoding="utf-8")
    db, errors = commanddb.database()
    assert "GOOD" in db and "BAD" not in db and "FIST" in db
    assert len(errors) == 1
    message = commanddb.error_summary(errors)
    assert "hand_commands.toml:7" in message and "BAD" in message and "BENDY" in message
    add_hand()
    assert bpy.ops.tendon_hand.apply_hand_command(command="GOOD") == {"FINISHED"}


def test_a_left_hand_mirrors_the_right(blender):
    from th_helpers import add_hand

    scene = bpy.context.scene
    hands = {}
    for side in ("R", "L"):
        hands[side] = add_hand(side)
        assert bpy.ops.tendon_hand.sign_text(text="g") == {"FINISHED"}
    frame = scene.timeline_markers[0].frame
    scene.frame_set(frame)
    bpy.context.view_layer.update()
    mirror = np.diag([-1.0, 1.0, 1.0])
    world = {}
    for side, obj in hands.items():
        ev = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
        world[side] = np.array([np.array(ev.matrix_world @ pb.head) for pb in ev.pose.bones])
    assert world["L"] == pytest.approx(world["R"] @ mirror, abs=1e-5)
    assert not np.allclose(world["L"], world["R"], atol=1e-3)


def test_commands_panel_draws_the_scene_settings(add_hand):
    from test_panels import draw

    add_hand()
    log = draw(commands_panel.VIEW3D_PT_tendon_hand_commands)
    props = {entry[1] for entry in log if entry[0] == "prop"}
    assert {"text", "rate", "hold", "bake_bones", "command", "command_frames"} <= props
    operators = {entry[1] for entry in log if entry[0] == "operator"}
    assert operators == {"tendon_hand.sign_text", "tendon_hand.apply_hand_command",
                         "tendon_hand.save_pose_command"}


def test_a_render_follows_the_baked_wrist(blender, tmp_path):
    """Transition frames of an animation render show the keyed wrist (posing.py's 'TIME')."""
    scene, obj = stage.new_scene("R", 24)
    db, _ = commanddb.database()
    timeline = plan_signing("gp", db, commanddb.current_hand(obj))
    bake.bake_timeline(obj, timeline, scene=scene)
    stage.set_resolution(scene, 32, 32)
    stage.frame_camera(scene, np.array([[-0.15, -0.15, -0.15], [0.15, 0.15, 0.15]]))
    frame = (timeline.letters[0]["hold_end"] + timeline.letters[1]["hold_start"]) // 2
    scene.frame_set(1)
    with stage.quiet():
        animation = stage.render_frames(scene, tmp_path / "frames", frame, frame)[0]
        still = stage.render_still(scene, tmp_path / "still.png", frame, aa="FXAA")
    assert pixels(animation) == pytest.approx(pixels(still), abs=0.02)


def pixels(path):
    image = bpy.data.images.load(str(path))
    try:
        return np.array(image.pixels[:])
    finally:
        bpy.data.images.remove(image)


def test_the_users_timing_is_the_default_rate(add_hand, user_dir):
    user_dir.mkdir(parents=True)
    (user_dir / commanddb.USER_FILE_NAME).write_text(
        "format = 1\n\n[timing]\nletters_per_second = 2.0\n", encoding="utf-8")
    assert bpy.context.scene.tendon_hand.rate == 2.0
    obj = add_hand()
    assert bpy.ops.tendon_hand.sign_text(text=TEXT) == {"FINISHED"}
    timeline = expected_timeline(obj, TEXT, 1)
    fc = tendon_curves(obj.data)[("index", "FDP")]
    assert len(fc.keyframe_points) == len(timeline.frames) > 24  # two letters at 2 per second
