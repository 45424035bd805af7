"""Small numpy feed-forward networks: the network, its forward pass, its error and gradient.

Vocabulary
----------
AHNN     Artificial Hand Neural Network: the whole hierarchy, one FFENN and one FAANN per digit
         (thesis section 5.4). Built in ``ahnn.py`` from the :class:`Network` defined here.
FFENN    finger flexion/extension network: inputs are the 5 goal and the 5 current normalised
         tendon lengths (FDP, FDS, DOR, EDC, INTR), outputs the 5 tendon activations, one
         hidden layer between (the shipped networks' sizes are ``training.HIDDEN``, the
         thesis's are in data/thesis.toml).
FAANN    finger abduction/adduction network (goal and current PI, DI; 2 activations), sized
         the same way.
pattern  one training example: an input vector x (n_in,) and its desired output d (n_out,).
E        cumulative error: 0.5 * sum over patterns and outputs of (d - o)**2 (section 5.3.2).
         It is a sum, not a mean: it grows with the number of patterns.
V, W     weights input->hidden, shape (n_hidden, n_in [+1]), and hidden->output, shape
         (n_out, n_hidden [+1]); the optional last column is the bias weight.
bias     a constant input of 1 to every hidden and output neuron. The thesis's nets have none
         (net = sum w_i z_i); ``bias=False`` reproduces that. ``DEFAULT_BIAS`` is on: a bias
         lets an output sit near 0 (most desired activations are 0) without every hidden unit
         having to saturate (the comparison is in docs/networks.md).

Activation: F(net) = 1.02 / (1 + exp(-net)), range (0, 1.02), computed as
0.51 * (1 + tanh(net / 2)), which is the same function but cannot overflow for any net.

Training is in :mod:`.optimisers`, weight files in :mod:`.weights`.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "DEFAULT_BIAS",
    "Network",
    "NetworkStack",
    "activation",
    "activation_derivative",
    "cumulative_error",
    "gradient",
    "within_band_counts",
]

DEFAULT_BIAS = True
F_MAX = 1.02  # upper end of the activation's range


# --------------------------------------------------------------------------- activation


def activation(net):
    """F(net) = 1.02 / (1 + exp(-net)) elementwise, as 0.51 * (1 + tanh(net / 2)).

    The tanh form never overflows (no RuntimeWarning for any finite or infinite net). In float64
    the result saturates to exactly 0.0 below net ~ -38 and to 1.02 above net ~ +38; it lies
    strictly inside (0, 1.02) for |net| <= 30. Absolute accuracy is ~1e-16 everywhere.
    """
    return 0.51 * (1.0 + np.tanh(0.5 * np.asarray(net, dtype=float)))


def activation_derivative(net):
    """dF/dnet = 1.02 * s * (1 - s) with s the logistic sigmoid, = 0.255 * (1 - tanh(net/2)**2).

    Equal to the thesis's ``func_cont_der`` (lambda = 1) and overflow-free.
    """
    t = np.tanh(0.5 * np.asarray(net, dtype=float))
    return 0.255 * (1.0 - t * t)


# --------------------------------------------------------------------------- the network


class _Inference:
    """Weights rearranged for the single-pattern forward pass, plus its work arrays.

    With th = tanh(net_h / 2) the hidden output is y = 0.51 (1 + th), so
    net_o / 2 = 0.5 (W_h y + w_bias) = 0.255 W_h th + (0.255 W_h 1 + 0.5 w_bias):
    A = 0.5 V and B = [0.255 W_h | that constant column] turn the pass into dot, tanh, dot,
    tanh and one affine step (7 numpy calls with a bias, 6 without) on preallocated arrays.
    """

    __slots__ = ("A", "B", "zb", "zh", "thb", "th", "to", "c51")

    def __init__(self, V, W, bias):
        n_hidden, n_in = V.shape[0], V.shape[1] - bias
        self.A = 0.5 * V
        Wh = W[:, :n_hidden]
        self.B = np.empty((W.shape[0], n_hidden + 1))
        self.B[:, :n_hidden] = 0.255 * Wh
        self.B[:, n_hidden] = 0.255 * Wh.sum(axis=1) + (0.5 * W[:, n_hidden] if bias else 0.0)
        self.zb = np.ones(n_in + bias)  # [x, 1]
        self.zh = self.zb[:n_in]
        self.thb = np.ones(n_hidden + 1)  # [tanh(net_h / 2), 1]
        self.th = self.thb[:n_hidden]
        self.to = np.empty(W.shape[0])
        # A constant as an array: a Python float operand costs a scalar conversion per call.
        self.c51 = np.full(W.shape[0], 0.51)


def _readonly(value, shape, name):
    value = np.array(value, dtype=np.float64, order="C")
    if shape is not None and value.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {value.shape}")
    value.flags.writeable = False
    return value


class Network:
    """Fully connected feed-forward net with one hidden layer and the 1.02-sigmoid everywhere.

    Shapes: ``V`` (n_hidden, n_in + bias), ``W`` (n_out, n_hidden + bias). With ``bias`` the
    last column of each matrix multiplies a constant input of 1.

    ``Network(n_in, n_hidden, n_out, bias=..., seed=...)`` draws every weight uniformly from
    [-0.5, 0.5] with ``numpy.random.default_rng(seed)`` (V first, then W). The thesis drew from
    the 11 values -0.5, -0.4, ..., 0.5; a continuous draw avoids exact ties between neurons.

    ``V`` and ``W`` are read-only arrays; change the weights by assigning new arrays of the same
    shape (``net.V = ...``), which also refreshes the precomputed inference arrays.
    ``forward`` is not re-entrant: the single-pattern path reuses work arrays owned by the
    instance (call it from one thread at a time; it returns a fresh array each call).
    """

    __slots__ = ("_V", "_W", "bias", "seed", "_inf")

    def __init__(self, n_in, n_hidden, n_out, *, bias=DEFAULT_BIAS, seed=0):
        for name, n in (("n_in", n_in), ("n_hidden", n_hidden), ("n_out", n_out)):
            if int(n) != n or n < 1:
                raise ValueError(f"{name} must be a positive integer, got {n!r}")
        n_in, n_hidden, n_out, bias = int(n_in), int(n_hidden), int(n_out), bool(bias)
        rng = np.random.default_rng(seed)
        V = rng.uniform(-0.5, 0.5, size=(n_hidden, n_in + bias))
        W = rng.uniform(-0.5, 0.5, size=(n_out, n_hidden + bias))
        self._init(V, W, bias, seed)

    @classmethod
    def from_weights(cls, V, W, *, bias, seed=None):
        """A network with the given weight matrices (copied to float64, C order)."""
        V, W, bias = np.asarray(V), np.asarray(W), bool(bias)
        if V.ndim != 2 or W.ndim != 2:
            raise ValueError(f"V and W must be 2-D, got shapes {V.shape} and {W.shape}")
        if W.shape[1] != V.shape[0] + bias or V.shape[1] <= bias:
            raise ValueError(f"V {V.shape} and W {W.shape} do not fit together (bias={bias})")
        net = cls.__new__(cls)
        net._init(V, W, bias, seed)
        return net

    def _init(self, V, W, bias, seed):
        self.bias, self.seed = bias, seed
        self._V = _readonly(V, None, "V")
        self._W = _readonly(W, None, "W")
        self._inf = _Inference(self._V, self._W, bias)

    @property
    def V(self):
        """Input->hidden weights, (n_hidden, n_in + bias), read-only."""
        return self._V

    @V.setter
    def V(self, value):
        self._V = _readonly(value, self._V.shape, "V")
        self._inf = _Inference(self._V, self._W, self.bias)

    @property
    def W(self):
        """Hidden->output weights, (n_out, n_hidden + bias), read-only."""
        return self._W

    @W.setter
    def W(self, value):
        self._W = _readonly(value, self._W.shape, "W")
        self._inf = _Inference(self._V, self._W, self.bias)

    @property
    def stamp(self):
        """An object that changes whenever the weights do (for results remembered by them)."""
        return self._inf

    @property
    def shape(self):
        """(n_in, n_hidden, n_out)."""
        return (self._V.shape[1] - self.bias, self._V.shape[0], self._W.shape[0])

    n_in = property(lambda self: self.shape[0], doc="number of inputs")
    n_hidden = property(lambda self: self.shape[1], doc="number of hidden neurons")
    n_out = property(lambda self: self.shape[2], doc="number of outputs")

    def copy(self):
        """An independent copy."""
        return Network.from_weights(self._V, self._W, bias=self.bias, seed=self.seed)

    def __repr__(self):
        return f"Network(shape={self.shape}, bias={self.bias}, seed={self.seed})"

    def forward(self, x):
        """Outputs for one pattern x (n_in,) -> (n_out,), or a batch X (n, n_in) -> (n, n_out)."""
        x = np.asarray(x, dtype=np.float64)
        n_in = self._V.shape[1] - self.bias
        if x.ndim == 1 and x.shape[0] == n_in:
            return self._forward_one(x)
        if x.ndim == 2 and x.shape[1] == n_in:
            return _forward_batch(self._V, self._W, self.bias, x)[2]
        raise ValueError(f"forward() needs shape ({n_in},) or (n, {n_in}), got {x.shape}")

    def _forward_one(self, x):
        # Positional out= everywhere: the keyword form costs more per call on tiny arrays.
        f = self._inf
        if self.bias:
            f.zh[...] = x
            x = f.zb
        f.A.dot(x, f.th)  # tanh(net_h / 2) into [th, 1]
        np.tanh(f.th, f.th)
        f.B.dot(f.thb, f.to)  # net_o / 2
        np.tanh(f.to, f.to)
        out = np.multiply(f.to, f.c51)  # a fresh array: the caller may keep it
        np.add(out, f.c51, out)
        return out


class NetworkStack:
    """Several networks of one shape, each given its own pattern, evaluated in one go.

    ``NetworkStack([net_index, net_middle, ...]).forward(X)`` with X (m, n_in) returns
    (m, n_out), row i = nets[i].forward(X[i]), using two batched matmuls instead of 2 m dots:
    the five FFENNs (or FAANNs) of a hand cost about as much as two single forwards. The stack
    copies the nets' weights when built; build a new one after retraining.
    """

    __slots__ = ("shape", "bias", "_A", "_B", "_Z", "_Zh", "_T", "_Th", "_O", "_Ov", "_c51")

    def __init__(self, nets):
        nets = list(nets)
        if not nets:
            raise ValueError("NetworkStack needs at least one network")
        self.shape, self.bias = nets[0].shape, nets[0].bias
        for net in nets:
            if net.shape != self.shape or net.bias != self.bias:
                raise ValueError(f"all networks must have shape {self.shape} and bias="
                                 f"{self.bias}, got {net.shape} and bias={net.bias}")
        m, (n_in, n_hidden, n_out) = len(nets), self.shape
        self._A = np.stack([net._inf.A for net in nets])  # (m, n_hidden, n_in + bias)
        self._B = np.stack([net._inf.B for net in nets])  # (m, n_out, n_hidden + 1)
        self._Z = np.ones((m, n_in + self.bias, 1))
        self._Zh = self._Z[:, :n_in, 0]
        self._T = np.ones((m, n_hidden + 1, 1))
        self._Th = self._T[:, :n_hidden]
        self._O = np.empty((m, n_out, 1))
        self._Ov = self._O[:, :, 0]
        self._c51 = np.full((m, n_out), 0.51)

    def __len__(self):
        return self._A.shape[0]

    def forward(self, X):
        """Outputs (m, n_out) for X (m, n_in): row i through network i."""
        X = np.asarray(X, dtype=np.float64)
        if X.shape != self._Zh.shape:
            raise ValueError(f"forward() needs shape {self._Zh.shape}, got {X.shape}")
        self._Zh[...] = X
        np.matmul(self._A, self._Z, self._Th)
        np.tanh(self._Th, self._Th)
        np.matmul(self._B, self._T, self._O)
        np.tanh(self._O, self._O)
        out = np.multiply(self._Ov, self._c51)
        np.add(out, self._c51, out)
        return out


def _augment(A, bias):
    """[A, 1] (a column of ones appended) when bias, else A itself. A: (n, m)."""
    if not bias:
        return A
    out = np.empty((A.shape[0], A.shape[1] + 1))
    out[:, :-1] = A
    out[:, -1] = 1.0
    return out


def _forward_batch(V, W, bias, X):
    """Batch forward pass. X (n, n_in) -> (Zb, Th, O, To, Yb).

    Zb = [X, 1] (n, n_in + bias); Th = tanh(net_hidden / 2) (n, n_hidden);
    Yb = [Y, 1] (n, n_hidden + bias); To = tanh(net_out / 2) (n, n_out); O = outputs (n, n_out).
    The order is (Zb, Th, O, To, Yb) so that ``[2]`` is the output.
    """
    Zb = _augment(X, bias)
    Th = np.tanh(0.5 * (Zb @ V.T))
    Yb = _augment(0.51 * (1.0 + Th), bias)
    To = np.tanh(0.5 * (Yb @ W.T))
    return Zb, Th, 0.51 * (1.0 + To), To, Yb


# --------------------------------------------------------------------------- error, gradient


def _check_data(net, X, D):
    X = np.ascontiguousarray(X, dtype=np.float64)
    D = np.ascontiguousarray(D, dtype=np.float64)
    n_in, _, n_out = net.shape
    if X.ndim != 2 or X.shape[1] != n_in:
        raise ValueError(f"X must have shape (n, {n_in}), got {X.shape}")
    if D.ndim != 2 or D.shape != (X.shape[0], n_out):
        raise ValueError(f"D must have shape ({X.shape[0]}, {n_out}), got {D.shape}")
    if not (np.isfinite(X).all() and np.isfinite(D).all()):
        raise ValueError("X and D must be finite")
    return X, D


def cumulative_error(net, X, D):
    """E = 0.5 * sum over patterns and outputs of (d - o)**2. X (n, n_in), D (n, n_out)."""
    X, D = _check_data(net, X, D)
    R = D - _forward_batch(net.V, net.W, net.bias, X)[2]
    return 0.5 * float(np.vdot(R, R))


def _backprop(V, W, bias, X, D):
    """E and its gradient (dE/dV, dE/dW) over the batch X (n, n_in), D (n, n_out)."""
    Zb, Th, out, To, Yb = _forward_batch(V, W, bias, X)
    R = D - out
    delta_o = R * (0.255 * (1.0 - To * To))  # (d - o) F'(net_out), the thesis's ESFO
    n_hidden = V.shape[0]
    delta_h = (delta_o @ W[:, :n_hidden]) * (0.255 * (1.0 - Th * Th))  # ESFH
    # E decreases along +delta: the gradient is its negative.
    return 0.5 * float(np.vdot(R, R)), -(delta_h.T @ Zb), -(delta_o.T @ Yb)


def gradient(net, X, D):
    """Analytic gradient of E: (dE/dV with V's shape, dE/dW with W's shape)."""
    X, D = _check_data(net, X, D)
    _, gV, gW = _backprop(net.V, net.W, net.bias, X, D)
    return gV, gW


def within_band_counts(net, X, D, bands=(0.01, 0.03, 0.05), *, per="pattern"):
    """How many patterns the net gets within +-b of the desired output, for each band b.

    A pattern is within +-b when *every* one of its outputs has |d - o| <= b (outputs are
    normalised fractions, so b = 0.01 is the thesis's "+-1 %"). ``per="value"`` counts output
    values instead of patterns. Returns {b: count}.
    """
    X, D = _check_data(net, X, D)
    err = np.abs(D - _forward_batch(net.V, net.W, net.bias, X)[2])
    if per == "pattern":
        err = err.max(axis=1)
    elif per != "value":
        raise ValueError(f"per must be 'pattern' or 'value', got {per!r}")
    return {b: int(np.count_nonzero(err <= b)) for b in bands}
