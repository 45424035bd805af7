"""Training the index FFENN on the solver's patterns: thesis mode against Adam, in one run.

Each mode trains from the same initial weights (a) until E falls below a level both reach,
timing it, and (b) for a fixed budget, reporting the E reached and whether EMAX was.
Run: ``python bench/bench_training.py [--budget SECONDS]`` (default 60). Adam runs with the
shipped schedule (``training.ADAM``: rate 0.02 decaying toward 0.0002 over 1.2 M epochs).
"""

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from _results import record  # noqa: E402

from tendon_hand.core.network import Network, train  # noqa: E402
from tendon_hand.core.patterns import build_patterns  # noqa: E402
from tendon_hand.core.spec import default_spec  # noqa: E402
from tendon_hand.core.tendons import hand_models  # noqa: E402
from tendon_hand.core.training import ADAM, EMAX, HIDDEN  # noqa: E402

LEVEL = 0.5  # an E both modes reach within a minute


def run(mode, X, D, hidden, emax, budget):
    """Train from seed 0 with the shipped settings of ``mode`` (Adam: its decaying rate)."""
    net = Network(X.shape[1], hidden, D.shape[1], seed=0)
    options = dict(ADAM) if mode == "adam" else {"max_cycles": 10**7}
    return train(net, X, D, mode=mode, emax=emax, max_seconds=budget, **options)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--budget", type=float, default=60.0)
    budget = parser.parse_args().budget
    ps = build_patterns(hand_models(default_spec()), "ffenn", "index")
    X, D = ps.X[ps.train], ps.D[ps.train]
    for hidden in (9, HIDDEN["ffenn"]):
        to_level = {m: run(m, X, D, hidden, LEVEL, budget) for m in ("thesis", "adam")}
        for mode, r in to_level.items():
            print(f"10-{hidden}-5 {mode}: E < {LEVEL} after {r.cycles} cycles, {r.seconds:.2f} s"
                  f" ({'reached' if r.reached_emax else 'not reached'})")
        record(f"training.ffenn_10-{hidden}-5_to_E{LEVEL}",
               f"seconds to E < {LEVEL} on the index FFENN's {len(X)} training patterns: "
               f"thesis mode ({to_level['thesis'].cycles} cycles) vs adam "
               f"({to_level['adam'].cycles} epochs)",
               to_level["thesis"].seconds, to_level["adam"].seconds)
        full = {m: run(m, X, D, hidden, EMAX["ffenn"], budget) for m in ("thesis", "adam")}
        for mode, r in full.items():
            print(f"10-{hidden}-5 {mode}, {budget:.0f} s budget: {r.cycles} cycles, "
                  f"{r.seconds:.1f} s, best E {r.best_E:.4f}, EMAX {EMAX['ffenn']} "
                  f"{'reached' if r.reached_emax else 'not reached'}")


if __name__ == "__main__":
    main()
