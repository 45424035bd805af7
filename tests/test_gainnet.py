"""The gain-form networks: zero at the goal, training by variable projection, weight files."""

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tendon_hand.core import coverage as cov
from tendon_hand.core.ahnn import AHNN, KINDS, weights_dir, weights_path
from tendon_hand.core.anatomy import DIGITS, tendons
from tendon_hand.core.errors import SpecError
from tendon_hand.core.gainnet import GainNetwork, GainStack, error, fit, input_size, inputs
from tendon_hand.core.gaintraining import Features, digit_ahnn, train_digit
from tendon_hand.core.generalisation import random_postures
from tendon_hand.core.network import Network
from tendon_hand.core.solver import Hand
from tendon_hand.core.spec import default_spec
from tendon_hand.core.weights import load_weights, save_weights

HAND = Hand(default_spec())


def random_net(seed, n_in=21, hidden=6, k=5):
    rng = np.random.default_rng(seed)
    return GainNetwork(rng.normal(size=(hidden, n_in + 1)), rng.normal(size=(k, k, hidden + 1)))


@settings(max_examples=30)
@given(st.integers(0, 10_000))
def test_the_output_is_zero_at_the_goal_whatever_the_weights(seed):
    net = random_net(seed)
    x = np.random.default_rng(seed).uniform(0, 1, 21)
    assert not net.forward(x, np.zeros(5)).any()


def test_one_forward_is_the_clipped_batch_forward():
    net = random_net(1)
    rng = np.random.default_rng(2)
    X, Delta = rng.uniform(0, 1, (20, 21)), rng.uniform(-0.5, 0.5, (20, 5))
    batch = np.clip(net.forward_batch(X, Delta), 0, 1)
    assert 0 < np.count_nonzero(batch) < batch.size  # some pulls, some clipped to 0
    for x, d, want in zip(X, Delta, batch, strict=True):
        np.testing.assert_allclose(net.forward(x, d), want, atol=1e-12)


def test_variable_projection_recovers_a_gain_network():
    """Targets made by a gain network of the same size are fitted closely."""
    teacher = random_net(3, n_in=6, hidden=4, k=3)
    rng = np.random.default_rng(4)
    X, Delta = rng.uniform(0, 1, (400, 6)), rng.uniform(-1, 1, (400, 3))
    T = teacher.forward_batch(X, Delta)
    net = GainNetwork.initial(6, 4, 3, seed=5)
    before = error(GainNetwork(net.V, rng.normal(size=net.W.shape)), X, Delta, T)
    e, epochs = fit(net, X, Delta, T, epochs=2000, lr=0.05, lr_final=0.001)
    assert epochs == 2000
    assert e == pytest.approx(error(net, X, Delta, T))
    assert e < 1e-5 * before


def test_weight_files_keep_the_form(tmp_path):
    net = random_net(6)
    path = tmp_path / "index_flex.npz"
    meta = save_weights(path, net, {"digit": "index"})
    assert meta["form"] == "gain" and meta["architecture"] == [21, 6, 5]
    back, meta = load_weights(path)
    assert isinstance(back, GainNetwork) and meta["digit"] == "index"
    np.testing.assert_array_equal(back.V, net.V)
    np.testing.assert_array_equal(back.W, net.W)
    save_weights(tmp_path / "t.npz", Network(10, 3, 5))
    assert load_weights(tmp_path / "t.npz")[1]["form"] == "thesis"


def test_a_weights_folder_of_the_other_form_is_refused(tmp_path):
    with pytest.raises(SpecError, match="thesis-form network where gain-form"):
        AHNN.load(weights_dir("thesis"), form="gain")
    for digit in DIGITS:
        for kind, k in zip(KINDS, (5, 2), strict=True):
            save_weights(weights_path(digit, kind, tmp_path),
                         GainNetwork.initial(input_size(len(tendons(digit))), 3, k))
    assert AHNN.load(tmp_path).form == "gain"
    save_weights(weights_path("ring", "abd", tmp_path), GainNetwork.initial(21, 3, 3))
    with pytest.raises(SpecError, match="ring_abd.npz.*does not fit"):
        AHNN.load(tmp_path)


def test_gain_weights_from_before_the_direction_input_ask_to_be_retrained(tmp_path):
    for digit in DIGITS:
        for kind, k in zip(KINDS, (5, 2), strict=True):
            save_weights(weights_path(digit, kind, tmp_path),
                         GainNetwork.initial(input_size(len(tendons(digit))), 3, k))
    save_weights(weights_path("thumb", "flex", tmp_path), GainNetwork.initial(16, 3, 5))
    with pytest.raises(SpecError, match=r"thumb_flex.npz.*reads 16 inputs; a gain network of "
                       r"the thumb reads 24 .*retrain it with 'train --form gain'"):
        AHNN.load(tmp_path)


def test_dagger_rounds_train_on_the_states_the_networks_reach():
    model = HAND.models["middle"]
    rng = np.random.default_rng(7)
    pairs = cov.Pairs(random_postures(model, rng, 40), random_postures(model, rng, 40),
                      [100] * 40)
    lines = []
    nets, metas = train_digit(model, pairs, heldout_share=0.2, seed=1, epochs=60,
                              rounds=1, log=lines.append)
    runs = metas["flex"]["runs"]
    assert len(runs) == 2 and runs[1]["patterns"] > runs[0]["patterns"]
    kept = runs[metas["flex"]["kept_round"]]["heldout_pairs_reached"]
    assert metas["flex"]["heldout_pairs_reached"] == kept == max(
        r["heldout_pairs_reached"] for r in runs)
    assert "round 1" in lines[-1]
    # The trained networks move the digit toward its goals from the held-out pairs' starts.
    ahnn = digit_ahnn(model, nets)
    train = cov.heldout_draw(np.asarray(pairs.sources), 0.2, 1)
    closer = 0
    for i in np.flatnonzero(~train):
        q = ahnn.step(model, pairs.starts[i], pairs.goals[i])
        closer += np.abs(q - pairs.goals[i]).sum() < np.abs(pairs.starts[i] - pairs.goals[i]).sum()
    assert closer >= 6  # of 8


def test_features_are_all_lengths_the_changes_direction_and_the_networks_length_change():
    model = HAND.models["thumb"]
    f = Features(model)
    q, goal = np.zeros(5), model.clamp(model.hi)
    x, delta = f("abd", q, goal)
    assert x.shape == (24,) == (input_size(8),) and delta.shape == (2,)
    change = model.lengths(goal) - model.lengths(q)
    np.testing.assert_allclose(x[:8], model.lengths(goal))
    np.testing.assert_allclose(x[8:16], model.lengths(q))
    np.testing.assert_allclose(x[16:], change / np.linalg.norm(change))
    rows = [model.tendon_index(t) for t in ("APL", "AP")]
    np.testing.assert_allclose(delta, change[rows])


def test_a_gain_stack_is_its_networks_one_by_one_whatever_their_input_lengths():
    """A stack of a 24-input (8 tendons) and two 21-input (7 tendons) networks: each row is
    its network's own forward of its unpadded input; a stack of two hidden sizes is refused."""
    rng = np.random.default_rng(5)
    widths = [8, 7, 7]
    nets = []
    for n in widths:
        net = GainNetwork.initial(input_size(n), 6, 3, seed=n)
        net.W = rng.normal(0.0, 2.0, net.W.shape)
        nets.append(net)
    stack = GainStack(nets, widths)
    goals, currents = rng.uniform(0, 1, (3, 8)), rng.uniform(0, 1, (3, 8))
    goals[1:, 7] = currents[1:, 7] = 0.0  # the padding of the 7-tendon digits
    x, change = inputs(goals, currents, slice(None))
    rows = [[0, 3, 5], [1, 2, 6], [0, 4, 6]]
    got = stack.forward(x, np.array([change[i, r] for i, r in enumerate(rows)]))
    assert 0.0 < got.mean() < 1.0 and got.std() > 0.05  # clipped, not all 0 or 1
    for i, (net, n) in enumerate(zip(nets, widths, strict=True)):
        xi, ci = inputs(goals[i, :n], currents[i, :n], rows[i])
        np.testing.assert_allclose(got[i], net.forward(xi, ci), atol=1e-12)
    with pytest.raises(ValueError, match="one hidden and output size"):
        GainStack([nets[0], GainNetwork.initial(input_size(7), 5, 3)], [8, 7])
    with pytest.raises(ValueError, match="reads 24 inputs, not 21"):
        GainStack(nets, [7, 7, 7])


def test_a_hand_of_mixed_hidden_sizes_runs_its_networks_one_by_one():
    """A digit retrained with another hidden size cannot join the stack: the whole hand's
    activations are then the ten forwards one by one, and still each digit's own."""
    from tendon_hand.core.postures import posture_angles

    ahnn = AHNN.load(form="gain")
    nets = dict(ahnn.nets)
    index = nets["index"]
    small = GainNetwork.initial(index.flex.shape[0], 12, index.flex.shape[2], seed=2)
    nets["index"] = dataclasses.replace(index, flex=small)
    mixed = AHNN(nets)
    assert mixed._stacked() == [] and ahnn._stacked()
    models = HAND.models
    now = {d: models[d].lengths(posture_angles(models[d], "OPEN")) for d in DIGITS}
    goal = {d: models[d].lengths(posture_angles(models[d], "CLOSE")) for d in DIGITS}
    whole, stacked = mixed.hand_activations(now, goal), ahnn.hand_activations(now, goal)
    for d in DIGITS:
        one = mixed.activations(models[d], posture_angles(models[d], "OPEN"),
                                posture_angles(models[d], "CLOSE"))
        assert whole[d] == one
        if d != "index":
            np.testing.assert_allclose([stacked[d][t] for t in one], list(one.values()),
                                       atol=1e-12)


def test_labelled_states_give_both_networks_one_input_and_their_own_changes():
    """A state's x is built once for both networks (``Features.both``); each network gets
    its own tendons' length changes and the teacher's activations for its tendons."""
    from tendon_hand.core.gaintraining import _labelled

    model = HAND.models["index"]
    f = Features(model)
    rng = np.random.default_rng(3)
    states, goals = random_postures(model, rng, 4), random_postures(model, rng, 4)
    data = _labelled(model, f, states, goals)
    np.testing.assert_array_equal(data["flex"][0], data["abd"][0])
    for i, (q, goal) in enumerate(zip(states, goals, strict=True)):
        teacher = cov.teach_step(model, q, goal, cov.MARGIN)
        for k, kind in enumerate(KINDS):
            x, delta = f(kind, q, goal)
            np.testing.assert_allclose(data[kind][0][i], x, atol=1e-12)
            np.testing.assert_allclose(data[kind][1][i], delta, atol=1e-12)
            np.testing.assert_allclose(data[kind][2][i], teacher[k], atol=1e-12)
    assert data["flex"][1].shape == (4, 5) and data["abd"][1].shape == (4, 2)


def test_the_direction_input_tells_a_hairs_change_apart_from_its_opposite():
    """Goal and current lengths 1e-6 apart: the direction is still a unit vector, and the
    opposite change has the opposite one (tanh units reading the lengths could not tell)."""
    lengths = np.linspace(0.2, 0.8, 7)
    step = np.array([1.0, -2.0, 0.0, 0.5, 0.0, 0.0, 1.0]) * 1e-6
    there, _ = inputs(lengths + step, lengths, [0, 1])
    back, delta = inputs(lengths - step, lengths, [0, 1])
    np.testing.assert_allclose(np.linalg.norm(there[14:]), 1.0)
    np.testing.assert_allclose(there[14:], -back[14:])
    np.testing.assert_allclose(delta, -step[:2])
    # At the goal the direction is 0 (and the activations with it)
    x, delta = inputs(lengths, lengths, [0, 1])
    assert not x[14:].any() and not delta.any()
    batch, _ = inputs(np.stack([lengths + step, lengths]), np.stack([lengths, lengths]), [0])
    np.testing.assert_allclose(batch, np.stack([there, x]))


def test_cli_refuses_the_thesis_forms_options_for_the_gain_form(capsys):
    from tendon_hand.cli import main

    assert main(["train", "--form", "gain", "--kind", "flex"]) == 2
    assert "--kind, --coverage, --mode, --hidden and --patterns-dir go with --form thesis" \
        in capsys.readouterr().err


def test_cli_keeps_the_restart_that_reaches_the_most_held_out_pairs(tmp_path, monkeypatch,
                                                                    capsys):
    from tendon_hand.cli import main
    from tendon_hand.core import gaintraining
    from tendon_hand.core.weights import load_weights

    reached = {3: 40, 4: 90, 5: 60}  # by seed
    seen = []
    n_in = input_size(len(tendons("pinky")))

    def fake_train(model, pairs, *, heldout_share, seed, max_seconds, log):
        seen.append((seed[1], len(pairs.starts), pairs.starts[0].tolist()))
        nets = {kind: GainNetwork.initial(n_in, 3, n, seed=seed[1])
                for kind, n in (("flex", 5), ("abd", 2))}
        return nets, {kind: {"digit": model.digit, "kind": kind, "seed": seed,
                             "heldout_pairs_reached": reached[seed[1]]} for kind in nets}

    monkeypatch.setattr(gaintraining, "train_digit", fake_train)
    assert main(["train", "--form", "gain", "--digit", "pinky", "--seed", "3", "--restarts",
                 "3", "--weights-dir", str(tmp_path)]) == 0
    assert [s[0] for s in seen] == [3, 4, 5]
    assert seen[0][2] != seen[1][2]  # each restart draws its own pairs
    net, meta = load_weights(tmp_path / "pinky_flex.npz")
    np.testing.assert_array_equal(net.V, GainNetwork.initial(n_in, 3, 5, seed=4).V)
    assert meta["heldout_pairs_reached"] == 90
    assert meta["restarts"] == [{"seed": s, "heldout_pairs_reached": r}
                                for s, r in reached.items()]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pinky_abd.npz", "pinky_flex.npz"]
    assert main(["train", "--restarts", "2", "--digit", "pinky"]) == 2
    assert "--restarts goes with --form gain" in capsys.readouterr().err


def test_evaluate_reports_the_form_it_measured(capsys):
    import json

    from tendon_hand.cli import main

    for form in ("thesis", "gain"):
        assert main(["evaluate", "--json", "--form", form, "--no-transitions",
                     "--random-starts", "1"]) == 0
        report = json.loads(capsys.readouterr().out)
        assert report["form"] == form
        assert report["ffenn"]["heldout"]["n"] == 3600


def test_assigned_weights_refresh_the_forward_pass_and_the_stamp():
    net = random_net(8)
    x, d = np.random.default_rng(9).uniform(0, 1, 21), np.full(5, 0.2)
    stamp = net.stamp
    with pytest.raises(ValueError):
        net.V[0, 0] += 1.0  # read-only: a change in place would bypass the refresh
    net.W = 0.5 * net.W
    assert net.stamp is not stamp
    np.testing.assert_allclose(net.forward(x, d), np.clip(net.forward_batch(x[None], d[None])[0],
                                                          0, 1), atol=1e-12)
    ahnn = digit_ahnn(HAND.models["index"], {"flex": GainNetwork.initial(21, 3, 5),
                                             "abd": GainNetwork.initial(21, 3, 2)})
    model, q, goal = HAND.models["index"], np.zeros(4), np.array([30.0, 40, 20, 0])
    before = ahnn.activations(model, q, goal)
    ahnn.nets["index"].flex.W = -np.ones((5, 5, 4))  # every length shortens: pulls
    assert ahnn.activations(model, q, goal) != before  # not the remembered answer


def test_unknown_forms_and_thesis_options_are_refused(capsys):
    from tendon_hand.cli import main
    from tendon_hand.core.errors import InputError

    with pytest.raises(InputError, match="gain, thesis"):
        AHNN.load(weights_dir("thesis"), form="Gain")
    for argv, says in ((["train", "--thesis", "--form", "gain"], "--form"),
                       (["train", "--thesis", "--restarts", "2"], "--restarts"),
                       (["evaluate", "--thesis", "--form", "gain"], "--form"),
                       (["train", "--form", "gain", "--seeds", "4"],
                        "--seeds and --lengths go with --thesis")):
        assert main(argv) == 2, argv
        assert says in capsys.readouterr().err, argv


def test_the_gain_forms_noise_floor_lets_feedback_finish_the_last_degree():
    # The FDP's pull for the index's last 0.4 degrees of DIP is below the thesis form's noise
    # floor (THRESHOLD), so under it feedback would stop 0.4 degrees short, inside a
    # REACHED_DEG of 0.5 only by luck; under the gain form's floor the pull moves the joint.
    from tendon_hand.core.ahnn import GAIN_NOISE, THRESHOLD, apply_activations

    assert AHNN.load().noise == GAIN_NOISE and AHNN.load(form="thesis").noise == THRESHOLD
    model = HAND.models["index"]
    flex, _ = cov.network_tendons("index")
    goal = model.clamp(np.array([0.0, 40.0, 30.0, 0.0]))
    q = goal.copy()
    q[2] -= 0.4
    pull = cov.teach(model, q, goal, flex)
    assert 0 < pull.max() <= THRESHOLD
    np.testing.assert_array_equal(apply_activations(model, q, flex, pull, THRESHOLD), q)
    np.testing.assert_allclose(apply_activations(model, q, flex, pull, GAIN_NOISE), goal,
                               atol=1e-6)


def test_a_digits_activations_are_its_two_networks_forwards_on_their_own_inputs():
    """Both gain networks of a digit read one shared hidden input (``AHNN._digit_activations``
    builds it once); each answers as its own forward on ``inputs`` with its tendons' rows."""
    ahnn = AHNN.load()
    rng = np.random.default_rng(12)
    for digit in DIGITS:
        model, nets = HAND.models[digit], ahnn.nets[digit]
        q, goal = random_postures(model, rng, 2)
        acts = ahnn.activations(model, q, goal)
        for net, names in ((nets.flex, nets.flex_tendons), (nets.abd, nets.abd_tendons)):
            rows = [model.tendon_index(t) for t in names]
            want = net.forward(*inputs(model.lengths(goal), model.lengths(q), rows))
            np.testing.assert_allclose([acts[t] for t in names], want, atol=1e-12)
            assert want.any()  # the check compares pulls, not zeros
