"""The gain form of a digit's network: activations = K(x) @ (goal - current), clipped to [0, 1].

The thesis's networks map (goal lengths, current lengths) straight to activations, so at the
goal they must output exactly 0 from a sigmoid, and every error in an output is a pull the
feedback loop cannot take back: fitted to the coverage patterns they stop tens of millimetres
from the goal (docs/networks.md). In the gain form one hidden layer reads the posture and the
goal and outputs a gain matrix K (n_out x n_out); the activations are K times the remaining
length change of the network's tendons. At the goal the output is 0 whatever the weights, and
an error in K is an error in proportion to what is left, which the next feedback step shrinks
again.

Vocabulary
----------
x       hidden input: goal lengths, current lengths and the direction of the change left
        (goal minus current over its Euclidean norm), each of every tendon of the digit
        (``anatomy.tendons`` order; 21 numbers for a finger, 24 for the thumb). All the
        tendons: the abduction's range depends on the MCP, which only the flexion tendons
        tell. The direction: near the goal the teacher's step is its size times what its
        direction asks (which joints flex, which extend), and tanh units reading goal and
        current alone cannot tell the direction where the two nearly agree
        (docs/networks.md).
delta   goal minus current length of the network's own tendons (its ``tendons`` order).
V       (n_hidden, n_in + 1) input -> hidden weights, bias last; hidden y = tanh(V [x, 1]).
W       (n_out, n_out, n_hidden + 1): K[i, j] = W[i, j] . [y, 1].

Training (:func:`fit`) is variable projection: for given V the activations are linear in W,
so W is solved by (ridge) least squares, and V follows Adam on the error left after that
solve. E is the thesis's: 0.5 * sum of squared output errors.
"""

from __future__ import annotations

import math
import time

import numpy as np

# Tikhonov weight of the W solve, relative to the mean diagonal of the normal equations when
# that is above 1: keeps the solve well posed where a gain is unused.
RIDGE = 1e-6
TINY = 1e-12  # a change left smaller than this has no direction


def inputs(goal, current, rows):
    """A gain network's (x, delta) from all of a digit's goal and current lengths (1-D for one
    posture, or one row per posture); ``rows``: the network's tendons among them."""
    change = goal - current
    if change.ndim == 1:  # signing's case: numpy's reductions cost more on a few numbers
        size = math.sqrt(change.dot(change))
        direction = change / (size if size > TINY else TINY)
    else:
        size = np.sqrt(np.sum(change * change, axis=-1, keepdims=True))
        direction = change / np.maximum(size, TINY)
    # the direction is 0 at the goal, where delta is 0 too
    return np.concatenate((goal, current, direction), axis=-1), change[..., rows]


def input_size(n_tendons):
    """The hidden layer's inputs for a digit of ``n_tendons`` tendons (``inputs``'s x)."""
    return 3 * n_tendons


class GainNetwork:
    """One digit's gain-form network (see the module's text).

    ``V`` and ``W`` are read-only arrays; change the weights by assigning new arrays
    (``net.W = ...``) or with :meth:`set_weights`, which also refresh the forward pass's
    arrays and ``stamp``.
    """

    def __init__(self, V, W):
        self.set_weights(V, W)

    def set_weights(self, V, W):
        V, W = np.array(V, dtype=float), np.array(W, dtype=float)
        if W.ndim != 3 or W.shape[0] != W.shape[1] or V.ndim != 2 or V.shape[0] + 1 != W.shape[2]:
            raise ValueError(f"V {V.shape} and W {W.shape} do not fit a gain network")
        V.flags.writeable = W.flags.writeable = False
        self._V, self._W = V, W
        # The forward pass's pieces, contiguous (one pattern at a time runs on 5-16 numbers,
        # where each numpy call's overhead counts).
        Wf = W.reshape(W.shape[0] * W.shape[1], W.shape[2])
        self._Vx, self._vb = np.ascontiguousarray(V[:, :-1]), V[:, -1].copy()
        self._Wy, self._wb = np.ascontiguousarray(Wf[:, :-1]), Wf[:, -1].copy()
        self.stamp = object()  # changes with the weights (for results remembered by them)

    @property
    def V(self):
        return self._V

    @V.setter
    def V(self, value):
        self.set_weights(value, self._W)

    @property
    def W(self):
        return self._W

    @W.setter
    def W(self, value):
        self.set_weights(self._V, value)

    @classmethod
    def initial(cls, n_in, n_hidden, n_out, seed=0):
        """Untrained weights: V uniform in [-1, 1], W zero (the first solve sets it)."""
        rng = np.random.default_rng(seed)
        return cls(rng.uniform(-1.0, 1.0, (n_hidden, n_in + 1)),
                   np.zeros((n_out, n_out, n_hidden + 1)))

    @property
    def shape(self):
        """(n_in, n_hidden, n_out)."""
        return self.V.shape[1] - 1, self.V.shape[0], self.W.shape[0]

    def forward(self, x, delta):
        """Activations (n_out,) for one input, clipped to [0, 1]."""
        y = np.tanh(self._Vx @ x + self._vb)
        k = self.W.shape[0]
        a = (self._Wy @ y + self._wb).reshape(k, k) @ delta
        return np.minimum(np.maximum(a, 0.0), 1.0)  # np.clip's wrapper costs more

    def forward_batch(self, X, Delta):
        """Unclipped activations (P, n_out) for inputs X (P, n_in) and Delta (P, n_out)."""
        Phi = _features(self.V, X, Delta)[1]
        return Phi.reshape(len(Phi), -1) @ self.W.reshape(self.W.shape[0], -1).T

    def copy(self):
        return GainNetwork(self.V, self.W)


class GainStack:
    """Gain networks of one hidden and output size, each given its own input, run in one go.

    ``n_tendons``: per network, the tendons of its digit (its input is ``inputs`` of them:
    goal, current lengths and direction, 3 n). ``forward(X, Delta)`` takes X (m, 3 n_max),
    ``inputs``' x of the lengths laid out n_max wide (a digit of fewer tendons padded with
    zeros after its own: its network's weights skip the padding), and Delta (m, n_out); it
    returns the clipped activations (m, n_out), row i = nets[i].forward of its own input (to
    rounding), in three batched matmuls instead of 3 m. The stack copies the weights when
    built; build a new one after retraining.
    """

    def __init__(self, nets, n_tendons):
        nets, n_tendons = list(nets), list(n_tendons)
        shapes = {net.shape[1:] for net in nets}
        if len(shapes) != 1:
            raise ValueError(f"a GainStack needs one hidden and output size, got {shapes}")
        n_hidden, self._k = shapes.pop()
        self.n = max(n_tendons)
        self._V = np.zeros((len(nets), n_hidden, 3 * self.n))
        for i, (net, n) in enumerate(zip(nets, n_tendons, strict=True)):
            if net.shape[0] != input_size(n):
                raise ValueError(f"network {i} reads {net.shape[0]} inputs, not "
                                 f"{input_size(n)} for {n} tendons")
            for block in range(3):  # goal, current, direction
                self._V[i, :, block * self.n:block * self.n + n] = \
                    net._Vx[:, block * n:(block + 1) * n]
        self._vb = np.stack([net._vb for net in nets])
        self._Wy = np.stack([net._Wy for net in nets])  # (m, k * k, n_hidden)
        self._wb = np.stack([net._wb for net in nets])

    def forward(self, X, Delta):
        """Clipped activations (m, n_out) for X (m, 3 n_max) and Delta (m, n_out)."""
        Y = np.tanh(np.matmul(self._V, X[:, :, None])[:, :, 0] + self._vb)
        G = np.matmul(self._Wy, Y[:, :, None])[:, :, 0] + self._wb
        a = np.matmul(G.reshape(len(G), self._k, self._k), Delta[:, :, None])[:, :, 0]
        return np.minimum(np.maximum(a, 0.0), 1.0)


def _features(V, X, Delta):
    """(hidden outputs Y (P, H), features (P, n_out, H + 1): delta_j * [y, 1])."""
    Y = np.tanh(X @ V[:, :-1].T + V[:, -1])
    Yb = np.concatenate([Y, np.ones((len(X), 1))], axis=1)
    return Y, Delta[:, :, None] * Yb[:, None, :]


def _solve_w(Phi, T, ridge=RIDGE):
    """W (n_out, n_out, H + 1) minimising the squared error of Phi . W against T."""
    P, k, h1 = Phi.shape
    F = Phi.reshape(P, k * h1)
    A = F.T @ F
    A[np.diag_indices_from(A)] += ridge * max(1.0, float(np.trace(A)) / len(A))
    return np.linalg.solve(A, F.T @ T).T.reshape(k, k, h1)


def error(net, X, Delta, T):
    """E = 0.5 * sum (activations - T)**2, unclipped (as trained)."""
    R = net.forward_batch(X, Delta) - T
    return 0.5 * float(np.sum(R * R))


def fit(net, X, Delta, T, *, epochs=3000, max_seconds=None, lr=0.01, lr_final=2e-4):
    """Train ``net`` in place by variable projection; returns (best E, epochs run).

    Each epoch solves W for the current V, then takes one Adam step on V (rate decaying
    exponentially from ``lr`` to ``lr_final`` over ``epochs``). The net keeps the best epoch's
    weights. Stops after ``epochs`` or once ``max_seconds`` ran out.
    """
    X, Delta, T = (np.asarray(A, dtype=float) for A in (X, Delta, T))
    V = np.array(net.V)
    m, v = np.zeros_like(V), np.zeros_like(V)
    Xb = np.concatenate([X, np.ones((len(X), 1))], axis=1)
    deadline = None if max_seconds is None else time.perf_counter() + max_seconds
    best = (np.inf, V.copy(), net.W.copy())
    epoch = 0
    P, k = Delta.shape
    for epoch in range(1, epochs + 1):
        Y, Phi = _features(V, X, Delta)
        W = _solve_w(Phi, T)
        R = Phi.reshape(P, -1) @ W.reshape(k, -1).T - T
        e = 0.5 * float(np.sum(R * R))
        if e < best[0]:
            best = (e, V.copy(), W)
        # dE/dy_h = sum_ij R_i delta_j W_ijh, W held at its solve (whose own gradient is 0
        # but for the ridge's tiny pull: this follows E plus the ridge term).
        gY = (R[:, :, None] * Delta[:, None, :]).reshape(P, k * k) @ \
            W[:, :, :-1].reshape(k * k, -1)
        g = ((1.0 - Y * Y) * gY).T @ Xb
        rate = lr * (lr_final / lr) ** (epoch / epochs)
        m = 0.9 * m + 0.1 * g
        v = 0.999 * v + 0.001 * g * g
        V -= rate * (m / (1.0 - 0.9 ** epoch)) / (np.sqrt(v / (1.0 - 0.999 ** epoch)) + 1e-8)
        if deadline is not None and time.perf_counter() > deadline:
            break
    net.set_weights(best[1], best[2])
    return best[0], epoch


__all__ = ["GainNetwork", "GainStack", "error", "fit", "input_size", "inputs"]
