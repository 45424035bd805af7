"""``python -m tendon_hand sign|pose`` run as a user runs them: in a fresh interpreter."""

import json
import os
import subprocess
import sys
from pathlib import Path

import bpy
import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]


def run(*args, cwd, prelude=None):
    """Run the CLI with this interpreter (the venv's bpy); returns the CompletedProcess."""
    code = ["import sys", "from tendon_hand.cli import main", "sys.exit(main(sys.argv[1:]))"]
    if prelude:
        code.insert(1, prelude)
    env = dict(os.environ, PYTHONPATH=str(REPO))
    return subprocess.run([sys.executable, "-c", "; ".join(code), *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


def pixels(path):
    image = bpy.data.images.load(str(path))
    try:
        width, height = image.size
        return np.array(image.pixels[:]).reshape(height, width, -1)[..., :3]
    finally:
        bpy.data.images.remove(image)


def test_sign_writes_blend_landmarks_and_frames(tmp_path):
    result = run("sign", "hi", "--out", "hi.blend", "--landmarks", "hi.json", "--render",
                 "frames/", "--resolution", "32", "--frames", "1-2", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "Signed 'hi': 2 letters" in result.stdout
    assert (tmp_path / "hi.blend").stat().st_size > 0
    marks = json.loads((tmp_path / "hi.json").read_text())
    assert marks["units"] == "m" and marks["handedness"] == "Right"
    assert [f["frame"] for f in marks["frames"]] == list(range(1, len(marks["frames"]) + 1))
    points = np.array([f["landmarks"] for f in marks["frames"]])
    assert points.shape[1:] == (21, 3)
    assert np.abs(points).max() < 0.5  # metres: a hand at the origin
    assert [letter["char"] for letter in marks["letters"]] == ["H", "I"]
    frames = sorted(p.name for p in (tmp_path / "frames").iterdir())
    assert frames == ["frame_0001.png", "frame_0002.png"]
    mask = os.umask(0)
    os.umask(mask)
    for name, made in (("hi.blend", 0o666), ("hi.json", 0o666), ("frames", 0o777)):
        # staged, yet with the permissions of any file or folder made here
        assert (tmp_path / name).stat().st_mode & 0o777 == made & ~mask, name
    assert sorted(p.name for p in tmp_path.iterdir()) == ["frames", "hi.blend", "hi.json"]
    assert pixels(tmp_path / "frames" / frames[0]).shape == (32, 32, 3)


def test_pose_renders_the_hand_in_the_middle_of_the_picture(tmp_path):
    result = run("pose", "fist", "--render", "fist.png", "--resolution", "48", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("Posed FIST")
    image = pixels(tmp_path / "fist.png")
    background = image[0, 0]
    centre = image[20:28, 20:28].reshape(-1, 3)
    assert np.abs(centre - background).max(axis=1).mean() > 0.05  # mostly hand, not background
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fist.png"]


def silhouette(image, background, threshold=0.06):
    """Pixels that are not the background: a boolean (height, width) mask."""
    return np.abs(image - background).max(axis=2) > threshold


def test_a_still_frames_the_hand_at_the_share_asked_with_its_image_landmarks(tmp_path):
    """The hand (its silhouette beyond the wrist line) takes about --framing of the picture;
    the image landmarks land on it; the document says what MediaPipe calls the hand."""
    size = 240
    for share in (0.40, 0.6):
        name = f"b{share:g}"
        result = run("pose", "B", "--render", f"{name}.png", "--landmarks", f"{name}.json",
                     "--resolution", str(size), "--framing", str(share), cwd=tmp_path)
        assert result.returncode == 0, result.stderr
        doc = json.loads((tmp_path / f"{name}.json").read_text())
        assert doc["version"] == 2
        assert doc["image"] == {"mediapipe_handedness": "Left", "width": size, "height": size}
        image = np.array(doc["frames"][-1]["image_landmarks"])
        assert image.shape == (21, 3) and abs(image[0, 2]) < 1e-9  # z from the wrist's depth
        picture = pixels(tmp_path / f"{name}.png")[::-1]  # Blender's rows run bottom-up
        mask = silhouette(picture, picture[0, 0])
        # every landmark on the hand (the tips lie at the bone ends, inside the skin)
        grown = mask | np.roll(mask, 2, 0) | np.roll(mask, -2, 0) | np.roll(mask, 2, 1) \
            | np.roll(mask, -2, 1)
        cols, rows = (image[:, :2] * size).astype(int).T
        assert grown[rows, cols].all()
        # the hand's part of the silhouette: beyond the line through the wrist, across the
        # direction to the middle knuckle
        ys, xs = np.nonzero(mask)
        wrist, knuckle = image[0, :2] * size, image[9, :2] * size
        ahead = (np.stack([xs, ys], axis=1) - wrist) @ (knuckle - wrist) >= 0.0
        width = np.ptp(xs[ahead]) / size
        height = np.ptp(ys[ahead]) / size
        measured = max(width, height)
        # the box also counts the skin below the wrist landmark and around the tips
        assert 0.82 * share < measured < 1.02 * share, (share, measured)
        assert not ahead.all()  # some wrist and forearm show below the wrist line


def test_background_skin_and_engine_options_reach_the_render(tmp_path):
    result = run("pose", "FIST", "--render", "dark.png", "--resolution", "32", "--background",
                 "#203040", "--skin", "dark", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    picture = pixels(tmp_path / "dark.png")
    # Blender's pixels of an 8-bit PNG are its sRGB values
    np.testing.assert_allclose(picture[0, 0], np.array([0x20, 0x30, 0x40]) / 255.0, atol=0.01)
    hand = picture[silhouette(picture, picture[0, 0])]
    # a dark skin (its nails, lighter by design, are a few pixels of it)
    assert len(hand) > 20 and np.median(hand) < 0.35
    result = run("pose", "FIST", "--render", "cycles.png", "--resolution", "32", "--engine",
                 "cycles", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    picture = pixels(tmp_path / "cycles.png")
    assert silhouette(picture, picture[0, 0]).sum() > 20


@pytest.mark.parametrize(("args", "message"), [
    (("pose", "FISTT", "--out", "x.blend"), "did you mean FIST"),
    (("sign", "h\u20acllo", "--out", "x.blend"), "U+20AC"),
    (("sign", "hello", "--rate", "50", "--out", "x.blend"), "rate"),
    (("sign", "hello", "--out", "file.txt/x.blend"), "not a folder"),
    (("sign", "hello", "--render", "x.avi"), "unknown output '.avi'"),
    (("sign", "hello", "--render", "x.png"), "still is for 'pose'"),
    (("sign", "hello", "--out", "x.txt"), "must end with .blend"),
    (("pose", "FIST"), "nothing to write"),
    (("pose", "FIST", "--out", "x.blend", "--rate", "2"), "unrecognized arguments"),
    (("pose", "FIST", "--render", "x.mp4", "--resolution", "33"), "even"),
    (("pose", "FIST", "--render", "x.png", "--framing", "2"), "--framing: expected 0.1-0.95"),
    (("sign", "hi", "--out", "x.blend", "--framing", "half"), "expected a number"),
    (("pose", "FIST", "--out", "x.blend", "--background", "pink"),
     "--background: expected one of light, grey, dark or a colour #rrggbb, got 'pink'"),
    (("sign", "hi", "--out", "x.blend", "--skin", "green"), "--skin: invalid choice"),
    (("pose", "FIST", "--out", "x.blend", "--engine", "eevee"), "--engine: invalid choice"),
])
def test_bad_arguments_exit_2_with_one_line_and_write_nothing(tmp_path, args, message):
    (tmp_path / "file.txt").write_text("not a folder\n")
    result = run(*args, cwd=tmp_path)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file.txt"]


def test_without_bpy_sign_exits_2_with_one_line(tmp_path):
    result = run("sign", "hello", "--out", "x.blend", cwd=tmp_path,
                 prelude="sys.modules['bpy'] = None")
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "bpy" in lines[0]
    assert list(tmp_path.iterdir()) == []


def test_planning_progress_redraws_on_a_terminal_and_logs_tenths_elsewhere():
    import io

    from tendon_hand import cli_blender

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    terminal = Terminal()
    show = cli_blender.progress_printer("planning", terminal)
    for share in (0.25, 0.5, 1.0):
        show(share)
    assert terminal.getvalue() == "\r  planning  25%\r  planning  50%\r  planning 100%\n"
    log = io.StringIO()
    show = cli_blender.progress_printer("planning", log)
    for i in range(101):
        show(i / 100)
    assert log.getvalue().splitlines() == [f"  planning {p}%" for p in range(0, 101, 10)]


@pytest.mark.parametrize("args", [
    ("--out", "/proc/x.blend"),
    ("--out", "ok.blend", "--landmarks", "/proc/x.json"),
    ("--landmarks", "ok.json", "--render", "/proc/frames/"),
])
def test_an_unwritable_output_exits_2_with_one_line_and_leaves_nothing(tmp_path, args):
    result = run("pose", "FIST", *args, cwd=tmp_path)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "/proc/" in lines[0] and "Traceback" not in result.stderr
    assert list(tmp_path.iterdir()) == []


def test_a_run_failing_midway_leaves_none_of_its_outputs(tmp_path):
    prelude = ("import tendon_hand.stage as s; from tendon_hand.core.errors import InputError; "
               "s.render_frames = lambda *a: (_ for _ in ()).throw(InputError('disk full'))")
    result = run("sign", "hi", "--out", "sub/hi.blend", "--landmarks", "hi.json", "--render",
                 "frames/", "--resolution", "32", cwd=tmp_path, prelude=prelude)
    assert result.returncode == 2 and "disk full" in result.stderr
    assert list(tmp_path.iterdir()) == []  # no file, no staging folder, not even sub/


def test_ctrl_c_stops_signing_and_leaves_no_output(tmp_path):
    import signal

    env = dict(os.environ, PYTHONPATH=str(REPO))
    # Long enough that planning is still going when the signal comes, on a busy machine
    # too (35 letters plan in a fraction of a second).
    text = " ".join(["the quick brown fox jumps over the lazy dog"] * 12)
    # A job started in the background by a non-interactive shell (a CI runner's, say)
    # inherits SIGINT ignored, and Python then leaves it ignored: the child gets the
    # default disposition back, as in a terminal where a user presses Ctrl+C.
    process = subprocess.Popen(
        [sys.executable, "-m", "tendon_hand", "sign", text, "--out", "fox.blend",
         "--landmarks", "fox.json"], cwd=tmp_path, env=env,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    for line in process.stderr:  # not a terminal: progress comes as a line per tenth
        if "planning 0%" in line:
            process.send_signal(signal.SIGINT)
            break
    _out, err = process.communicate(timeout=120)
    assert process.returncode == 130
    assert err.strip().splitlines()[-1] == "python -m tendon_hand: interrupted"
    assert list(tmp_path.iterdir()) == []


def test_a_pose_saved_in_blender_is_posed_from_the_cli(blender, tmp_path):
    import tendon_hand
    from tendon_hand import commanddb

    assert bpy.ops.tendon_hand.add_hand(side="R", bones_only=True) == {"FINISHED"}
    bpy.context.view_layer.objects.active.data.tendon_hand.index.FDP = 0.1
    assert bpy.ops.tendon_hand.save_pose_command(name="my_hook") == {"FINISHED"}
    assert commanddb.user_file().is_file()  # the test run's user folder (tests/conftest.py)
    tendon_hand.unregister()
    result = run("pose", "My_Hook", "--landmarks", "hook.json", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("Posed MY_HOOK")
    result = run("pose", "MY_HOOKK", "--landmarks", "hook.json", cwd=tmp_path)
    assert result.returncode == 2 and "did you mean MY_HOOK" in result.stderr


def test_commands_files_add_commands_and_bad_ones_are_named(tmp_path):
    shipped = (REPO / "tendon_hand/data/hand_commands.toml").read_text("utf-8")
    start = shipped.index("[FIST]")
    fist = shipped[start:shipped.index("\n[", start + 1)]
    (tmp_path / "mine.toml").write_text("format = 1\n\n" + fist.replace("[FIST]", "[MY_FIST]"),
                                        "utf-8")
    result = run("pose", "my_fist", "--commands", "mine.toml", "--landmarks", "f.json",
                 cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    (tmp_path / "bad.toml").write_text("format = 1\n[OOPS]\nthumb = 3\n", "utf-8")
    result = run("pose", "FIST", "--commands", "bad.toml", "--landmarks", "g.json",
                 cwd=tmp_path)
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2 and len(lines) == 1 and "bad.toml:3" in lines[0], lines
    assert not (tmp_path / "g.json").exists()


def test_spec_builds_the_hand_the_cli_poses(tmp_path):
    from tendon_hand.core.spec import default_spec, to_toml

    text = to_toml(default_spec()).replace("[index]\ndistal = 23.5", "[index]\ndistal = 30.0")
    (tmp_path / "long.toml").write_text(text, "utf-8")
    result = run("--spec", "long.toml", "pose", "FLAT", "--landmarks", "flat.json",
                 cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    points = np.array(json.loads((tmp_path / "flat.json").read_text())["frames"][-1]
                      ["landmarks"])
    dip, tip = points[7], points[8]  # INDEX_FINGER_DIP, INDEX_FINGER_TIP
    assert np.linalg.norm(tip - dip) == pytest.approx(0.030, abs=1e-4)
