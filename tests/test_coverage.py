"""Coverage patterns (core/coverage.py): every pattern's desired output, applied through the
solver, does what it claims: the digit moves from the pattern's state to the next state of
the teacher's loop, and the last one reaches the pair's goal."""

import numpy as np
import pytest

from tendon_hand.core import coverage as cov
from tendon_hand.core.ahnn import GAIN_NOISE, REACHED_DEG, apply_activations
from tendon_hand.core.anatomy import DIGITS
from tendon_hand.core.generalisation import own_dofs, text_pairs

STEPS = cov.settings()["steps"]


@pytest.fixture(scope="module")
def poses(db, hand):
    return cov.command_poses(db, hand)


@pytest.fixture(scope="module")
def built(poses, hand):
    """Per digit: the shipped settings' pairs and the teacher's loop of each."""
    out = {}
    for digit in DIGITS:
        model = hand.models[digit]
        pairs = cov.coverage_pairs(model, poses)
        out[digit] = (pairs, cov.coverage_rows(model, pairs, STEPS))
    return out


def test_pairs_cover_random_space_every_handshape_and_the_training_texts(built, poses, hand):
    config = cov.settings()
    for digit in DIGITS:
        model = hand.models[digit]
        pairs, _ = built[digit]
        sources = np.array(pairs.sources)
        starts, goals = np.array(pairs.starts), np.array(pairs.goals)
        random = sources == cov.SOURCES["random"]
        assert random.sum() == config["random_pairs"]
        # Random starts and goals spread over each DOF's whole range, the thumb's included.
        span = model.hi - model.lo
        for q in (starts[random], goals[random]):
            lo, hi = q.min(axis=0), q.max(axis=0)
            free = span > 0
            assert np.all((lo - model.lo)[free] <= 0.05 * span[free])
            assert np.all((model.hi - hi)[free] <= 0.05 * span[free])
        # Every command of the database is a goal from handshape_starts starts.
        shapes = goals[sources == cov.SOURCES["handshapes"]]
        assert len(shapes) == config["handshape_starts"] * len(poses)
        for name, pose in poses.items():
            goal = model.clamp(np.asarray(pose.q[digit], dtype=float))
            hits = np.all(np.abs(shapes - goal) <= 1e-12, axis=1).sum()
            assert hits >= config["handshape_starts"], name
        # The transitions are the training texts' letter pairs in which the digit moves.
        expected = {(a, b) for a, b in text_pairs(config["texts"]["train"])
                    if np.max(np.abs(np.asarray(poses[a].q[digit])
                                     - np.asarray(poses[b].q[digit]))) > 1e-6}
        assert (sources == cov.SOURCES["transitions"]).sum() == len(expected) > 0


def test_held_out_transitions_are_never_trained_on():
    texts = cov.settings()["texts"]
    held = cov.heldout_transitions()
    assert len(held) >= 40
    assert not set(held) & set(text_pairs(texts["train"]))
    assert set(held) <= set(text_pairs(texts["heldout"]))


@pytest.mark.parametrize("digit", DIGITS)
def test_every_patterns_output_applied_through_the_solver_does_what_it_claims(built, hand,
                                                                              digit):
    model = hand.models[digit]
    pairs, rows = built[digit]
    P, Q, G, AF, AA = rows
    flex, abd = cov.network_tendons(digit)
    assert set(np.unique(P)) == set(range(len(pairs.starts)))  # every pair has patterns
    for i in range(len(P)):
        # the desired outputs are activations, in [0, 1]
        assert AF[i].min() >= 0.0 and AF[i].max() <= 1.0
        assert AA[i].min() >= 0.0 and AA[i].max() <= 1.0
        new = apply_activations(model, Q[i], flex, AF[i], GAIN_NOISE)  # exact: none is noise
        new = apply_activations(model, new, abd, AA[i], GAIN_NOISE)
        if i + 1 < len(P) and P[i + 1] == P[i]:
            # not there yet: the step leads to the next pattern's state, closer to the goal
            np.testing.assert_allclose(new, Q[i + 1], atol=1e-9)
            assert np.max(np.abs(new - G[i])) > REACHED_DEG
        else:
            # the pair's last pattern: its step reaches the goal
            assert np.max(np.abs(new - G[i])) <= REACHED_DEG, (i, Q[i], G[i], new)
    # and within the steps a pair is given
    assert np.bincount(P).max() <= STEPS


@pytest.mark.parametrize("digit", ["index", "thumb"])
def test_patterns_inputs_are_the_goal_and_state_lengths(built, hand, digit):
    model = hand.models[digit]
    pairs, rows = built[digit]
    for kind, tendons in zip(("flex", "abd"), cov.network_tendons(digit), strict=True):
        X, D, C = cov.coverage_patterns(model, pairs, kind, STEPS, rows=rows)
        index = [model.tendon_index(t) for t in tendons]
        k = len(tendons)
        for i in range(0, len(X), 97):
            np.testing.assert_allclose(X[i, :k], model.lengths(rows[2][i])[index])
            np.testing.assert_allclose(X[i, k:], model.lengths(rows[1][i])[index])
        np.testing.assert_array_equal(D, rows[3] if kind == "flex" else rows[4])
        np.testing.assert_array_equal(C, np.array(pairs.sources)[rows[0]])


def test_a_networks_own_goal_is_reached_by_its_own_teacher(hand):
    # One network alone (the other's DOFs already at the goal): the abduction teacher moves
    # only the abduction, the finger flexion teacher only the flexion.
    rng = np.random.default_rng(4)
    model = hand.models["ring"]
    flex, abd = cov.network_tendons("ring")
    for _ in range(40):
        q = model.clamp(rng.uniform(model.lo, model.hi))
        target = model.clamp(rng.uniform(model.lo, model.hi))
        own = own_dofs(model, "abd")
        goal = q.copy()
        goal[own] = target[own]
        goal = model.clamp(goal)
        a = cov.teach(model, q, goal, abd)
        assert not cov.teach(model, q, goal, flex).any()
        new = apply_activations(model, q, abd, a)
        if np.max(np.abs(new - goal)) > REACHED_DEG:  # limit to limit: midline first
            new = apply_activations(model, new, abd, cov.teach(model, new, goal, abd))
        assert np.max(np.abs(new - goal)) <= REACHED_DEG


def test_the_teacher_asks_for_more_where_more_changes_nothing(hand):
    model = hand.models["index"]
    flex, abd = cov.network_tendons("index")
    fist = model.clamp(model.hi.copy())
    fist[3] = 0.0
    open_ = np.zeros(4)
    exact = cov.teach(model, open_, fist, flex)
    a_flex, a_abd, end = cov.teach_step(model, open_, fist)
    pulled = exact > 0
    assert pulled.sum() == 3  # FDP, FDS, DOR
    np.testing.assert_allclose(a_flex[pulled], np.minimum(1.0, cov.MARGIN * exact[pulled]))
    assert a_flex[0] > exact[0]
    np.testing.assert_allclose(end, fist, atol=1e-9)
    # so a network 20 % low on the raised pulls still makes the fist in one step
    raised = pulled & (a_flex >= cov.MARGIN * exact - 1e-12)  # FDP, FDS (the DOR is at 1)
    assert raised.sum() == 2
    low = apply_activations(model, open_, flex, np.where(raised, 0.8 * a_flex, a_flex),
                            GAIN_NOISE)
    np.testing.assert_allclose(low, fist, atol=1e-9)
    # A gain network's labels go past 1 (its output is clipped to 1): the DOR's full pull
    # too is asked 1.3 times over, so a network a little low on it still pulls fully.
    a_gain, _, end = cov.teach_step(model, open_, fist, cov.MARGIN)
    np.testing.assert_allclose(a_gain[pulled], cov.MARGIN * exact[pulled])
    assert a_gain.max() > 1.0
    np.testing.assert_allclose(end, fist, atol=1e-9)
    low = apply_activations(model, open_, flex, np.minimum(0.8 * a_gain, 1.0), GAIN_NOISE)
    np.testing.assert_allclose(low, fist, atol=1e-9)
    # a goal short of the limits: the exact pull, as more would overshoot
    half = model.clamp(0.5 * fist)
    a_flex, _, end = cov.teach_step(model, open_, half)
    np.testing.assert_array_equal(a_flex, cov.teach(model, open_, half, flex))
    np.testing.assert_allclose(end, half, atol=1e-6)


def test_the_thumbs_teacher_has_no_jump_at_the_current_mcp(hand):
    # The FPB flexes the MCP first, so an MCP goal a degree above the current one asks for
    # a small FPB pull, not the metacarpal's whole swing and the EPB's pull back.
    model = hand.models["thumb"]
    flex, _ = cov.network_tendons("thumb")
    mcp = model.dofs.index("mcp")
    q = model.clamp(0.4 * model.hi)
    for d in (1.0, -1.0):
        goal = q.copy()
        goal[mcp] += d
        goal = model.clamp(goal)
        a = cov.teach(model, q, goal, flex)
        assert a.max() < 0.05, (d, dict(zip(flex, a.round(3), strict=True)))
        end = cov.teach_step(model, q, goal)[2]
        # (the EPL also lowers the metacarpal's abduction, the abduction network's to mend)
        flexion = own_dofs(model, "flex")
        assert np.max(np.abs(end - goal)[flexion]) <= 1e-6


@pytest.mark.parametrize("digit, symbol, held, partner, extensor",
                         [("index", "M", "dip", "pip", "INTR"), ("thumb", "K", "ip", "mcp", "EPL")])
def test_a_hair_of_flexion_on_a_straight_joint_is_held(hand, poses, digit, symbol, held,
                                                       partner, extensor):
    # M's index: PIP flexed, DIP straight (K's thumb: MCP flexed, IP straight). From a state
    # a hair of DIP flexion off and the PIP short, the INTR cannot straighten the DIP without
    # taking the PIP home too: the teacher flexes the PIP and holds the DIP.
    model = hand.models[digit]
    flex, _ = cov.network_tendons(digit)
    goal = model.clamp(np.asarray(poses[symbol].q[digit], dtype=float))
    h, p = model.dofs.index(held), model.dofs.index(partner)
    assert goal[h] == 0.0 and goal[p] > 60.0
    q = goal.copy()
    q[h], q[p] = 0.4, goal[p] - 18.0
    q = model.clamp(q)
    assert cov.HOLD_DEG >= 0.4
    a = dict(zip(flex, cov.teach(model, q, goal, flex), strict=True))
    assert a[extensor] == 0.0, a
    end = cov.teach_step(model, q, goal)[2]
    assert abs(end[p] - goal[p]) < 1e-6 and abs(end[h] - 0.4) < 1e-6
    # Further off than HOLD_DEG, the joint is straightened (and the partner with it).
    q[h] = cov.HOLD_DEG + 0.3
    a = dict(zip(flex, cov.teach(model, q, goal, flex), strict=True))
    assert a[extensor] > 0.0
    assert cov.teach_step(model, q, goal)[2][h] < 1e-6


def test_the_thumbs_epl_leaves_the_abduction_for_a_hair_of_extension(hand, poses):
    # L: the metacarpal abducted 45 degrees, MCP and IP straight. The EPL's fraction would
    # lower the abduction with them, all of it for a fraction of 1: a hair of MCP and IP
    # flexion is held, and the abduction network's APL finishes the step.
    model = hand.models["thumb"]
    flex, _ = cov.network_tendons("thumb")
    goal = model.clamp(np.asarray(poses["L"].q["thumb"], dtype=float))
    mcp, ip, abd = (model.dofs.index(d) for d in ("mcp", "ip", "cmc_abd"))
    assert goal[mcp] == goal[ip] == 0.0 and goal[abd] > 40.0
    q = goal.copy()
    q[mcp], q[ip], q[abd] = 0.3, 0.3, goal[abd] - 1.0
    q = model.clamp(q)
    a = dict(zip(flex, cov.teach(model, q, goal, flex), strict=True))
    assert a["EPL"] == 0.0, a
    end = cov.teach_step(model, q, goal)[2]
    assert np.max(np.abs(end - goal)) <= REACHED_DEG
    assert abs(end[abd] - goal[abd]) < 1e-6
    # IP 0.4 degrees above a goal of 20: its fraction, 2 %, would lower an abduction of 30
    # by 0.6 degrees (held), one of 5 by 0.1 (extended: the step lands the IP).
    for abduction, held in ((30.0, True), (5.0, False)):
        goal = model.clamp(np.array([10.0, abduction, 30.0, 0.0, 20.0]))
        q = goal.copy()
        q[ip] += 0.4
        a = dict(zip(flex, cov.teach(model, q, goal, flex), strict=True))
        assert (a["EPL"] == 0.0) == held, (abduction, a)
        end = cov.teach_step(model, q, goal)[2]
        assert abs(end[ip] - (q[ip] if held else goal[ip])) < 1e-6


def test_heldout_draw_holds_out_the_share_per_source():
    sources = np.repeat([100, 101, 102], [50, 30, 20])
    train = cov.heldout_draw(sources, 0.2, seed=3)
    for s, n in ((100, 50), (101, 30), (102, 20)):
        assert np.count_nonzero(~train[sources == s]) == round(0.2 * n)
    np.testing.assert_array_equal(train, cov.heldout_draw(sources, 0.2, seed=3))


def test_coverage_pattern_sets_add_to_the_case_patterns(poses, hand, built):
    from tendon_hand.core.patterns import build_patterns
    from tendon_hand.core.training import coverage_pattern_set

    models = hand.models
    cases = build_patterns(models, "faann", "ring")
    only = coverage_pattern_set(models, "ring", "abd", poses, coverage="only")
    add = coverage_pattern_set(models, "ring", "abd", poses, coverage="add")
    pairs, rows = built["ring"]
    X, D, C = cov.coverage_patterns(models["ring"], pairs, "abd", STEPS, rows=rows)
    np.testing.assert_array_equal(only.X, X)
    np.testing.assert_array_equal(only.D, D)
    assert only.case.min() >= 100
    n = len(cases.X)
    np.testing.assert_array_equal(add.X[:n], cases.X)
    np.testing.assert_array_equal(add.train[:n], cases.train)
    np.testing.assert_array_equal(add.X[n:], X)
    np.testing.assert_array_equal(add.train[n:], only.train)
    share = cov.settings()["heldout_share"]
    assert abs(np.mean(~only.train) - share) < 0.01


def test_train_with_coverage_writes_weights_and_patterns(poses, hand, tmp_path):
    from tendon_hand.core.training import load_patterns, train_digit_net

    meta = train_digit_net(hand.models, "pinky", "abd", mode="lm", max_seconds=0.5,
                           coverage="only", poses=poses, weights_dir=tmp_path / "w",
                           patterns_dir=tmp_path / "p", log=lambda _: None)
    assert meta["coverage"] == "only"
    ps = load_patterns(tmp_path / "p" / "pinky_abd.npz", "faann", "pinky")
    assert ps.case.min() >= 100 and (tmp_path / "w" / "pinky_abd.npz").exists()
