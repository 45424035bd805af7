"""One digit's two networks trained on its coverage patterns alone, measured away from them.

The experiment of docs/networks.md, "Retraining with coverage patterns": can the thesis's
inputs (goal and current tendon lengths of the network's tendons) carry the coverage patterns
(core/coverage.py), or do joint angles serve better? It trains the flexion and the abduction
network of ``--digit`` on the coverage patterns' training share (seed 0), prints E and the
held-out share within +-1 % / +-3 %, then drives the digit with them, through a controller
that steps as ``AHNN.step`` does, over the measures of ``evaluate --json``: random pairs
(both networks, and each alone on its own DOFs), the 1296 letter transitions and the held-out
texts' new pairs. Nothing is written into the package.

    python tools/coverage_experiment.py --digit index --enc lengths --hidden 20 --seconds 400
    python tools/coverage_experiment.py --enc lengths --hidden 60 --opt adam --epochs 150000 \
        --seconds 420 --save /tmp/len60
    python tools/coverage_experiment.py --enc hybrid --hidden 60 --opt adam --epochs 150000 \
        --seconds 300 --load-flex /tmp/len60_flex.npz

``--enc``: lengths (the thesis's inputs), angles (goal and current joint angles scaled to the
limits, every DOF of the digit), hybrid (lengths for the flexion network, angles for the
abduction network). The abduction network has max(5, hidden // 4) hidden units.
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from tendon_hand.core import coverage as cov  # noqa: E402
from tendon_hand.core import generalisation as gen  # noqa: E402
from tendon_hand.core.ahnn import AHNN, KINDS, apply_activations  # noqa: E402
from tendon_hand.core.anatomy import DIGITS  # noqa: E402
from tendon_hand.core.commands import load_database  # noqa: E402
from tendon_hand.core.network import Network, within_band_counts  # noqa: E402
from tendon_hand.core.optimisers import train  # noqa: E402
from tendon_hand.core.patterns import NETS, net_for  # noqa: E402
from tendon_hand.core.skeleton import build_skeleton  # noqa: E402
from tendon_hand.core.solver import Hand  # noqa: E402
from tendon_hand.core.spec import default_spec  # noqa: E402
from tendon_hand.core.training import ADAM_EMAX, LM_MAX_CYCLES, RANDOM_PAIR_SEED  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--digit", default="index", choices=DIGITS)
    ap.add_argument("--enc", default="lengths", choices=("lengths", "angles", "hybrid"))
    ap.add_argument("--hidden", type=int, default=20, help="flexion network's hidden units")
    ap.add_argument("--seconds", type=float, default=300, help="time cap per network")
    ap.add_argument("--opt", default="lm", choices=("lm", "adam"))
    ap.add_argument("--epochs", type=int, default=100_000, help="Adam's epochs (its decay)")
    ap.add_argument("--save", help="write PREFIX_flex.npz and PREFIX_abd.npz (V, W)")
    ap.add_argument("--load-flex", help="a flexion network saved by --save: not retrained")
    ap.add_argument("--random-pairs", type=int, default=None,
                    help="random pairs per digit instead of data/coverage.toml's")
    a = ap.parse_args(argv)

    spec = default_spec()
    hand, skeleton = Hand(spec), build_skeleton(spec)
    database, _ = load_database()
    model, config = hand.models[a.digit], dict(cov.settings())
    if a.random_pairs is not None:
        config["random_pairs"] = a.random_pairs
    pairs = cov.coverage_pairs(model, cov.command_poses(database, hand), config=config)
    P, Q, G, AF, AA = cov.coverage_rows(model, pairs, config["steps"])
    sources = np.asarray(pairs.sources)[P]
    tr = cov.heldout_draw(sources, config["heldout_share"], [config["seed"], 0])
    tendons = cov.network_tendons(a.digit)
    span = np.where(model.hi > model.lo, model.hi - model.lo, 1.0)

    def encode(kind, q, goal):
        if a.enc == "angles" or (a.enc == "hybrid" and kind == "abd"):
            return np.concatenate([(goal - model.lo) / span, (q - model.lo) / span])
        index = [model.tendon_index(t) for t in tendons[KINDS.index(kind)]]
        return np.concatenate([model.lengths(goal)[index], model.lengths(q)[index]])

    nets = {}
    for kind, D in (("flex", AF), ("abd", AA)):
        X = np.array([encode(kind, q, g) for q, g in zip(Q, G, strict=True)])
        k = D.shape[1]
        if kind == "flex" and a.load_flex:
            saved = np.load(a.load_flex)
            net = Network(X.shape[1], saved["V"].shape[0], k, seed=0)
            net.V, net.W = saved["V"], saved["W"]
            c = within_band_counts(net, X[~tr], D[~tr], bands=(0.01, 0.03))
            print(f"flex loaded: held-out +-1% {c[0.01]}/{(~tr).sum()} +-3% {c[0.03]}")
            nets[kind] = net
            continue
        hidden = a.hidden if kind == "flex" else max(5, a.hidden // 4)
        net = Network(X.shape[1], hidden, k, seed=0)
        name = net_for(a.digit, kind)
        emax = ADAM_EMAX[name] * tr.sum() / NETS[name].train_size  # the case E per pattern
        start = time.perf_counter()
        if a.opt == "lm":
            res = train(net, X[tr], D[tr], mode="lm", emax=emax, max_cycles=LM_MAX_CYCLES,
                        max_seconds=a.seconds, seed=0)
        else:
            res = train(net, X[tr], D[tr], mode="adam", emax=emax, max_cycles=a.epochs,
                        lr=0.02, lr_final=0.0002, max_seconds=a.seconds, seed=0)
        held = within_band_counts(net, X[~tr], D[~tr], bands=(0.01, 0.03))
        print(f"{a.digit} {kind} enc={a.enc} {X.shape[1]}-{hidden}-{k} train={tr.sum()} "
              f"E={res.best_E:.4f} (target {emax:.4f}) cycles={res.cycles} "
              f"{time.perf_counter() - start:.0f}s held-out +-1% {held[0.01]}/{(~tr).sum()} "
              f"+-3% {held[0.03]}", flush=True)
        nets[kind] = net
        if a.save:
            np.savez(f"{a.save}_{kind}.npz", V=net.V, W=net.W)

    shipped = AHNN.load(form="thesis")

    class Controller:
        """Steps as AHNN.step: both networks' activations from q, flexion applied first."""

        def __init__(self):
            self.nets = shipped.nets  # the tendon names kind_goal reads

        def step(self, model, q, goal, goal_lengths=None, kinds=KINDS):
            q, goal = np.asarray(q, float), np.asarray(goal, float)
            acts = {k: np.clip(nets[k].forward(encode(k, q, goal)), 0.0, 1.0) for k in KINDS}
            for k in kinds:
                q = apply_activations(model, q, tendons[KINDS.index(k)], acts[k].tolist())
            return q

    ctl, seed = Controller(), RANDOM_PAIR_SEED + 1  # evaluate's default seed
    print("random pairs, both networks",
          gen.random_pairs(ctl, hand.models, skeleton, a.digit, None, 240, seed))
    for kind in KINDS:
        print(f"random pairs, {kind} alone",
              gen.random_pairs(ctl, hand.models, skeleton, a.digit, kind, 240, seed))
    symbols = gen.resolved_poses(database, hand)
    print("letter transitions", gen.letter_transitions(
        ctl, hand, symbols, digits=(a.digit,), skeleton=skeleton)[a.digit])
    held = [p for p in cov.heldout_transitions() if set(p) <= set(symbols)]
    print("held-out texts", gen.letter_transitions(
        ctl, hand, symbols, held, digits=(a.digit,), skeleton=skeleton)[a.digit])


if __name__ == "__main__":
    main()
