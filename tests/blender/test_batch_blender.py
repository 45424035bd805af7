"""``batch`` jobs that render or save a .blend: one scene reused, image landmarks."""

import json

import bpy
import numpy as np

from tendon_hand.batch.runner import run_batch


def video_frames(path):
    import av  # comes with pose-format

    with av.open(str(path)) as video:
        return np.array([f.to_ndarray(format="rgb24") for f in video.decode(video=0)],
                        dtype=float)


def png_pixels(path):
    image = bpy.data.images.load(str(path))
    try:
        return np.array(image.pixels[:]).reshape(image.size[1], image.size[0], -1)
    finally:
        bpy.data.images.remove(image)


def test_render_and_blend_jobs_reuse_one_scene(tmp_path, monkeypatch):
    # Each video's frames are also rendered as PNG files before H.264 encodes them: the lossy
    # codec can turn a one-level difference into tens of levels at a 32-pixel frame's edge.
    from tendon_hand import stage

    frames, render_video = [], stage.render_video

    def render_both(scene, path, start, end):
        frames.append(stage.render_frames(scene, tmp_path / f"frames{len(frames)}", start, end))
        return render_video(scene, path, start, end)

    monkeypatch.setattr(stage, "render_video", render_both)
    jobs = tmp_path / "jobs.jsonl"
    rows = [{"id": "b-left", "command": "B", "side": "L", "transition": 2,
             "outputs": "landmarks render", "resolution": 32,
             "vary": "camera lighting background skin", "seed": 2},
            {"id": "a", "command": "A", "transition": 2, "outputs": "landmarks render blend",
             "resolution": 32}]
    jobs.write_text("".join(json.dumps(r) + "\n" for r in rows), encoding="utf-8")
    assert run_batch(jobs, tmp_path / "out", progress=False) == 0
    # Job a after a varied job on the reused scene gives what it gives alone.
    alone = tmp_path / "alone.jsonl"
    alone.write_text(json.dumps(rows[1]) + "\n", encoding="utf-8")
    assert run_batch(alone, tmp_path / "alone", progress=False) == 0
    a, b = (np.array([f["image_landmarks"] for f in json.loads(
        (tmp_path / d / "a" / "landmarks.json").read_text())["frames"]])
        for d in ("out", "alone"))
    assert np.allclose(a, b, atol=1e-6)
    # The pictures too: nothing of b-left's drawn light, background or skin carried over.
    # Rendered in the order b-left, a (batch), a (alone).
    other, shown, alone_shown = (np.array([png_pixels(f) for f in paths]) for paths in frames)
    assert shown.shape == alone_shown.shape == (3, 32, 32, 4)
    assert np.abs(shown - alone_shown).max() <= 1.5 / 255
    assert np.abs(shown - other).mean() > 10 / 255  # another hand, camera and look
    videos = [video_frames(tmp_path / d / "a" / "render.mp4") for d in ("out", "alone")]
    assert videos[0].shape == videos[1].shape == (3, 32, 32, 3)
    # What H.264 kept of the pictures (its frames are stored top row first).
    assert np.abs(videos[0] / 255 - shown[:, ::-1, :, :3]).mean() < 0.03
    out = tmp_path / "out"
    assert sorted(p.name for p in (out / "a").iterdir()) == [
        "job.json", "landmarks.json", "render.mp4", "scene.blend"]
    assert sorted(p.name for p in (out / "b-left").iterdir()) == [
        "job.json", "landmarks.json", "render.mp4"]
    assert (out / "a" / "render.mp4").stat().st_size > 0
    for name in ("a", "b-left"):
        doc = json.loads((out / name / "landmarks.json").read_text())
        image = np.array([f["image_landmarks"] for f in doc["frames"]])
        assert image.shape == (3, 21, 3)
        # The camera frames the hand: every landmark inside the picture, not in one corner.
        assert image[..., :2].min() > 0.0 and image[..., :2].max() < 1.0
        assert np.ptp(image[..., 0]) > 0.2 and np.ptp(image[..., 1]) > 0.2
        assert abs(image[:, 0, 2]).max() < 1e-9  # depth relative to the wrist
        # The fingertips are above the wrist in the picture (y grows downward).
        assert image[-1, 12, 1] < image[-1, 0, 1]
    drawn = json.loads((out / "b-left" / "job.json").read_text())["drawn"]
    assert set(drawn) == {"camera", "lighting", "background", "skin"}
    # The saved scene holds one animated right hand and plays the job's frames.
    bpy.ops.wm.open_mainfile(filepath=str(out / "a" / "scene.blend"))
    try:
        scene = bpy.context.scene
        assert (scene.frame_start, scene.frame_end) == (1, 3)
        shown = [o for o in scene.objects if o.type == "ARMATURE" and not o.hide_render]
        assert [o.name for o in shown] == ["TendonHand.R"]
        assert shown[0].animation_data is not None or shown[0].data.animation_data is not None
        # Nothing of the job before it (another hand, its actions) went into the file.
        assert len(bpy.data.armatures) == 1 and len(bpy.data.actions) == 2
    finally:
        bpy.ops.wm.read_factory_settings(use_empty=True)


def test_each_blend_file_holds_its_own_job_only(tmp_path):
    jobs = tmp_path / "jobs.jsonl"
    rows = [{"id": "l", "command": "B", "side": "L", "transition": 2, "outputs": "blend"},
            {"id": "m", "command": "A", "transition": 2, "outputs": "blend",
             "vary": "measurements", "seed": 4},
            {"id": "r", "command": "A", "transition": 2, "outputs": "landmarks render blend",
             "resolution": 32}]
    jobs.write_text("".join(json.dumps(r) + "\n" for r in rows), encoding="utf-8")
    assert run_batch(jobs, tmp_path / "out", progress=False) == 0
    sizes = {}
    for row in rows:
        path = tmp_path / "out" / row["id"] / "scene.blend"
        sizes[row["id"]] = path.stat().st_size
        bpy.ops.wm.open_mainfile(filepath=str(path))
        try:
            assert len(bpy.data.armatures) == 1, row["id"]
            assert len(bpy.data.actions) == 2, row["id"]  # tendons, wrist
            assert len([o for o in bpy.data.objects if o.type == "MESH"]) == 1, row["id"]
            side = bpy.data.armatures[0].bones[0].name[-1]  # e.g. thumb.metacarpal.L
            assert side == row.get("side", "R"), row["id"]
        finally:
            bpy.ops.wm.read_factory_settings(use_empty=True)
    assert max(sizes.values()) < 2 * min(sizes.values())

