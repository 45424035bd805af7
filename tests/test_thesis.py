"""The thesis mode (core/thesis.py, core/projection.py): init, no-bias nets, C2, the first set."""

import json

import numpy as np
import pytest

from tendon_hand.core import thesis as th
from tendon_hand.core.ahnn import apply_activations
from tendon_hand.core.cases import load_cases
from tendon_hand.core.network import activation
from tendon_hand.core.postures import posture_angles
from tendon_hand.core.projection import arcsine_pull, projection_for
from tendon_hand.core.solver import cascade
from tendon_hand.core.spec import default_spec
from tendon_hand.core.tendons import hand_models

MODELS = hand_models(default_spec())
VALUES = np.round(np.arange(-5, 6) / 10, 10)


def test_thesis_init_draws_the_eleven_values_output_layer_first():
    net = th.thesis_network(10, 9, 5, seed=3)
    assert net.shape == (10, 9, 5) and not net.bias
    assert net.V.shape == (9, 10) and net.W.shape == (5, 9)  # no bias column
    weights = np.concatenate([net.V.ravel(), net.W.ravel()])
    assert set(np.round(weights, 10)) <= set(VALUES)
    assert len(set(np.round(weights, 10))) == 11  # 135 draws: every value turns up
    # Appendix B draws W before V
    rng = np.random.default_rng(3)
    np.testing.assert_allclose(net.W, VALUES[rng.integers(0, 11, (5, 9))], atol=1e-12)
    np.testing.assert_allclose(net.V, VALUES[rng.integers(0, 11, (9, 10))], atol=1e-12)
    again, other = th.thesis_network(10, 9, 5, seed=3), th.thesis_network(10, 9, 5, seed=4)
    np.testing.assert_allclose(again.V, net.V, atol=0)
    assert not np.allclose(other.V, net.V)
    with_bias = th.thesis_network(4, 5, 2, seed=0, bias=True)
    assert with_bias.V.shape == (5, 5) and with_bias.W.shape == (2, 6)


def test_no_bias_forward_is_the_thesis_sum():
    net = th.thesis_network(10, 9, 5, seed=1)
    x = np.linspace(0.1, 0.9, 10)
    expected = activation(net.W @ activation(net.V @ x))  # net = sum w_i z_i, no constant
    np.testing.assert_allclose(net.forward(x), expected, rtol=1e-12)
    # Without a bias every hidden unit gives F(0) = 0.51 for a zero input, whatever V holds.
    other = th.thesis_network(10, 9, 5, seed=2)
    other.W = net.W
    np.testing.assert_allclose(other.forward(np.zeros(10)), net.forward(np.zeros(10)),
                               rtol=1e-12)
    np.testing.assert_allclose(net.forward(np.zeros(10)), activation(0.51 * net.W.sum(axis=1)),
                               rtol=1e-12)


def test_first_set_is_the_eighteen_single_tendon_cases():
    cases = th.first_set_cases()
    assert [c.number for c in cases] == [1, 2, 3, 4, 5, 6, 7, 9, 12, 13, 15, 16, 17, 18, 19,
                                         20, 21, 22]
    assert all(len(c.tendons) == 1 for c in cases)
    left_out = [c for c in load_cases()["finger"] if c not in cases]
    assert [c.number for c in left_out] == [8, 10, 11, 14, 23, 24, 25]
    assert all(len(c.tendons) == 2 for c in left_out)  # 11 too: DOR+INTR


def test_first_set_sizes_and_training_drawn_from_the_test_set():
    data = th.thesis_data(MODELS, "ffenn", seed=0)
    assert data.X.shape == (834, 10) and data.D.shape == (834, 5)  # thesis: 826
    assert data.train.sum() == 317 and len(data.order) == 317  # thesis: 317
    assert set(data.order) == set(np.flatnonzero(data.train))
    assert set(np.unique(data.case[data.train])) == set(np.unique(data.case))
    # single-tendon cases: one activation per pattern, on the case's tendon
    assert np.all(np.count_nonzero(data.D, axis=1) <= 1)
    assert len(np.unique(np.round(data.X, 9), axis=0)) == len(data.X)
    other = th.thesis_data(MODELS, "ffenn", seed=1)
    np.testing.assert_allclose(other.X, data.X, atol=0)  # the seed changes the draw only
    assert not np.array_equal(other.train, data.train)
    assert not np.array_equal(other.order[:20], data.order[:20])


def test_first_set_patterns_reach_their_goal_through_the_solver():
    data = th.thesis_data(MODELS, "ffenn", seed=0)
    model, tendons = MODELS["index"], ("FDP", "FDS", "DOR", "EDC", "INTR")
    for i in range(0, len(data.X), 7):
        x, d = data.X[i], data.D[i]
        full = np.ones(len(model.tendons))
        full[:5] = x[:5]
        goal = model.pose(full)
        full[:5] = x[5:]
        end = apply_activations(model, model.pose(full), tendons, d)
        assert np.max(np.abs(end - goal)) < 1e-6, i


def test_c2_encoding():
    data = th.thesis_data(MODELS, "faann", "ring", seed=0)
    assert data.X.shape == (1308, 4) and data.train.sum() == 328
    goal, current = data.X[:, :2], data.X[:, 2:]
    abduct = np.all(goal == 0.0, axis=1)
    adduct = np.all(goal == 1.0, axis=1)
    assert abduct.sum() == 654 and adduct.sum() == 654  # ABDUCT (0, 0), ADDUCT (1, 1)
    np.testing.assert_allclose(current[:, 0], current[:, 1], atol=1e-12)  # move together
    np.testing.assert_allclose(data.D[abduct], np.column_stack(
        [current[abduct, 0], np.zeros(654)]), atol=1e-12)  # DI shortens by the current DI
    np.testing.assert_allclose(data.D[adduct], np.column_stack(
        [np.zeros(654), 1.0 - current[adduct, 1]]), atol=1e-12)  # PI lengthens to 1
    assert current.min() == pytest.approx(0.0, abs=1e-9)
    assert current.max() == pytest.approx(1.0, abs=1e-9)
    assert set(np.unique(data.case)) == {26, 27}


def test_a_capped_thesis_run_reports_that_emax_was_not_reached():
    setup = th.Setup(net="faann", max_seconds=0.3)
    net, result, data = th.train_run(MODELS, setup, seed=0)
    assert not result.reached_emax and result.stop == "max_seconds" and result.cycles > 5
    assert result.history[-1, 1] < result.history[0, 1]  # it learns
    record = th.run_record(0, result, th.measure(net, data))
    assert "EMAX 0.001 not reached after" in th.stop_text(record, setup.target)
    assert record["test"]["n"] == 1308 and record["train"]["n"] == 328
    assert record["heldout"]["n"] == 1308 - 328


def test_projection_lengths_are_appendix_a_s():
    proj = projection_for("index")
    model = MODELS["index"]
    tendons = ("FDP", "FDS", "DOR", "EDC", "INTR")
    close = proj.lengths_of(posture_angles(model, "CLOSE"), tendons)
    assert close[0] == pytest.approx(0.049, abs=0.01)  # Table 5-4: FDP 4.9 % at CLOSE
    assert close[1:4] == pytest.approx([0, 0, 0], abs=1e-9)
    assert proj.lengths_of(posture_angles(model, "OPEN"), tendons) == pytest.approx(np.ones(5))
    # FDS-only flexion takes the distal midpoint furthest back: the FDP's 0
    assert proj.normalised(posture_angles(model, "FF-DIP-STR"), "FDP") < close[0]


@pytest.fixture(scope="module")
def fdp_path():
    """Our cascade's FDP path from the open index finger (DIP, then PIP, then MCP)."""
    model = MODELS["index"]
    return np.array([cascade(model, np.zeros(4), "FDP", u)[:3]
                     for u in np.linspace(1.0, 0.0, 1501)])


def test_arcsine_pull_lands_on_the_cascade_path(fdp_path):
    proj = projection_for("index")
    for value in (0.95, 0.7, 0.4, 0.2):
        q = arcsine_pull(proj, np.zeros(3), "FDP", value)
        assert proj.normalised(q, "FDP") == pytest.approx(value, abs=1e-9)
        assert np.min(np.max(np.abs(fdp_path - q), axis=1)) < 0.2, value
    # the DIP goes first, to its limit, before the PIP turns
    q = arcsine_pull(proj, np.zeros(3), "FDP", 0.8)
    assert q[0] == 0.0 and q[2] == pytest.approx(proj.limits[2]) and q[1] > 0


def test_thesis_lengths_option_gives_a_data_set_of_the_same_cases():
    data = th.thesis_data(MODELS, "ffenn", seed=0, lengths="thesis")
    assert 800 <= len(data.X) <= 870 and data.train.sum() == 317
    assert set(np.unique(data.case)) == {c.number for c in th.first_set_cases()}
    assert data.X.min() >= 0 and data.X.max() <= 1 and data.D.min() >= 0
    # as in Appendix C1: the EDC reads what the DOR reads, the INTR what the FDP reads
    for offset in (0, 5):
        np.testing.assert_allclose(data.X[:, offset + 3], data.X[:, offset + 2], atol=1e-12)
        np.testing.assert_allclose(data.X[:, offset + 4], data.X[:, offset], atol=1e-12)
    ours = th.thesis_data(MODELS, "ffenn", seed=0)
    assert not np.allclose(ours.X[:, 4], ours.X[:, 0])  # not so in our wrap model


def test_cli_trains_and_evaluates_the_thesis_mode(tmp_path, capsys):
    from tendon_hand.cli import main

    runs = tmp_path / "runs"
    assert main(["train", "--thesis", "--kind", "abd", "--seeds", "0", "1",
                 "--max-seconds", "0.2", "--runs-dir", str(runs)]) == 0
    assert sorted(p.name for p in runs.iterdir()) == ["faann_seed0.npz", "faann_seed1.npz"]
    capsys.readouterr()
    assert main(["evaluate", "--thesis", "--json", "--runs-dir", str(runs)]) == 0
    report = json.loads(capsys.readouterr().out)
    entry = report["faann"]
    assert entry["thesis"]["test"] == {"n": 1308, "within": [1294, 1308, 1308]}
    assert entry["ours"]["seeds"] == [0, 1] and entry["ours"]["test"]["n"] == 1308
    within = entry["ours"]["test"]["within_1"]
    assert within["min"] <= within["mean"] <= within["max"]
    assert set(entry["one_network_all_fingers"]) == {"index", "middle", "ring", "pinky"}
    assert report["shipped_index_on_every_finger"]["ffenn"]["pinky"]["n"] == 1656
    assert report["choices"]


def test_cli_thesis_errors_are_one_line(tmp_path, capsys):
    from tendon_hand.cli import main

    assert main(["evaluate", "--thesis", "--runs-dir", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "train --thesis" in err
    assert main(["train", "--thesis", "--hidden", "9", "--runs-dir", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--hidden" in err
    assert main(["train", "--seeds", "3"]) == 2
    assert "--thesis" in capsys.readouterr().err


def test_one_network_for_every_finger_reuses_the_index_networks():
    from tendon_hand.core.ahnn import AHNN

    own, one = AHNN.load(form="thesis"), AHNN.load(one_network=True, form="thesis")
    for finger in ("middle", "ring", "pinky"):
        assert one.nets[finger].flex is one.nets["index"].flex
        assert one.nets[finger].abd is one.nets["index"].abd
        assert not np.allclose(own.nets[finger].flex.V, own.nets["index"].flex.V)
    assert one.nets["thumb"].flex.shape == own.nets["thumb"].flex.shape
    np.testing.assert_allclose(one.nets["thumb"].flex.V, own.nets["thumb"].flex.V, atol=0)
    # the index's network on the pinky's patterns: far fewer within +-1 % than the pinky's own
    reuse = th.shipped_reuse(MODELS)["ffenn"]
    assert reuse["index"]["index_net_within_1"] == reuse["index"]["own_net_within_1"]
    assert reuse["pinky"]["index_net_within_1"] < 0.5 * reuse["pinky"]["own_net_within_1"]


def test_levenberg_marquardt_survives_two_equal_inputs():
    """C2's DI and PI inputs are equal, so two columns of the Jacobian are equal; once the
    damping is below the rounding of J'J the system is exactly singular (it raised after 23 s
    of the C2 run). Started there, the step must grow the damping instead of raising."""
    from tendon_hand.core import network as nw
    from tendon_hand.core import optimisers as opt

    rng = np.random.default_rng(0)
    c, g = rng.uniform(0, 1, 300), (rng.uniform(0, 1, 300) > 0.5) * 1.0
    X = np.column_stack([g, g, c, c])
    D = np.column_stack([c * (g == 0), (1 - c) * (g == 1)])
    net = nw.Network(4, 5, 2, bias=False, seed=0)
    cycles, e, best, *_ = opt._lm_cycles(net, X, D, 1e-9, 5, None, [], mu=1e-20)
    assert cycles >= 1 and np.isfinite(best) and best <= nw.cumulative_error(net, X, D)


def test_the_measured_runs_give_the_documented_table(capsys):
    """bench/thesis_runs (docs/networks.md's like-for-like table) re-measured: evaluate
    --thesis --json without --runs-dir reads them. Counts within 2 of the documented ones
    (another CPU's BLAS may move a pattern on a band's edge)."""
    from tendon_hand.cli import main

    assert main(["evaluate", "--thesis", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    documented = {("ffenn", "train"): [154, 292, 311], ("ffenn", "test"): [411, 774, 823],
                  ("faann", "train"): [66, 260, 297], ("faann", "test"): [267, 1040, 1187]}
    for (net, split), counts in documented.items():
        ours = report[net]["ours"][split]
        got = [ours[f"within_{b}"]["mean"] for b in (1, 3, 5)]
        assert got == pytest.approx(counts, abs=2), (net, split)
        assert report[net]["thesis"][split]["within"] == th.thesis_figures(net)[split]["within"]
    assert report["ffenn"]["ours"]["seeds"] == [0, 1, 2]
    assert report["ffenn"]["ours"]["reached_emax"] == 0
