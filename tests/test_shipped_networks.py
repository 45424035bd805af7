"""The shipped AHNN weights, re-evaluated on the shipped patterns (docs/networks.md)."""

import numpy as np
import pytest

from tendon_hand.core.ahnn import AHNN, FORMS, KINDS, weights_path
from tendon_hand.core.anatomy import DIGITS
from tendon_hand.core.generalisation import Tips
from tendon_hand.core.network import within_band_counts
from tendon_hand.core.patterns import net_for
from tendon_hand.core.skeleton import build_skeleton
from tendon_hand.core.solver import antagonist, slack
from tendon_hand.core.spec import default_spec
from tendon_hand.core.tendons import hand_models
from tendon_hand.core.training import _full_lengths as full_lengths
from tendon_hand.core.training import closed_loop, load_patterns, patterns_path
from tendon_hand.core.weights import data_hash, load_weights

MODELS = hand_models(default_spec())
AHNN_ = AHNN.load(form="thesis")
CASES = [(d, k) for d in DIGITS for k in KINDS]


def shipped(digit, kind):
    ps = load_patterns(patterns_path(digit, kind), net_for(digit, kind), digit)
    nets = AHNN_.nets[digit]
    net = nets.flex if kind == "flex" else nets.abd
    tendons = nets.flex_tendons if kind == "flex" else nets.abd_tendons
    return ps, net, tendons


@pytest.mark.parametrize("digit, kind", CASES)
def test_weights_were_trained_on_the_shipped_training_split(digit, kind):
    ps, _, _ = shipped(digit, kind)
    _, meta = load_weights(weights_path(digit, kind))
    assert meta["data_hash"] == data_hash(ps.X[ps.train], ps.D[ps.train])
    assert meta["digit"] == digit and meta["training_mode"] == "adam"


NETWORKS = sorted({net_for(d, k) for d, k in CASES})


def per_network(net_name):
    """[(digit, patterns, network, tendons)] of every digit a network kind serves."""
    return [(d, *shipped(d, k)) for d, k in CASES if net_for(d, k) == net_name]


@pytest.mark.parametrize("net_name", NETWORKS)
def test_heldout_accuracy_meets_the_goal(net_name):
    """Held-out patterns (never trained on), summed over the digits: at least 99 % within +-1 %
    (the thesis: 64 % of its FFENN test set) and all within +-3 %."""
    n = within_1 = within_3 = 0
    for _, ps, net, _ in per_network(net_name):
        X, D = ps.X[ps.heldout], ps.D[ps.heldout]
        counts = within_band_counts(net, X, D, bands=(0.01, 0.03))
        n, within_1, within_3 = n + len(X), within_1 + counts[0.01], within_3 + counts[0.03]
    assert within_1 >= 0.99 * n
    assert within_3 == n


@pytest.mark.parametrize("net_name", NETWORKS)
def test_closed_loop_fingertips_within_a_millimetre_for_99_percent(net_name):
    tips = np.concatenate([
        closed_loop(MODELS, build_skeleton(default_spec()), d, net, tendons, ps)[0]
        for d, ps, net, tendons in per_network(net_name)])
    assert np.mean(tips <= 1.0) >= 0.99


def needs_two_steps(model, q, goal):
    """A swing across the midline whose pull and antagonist's payout add up to more than 1."""
    t = "DI" if goal[3] > q[3] else "PI"
    if not slack(model, q, t):
        return False
    i, j = model.tendon_index(t), model.tendon_index(antagonist(model, t))
    return abs(model.length(i, goal) - model.length(i, q)) + 1.0 - model.length(j, q) > 1.0


@pytest.mark.parametrize("digit", DIGITS)
def test_abduction_closed_loop_within_a_millimetre(digit):
    """One step from every held-out abduction pattern lands within 1 mm; a swing that needs
    two (from the far limit across the midline, cases 27 and 46) lands with a second."""
    ps, net, tendons = shipped(digit, "abd")
    tips, _ = closed_loop(MODELS, build_skeleton(default_spec()), digit, net, tendons, ps)
    model = MODELS[digit]
    tip = Tips(MODELS, build_skeleton(default_spec()), digit)
    two = 0
    for x, error in zip(ps.X[ps.heldout], tips, strict=True):
        goal = model.pose(full_lengths(model, tendons, x[:2]))
        q = model.pose(full_lengths(model, tendons, x[2:]))
        if model.thumb or not needs_two_steps(model, q, goal):
            assert error < 1.0
            continue
        two += 1
        for _ in range(2):
            q = AHNN_.step(model, q, goal, kinds=("abd",))
        assert tip.error(q, goal) < 1.0
    assert two <= 2


@pytest.mark.parametrize("form", FORMS)
def test_whole_hand_activations_equal_the_digits_one_by_one(form):
    """Two stacked forwards (NetworkStack, GainStack: the thumb's 24 inputs beside the
    fingers' 21) give each digit's activations of its own two forwards."""
    from tendon_hand.core.postures import posture_angles

    ahnn = AHNN.load(form=form)
    assert ahnn._stacked()
    rng = np.random.default_rng(4)
    for start, end in (("OPEN", "CLOSE"), ("HOOK", "OPEN")):
        q0 = {d: posture_angles(MODELS[d], start) for d in DIGITS}
        q1 = {d: posture_angles(MODELS[d], end) for d in DIGITS}
        q0["index"] = MODELS["index"].clamp(q0["index"] + rng.uniform(0, 30, 4))
        now = {d: MODELS[d].lengths(q0[d]) for d in DIGITS}
        goal = {d: MODELS[d].lengths(q1[d]) for d in DIGITS}
        whole = ahnn.hand_activations(now, goal)
        for d in DIGITS:
            one = ahnn.activations(MODELS[d], q0[d], q1[d])
            assert whole[d].keys() == one.keys()
            np.testing.assert_allclose([whole[d][t] for t in one], list(one.values()),
                                       atol=1e-12)


@pytest.mark.parametrize("form", FORMS)
def test_whole_hand_activations_follow_new_weights(form):
    """The stacked forward copies the ten networks' weights: assigning a network new ones
    restacks, so the whole hand's activations equal the digits' one by one again."""
    from tendon_hand.core.postures import posture_angles

    ahnn = AHNN.load(form=form)
    now = {d: MODELS[d].lengths(posture_angles(MODELS[d], "OPEN")) for d in DIGITS}
    goal = {d: MODELS[d].lengths(posture_angles(MODELS[d], "CLOSE")) for d in DIGITS}
    before = ahnn.hand_activations(now, goal)["index"]
    flex = ahnn.nets["index"].flex
    flex.W = flex.W * 0.5
    after = ahnn.hand_activations(now, goal)["index"]
    one = ahnn.activations(MODELS["index"], posture_angles(MODELS["index"], "OPEN"),
                           posture_angles(MODELS["index"], "CLOSE"))
    np.testing.assert_allclose([after[t] for t in one], list(one.values()), atol=1e-12)
    assert max(abs(after[t] - before[t]) for t in one) > 0.01


def test_an_unknown_tendon_is_named():
    from tendon_hand.core.ahnn import apply_activations
    from tendon_hand.core.errors import InputError

    with pytest.raises(InputError, match="the index has no tendon 'XYZ'"):
        apply_activations(MODELS["index"], [0.0, 0.0, 0.0, 0.0], ("FDP", "XYZ"), (0.2, 0.3))
