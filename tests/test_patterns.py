"""Training patterns and the AHNN plumbing (bpy-free)."""

import numpy as np
import pytest

from tendon_hand.core.ahnn import AHNN, apply_activations, drive, weights_path
from tendon_hand.core.errors import SpecError
from tendon_hand.core.network import Network
from tendon_hand.core.patterns import NETS, activation_of, build_patterns, net_digits
from tendon_hand.core.postures import posture_angles
from tendon_hand.core.solver import antagonist, slack
from tendon_hand.core.spec import default_spec
from tendon_hand.core.tendons import hand_models
from tendon_hand.core.weights import save_weights

MODELS = hand_models(default_spec())


@pytest.fixture(scope="module")
def pattern_sets():
    return {(net, d): build_patterns(MODELS, net, d) for net in NETS for d in net_digits(net)}


def test_sizes_are_the_thesis_sizes(pattern_sets):
    ps = pattern_sets[("ffenn", "index")]
    assert 1600 <= len(ps.X) <= 1700 and 740 <= ps.train.sum() <= 770  # thesis: 1634 / 756
    ps = pattern_sets[("faann", "index")]
    assert 1290 <= len(ps.X) <= 1330 and 320 <= ps.train.sum() <= 340  # thesis: 1308 / 328


def test_no_duplicates_and_disjoint_split(pattern_sets):
    for ps in pattern_sets.values():
        assert len(np.unique(np.round(ps.X, 9), axis=0)) == len(ps.X)
        assert not np.any(ps.train & ps.heldout)
        assert set(np.unique(ps.case[ps.train])) == set(np.unique(ps.case))  # stratified
        for number in np.unique(ps.case):  # and along each path: no long untrained stretch
            rows = ps.train[ps.case == number]
            stretch = np.ceil(len(rows) / rows.sum())  # patterns per training pattern, rounded up
            trained = np.flatnonzero(rows)
            assert trained[0] < stretch and len(rows) - 1 - trained[-1] < stretch, number
            assert np.diff(trained).max(initial=1) < 2 * stretch, (ps.net, ps.digit, number)


def test_shipped_pattern_files_are_what_the_generator_builds(pattern_sets):
    from tendon_hand.core.training import load_patterns, patterns_path

    for (net, digit), ps in pattern_sets.items():
        shipped = load_patterns(patterns_path(digit, "abd" if "faann" in net else "flex"), net,
                                digit)
        # Case numbers and the split are exact by construction; the tendon lengths are
        # computed, and another CPU's BLAS kernel changes their last bits.
        for name in ("case", "train"):
            assert np.array_equal(getattr(shipped, name), getattr(ps, name)), (net, digit, name)
        for name in ("X", "D"):
            np.testing.assert_allclose(getattr(shipped, name), getattr(ps, name), rtol=0,
                                       atol=1e-9, err_msg=f"{net} {digit} {name}")
        assert ps.X.min() >= 0 and ps.X.max() <= 1 and ps.D.min() >= 0 and ps.D.max() <= 1


def test_deterministic_for_a_seed():
    a = build_patterns(MODELS, "faann", "ring", seed=3)
    b = build_patterns(MODELS, "faann", "ring", seed=3)
    c = build_patterns(MODELS, "faann", "ring", seed=4)
    assert np.array_equal(a.X, b.X) and np.array_equal(a.train, b.train)
    assert not np.array_equal(a.train, c.train)


def full(model, tendons, values):
    n = np.ones(len(model.tendons))
    n[[model.tendon_index(t) for t in tendons]] = values
    return n


def test_desired_activations_reach_the_goal_through_the_solver(pattern_sets):
    """The patterns teach exactly what works: applying a pattern's desired output from its
    current posture ends at its goal posture, for every pattern of every network. Only a
    swing across the midline that needs more than a whole activation (the finger from one
    side's limit toward the other's) takes two steps: the first ends at the midline."""
    two_steps = 0
    for (net, digit), ps in pattern_sets.items():
        model, tendons = MODELS[digit], NETS[net].tendons
        k = len(tendons)
        for x, d in zip(ps.X, ps.D, strict=True):
            goal = model.pose(full(model, tendons, x[:k]))
            start = model.pose(full(model, tendons, x[k:]))
            end = apply_activations(model, start, tendons, d)
            if np.max(np.abs(end - goal)) >= 1e-6:
                # The pulling tendon is slack and its own change plus its antagonist's
                # payout is more than 1.
                t = tendons[int(np.argmax(d))]
                other = antagonist(model, t)
                assert d.max() == 1.0 and slack(model, start, t), (net, digit)
                own = abs(x[tendons.index(t)] - x[k + tendons.index(t)])
                assert own + 1.0 - model.length(model.tendon_index(other), start) > 1.0
                assert end[model.dofs.index("abd")] == pytest.approx(0.0, abs=1e-9)
                again = [activation_of(model, end, t, v) for t, v in zip(tendons, x[:k],
                                                                             strict=True)]
                end = apply_activations(model, end, tendons, again)
                two_steps += 1
            assert np.max(np.abs(end - goal)) < 1e-6, (net, digit)
    assert two_steps == 8  # cases 27 and 46 start at the far limit: one pattern each, four fingers


def test_flexors_pull_first_and_a_slack_fdp_retries():
    model = MODELS["index"]
    ff = posture_angles(model, "FF-DIP-STR")
    hook = posture_angles(model, "HOOK")
    n_ff, n_hook = model.lengths(ff), model.lengths(hook)
    v = posture_angles(model, "V-SHAPE")
    fdp = model.lengths(v)[0] - n_hook[0]
    edc = 1.0 - n_ff[3]
    end = apply_activations(model, ff, ("FDP", "FDS", "DOR", "EDC", "INTR"),
                            [fdp, 0, 0, edc, 0])
    assert end == pytest.approx(hook, abs=1e-6)


def test_a_slack_tendon_pays_out_its_antagonist():
    """The DI of an adducted finger is slack: its pull first lets the PI lengthen by as much,
    so the finger comes back toward the midline in proportion, without a jump."""
    model = MODELS["middle"]
    adducted = posture_angles(model, "ADDUCT")
    pi = model.tendon_index("PI")
    assert model.length(pi, adducted) == pytest.approx(0.0)
    last = adducted[3]
    for a in (0.002, 0.01, 0.1, 0.5, 0.9):
        q = apply_activations(model, adducted, ("DI", "PI"), [a, 0.0])
        assert model.length(pi, q) == pytest.approx(a, abs=1e-9)
        assert q[3] > last
        last = q[3]
    midline = apply_activations(model, adducted, ("DI", "PI"), [1.0, 0.0])
    assert midline[3] == pytest.approx(0.0, abs=1e-9)
    abducted = apply_activations(model, midline, ("DI", "PI"), [1.0, 0.0])
    assert abducted[3] == pytest.approx(model.hi[3])
    assert apply_activations(model, adducted, ("DI", "PI"), [0.0005, 0.0]) == pytest.approx(
        adducted)  # below the noise floor


def test_missing_or_misshaped_weights_name_the_file(tmp_path):
    with pytest.raises(SpecError, match="thumb_flex.npz"):
        AHNN.load(tmp_path)
    for digit in MODELS:
        for kind in ("flex", "abd"):
            k = len(NETS[("thumb_" if digit == "thumb" else "") +
                          ("ffenn" if kind == "flex" else "faann")].tendons)
            save_weights(weights_path(digit, kind, tmp_path), Network(2 * k, 3, k))
    AHNN.load(tmp_path)
    save_weights(weights_path("ring", "abd", tmp_path), Network(10, 3, 5))
    with pytest.raises(SpecError, match="ring_abd.npz.*does not fit"):
        AHNN.load(tmp_path)


def test_shipped_networks_drive_a_finger_to_a_fist():
    ahnn = AHNN.load()
    model = MODELS["index"]
    start, goal = np.zeros(4), posture_angles(model, "CLOSE")
    path, reached = drive(ahnn, model, start, goal)
    assert reached and np.max(np.abs(path[-1] - goal)) <= 0.5


def test_cli_trains_a_network_with_levenberg_marquardt(tmp_path):
    from tendon_hand.cli import main
    from tendon_hand.core.training import ADAM_EMAX
    from tendon_hand.core.weights import load_weights

    weights, patterns = tmp_path / "weights", tmp_path / "patterns"
    weights.mkdir()
    patterns.mkdir()
    assert main(["train", "--mode", "lm", "--digit", "ring", "--kind", "abd",
                 "--weights-dir", str(weights), "--patterns-dir", str(patterns)]) == 0
    net, meta = load_weights(weights / "ring_abd.npz")
    assert meta["training_mode"] == "lm" and meta["reached_emax"]
    assert meta["best_E"] < ADAM_EMAX["faann"] and net.shape == (4, 5, 2)
    assert [f.name for f in patterns.iterdir()] == ["ring_abd.npz"]


def test_cli_trains_the_thesis_architecture_on_request(tmp_path, capsys):
    from tendon_hand.cli import main
    from tendon_hand.core.weights import load_weights

    assert main(["train", "--hidden", "9", "--digit", "index", "--kind", "flex",
                 "--max-seconds", "0.5", "--weights-dir", str(tmp_path / "w"),
                 "--patterns-dir", str(tmp_path / "p")]) == 0
    net, _ = load_weights(tmp_path / "w" / "index_flex.npz")
    assert net.shape == (10, 9, 5)
    with pytest.raises(SystemExit):
        main(["train", "--hidden", "0"])
    assert "--hidden: must be at least 1, got 0" in capsys.readouterr().err


def test_a_target_on_the_slack_side_adds_no_payout():
    model = MODELS["middle"]
    adducted = posture_angles(model, "ADDUCT")
    # The DI is slack at ADDUCT; a DI target of 1 (any posture on the adducted side or the
    # midline) asks for no pull, a target past the midline for the PI's payout and the pull.
    assert activation_of(model, adducted, "DI", 1.0) == 0.0
    assert activation_of(model, adducted, "DI", 0.9) == pytest.approx(1.0)  # 1 + 0.1, capped
    assert activation_of(model, posture_angles(model, "OPEN"), "DI", 0.9) == pytest.approx(0.1)
