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


def test_planning_progress_shows_on_a_terminal_only(monkeypatch):
    import io

    from tendon_hand import cli_blender

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    monkeypatch.setattr(sys, "stderr", io.StringIO())
    assert cli_blender._terminal_progress("planning") is None  # a log file stays clean
    terminal = Terminal()
    monkeypatch.setattr(sys, "stderr", terminal)
    show = cli_blender._terminal_progress("planning")
    for share in (0.25, 0.5, 1.0):
        show(share)
    assert terminal.getvalue() == "\r  planning  25%\r  planning  50%\r  planning 100%\n"
