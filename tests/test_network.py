"""tendon_hand.core.network: activation, forward, back-propagation, training, weight files."""

import json
import math
import warnings
import zipfile

import numpy as np
import pytest

from tendon_hand.core import network as nw
from tendon_hand.core.errors import SpecError


def random_data(n, n_in, n_out, seed):
    rng = np.random.default_rng(seed)
    return rng.uniform(0.0, 1.0, (n, n_in)), rng.uniform(0.0, 1.0, (n, n_out))


# --------------------------------------------------------------------------- activation


def test_activation_values_and_derivative():
    net = np.array([-3.0, -0.5, 0.0, 0.7, 4.0])
    expected = np.array([1.02 / (1.0 + math.exp(-v)) for v in net])
    np.testing.assert_allclose(nw.activation(net), expected, rtol=1e-14)
    # The thesis's derivative, written as in Appendix B (lambda = 1).
    thesis_der = [1.02 * math.exp(-v) / (1.0 + math.exp(-v)) ** 2 for v in net]
    np.testing.assert_allclose(nw.activation_derivative(net), thesis_der, rtol=1e-13)


def test_activation_extreme_inputs_give_no_warning_and_stay_in_range():
    net = np.array([-np.inf, -1e308, -1e4, -800.0, -50.0, 0.0, 50.0, 800.0, 1e4, 1e308, np.inf])
    with warnings.catch_warnings(), np.errstate(all="raise"):
        warnings.simplefilter("error")  # any RuntimeWarning fails the test
        a = nw.activation(net)
        da = nw.activation_derivative(net)
        # A net with huge weights must not warn either.
        big = nw.Network.from_weights(np.full((3, 2), 1e6), np.full((1, 4), -1e6), bias=True)
        out = big.forward(np.array([1.0]))
        out_batch = big.forward(np.array([[1.0], [-1.0]]))
    assert np.isfinite(a).all() and np.isfinite(da).all()
    # float64 saturates at the ends: the range is [0, 1.02] there ...
    assert ((a >= 0.0) & (a <= 1.02)).all()
    assert ((da >= 0.0) & (da <= 0.255)).all()
    assert np.isfinite(out).all() and np.isfinite(out_batch).all()
    # ... and strictly inside (0, 1.02) for |net| <= 30.
    inner = nw.activation(np.linspace(-30.0, 30.0, 601))
    assert ((inner > 0.0) & (inner < 1.02)).all()


# --------------------------------------------------------------------------- forward


@pytest.mark.parametrize("bias", [False, True])
@pytest.mark.parametrize("shape", [(10, 9, 5), (4, 5, 2), (1, 1, 1)])
def test_batch_forward_equals_stacked_single_forwards(shape, bias):
    net = nw.Network(*shape, bias=bias, seed=3)
    X, _ = random_data(17, shape[0], shape[2], seed=4)
    single = np.stack([net.forward(x) for x in X])
    np.testing.assert_allclose(net.forward(X), single, rtol=0, atol=1e-15)
    assert net.forward(X).shape == (17, shape[2])


def test_forward_matches_the_definition():
    net = nw.Network(3, 4, 2, bias=True, seed=5)
    x = np.array([0.2, 0.9, 0.4])
    F = lambda v: 1.02 / (1.0 + np.exp(-v))  # noqa: E731
    y = F(net.V @ np.append(x, 1.0))
    o = F(net.W @ np.append(y, 1.0))
    np.testing.assert_allclose(net.forward(x), o, rtol=1e-14)


def test_forward_returns_a_fresh_array_and_checks_shape():
    net = nw.Network(4, 5, 2, seed=0)
    a = net.forward(np.zeros(4))
    b = net.forward(np.ones(4))
    assert not np.array_equal(a, b)  # a was not overwritten by the second call
    np.testing.assert_array_equal(a, net.forward([0.0, 0.0, 0.0, 0.0]))
    for bad in (np.zeros(3), np.zeros(5), np.zeros((2, 3)), np.zeros((1, 1, 4)), 0.5):
        with pytest.raises(ValueError):
            net.forward(bad)


def test_network_stack_equals_single_forwards():
    nets = [nw.Network(10, 9, 5, seed=i) for i in range(5)]
    X, _ = random_data(5, 10, 5, seed=1)
    stack = nw.NetworkStack(nets)
    np.testing.assert_allclose(
        stack.forward(X), np.stack([n.forward(x) for n, x in zip(nets, X, strict=True)]),
        rtol=0, atol=1e-15)
    with pytest.raises(ValueError):
        stack.forward(X[:4])
    with pytest.raises(ValueError):
        nw.NetworkStack([nets[0], nw.Network(4, 5, 2)])


def test_weights_are_read_only_and_assignment_refreshes_forward():
    net = nw.Network(2, 2, 1, bias=False, seed=0)
    with pytest.raises(ValueError):
        net.V[0, 0] = 1.0
    before = net.forward(np.array([0.3, 0.6]))
    V = net.V.copy()
    V[0, 0] += 1.0
    net.V = V
    assert not np.array_equal(before, net.forward(np.array([0.3, 0.6])))
    with pytest.raises(ValueError):
        net.W = np.zeros((1, 3))


def test_init_is_uniform_in_half_range_and_seeded():
    a = nw.Network(10, 9, 5, seed=7)
    b = nw.Network(10, 9, 5, seed=7)
    c = nw.Network(10, 9, 5, seed=8)
    np.testing.assert_array_equal(a.V, b.V)
    assert not np.array_equal(a.V, c.V)
    big = nw.Network(50, 40, 30, seed=0)
    w = np.concatenate([big.V.ravel(), big.W.ravel()])
    assert w.min() >= -0.5 and w.max() <= 0.5 and w.min() < -0.45 and w.max() > 0.45
    assert a.V.shape == (9, 10 + nw.DEFAULT_BIAS) and a.W.shape == (5, 9 + nw.DEFAULT_BIAS)


# --------------------------------------------------------------------------- error, gradient


def test_cumulative_error_is_half_the_sum_of_squares():
    net = nw.Network(3, 4, 2, seed=2)
    X, D = random_data(6, 3, 2, seed=3)
    out = np.stack([net.forward(x) for x in X])
    assert nw.cumulative_error(net, X, D) == pytest.approx(0.5 * np.sum((D - out) ** 2), rel=1e-13)


def numeric_gradient(net, X, D, h=1e-6):
    """Central differences of E for every weight of V and W."""
    grads = []
    for name in ("V", "W"):
        base = getattr(net, name).copy()
        g = np.empty_like(base)
        probe = net.copy()
        for idx in np.ndindex(base.shape):
            w = base.copy()
            w[idx] = base[idx] + h
            setattr(probe, name, w)
            e_plus = nw.cumulative_error(probe, X, D)
            w[idx] = base[idx] - h
            setattr(probe, name, w)
            e_minus = nw.cumulative_error(probe, X, D)
            g[idx] = (e_plus - e_minus) / (2 * h)
        setattr(probe, name, base)
        grads.append(g)
    return grads


@pytest.mark.parametrize("bias", [False, True])
def test_gradient_matches_central_finite_differences(bias):
    # Larger random weights than the init, so that no derivative is near its flat middle.
    rng = np.random.default_rng(11)
    V = rng.uniform(-1.5, 1.5, (4, 3 + bias))
    W = rng.uniform(-1.5, 1.5, (2, 4 + bias))
    net = nw.Network.from_weights(V, W, bias=bias)
    X, D = random_data(7, 3, 2, seed=12)
    for analytic, numeric in zip(nw.gradient(net, X, D), numeric_gradient(net, X, D),
                                 strict=True):
        rel = np.linalg.norm(analytic - numeric) / np.linalg.norm(analytic + numeric)
        assert rel < 1e-6


@pytest.mark.parametrize("bias", [False, True])
def test_jacobian_matches_central_finite_differences(bias):
    # Levenberg-Marquardt's dO/d(V, W), against the outputs' finite differences.
    rng = np.random.default_rng(13)
    V = rng.uniform(-1.5, 1.5, (4, 3 + bias))
    W = rng.uniform(-1.5, 1.5, (2, 4 + bias))
    X, _ = random_data(6, 3, 2, seed=14)
    Zb = nw._augment(X, bias)
    out, J = nw._jacobian(V, W, bias, Zb)
    np.testing.assert_allclose(out, nw.Network.from_weights(V, W, bias=bias).forward(X))
    theta, h = np.concatenate([V.ravel(), W.ravel()]), 1e-6
    for i in range(theta.size):
        outs = []
        for sign in (1, -1):
            t = theta.copy()
            t[i] += sign * h
            net = nw.Network.from_weights(t[:V.size].reshape(V.shape),
                                          t[V.size:].reshape(W.shape), bias=bias)
            outs.append(net.forward(X).ravel())
        np.testing.assert_allclose(J[:, i], (outs[0] - outs[1]) / (2 * h), atol=1e-8)


# --------------------------------------------------------------------------- thesis mode


def hand_thesis_step(V, W, x, d, lr, bias):
    """One thesis update (Appendix B) in plain Python floats, independent of the module.

    F(n) = 1.02 / (1 + e^-n), F'(n) = 1.02 e^-n / (1 + e^-n)^2. Lists of lists in, out.
    """
    F = lambda n: 1.02 / (1.0 + math.exp(-n))  # noqa: E731
    dF = lambda n: 1.02 * math.exp(-n) / (1.0 + math.exp(-n)) ** 2  # noqa: E731
    V = [row[:] for row in V]
    W = [row[:] for row in W]
    z = list(x) + ([1.0] if bias else [])
    J = len(V)

    def fwd():
        net_h = [sum(v * zi for v, zi in zip(row, z, strict=True)) for row in V]
        y = [F(n) for n in net_h] + ([1.0] if bias else [])
        net_o = [sum(w * yi for w, yi in zip(row, y, strict=True)) for row in W]
        return net_h, y, net_o, [F(n) for n in net_o]

    net_h, y, net_o, o = fwd()
    esfo = [(dk - ok) * dF(n) for dk, ok, n in zip(d, o, net_o, strict=True)]
    esfh = [dF(net_h[j]) * sum(esfo[k] * W[k][j] for k in range(len(W))) for j in range(J)]
    for j in range(J):  # STEP 6 first: input->hidden weights
        for i in range(len(z)):
            V[j][i] += lr * esfh[j] * z[i]
    net_h, y, net_o, o = fwd()  # rerun the network
    e_p = sum(0.5 * (dk - ok) ** 2 for dk, ok in zip(d, o, strict=True))
    esfo = [(dk - ok) * dF(n) for dk, ok, n in zip(d, o, net_o, strict=True)]
    for k in range(len(W)):  # STEP 5: hidden->output weights
        for j in range(len(y)):
            W[k][j] += lr * esfo[k] * y[j]
    return V, W, e_p


V221 = [[0.2, -0.1], [0.4, 0.3]]
W221 = [[0.5, -0.3]]
X221 = [1.0, 0.5]
D221 = [0.9]


def test_hand_derivation_numbers_2_2_1():
    # The numbers of one step worked out by hand (calculator, 12 digits) for the net above:
    # net_h = (0.15, 0.55), y = (0.548178442251, 0.646818302831), net_o = 0.080043730276,
    # o = 0.530400260346, ESFO = (0.9 - o) F'(net_o) = 0.094097133069,
    # ESFH = F'(net_h) * W^T ESFO = (0.011930151444, -0.006680363748),
    # V' = V + 0.1 ESFH x^T; then o' = 0.530463488161, E = 0.5 (0.9 - o')^2 = 0.068278616791,
    # ESFO' = 0.094080099714 and W' = W + 0.1 ESFO' y'^T.
    V, W, e_p = hand_thesis_step(V221, W221, X221, D221, 0.1, bias=False)
    np.testing.assert_allclose(V, [[0.201193015144, -0.099403492428],
                                   [0.399331963625, 0.299665981813]], atol=1e-12)
    np.testing.assert_allclose(W, [[0.505160825620, -0.293916586298]], atol=1e-12)
    assert e_p == pytest.approx(0.068278616791, abs=1e-12)


def test_thesis_update_equals_hand_computed_step_2_2_1():
    net = nw.Network.from_weights(V221, W221, bias=False)
    e_p = nw.thesis_update(net, np.array(X221), np.array(D221), lr=0.1)
    V, W, e_hand = hand_thesis_step(V221, W221, X221, D221, 0.1, bias=False)
    np.testing.assert_allclose(net.V, V, rtol=0, atol=1e-15)
    np.testing.assert_allclose(net.W, W, rtol=0, atol=1e-15)
    assert e_p == pytest.approx(e_hand, rel=1e-13)


@pytest.mark.parametrize("bias", [False, True])
def test_train_one_cycle_of_one_pattern_equals_hand_step(bias):
    rng = np.random.default_rng(5)
    V0 = rng.uniform(-0.5, 0.5, (2, 2 + bias)).tolist()
    W0 = rng.uniform(-0.5, 0.5, (1, 2 + bias)).tolist()
    net = nw.Network.from_weights(V0, W0, bias=bias)
    res = nw.train(net, np.array([X221]), np.array([D221]), mode="thesis", lr=0.1, emax=0.0,
                   max_cycles=1)
    V, W, e_hand = hand_thesis_step(V0, W0, X221, D221, 0.1, bias=bias)
    np.testing.assert_allclose(net.V, V, rtol=0, atol=1e-15)
    np.testing.assert_allclose(net.W, W, rtol=0, atol=1e-15)
    assert res.cycles == 1 and res.final_E == pytest.approx(e_hand, rel=1e-12)


@pytest.mark.parametrize("bias", [False, True])
def test_fast_thesis_loop_equals_reference_updates(bias):
    X, D = random_data(25, 10, 5, seed=6)
    ref = nw.Network(10, 9, 5, bias=bias, seed=9)
    fast = ref.copy()
    errors = []
    for _ in range(4):
        errors.append(sum(nw.thesis_update(ref, x, d) for x, d in zip(X, D, strict=True)))
    # emax 0 and a falling E: the kept best weights are those after the 4th cycle.
    res = nw.train(fast, X, D, mode="thesis", emax=0.0, max_cycles=4)
    assert errors == sorted(errors, reverse=True)
    np.testing.assert_allclose(fast.V, ref.V, rtol=0, atol=1e-13)
    np.testing.assert_allclose(fast.W, ref.W, rtol=0, atol=1e-13)
    np.testing.assert_allclose(res.history[:, 1], errors, rtol=1e-12)
    assert res.best_cycle == 4 and res.best_E == pytest.approx(errors[-1], rel=1e-12)


# --------------------------------------------------------------------------- training


@pytest.mark.parametrize("bias", [False, True])
def test_full_batch_work_arrays_give_the_reference_backprop_bit_for_bit(bias):
    X, D = random_data(40, 10, 5, seed=7)
    work = nw._FullBatch(X, D, 20, bias)
    for seed in (1, 2):  # a second call reuses the work arrays
        net = nw.Network(10, 20, 5, bias=bias, seed=seed)
        gV, gW = np.empty_like(net.V), np.empty_like(net.W)
        e, rV, rW = nw._backprop(net.V, net.W, bias, X, D)
        assert work.backprop(net.V, net.W, gV, gW) == e
        np.testing.assert_array_equal(gV, rV)
        np.testing.assert_array_equal(gW, rW)
        assert work.error(net.V, net.W) == e


def reference_adam(net, X, D, lr, max_cycles, batch_size=None, lr_final=None, seed=0):
    """Adam as written plainly (per matrix, fresh temporaries); (V, W, E) after each epoch."""
    V, W, bias = net.V.copy(), net.W.copy(), net.bias
    P = X.shape[0]
    steps = max_cycles * (1 if batch_size is None else -(-P // batch_size))
    decay = 1.0 if lr_final is None else lr_final / lr
    mV, vV, mW, vW = (np.zeros_like(V), np.zeros_like(V), np.zeros_like(W), np.zeros_like(W))
    rng = np.random.default_rng(seed)
    epochs = []
    step = 0
    for _ in range(max_cycles):
        batches = [slice(None)] if batch_size is None else np.array_split(
            rng.permutation(P), range(batch_size, P, batch_size))
        for idx in batches:
            _, gV, gW = nw._backprop(V, W, bias, X[idx], D[idx])
            step += 1
            rate = lr if lr_final is None else lr * decay ** min(step / steps, 1.0)
            a = rate * np.sqrt(1.0 - 0.999**step) / (1.0 - 0.9**step)
            for p, g, m, v in ((V, gV, mV, vV), (W, gW, mW, vW)):
                m *= 0.9
                m += (1.0 - 0.9) * g
                v *= 0.999
                v += (1.0 - 0.999) * (g * g)
                p -= a * m / (np.sqrt(v) + 1e-8)
        epochs.append((V.copy(), W.copy(), nw._backprop(V, W, bias, X, D)[0]))
    return epochs


@pytest.mark.parametrize("bias", [False, True])
@pytest.mark.parametrize("kw", [{}, {"lr_final": 0.001}, {"batch_size": 16}])
def test_adam_follows_the_plain_reference_bit_for_bit(bias, kw):
    # train() keeps V and W in one flat array and reuses work arrays; neither may change a bit
    # of the trajectory (the shipped weights must be reproducible).
    X, D = random_data(50, 10, 5, seed=8)
    net = nw.Network(10, 20, 5, bias=bias, seed=3)
    epochs = reference_adam(net, X, D, 0.02, 40, seed=5, **kw)
    res = nw.train(net, X, D, mode="adam", lr=0.02, emax=0.0, max_cycles=40, seed=5,
                   history_points=40, **kw)
    np.testing.assert_array_equal(res.history[:, 1], [e for _, _, e in epochs])
    V, W, _ = epochs[res.best_cycle - 1]
    np.testing.assert_array_equal(net.V, V)
    np.testing.assert_array_equal(net.W, W)


@pytest.mark.parametrize(("mode", "kw"), [("thesis", {}), ("thesis", {"shuffle": True}),
                                          ("adam", {}), ("adam", {"batch_size": 8}),
                                          ("lm", {})])
def test_training_is_deterministic_for_a_seed(mode, kw):
    X, D = random_data(30, 4, 2, seed=1)

    def run(seed):
        net = nw.Network(4, 5, 2, seed=seed)
        nw.train(net, X, D, mode=mode, emax=0.0, max_cycles=15, seed=seed, **kw)
        return net

    a, b, c = run(1), run(1), run(2)
    np.testing.assert_array_equal(a.V, b.V)
    np.testing.assert_array_equal(a.W, b.W)
    assert not np.array_equal(a.V, c.V) and not np.array_equal(a.W, c.W)


# y = x on 7 points in [0.2, 0.8]; E is summed, so EMAX 0.002 is an RMS error of 0.024.
# (Without a bias the net cannot make o(0) = 0, hence no point at 0.)
YX_X = np.linspace(0.2, 0.8, 7)[:, None]
YX_EMAX = 0.002


@pytest.mark.parametrize("mode", ["thesis", "adam", "lm"])
@pytest.mark.parametrize("bias", [False, True])
def test_training_learns_identity_to_emax(mode, bias):
    net = nw.Network(1, 3, 1, bias=bias, seed=0)
    e0 = nw.cumulative_error(net, YX_X, YX_X)
    res = nw.train(net, YX_X, YX_X, mode=mode, emax=YX_EMAX, max_cycles=20_000)
    assert res.reached_emax and res.stop == "emax"
    assert res.best_E < YX_EMAX < e0
    assert res.eval_E == pytest.approx(nw.cumulative_error(net, YX_X, YX_X))
    # Adam's and LM's E are measured with fixed weights, so it is the returned net's E.
    if mode in ("adam", "lm"):
        assert res.eval_E < YX_EMAX
    assert res.history.shape[1] == 2 and res.history[-1, 0] == res.cycles
    assert res.history[-1, 1] == res.final_E and res.seconds > 0


def test_train_keeps_the_best_weights_and_downsamples_history():
    X, D = random_data(40, 4, 2, seed=3)
    net = nw.Network(4, 5, 2, seed=4)
    res = nw.train(net, X, D, mode="adam", lr=0.5, emax=0.0, max_cycles=300, history_points=50)
    assert res.stop == "max_cycles" and not res.reached_emax and res.cycles == 300
    assert len(res.history) <= 50 and res.history[0, 0] == 1 and res.history[-1, 0] == 300
    assert res.best_E <= res.history[:, 1].min()
    assert res.eval_E == pytest.approx(res.best_E, rel=1e-12)


def test_levenberg_marquardt_stops_when_no_step_lowers_the_error():
    # Ten random patterns, one hidden unit: E settles at a minimum above 0, where no step
    # lowers it however much it is damped.
    X, D = random_data(10, 4, 2, seed=5)
    net = nw.Network(4, 1, 2, seed=6)
    e0 = nw.cumulative_error(net, X, D)
    res = nw.train(net, X, D, mode="lm", emax=0.0, max_cycles=20_000)
    assert res.stop == "stalled" and not res.reached_emax and res.cycles < 20_000
    assert res.best_E < 0.5 * e0 and res.final_E == res.best_E
    assert res.eval_E == pytest.approx(res.best_E, rel=1e-12)  # the net holds the best weights


def test_train_rejects_bad_arguments():
    net = nw.Network(4, 5, 2, seed=0)
    X, D = random_data(5, 4, 2, seed=0)
    with pytest.raises(ValueError):
        nw.train(net, X, D, mode="sgd")
    with pytest.raises(ValueError, match="mode 'lm' takes no lr, batch_size"):
        nw.train(net, X, D, mode="lm", lr=0.1, batch_size=4)
    with pytest.raises(ValueError):
        nw.train(net, X[:, :3], D)
    with pytest.raises(ValueError):
        nw.train(net, X, D[:4])
    with pytest.raises(ValueError):
        nw.train(net, X, np.full_like(D, np.nan))


def test_within_band_counts_per_pattern_and_per_value():
    net = nw.Network(3, 4, 2, seed=1)
    X, _ = random_data(4, 3, 2, seed=2)
    out = net.forward(X)
    # Errors per pattern: (0.005, 0.0), (0.02, 0.005), (0.0, -0.04), (0.06, 0.0).
    offsets = np.array([[0.005, 0.0], [0.02, 0.005], [0.0, -0.04], [0.06, 0.0]])
    counts = nw.within_band_counts(net, X, out + offsets)
    assert counts == {0.01: 1, 0.03: 2, 0.05: 3}
    values = nw.within_band_counts(net, X, out + offsets, per="value")
    assert values == {0.01: 5, 0.03: 6, 0.05: 7}


# --------------------------------------------------------------------------- weight files


def test_data_hash_depends_on_values_and_shapes():
    X, D = random_data(6, 4, 2, seed=0)
    h = nw.data_hash(X, D)
    # Only the values and shapes count, not the memory layout or the container.
    assert len(h) == 64 and h == nw.data_hash(np.asfortranarray(X), D.tolist())
    X2 = X.copy()
    X2[3, 1] += 1e-12
    assert nw.data_hash(X2, D) != h
    assert nw.data_hash(X.reshape(4, 6), D) != h


@pytest.mark.parametrize("bias", [False, True])
def test_save_load_round_trip(tmp_path, bias):
    X, D = random_data(20, 10, 5, seed=1)
    net = nw.Network(10, 9, 5, bias=bias, seed=42)
    res = nw.train(net, X, D, mode="thesis", emax=0.0, max_cycles=3)
    path = tmp_path / "ffenn_index.npz"
    meta = {"data_hash": nw.data_hash(X, D), "note": "index finger", **res.metadata()}
    written = nw.save_weights(path, net, meta)
    loaded, meta2 = nw.load_weights(path, expect_shape=(10, 9, 5))
    assert meta2 == written
    np.testing.assert_array_equal(loaded.V, net.V)
    np.testing.assert_array_equal(loaded.W, net.W)
    np.testing.assert_array_equal(loaded.forward(X), net.forward(X))
    np.testing.assert_array_equal(loaded.forward(X[0]), net.forward(X[0]))
    assert loaded.bias is bias and loaded.seed == 42
    assert meta2["architecture"] == [10, 9, 5] and meta2["bias"] is bias
    assert meta2["seed"] == 42 and meta2["data_hash"] == nw.data_hash(X, D)
    assert meta2["training_mode"] == "thesis" and meta2["cycles"] == 3
    assert meta2["final_E"] == res.final_E and meta2["note"] == "index finger"
    assert meta2["format_version"] == nw.FORMAT_VERSION and meta2["created"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ffenn_index.npz"]  # no temp left


def test_save_weights_reports_an_unwritable_path(tmp_path):
    with pytest.raises(SpecError, match="no_such_dir"):
        nw.save_weights(tmp_path / "no_such_dir" / "w.npz", nw.Network(2, 2, 1), {})
    with pytest.raises(ValueError):
        nw.save_weights(tmp_path / "w.npz", nw.Network(2, 2, 1), {"architecture": [3, 2, 1]})


def write_npz(path, **arrays):
    with open(path, "wb") as f:
        np.savez(f, **arrays)


def good_arrays(**meta_changes):
    """The arrays of a valid 4-5-2 weight file with a bias, metadata keys changed as given."""
    net = nw.Network(4, 5, 2, bias=True, seed=0)
    meta = {"format": nw.FORMAT_NAME, "format_version": nw.FORMAT_VERSION,
            "architecture": [4, 5, 2], "bias": True, **meta_changes}
    return {"V": net.V, "W": net.W, "metadata": np.array(json.dumps(meta))}


def corrupt_cases():
    """(name, writer(path)) for every kind of bad weight file."""

    def with_arrays(**changes):
        def write(path):
            arrays = good_arrays()
            arrays.update(changes)
            write_npz(path, **{k: v for k, v in arrays.items() if v is not None})
        return write

    def meta(**changes):
        return lambda path: write_npz(path, **good_arrays(**changes))

    def raw(data):
        return lambda path: path.write_bytes(data)

    def truncated(path):
        write_npz(path, **good_arrays())
        path.write_bytes(path.read_bytes()[:200])

    def npy(path):
        with open(path, "wb") as f:
            np.save(f, np.zeros(3))

    def zip_without_npy(path):
        with zipfile.ZipFile(path, "w") as z:
            z.writestr("readme.txt", "hello")

    V, W = good_arrays()["V"], good_arrays()["W"]
    V_nan = V.copy()
    V_nan[1, 2] = np.nan
    W_inf = W.copy()
    W_inf[0, 0] = np.inf
    return [
        ("empty file", raw(b"")),
        ("text file", raw(b"V = [[1, 2], [3, 4]]\n")),
        ("random bytes", raw(bytes(range(256)) * 4)),
        ("truncated npz", truncated),
        ("single npy", npy),
        ("zip with no arrays", zip_without_npy),
        ("missing V", with_arrays(V=None)),
        ("missing W", with_arrays(W=None)),
        ("missing metadata", with_arrays(metadata=None)),
        ("metadata not JSON", with_arrays(metadata=np.array("{architecture: [4, 5, 2]"))),
        ("metadata not a string", with_arrays(metadata=np.zeros(3))),
        ("metadata a JSON list", with_arrays(metadata=np.array("[4, 5, 2]"))),
        ("pickled object array", with_arrays(metadata=np.array([{"a": 1}], dtype=object))),
        ("wrong format version", meta(format_version=99)),
        ("bad architecture", meta(architecture=[4, 5])),
        ("architecture not ints", meta(architecture=[4, 5.5, 2])),
        ("bias not a bool", meta(bias="yes")),
        ("NaN weight", with_arrays(V=V_nan)),
        ("infinite weight", with_arrays(W=W_inf)),
        ("V shape vs metadata", with_arrays(V=V[:, :-1])),
        ("W shape vs metadata", with_arrays(W=np.zeros((3, 6)))),
        ("shape vs bias", meta(bias=False)),
        ("V not numeric", with_arrays(V=np.full((5, 5), "x"))),
        ("V 3-D", with_arrays(V=V[None])),
    ]


@pytest.mark.parametrize(("case", "writer"), corrupt_cases(), ids=[c[0] for c in corrupt_cases()])
def test_corrupt_weight_files_raise_spec_error_naming_the_file(tmp_path, case, writer):
    path = tmp_path / "bad_weights.npz"
    writer(path)
    with pytest.raises(SpecError) as info:
        nw.load_weights(path)
    assert "bad_weights.npz" in str(info.value)


def test_missing_file_and_directory_raise_spec_error(tmp_path):
    with pytest.raises(SpecError, match="nothere.npz.*not found"):
        nw.load_weights(tmp_path / "nothere.npz")
    with pytest.raises(SpecError, match="not a file"):
        nw.load_weights(tmp_path)


def test_expect_shape_mismatch_raises_spec_error(tmp_path):
    path = tmp_path / "faann.npz"
    nw.save_weights(path, nw.Network(4, 5, 2), {})
    with pytest.raises(SpecError, match="faann.npz.*expected"):
        nw.load_weights(path, expect_shape=(10, 9, 5))
    assert nw.load_weights(path, expect_shape=(4, 5, 2))[0].shape == (4, 5, 2)


def test_damaged_bytes_give_spec_error_or_a_valid_network(tmp_path):
    """Every truncation and many single-byte flips of a good file: SpecError, never a traceback."""
    good = tmp_path / "good.npz"
    nw.save_weights(good, nw.Network(4, 5, 2, seed=1), {})
    data = good.read_bytes()
    bad = tmp_path / "damaged.npz"
    rng = np.random.default_rng(0)
    cuts = list(range(0, len(data), 7))
    flips = rng.integers(0, len(data), 300)
    for i, n in enumerate(cuts + list(flips)):
        if i < len(cuts):
            damaged = data[:n]
        else:
            damaged = bytearray(data)
            damaged[n] ^= 1 << int(rng.integers(8))
        bad.write_bytes(bytes(damaged))
        try:
            net, _ = nw.load_weights(bad)
        except SpecError as error:
            assert "damaged.npz" in str(error)
        else:
            assert np.isfinite(net.V).all() and np.isfinite(net.W).all()
