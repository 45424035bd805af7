"""The motion measures (core/motion.py) on made-up speed profiles and a few letter pairs."""

import numpy as np
import pytest

from tendon_hand.core import motion, signing
from tendon_hand.core.ahnn import AHNN
from tendon_hand.core.commands import load_database
from tendon_hand.core.rotations import smoothstep
from tendon_hand.core.solver import Hand
from tendon_hand.core.spec import default_spec

FPS = 24.0


def eased(n, amplitude=60.0):
    """Joint angles (n + 1, 1) of one smoothstep move over n frame intervals."""
    return np.array([[amplitude * smoothstep(j / n)] for j in range(n + 1)])


def test_one_eased_move_has_one_peak_and_no_stall():
    speed = motion.speed_profile(eased(12), FPS)
    assert motion.velocity_peaks(speed) == 1
    assert motion.stalls(speed) == 0


@pytest.mark.parametrize("profile", [[1.0, 1.0], [0.2, 1.0, 1.0, 0.2], [3.0], [1.0, 2.0]])
def test_a_plateau_or_a_ramp_is_one_peak(profile):
    assert motion.velocity_peaks(profile) == 1


def test_two_moves_in_a_row_have_two_peaks():
    q = np.vstack([eased(8, 30.0), 30.0 + eased(8, 30.0)[1:]])  # stops at the middle
    speed = motion.speed_profile(q, FPS)
    assert motion.velocity_peaks(speed) == 2


def test_a_shallow_dip_is_not_a_second_peak():
    assert motion.velocity_peaks([1.0, 5.0, 4.8, 5.2, 1.0]) == 1  # 0.2 of 5.2: below 10 %
    assert motion.velocity_peaks([1.0, 5.0, 3.0, 5.2, 1.0]) == 2


def test_a_stall_is_a_near_stop_between_moves():
    speed = [2.0, 10.0, 0.1, 0.0, 8.0, 1.0]
    assert motion.stalls(speed) == 1
    assert motion.stalls([0.0, 0.1, 10.0, 5.0, 0.0]) == 0  # still at the ends: no stall
    assert motion.stalls([5.0, 0.0, 5.0, 0.0, 5.0]) == 2
    assert motion.velocity_peaks(speed) == 2


def test_no_motion_has_no_peak():
    assert motion.velocity_peaks(np.zeros(5)) == 0
    assert motion.stalls(np.zeros(5)) == 0
    assert motion.velocity_peaks([]) == 0


def test_joint_speeds_and_the_human_bound():
    q = np.array([[0.0, 0.0], [10.0, -5.0], [10.0, -5.0]])
    np.testing.assert_allclose(motion.joint_speeds(q, FPS), [[240.0, 120.0], [0.0, 0.0]])
    np.testing.assert_allclose(motion.speed_profile(q, FPS),
                               [np.hypot(240.0, 120.0), 0.0])
    model = Hand(default_spec()).models["index"]
    bound = motion.human_peak_deg_s(model)
    # PIP: its range (102 degrees) in 90 ms with a minimum-jerk profile.
    assert bound[1] == pytest.approx(1.875 * 102.0 / 0.090)


def test_a_few_letter_pairs_are_measured():
    db, _ = load_database()
    hand = Hand(default_spec())
    records = motion.pair_motion(db, hand, [("A", "B"), ("B", "A"), ("A", "A")], fps=FPS)
    assert {(r["from"], r["to"]) for r in records} == {("A", "B"), ("B", "A")}
    for r in records:
        assert r["peaks"] >= 1 and r["stalls"] >= 0 and r["travel_deg"] >= 1.0
        assert np.isfinite(r["peak_speed_deg_s"]) and r["human_share"] > 0.0
        assert len(r["joint_peak_deg_s"]) == len(hand.models[r["digit"]].dofs)
    summary = motion.summarise(records, pairs=3)
    assert summary["all"]["moved"] == len(records) and summary["pairs"] == 3
    assert 0.0 <= summary["all"]["one_peak"] <= 1.0
    assert motion.letters_and_digits(db)[:3] == ["A", "B", "C"]
    assert len(motion.letters_and_digits(db)) == 36


def test_the_last_phase_a_digit_needed():
    base = {"network": False, "drive_steps": 2, "set_lengths": False}
    assert motion.last_phase({**base, "network": True, "drive_steps": 0}) == "network"
    assert motion.last_phase(base) == "drive"
    assert motion.last_phase({**base, "set_lengths": True}) == "lengths"
    assert motion.last_phase(None) is None


def test_a_correction_runs_during_the_movement_not_after_it():
    """A to M, B to N and C to O at 120 fps (shipped networks): the index finger's network
    step misses, and the further steps or the last resort turn a joint back. Shown after the
    step, that was a second movement (two, three velocity peaks); run during it, one. (A to
    C was the first pair until the networks reached it in one step.)"""
    db, _ = load_database()
    pairs = [("A", "M"), ("B", "N"), ("C", "O")]
    records = motion.pair_motion(db, Hand(default_spec()), pairs, fps=120.0)
    index = [r for r in records if r["digit"] == "index"]
    assert [(r["from"], r["to"]) for r in index] == pairs
    assert all(r["phase"] in ("drive", "lengths") for r in index)  # a correction ran
    assert [r["peaks"] for r in index] == [1, 1, 1]
    assert all(r["stalls"] == 0 for r in index)


def test_frames_are_paced_by_the_joints_ranges():
    """L to W at 120 fps (shipped networks), one of the thumb's fastest CMC flexions of the
    1296 pairs: the CMC crosses its small range (21 degrees) in the time the MCP crosses much
    of its 75. Paced in shares of the ranges it stays near its human bound (1.15 with the
    networks first shipped on 2026-12-25, 0.48 with those of its last retraining); paced in
    degrees, as before, it got a quarter of
    the MCP's time and went 1.93 times the bound (L to M under the FPB's old order,
    docs/motion.md)."""
    db, _ = load_database()
    hand = Hand(default_spec())
    records = motion.pair_motion(db, hand, [("L", "W")], fps=120.0)
    thumb = [r for r in records if r["digit"] == "thumb"]
    assert len(thumb) == 1
    bound = motion.human_peak_deg_s(hand.models["thumb"])
    for r in thumb:
        assert r["peaks"] == 1
        assert r["joint_peak_deg_s"][0] / bound[0] < 1.3  # the CMC's flexion


def test_a_transition_the_steps_pace_breaks_is_paced_by_its_own_path():
    """C to 8 and B to K at 120 fps (shipped networks): the thumb's network step misses by
    far and the last resort's correction, paced by the step, went through the pose
    function's stages unevenly: C to 8 had three velocity peaks and its CMC went 1.13 times
    the human bound, B to K two peaks (2026-12-25). Paced by the transition's own path the
    thumb stays within the bound, B to K with one peak; the log says which pace ran, and
    every frame is still the step's point plus the same share of the correction."""
    db, _ = load_database()
    hand = Hand(default_spec())
    bound = motion.human_peak_deg_s(hand.models["thumb"])
    for text, peaks in (("C8", 2), ("BK", 1)):
        timeline = signing.plan_signing(text, db, hand, fps=120.0)
        t = timeline.transitions[1]
        assert t["digits"]["thumb"]["pace"] in ("range", "degrees")
        [r] = [r for r in motion.transition_motion(timeline, hand.models, [1])
               if r["digit"] == "thumb"]
        assert r["peaks"] <= peaks
        assert max(np.asarray(r["joint_peak_deg_s"]) / bound) <= 1.0

        # The step's pace, as before, broke the measures the chosen pace keeps.
        a, b = timeline.index(t["start"]), timeline.index(t["end"])
        model, ahnn = hand.models["thumb"], AHNN.load()
        q0, goal = timeline.q["thumb"][a], timeline.q["thumb"][b]
        acts = ahnn.activations(model, q0, goal)
        step = signing._Step(q0, signing.network_inbetween(ahnn, model, q0, acts, 1.0), acts)
        n = b - a
        samples = min(max(signing.SAMPLES[0], n), signing.SAMPLES[1])
        stepped, pace = signing._digit_frames(ahnn, model, step, goal, n, samples=samples)
        assert pace == "step"
        before = signing._motion_faults(model, q0, stepped[:-1], goal, 120.0)
        after = signing._motion_faults(model, q0, timeline.q["thumb"][a + 1:b], goal, 120.0)
        assert after < before and before[:2] > (False, 1)
        span = np.asarray(model.hi) - np.asarray(model.lo)
        unit = span if t["digits"]["thumb"]["pace"] == "range" else np.ones_like(span)
        correction = model.lengths(goal) - model.lengths(step.end)
        path = signing._sampled_path(ahnn, model, step, correction, goal, n, samples)
        us = signing._even_pace(*path, n, unit)
        for j, u in enumerate(us, start=a + 1):
            q, _ = signing._along(ahnn, model, step, correction, u, samples)
            np.testing.assert_allclose(timeline.q["thumb"][j], q, atol=1e-6)
