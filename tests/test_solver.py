"""The tendon cascade solver: cascades, limits, the pure pose function, robustness."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tendon_hand.core.anatomy import DIGITS, FINGERS, tendons
from tendon_hand.core.errors import InputError
from tendon_hand.core.skeleton import build_skeleton
from tendon_hand.core.solver import Hand, cascade, euler_angles, hand_euler
from tendon_hand.core.spec import default_spec
from tendon_hand.core.tendons import hand_models

SPEC = default_spec()
MODELS = hand_models(SPEC)
INDEX = MODELS["index"]
MCP, PIP, DIP, ABD = range(4)


def angles(q):
    return dict(zip(INDEX.dofs, np.round(q, 6), strict=True))


def test_fdp_flexes_dip_then_pip_then_mcp():
    q = np.zeros(4)
    f = SPEC.fingers["index"]
    seen = []
    for value in np.linspace(1, 0, 201):
        q = cascade(INDEX, q, "FDP", value)
        seen.append(q.copy())
    seen = np.array(seen)
    # PIP starts only once the DIP is at its limit, MCP only once the PIP is
    assert np.all(seen[seen[:, PIP] > 1e-9, DIP] == pytest.approx(f.dip_max))
    assert np.all(seen[seen[:, MCP] > 1e-9, PIP] == pytest.approx(f.pip_max))
    assert seen[-1] == pytest.approx([f.mcp_max, f.pip_max, f.dip_max, 0])
    assert np.all(np.diff(seen[:, :3], axis=0) >= -1e-9)  # monotone flexion


def test_fds_never_moves_the_dip():
    q = cascade(INDEX, np.zeros(4), "FDS", 0.0)
    assert q[DIP] == 0.0
    assert q[PIP] == SPEC.fingers["index"].pip_max and q[MCP] == SPEC.fingers["index"].mcp_max
    half = cascade(INDEX, np.zeros(4), "FDS", 0.7)
    assert half[MCP] == 0.0 and 0 < half[PIP] < SPEC.fingers["index"].pip_max


def test_fpb_flexes_the_thumbs_mcp_then_the_cmc():
    # 4.4.4.2.1: the FPB is modelled like the FDS, the joint beyond first (docs/tendon_model.md)
    thumb = MODELS["thumb"]
    cmc, mcp = thumb.dofs.index("cmc_flex"), thumb.dofs.index("mcp")
    seen = np.array([cascade(thumb, np.zeros(len(thumb.dofs)), "FPB", v)
                     for v in np.linspace(1, 0, 101)])
    assert seen[5, mcp] > 0 and seen[5, cmc] == 0.0
    assert np.all(seen[seen[:, cmc] > 1e-9, mcp] == pytest.approx(thumb.hi[mcp]))
    assert seen[-1, [cmc, mcp]] == pytest.approx(thumb.hi[[cmc, mcp]])


def test_dor_flexes_only_the_mcp_and_edc_extends_it():
    q = cascade(INDEX, np.zeros(4), "DOR", 0.5)
    assert q[MCP] == pytest.approx(SPEC.fingers["index"].mcp_max / 2)
    assert q[PIP] == q[DIP] == 0
    fist = cascade(INDEX, np.zeros(4), "FDP", 0.0)
    hook = cascade(INDEX, fist, "EDC", 1.0)
    assert hook[MCP] == 0 and hook[PIP] == fist[PIP] and hook[DIP] == fist[DIP]


def test_intr_extends_ip_joints_with_mcp_flexed():
    fist = cascade(INDEX, np.zeros(4), "FDP", 0.0)
    q = cascade(INDEX, fist, "INTR", 1.0)
    assert q[MCP] == fist[MCP] and q[PIP] == 0 and q[DIP] == 0
    # halfway, both IP joints have extended by the same share: never the DIP before the PIP
    half = cascade(INDEX, fist, "INTR", 0.5)
    assert half[PIP] / fist[PIP] == pytest.approx(half[DIP] / fist[DIP])


def test_fdp_cannot_flex_dip_once_pip_and_mcp_are_flexed():
    ff = cascade(INDEX, np.zeros(4), "FDS", 0.0)  # FF-DIP-STR
    q = cascade(INDEX, ff, "FDP", 0.0)
    assert q[DIP] == 0.0
    # with the MCP straight the FDP does flex the DIP
    v = cascade(INDEX, ff, "EDC", 1.0)
    assert cascade(INDEX, v, "FDP", 0.0)[DIP] > 0


def test_abduction_and_adduction():
    f = SPEC.fingers["index"]
    q = cascade(INDEX, np.zeros(4), "DI", 0.0)
    assert q[ABD] == pytest.approx(f.abduction_max)
    q = cascade(INDEX, q, "PI", 0.0)
    assert q[ABD] == pytest.approx(-f.adduction_max)
    mid = MODELS["middle"]
    assert cascade(mid, np.zeros(4), "PI", 0.0)[ABD] == pytest.approx(-32.0)


def test_abduction_shrinks_as_the_mcp_flexes():
    spread = cascade(INDEX, np.zeros(4), "DI", 0.0)
    bent = cascade(INDEX, spread, "DOR", 0.0)
    share = SPEC.abduction_at_full_flexion
    assert bent[ABD] == pytest.approx(share * SPEC.fingers["index"].abduction_max)
    q = cascade(INDEX, cascade(INDEX, np.zeros(4), "DOR", 0.5), "DI", 0.0)
    assert q[ABD] == pytest.approx((1 - (1 - share) * 0.5) * SPEC.fingers["index"].abduction_max)


def test_other_tendons_follow_the_geometry():
    hand = Hand(SPEC)
    hand.move("index", "FDP", 0.3)
    n = hand.lengths("index")
    assert n == pytest.approx(INDEX.lengths(hand.q["index"]))
    assert n[tendons("index").index("FDS")] < 1.0  # the FDS slackened with the joints
    assert n[tendons("index").index("EDC")] == pytest.approx(n[tendons("index").index("DOR")])


def test_order_matters_and_is_logged():
    a, b = Hand(SPEC), Hand(SPEC)
    a.move("index", "FDS", 0.0)
    a.move("index", "FDP", 0.0)
    b.move("index", "FDP", 0.0)
    b.move("index", "FDS", 0.0)
    assert not np.allclose(a.q["index"], b.q["index"])
    assert [(m.tendon, m.asked) for m in a.log] == [("FDS", 0.0), ("FDP", 0.0)]
    assert "index FDP" in str(a.log[-1]) and "stopped at" in str(a.log[-1])


def test_released_flexor_retraces_its_path():
    q1 = cascade(INDEX, np.zeros(4), "FDP", 0.2)
    q2 = cascade(INDEX, q1, "FDP", 0.6)
    assert q2 == pytest.approx(cascade(INDEX, np.zeros(4), "FDP", 0.6))


def test_bad_values_are_refused_or_clamped():
    hand = Hand(SPEC)
    for bad in (float("nan"), float("inf"), "0.5", None):
        with pytest.raises(InputError):
            hand.move("index", "FDP", bad)
    with pytest.raises(InputError, match="has no tendon"):
        hand.move("thumb", "FDP", 0.5)
    with pytest.raises(InputError, match="no digit"):
        hand.move("toe", "FDP", 0.5)
    hand.move("index", "FDP", -3.0)  # clamped to 0
    assert hand.length("index", "FDP") == 0.0
    assert hand.log[-1].asked == 0.0


def limits_ok(model, q):
    return bool(np.all(q >= model.lo - 1e-9) and np.all(q <= model.hi + 1e-9))


@st.composite
def joint_angles(draw, digit):
    model = MODELS[digit]
    q = np.array([draw(st.floats(lo, hi)) for lo, hi in zip(model.lo, model.hi, strict=True)])
    return model.clamp(q)


@pytest.mark.parametrize("digit", DIGITS)
@given(data=st.data())
@settings(max_examples=150, deadline=None)
def test_round_trip_angles_lengths_angles(digit, data):
    model = MODELS[digit]
    q = data.draw(joint_angles(digit))
    assert model.pose(model.lengths(q)) == pytest.approx(q, abs=1e-7)


values = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(-1, 2),
                   st.floats(0, 1))
moves = st.lists(st.tuples(st.sampled_from(DIGITS), st.integers(0, 7), st.floats(0, 1)),
                 max_size=25)


@given(sequence=moves)
@settings(max_examples=200, deadline=None)
def test_any_sequence_of_moves_stays_within_limits(sequence):
    hand = Hand(SPEC)
    for digit, k, value in sequence:
        names = tendons(digit)
        hand.move(digit, names[k % len(names)], value)
        for d in DIGITS:
            assert limits_ok(hand.models[d], hand.q[d])
            n = hand.lengths(d)
            assert np.all((n >= 0) & (n <= 1))
        # the state always agrees with the pure pose function
        assert hand.models[digit].pose(hand.lengths(digit)) == pytest.approx(hand.q[digit],
                                                                               abs=1e-6)


@given(rows=st.lists(st.lists(values, min_size=8, max_size=8), min_size=1, max_size=6),
       side=st.sampled_from("RL"))
@settings(max_examples=100, deadline=None)
def test_many_poses_at_once_are_the_one_pose_functions_values(rows, side):
    # Exact equality: the handlers memoise either result for the same values key.
    skeleton = build_skeleton(SPEC, side)
    Q, q_rows = {}, []
    for digit in DIGITS:
        model = MODELS[digit]
        N = [row[: len(model.tendons)] for row in rows]
        Q[digit] = model.pose_many(N)
        assert np.array_equal(Q[digit], [model.pose_list(n) for n in N])
    for i in range(len(rows)):
        q_rows.append(euler_angles(skeleton, {d: Q[d][i].tolist() for d in DIGITS}))
    assert np.array_equal(hand_euler(skeleton, Q), q_rows)


@pytest.mark.parametrize("digit", DIGITS)
@given(raw=st.lists(values, min_size=8, max_size=8))
@settings(max_examples=100, deadline=None)
def test_pose_function_accepts_anything(digit, raw):
    model = MODELS[digit]
    q = model.pose(raw[: len(model.tendons)])
    assert np.all(np.isfinite(q)) and limits_ok(model, q)


def test_fist_is_not_four_parallel_fingers():
    hand = Hand(SPEC)
    for finger in FINGERS:
        hand.move(finger, "FDP", 0.0)
    pose = hand.pose_matrices()
    flexion_axes = [pose[hand.skeleton.index[(f, "proximal")], :3, 0] for f in FINGERS]
    angle = math.degrees(math.acos(abs(np.dot(flexion_axes[0], flexion_axes[3]))))
    assert angle > 10  # index and pinky flex in clearly different planes
    # bent at the knuckle, each finger leans further toward the thumb side (-X) than the one
    # before it: the planes converge toward the thenar eminence (Figure 4-5)
    hand.reset()
    for finger in FINGERS:
        hand.move(finger, "DOR", 0.0)
    pose = hand.pose_matrices()
    lean = [pose[hand.skeleton.index[(f, "proximal")], 0, 1] for f in FINGERS]
    assert lean == sorted(lean, reverse=True) and lean[3] < lean[0] - 0.2
