"""The Artificial Hand Neural Network (thesis 5.4.3, Figure 5-5).

A hand command resolves to a goal per digit; each digit's flexion/extension network and
abduction/adduction network turn (goal lengths, current lengths) into tendon activations, and
the activations are applied through the cascade solver. Used once, that is the thesis's AHNN;
repeated until the digit stops moving, it is a feedback controller (:func:`drive`).

Two forms of network (docs/networks.md): "gain" (``gainnet``, shipped in
``data/weights/gain/``, the default) outputs a gain on the length change still to make, so its
activations vanish at the goal; "thesis" (``network.Network``, ``data/weights/``) is the
thesis's design, goal and current lengths straight to activations. Weight files:
``<digit>_<kind>.npz`` with kind "flex" or "abd" (ten per form).
"""

import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .anatomy import DIGITS, FINGERS, tendons
from .gainnet import GainNetwork, GainStack
from .gainnet import input_size as gain_input_size
from .gainnet import inputs as gain_inputs
from .network import NetworkStack
from .patterns import NETS, net_for
from .solver import MEMO_LIMIT, antagonist, cascade, model_memo, slack
from .weights import load_weights

WEIGHTS_DIR = Path(__file__).resolve().parent.parent / "data" / "weights"
FORMS = ("gain", "thesis")
DEFAULT_FORM = "gain"
KINDS = ("flex", "abd")
THRESHOLD = 0.001  # a thesis-form activation below this is network noise, not a pull
# The gain form's activations are exactly 0 at the goal and in proportion to what is left
# near it, so a floor of THRESHOLD (the FDP's pull for 0.45 degrees of the index's DIP)
# would end its feedback short of REACHED_DEG (docs/networks.md). Its floor only skips
# pulls too small to move a joint.
GAIN_NOISE = 1e-9
# A slack tendon (its joint on the far side, e.g. the PI of an abducted finger) is paid out
# by its antagonist: its pull first lets the antagonist lengthen by as much (the joint
# moves back toward the midline), and what is left pulls it past the midline. So the
# activation is the pair's length change, and the joint follows it without a jump
# (docs/networks.md, "Coverage patterns").
REACHED_DEG = 0.5  # the controller stops when every joint is this close to the goal


def weights_dir(form=DEFAULT_FORM):
    """The shipped weights of network form ``form`` ("gain" or "thesis")."""
    if form not in FORMS:
        from .errors import InputError

        raise InputError(f"network form must be one of {', '.join(FORMS)}, got {form!r}")
    return WEIGHTS_DIR / "gain" if form == "gain" else WEIGHTS_DIR


def weights_path(digit, kind, directory=WEIGHTS_DIR):
    return Path(directory) / f"{digit}_{kind}.npz"


def apply_activations(model, q, tendons, activation, noise=THRESHOLD):
    """Joint angles after pulling each of ``tendons`` by its activation.

    Flexors pull first (they shorten by their activation), then extensors (they lengthen); a
    flexor that could not move all of its activation because it was slack (the FDP with PIP and
    MCP flexed) tries again after the extensors (docs/cases.md, case 24). Activations at or
    below ``noise`` pull nothing (``AHNN.noise``: the networks' noise floor). Remembered per
    model, as :func:`~.solver.cascade` is.
    """
    memo = model_memo(model, "apply_activations")
    key = (tuple(q.tolist() if isinstance(q, np.ndarray) else q), tuple(tendons),
           tuple(activation), noise)
    found = memo.get(key)
    if found is not None:
        return found.copy()
    out = _apply_activations(model, q, tendons, activation, noise)
    memo[key] = np.array(out, dtype=float)
    return out


def _roles(model):
    """{tendon: (its index, is a flexor, its antagonist or None)} of ``model``."""
    roles = model_memo(model, "roles")
    if not roles:
        for i, name in enumerate(model.tendons):
            roles[name] = (i, model.defs[i].kind == "flexor", antagonist(model, name))
    return roles


def _apply_activations(model, q, tendons, activation, noise):
    q = np.asarray(q, dtype=float)
    roles = _roles(model)
    todo = {}
    for tendon, a in zip(tendons, activation, strict=True):
        if tendon not in roles:
            model.tendon_index(tendon)  # an InputError naming the digit's tendons
        if a > noise:
            todo[tendon] = float(a)
    flexors = [t for t in todo if roles[t][1]]
    order = flexors + [t for t in todo if not roles[t][1]] + flexors  # flexors retry last
    for tendon in order:
        a = todo[tendon]
        if a <= noise:
            continue
        i, flexor, other = roles[tendon]
        if other is not None and slack(model, q, tendon):  # only these go slack
            j = roles[other][0]
            before = model.length(j, q)
            q = cascade(model, q, other, min(before + a, 1.0))
            a -= model.length(j, q) - before
            todo[tendon] = a
            if a <= noise or slack(model, q, tendon):
                continue
        before = model.length(i, q)
        target = before - a if flexor else before + a
        q = cascade(model, q, tendon, min(max(target, 0.0), 1.0))
        todo[tendon] = a - abs(model.length(i, q) - before)
    return q


_LOADED = {}  # weight file -> ((mtime_ns, size), Network as read)


def _load_network(path):
    """The network of a weight file; a file read before and unchanged since (modification
    time and size) is not read again: planning one word at a time loads the ten each time.
    Every call returns its own copy."""
    try:
        stat = path.stat()
        stamp = (stat.st_mtime_ns, stat.st_size)
    except OSError:
        stamp = None
    known = _LOADED.get(str(path))
    if stamp is None or known is None or known[0] != stamp:
        net, _ = load_weights(path)  # every problem raises SpecError naming the file
        _LOADED[str(path)] = known = (stamp, net)
    return known[1].copy()


@functools.cache
def _rows(digit, names):
    """Indices of the tendons ``names`` among the digit's (``anatomy.tendons`` order)."""
    return np.array([tendons(digit).index(t) for t in names])


@dataclass
class DigitNets:
    """The two networks of one digit and the tendons they read and drive."""

    flex: object
    abd: object
    flex_tendons: tuple
    abd_tendons: tuple


class AHNN:
    """The ten networks of a hand, keyed by digit."""

    def __init__(self, nets):
        self.nets = nets  # digit -> DigitNets
        self._memos = {}  # digit -> (the networks' weights, {inputs: activations})
        # ((the ten networks' stamps), [(NetworkStack, input rows, tendon names)] per kind),
        # built lazily and again when a network's weights change (the stack copies them)
        self._stacks = None
        self._noise = None  # None: the form's floor (``noise``)

    def _stacked(self):
        """The five flexion and the five abduction networks each as one stack.

        Thesis form: the thumb's networks have the fingers' shapes (10-n-5 and 4-5-2), so
        one NetworkStack per kind serves the hand. With each stack the rows of its input
        matrix as indices into the hand's lengths laid end to end (all goals, then all
        current lengths, digit by digit): one gather builds the input. Gain form: a
        GainStack per kind (the thumb reads 24 inputs, the fingers 21: they are padded), with
        the indices of each network's tendons among the hand's length changes laid out
        8 wide per digit. Empty when the shapes differ (or the forms mix): then the ten
        forwards run one by one.
        """
        stamps = tuple(getattr(self.nets[d], kind).stamp for d in DIGITS for kind in KINDS)
        if self._stacks is None or self._stacks[0] != stamps:
            gain = [isinstance(getattr(self.nets[d], kind), GainNetwork) for d in DIGITS
                    for kind in KINDS]
            if all(gain):
                self._stacks = (stamps, self._gain_stacks())
                return self._stacks[1]
            offsets = np.cumsum([0] + [len(tendons(d)) for d in DIGITS])
            total = offsets[-1]
            stacks = []
            for kind in KINDS:
                nets = [getattr(self.nets[d], kind) for d in DIGITS]
                if any(gain) or len({(n.shape, n.bias) for n in nets}) != 1:
                    stacks = []
                    break
                names = [getattr(self.nets[d], f"{kind}_tendons") for d in DIGITS]
                rows = []
                for k, (d, ts) in enumerate(zip(DIGITS, names, strict=True)):
                    own = [offsets[k] + tendons(d).index(t) for t in ts]
                    rows.append(own + [total + i for i in own])
                stacks.append((NetworkStack(nets), np.array(rows), names))
            self._stacks = (stamps, stacks)
        return self._stacks[1]

    def _gain_stacks(self):
        """[(GainStack, indices of its tendons among the hand's changes, tendon names)] per
        kind, or [] when a kind's networks differ in hidden or output size."""
        widths = [len(tendons(d)) for d in DIGITS]
        stacks = []
        for kind in KINDS:
            nets = [getattr(self.nets[d], kind) for d in DIGITS]
            if len({net.shape[1:] for net in nets}) != 1:
                return []
            stack = GainStack(nets, widths)
            names = [getattr(self.nets[d], f"{kind}_tendons") for d in DIGITS]
            index = np.array([i * stack.n + _rows(d, tuple(ts)) for i, (d, ts)
                              in enumerate(zip(DIGITS, names, strict=True))])
            stacks.append((stack, index, names))
        return stacks

    def hand_activations(self, current, goal):
        """{digit: {tendon: activation}} of the whole hand in two stacked forwards.

        ``current`` and ``goal`` map each digit to its normalised tendon lengths (all its
        tendons, ``anatomy.tendons`` order). Equal to :meth:`activations` digit by digit (to
        rounding).
        """
        stacks = self._stacked()
        if not stacks:
            return {d: self._digit_activations(d, np.asarray(current[d]), np.asarray(goal[d]))
                    for d in DIGITS}
        out = {d: {} for d in DIGITS}
        if isinstance(stacks[0][0], GainStack):
            n = stacks[0][0].n
            laid = np.zeros((2, len(DIGITS), n))  # goals, current lengths; padded with zeros
            for i, d in enumerate(DIGITS):
                laid[0, i, :len(goal[d])] = goal[d]
                laid[1, i, :len(current[d])] = current[d]
            x, change = gain_inputs(laid[0], laid[1], slice(None))
            change = change.ravel()
            for stack, index, names in stacks:
                for d, ts, y in zip(DIGITS, names, stack.forward(x, change[index]).tolist(),
                                    strict=True):
                    out[d].update(zip(ts, y, strict=True))
            return out
        flat = np.concatenate([goal[d] for d in DIGITS] + [current[d] for d in DIGITS])
        for stack, rows, names in stacks:
            for d, ts, y in zip(DIGITS, names, stack.forward(flat[rows]).tolist(), strict=True):
                out[d].update((t, min(max(v, 0.0), 1.0)) for t, v in zip(ts, y, strict=True))
        return out

    @classmethod
    def load(cls, directory=None, *, one_network=False, form=None):
        """Load the ten weight files; a missing or bad file raises SpecError naming it.

        ``form``: "gain" or "thesis" (default: the form of the files in ``directory``, or
        DEFAULT_FORM's shipped weights when no directory is given); a file of the other form
        is refused. ``one_network``: the fingers II-V all use the index finger's two
        networks, as the thesis reused one FFENN and one FAANN for every finger (5.4.3); the
        thumb keeps its own. Accuracy per finger: docs/networks.md.
        """
        from .errors import SpecError

        if form is not None:
            weights_dir(form)  # an unknown form is an InputError naming the forms
        if directory is None:
            directory = weights_dir(DEFAULT_FORM if form is None else form)
        nets = {}
        for digit in DIGITS:
            if one_network and digit in FINGERS and digit != "index":
                nets[digit] = nets["index"]  # DIGITS lists the index before the others
                continue
            loaded = {}
            for kind in KINDS:
                spec = NETS[net_for(digit, kind)]
                k = len(spec.tendons)
                path = weights_path(digit, kind, directory)
                net = _load_network(path)
                gain = isinstance(net, GainNetwork)
                if form is None:
                    form = "gain" if gain else "thesis"
                if gain != (form == "gain"):
                    raise SpecError(path, f"a {'gain' if gain else 'thesis'}-form network "
                                    f"where {form}-form networks were asked for")
                n_in = gain_input_size(len(tendons(digit))) if gain else 2 * k
                if gain and net.shape[0] != n_in:
                    # 2 * 7 or 2 * 8: trained before the direction input (2026-12-25)
                    raise SpecError(path, f"the network reads {net.shape[0]} inputs; a gain "
                                    f"network of the {digit} reads {n_in} (goal, current "
                                    f"lengths and the change's direction of its "
                                    f"{len(tendons(digit))} tendons): retrain it with "
                                    f"'train --form gain'")
                if net.shape[0] != n_in or net.shape[2] != k:
                    raise SpecError(path, f"network shape {net.shape} does not fit the {k} "
                                    f"tendons {', '.join(spec.tendons)}")
                loaded[kind] = (net, spec.tendons)
            nets[digit] = DigitNets(loaded["flex"][0], loaded["abd"][0], loaded["flex"][1],
                                    loaded["abd"][1])
        ahnn = cls(nets)
        ahnn.form = form
        return ahnn

    @property
    def noise(self):
        """The networks' noise floor: activations at or below it pull nothing (set it to
        compare floors; by default the form's)."""
        if self._noise is not None:
            return self._noise
        gain = isinstance(next(iter(self.nets.values())).flex, GainNetwork)
        return GAIN_NOISE if gain else THRESHOLD

    @noise.setter
    def noise(self, value):
        self._noise = value

    def activations(self, model, q, goal, goal_lengths=None):
        """{tendon: activation} for moving the digit of ``model`` from ``q`` toward ``goal``.

        ``goal_lengths`` (all the digit's tendons) overrides the lengths derived from ``goal``:
        a command such as ABDUCT asks for the DI fully pulled even where the bent knuckle
        limits how far the finger can follow.
        """
        target = model.lengths(goal) if goal_lengths is None else np.asarray(goal_lengths)
        return self._digit_activations(model.digit, model.lengths(q), target)

    def _digit_activations(self, digit, current, target):
        nets = self.nets[digit]
        # Remembered by the exact inputs while the digit's networks keep their weights
        # (assigning a network's weights replaces its stamp, and the memo).
        weights = (nets.flex.stamp, nets.abd.stamp)
        memo = self._memos.get(digit)
        if memo is None or memo[0] != weights or len(memo[1]) >= MEMO_LIMIT:
            memo = self._memos[digit] = (weights, {})
        key = current.tobytes() + target.tobytes()
        found = memo[1].get(key)
        if found is not None:
            return dict(found)
        out = {}
        shared = None  # a gain network's hidden input, the same for both of a digit's
        for net, names in ((nets.flex, nets.flex_tendons), (nets.abd, nets.abd_tendons)):
            index = _rows(digit, tuple(names))
            if isinstance(net, GainNetwork):
                if shared is None:
                    shared = gain_inputs(target, current, slice(None))  # (x, all changes)
                y = net.forward(shared[0], shared[1][index])
                out.update(zip(names, y.tolist(), strict=True))
                continue
            x = np.concatenate((target[index], current[index]))
            out.update(zip(names, [0.0 if v < 0.0 else 1.0 if v > 1.0 else v
                                   for v in net.forward(x).tolist()], strict=True))
        memo[1][key] = dict(out)
        return out

    def step(self, model, q, goal, goal_lengths=None, kinds=KINDS):
        """One AHNN step: the digit's activations applied through the solver.

        ``kinds`` limits the step to some of the digit's networks ("flex", "abd").
        """
        return self.pull(model, q, self.activations(model, q, goal, goal_lengths), kinds=kinds)

    def pull(self, model, q, acts, share=1.0, kinds=KINDS):
        """Joint angles after pulling ``share`` of each activation of ``acts`` ({tendon:
        activation}) from ``q``, one network after the other in the order of ``kinds``,
        under this AHNN's noise floor."""
        nets = self.nets[model.digit]
        for kind in kinds:
            tendons = nets.flex_tendons if kind == "flex" else nets.abd_tendons
            q = apply_activations(model, q, tendons, [acts[t] * share for t in tendons],
                                  self.noise)
        return q


def drive(ahnn, model, q, goal, max_steps=10, goal_lengths=None, kinds=KINDS):
    """Repeat AHNN steps until the digit is within REACHED_DEG of ``goal`` or stops moving.

    Returns (joint angles after each step as a list, reached: bool).
    """
    goal = model.clamp(goal)
    path = []
    for _ in range(max_steps):
        new = ahnn.step(model, q, goal, goal_lengths, kinds)
        path.append(new)
        # max(map(abs, ...)) on a list: np.max's wrapper costs more than five numbers.
        if max(map(abs, (new - goal).tolist())) <= REACHED_DEG:
            return path, True
        if max(map(abs, (new - q).tolist())) < 1e-6:
            break
        q = new
    return path, False


__all__ = ["AHNN", "DEFAULT_FORM", "FINGERS", "FORMS", "apply_activations", "drive",
           "weights_dir", "weights_path"]
