"""Training a digit's two gain-form networks (``gainnet``) on the teacher, where they go.

The patterns are those of the coverage pairs (``coverage.coverage_pairs``: random pairs,
every command of the database from random starts, the training texts' letter transitions;
the held-out share never trains): first the states of the teacher's own loop, labelled with
its activations (``coverage.teach_step``). A network that copies the teacher closely but not
exactly lands between the states the teacher visits, so each further round (DAgger: Ross,
Gordon & Bagnell 2011) drives the digit with the networks just trained from every training
pair, labels the states they reach with the teacher's activations toward the same goal, adds
them, and trains again from the weights it has. Of the first training and the rounds, the
networks kept are those that reach the most held-out pairs (every joint within
``ahnn.REACHED_DEG`` after at most ROLLOUT_STEPS steps). docs/networks.md has the figures.
"""

import time

import numpy as np

from .ahnn import AHNN, KINDS, DigitNets, drive
from .anatomy import tendons
from .coverage import MARGIN, heldout_draw, network_tendons, teach_step, teacher_path
from .gainnet import GainNetwork, error, fit, input_size, inputs
from .weights import data_hash

HIDDEN = {"flex": 80, "abd": 10}  # hidden units of the shipped gain networks
EPOCHS = 3000  # variable-projection epochs of the first training (the rate decays over them)
ROUND_RATE = 0.003  # a DAgger round goes on from the weights it has: a gentler start
# DAgger rounds after the first training, per digit: the thumb's held-out pairs still rose
# through round 7 (273 of 474 at round 4, 292 at 7), the index's stayed at 271-281 after
# round 4 (docs/networks.md)
ROUNDS = {"thumb": 8, "index": 4, "middle": 4, "ring": 4, "pinky": 4}
ROLLOUT_STEPS = 4  # a transition's network steps (one, then at most 3 feedback steps)
# Trainings per digit from different seeds (``train --form gain --restarts``): one seed's
# networks reached 918 of the index's letter pairs, another's 1045 (docs/networks.md).
RESTARTS = 2


class Features:
    """Inputs of one digit's gain networks: (x, delta) for a state ``q`` and a ``goal``."""

    def __init__(self, model):
        self.model = model
        self.rows = {k: [model.tendon_index(t) for t in names]
                     for k, names in zip(KINDS, network_tendons(model.digit), strict=True)}

    def __call__(self, kind, q, goal):
        x, deltas = self.both(q, goal)
        return x, deltas[kind]

    def both(self, q, goal):
        """(x, {kind: delta}): the two networks share x, built once (as ``AHNN`` does)."""
        x, change = inputs(self.model.lengths(goal), self.model.lengths(q), slice(None))
        return x, {kind: change[rows] for kind, rows in self.rows.items()}


def _labelled(model, features, states, goals):
    """{kind: (X, Delta, T)}: the inputs of each state and the teacher's activations there."""
    out = {k: ([], [], []) for k in KINDS}
    for q, goal in zip(states, goals, strict=True):
        x, deltas = features.both(q, goal)
        for kind, target in zip(KINDS, teach_step(model, q, goal, MARGIN)[:2], strict=True):
            out[kind][0].append(x)
            out[kind][1].append(deltas[kind])
            out[kind][2].append(target)
    return {k: tuple(np.array(a, dtype=float).reshape(len(states), -1) for a in v)
            for k, v in out.items()}


def digit_ahnn(model, nets):
    """An AHNN of one digit's two networks (``nets``: {kind: network})."""
    flex, abd = network_tendons(model.digit)
    return AHNN({model.digit: DigitNets(nets["flex"], nets["abd"], flex, abd)})


def _rollout(ahnn, model, start, goal):
    """The states a transition's network steps (``ahnn.drive``, at most ROLLOUT_STEPS)
    visit short of ``goal``, and whether the last reached it."""
    path, reached = drive(ahnn, model, model.clamp(start), goal, max_steps=ROLLOUT_STEPS)
    return (path[:-1] if reached else path), reached


def train_digit(model, pairs, *, heldout_share, seed, hidden=None, rounds=None,
                epochs=EPOCHS, max_seconds=None, log=print):
    """Train the gain networks of ``model``'s digit on ``pairs`` (``coverage.Pairs``).

    A seeded ``heldout_share`` of the pairs of each source is held out. ``max_seconds`` caps
    each training (there are ``rounds`` + 1 per network; default the digit's ``ROUNDS``); a
    round trains a third of ``epochs`` at the rate ROUND_RATE. Returns
    ({kind: GainNetwork}, {kind: metadata dict}).
    """
    hidden = {**HIDDEN, **(hidden or {})}
    rounds = ROUNDS[model.digit] if rounds is None else rounds
    features = Features(model)
    train = heldout_draw(np.asarray(pairs.sources), heldout_share, seed)
    chosen = np.flatnonzero(train)
    goals = [model.clamp(pairs.goals[i]) for i in chosen]
    states, state_goals = [], []
    for i, goal in zip(chosen, goals, strict=True):
        for q, _, _ in teacher_path(model, pairs.starts[i], goal, ROLLOUT_STEPS)[0]:
            states.append(q)
            state_goals.append(goal)
    data = _labelled(model, features, states, state_goals)
    n_in = input_size(len(tendons(model.digit)))
    nets = {k: GainNetwork.initial(n_in, hidden[k], data[k][1].shape[1], seed=seed)
            for k in KINDS}
    runs = {k: [] for k in KINDS}
    heldout = [(pairs.starts[i], model.clamp(pairs.goals[i])) for i in np.flatnonzero(~train)]
    best = (-1, None, None, 0)  # (held-out pairs reached, networks, round, patterns)

    def train_all(label, round_):
        nonlocal best
        for kind in KINDS:
            start = time.perf_counter()
            options = {"epochs": epochs} if round_ == 0 else {"epochs": max(1, epochs // 3),
                                                              "lr": ROUND_RATE}
            e, done = fit(nets[kind], *data[kind], max_seconds=max_seconds, **options)
            runs[kind].append({"patterns": len(data[kind][0]), "E": round(e, 6),
                               "epochs": done, "seconds": round(time.perf_counter() - start, 1)})
        ahnn = digit_ahnn(model, nets)
        reached = sum(_rollout(ahnn, model, q, goal)[1] for q, goal in heldout)
        for kind in KINDS:
            runs[kind][-1]["heldout_pairs_reached"] = reached
        if reached > best[0]:
            best = (reached, {k: n.copy() for k, n in nets.items()}, round_,
                    len(data["flex"][0]))
        log(f"{model.digit:6s} gain {label}: {len(data['flex'][0])} patterns, E flex "
            f"{runs['flex'][-1]['E']:.4f} abd {runs['abd'][-1]['E']:.4f}, held-out pairs "
            f"reached {reached}/{len(heldout)}")

    train_all("teacher's states", 0)
    for r in range(1, rounds + 1):
        ahnn = digit_ahnn(model, nets)
        visited, visited_goals = [], []
        for i, goal in zip(chosen, goals, strict=True):
            states = _rollout(ahnn, model, pairs.starts[i], goal)[0]
            visited += states
            visited_goals += [goal] * len(states)
        new = _labelled(model, features, visited, visited_goals)
        for kind in KINDS:
            data[kind] = tuple(np.concatenate([a, b]) for a, b in zip(data[kind], new[kind],
                                                                       strict=True))
        train_all(f"round {r} (+{len(visited)} states)", r)
    nets = best[1]
    metas = {}
    for kind in KINDS:
        X, Delta, T = (a[:best[3]] for a in data[kind])  # what the kept networks trained on
        metas[kind] = {"digit": model.digit, "kind": kind, "seed": seed,
                       "training_mode": "gain-varpro-dagger", "rounds": rounds,
                       "kept_round": best[2], "heldout_pairs": len(heldout),
                       "heldout_pairs_reached": best[0],
                       "data_hash": data_hash(np.concatenate([X, Delta], axis=1), T),
                       "final_E": error(nets[kind], X, Delta, T), "runs": runs[kind],
                       "tendons": list(network_tendons(model.digit)[KINDS.index(kind)])}
    return nets, metas


__all__ = ["EPOCHS", "HIDDEN", "RESTARTS", "ROUNDS", "Features", "digit_ahnn",
           "train_digit"]
