"""Headless renders follow the keys: the render's own depsgraph poses the hand per frame."""

import bpy
import numpy as np
import pytest
from th_helpers import euler_of, expected_euler, fcurve_values, key_pose

import tendon_hand

FIST = [(f, "FDP", 0.0) for f in ("index", "middle", "ring", "pinky")] + [("thumb", "OP", 0.0)]
FRAME = 12


def markers(obj):
    """A small cube at every bone's tail, so the pose shows in a render."""
    bpy.ops.mesh.primitive_cube_add(size=0.012)
    cube = bpy.context.active_object
    mesh = cube.data
    bpy.data.objects.remove(cube)
    for bone in obj.data.bones:
        marker = bpy.data.objects.new(f"Marker {bone.name}", mesh)
        bpy.context.scene.collection.objects.link(marker)
        marker.parent = obj
        marker.parent_type = "BONE"
        marker.parent_bone = bone.name


def set_up_render(path_prefix):
    scene = bpy.context.scene
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(camera)
    camera.location = (0.0, 0.09, 0.45)  # above the back of the hand, looking down -Z
    scene.camera = camera
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.render.resolution_x = scene.render.resolution_y = 64
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    scene.display.render_aa = "OFF"
    scene.render.filepath = path_prefix


def render_still(path):
    bpy.context.scene.render.filepath = path
    bpy.ops.render.render(write_still=True)
    return pixels(path)


def pixels(path):
    image = bpy.data.images.load(path)
    try:
        return np.array(image.pixels[:])
    finally:
        bpy.data.images.remove(image)


@pytest.fixture
def animated(add_hand, tmp_path):
    obj = add_hand()
    key_pose(obj, 1, [])
    key_pose(obj, 24, FIST)
    markers(obj)
    set_up_render(str(tmp_path / "frame_"))
    bpy.context.scene.frame_set(1)
    return obj


@pytest.mark.parametrize("played", [False, True], ids=["fresh", "after-playback"])
def test_render_follows_the_keys(animated, tmp_path, played):
    obj = animated
    scene = bpy.context.scene
    if played:  # the frame-change handlers now predict every frame from what they read
        for k in range(1, 25):
            scene.frame_set(k)
        scene.frame_set(1)
    at_render = []

    def record(_scene, *_args):
        at_render.append((scene.frame_current, euler_of(obj)))

    bpy.app.handlers.render_post.append(record)
    try:
        # An animation render of frame 12 while the viewport stays on frame 1: the render's
        # depsgraph has the frame's values, the original datablock does not.
        scene.frame_start = scene.frame_end = FRAME
        bpy.ops.render.render(animation=True)
        animation = pixels(str(tmp_path / f"frame_{FRAME:04d}.png"))
        # A still of frame 12, the frame set without frame_set().
        scene.frame_current = FRAME
        still = render_still(str(tmp_path / "still.png"))
    finally:
        bpy.app.handlers.render_post.remove(record)
    expected = expected_euler(obj, fcurve_values(obj.data, FRAME))
    assert [frame for frame, _ in at_render] == [FRAME, FRAME]
    for _, euler in at_render:
        np.testing.assert_allclose(euler, expected, atol=1e-6)

    # The reference: the hand posed by frame_set(12), then frozen (extension disabled).
    scene.frame_set(FRAME)
    np.testing.assert_allclose(euler_of(obj), expected, atol=1e-6)
    tendon_hand.unregister()
    reference = render_still(str(tmp_path / "reference.png"))
    scene.frame_set(1)  # no handler now: the bones stay as frame 12 left them
    assert np.array_equal(render_still(str(tmp_path / "frozen.png")), reference)
    for k in range(len(obj.pose.bones)):
        obj.pose.bones[k].rotation_euler = (0.0, 0.0, 0.0)
    open_hand = render_still(str(tmp_path / "open.png"))

    assert np.array_equal(animation, reference)
    assert np.array_equal(still, reference)
    assert np.abs(open_hand - reference).max() > 0.5  # the renders do show the pose
