"""From the thesis's network set-up to the shipped one, one change at a time (docs/networks.md).

Each row trains the index finger's network for each seed under a time cap and measures it as
the thesis did (training set and test set = every pattern, within +-1 / 3 / 5 %) and on the
held-out patterns; the last row of each network measures the shipped weights. Results go to
bench/thesis_ablation/<row>.json, one file per row, so rows can run in separate processes;
``--table`` prints the markdown table from those files.

    python tools/thesis_ablation.py --rows ffenn-thesis ffenn-data ... [--seeds 0 1 2]
    python tools/thesis_ablation.py --table
"""

import argparse
import json
import time
from pathlib import Path

from tendon_hand.core import thesis as th
from tendon_hand.core.ahnn import AHNN
from tendon_hand.core.spec import default_spec
from tendon_hand.core.tendons import hand_models
from tendon_hand.core.training import ADAM_EMAX, load_patterns, patterns_path

OUT = Path(__file__).resolve().parent.parent / "bench" / "thesis_ablation"
BP_SECONDS, ADAM_SECONDS, FAANN_SECONDS, LM_SECONDS = 45.0, 90.0, 20.0, 30.0

_F = th.Setup(net="ffenn", max_seconds=BP_SECONDS)
_A = th.Setup(net="faann", max_seconds=FAANN_SECONDS)
# (row name, what changes, setup); each row changes one thing from the row above it
ROWS = [
    ("ffenn-thesis", "the thesis's set-up (first set, 10-9-5 no bias, its init and rule, "
     "EMAX 0.002)", _F),
    ("ffenn-thesis-lengths", "the same on Appendix A's length model (side row)",
     _F.with_(lengths="thesis")),
    ("ffenn-thesis-lm", "the thesis's set-up trained by Levenberg-Marquardt (side row)",
     _F.with_(mode="lm", max_seconds=LM_SECONDS)),
    ("ffenn-thesis-lm-bias", "the same with a bias (side row)",
     _F.with_(mode="lm", bias=True, max_seconds=LM_SECONDS)),
    ("ffenn-thesis-lengths-lm", "Appendix A's lengths, by Levenberg-Marquardt (side row)",
     _F.with_(lengths="thesis", mode="lm", max_seconds=LM_SECONDS)),
    ("ffenn-data", "data: all 25 cases (1656 patterns, 756 training)", _F.with_(data="shipped")),
    ("ffenn-bias", "+ bias", _F.with_(data="shipped", bias=True)),
    ("ffenn-hidden", "+ 20 hidden units", _F.with_(data="shipped", bias=True, hidden=20)),
    ("ffenn-init", "+ continuous uniform init", _F.with_(data="shipped", bias=True, hidden=20,
                                                         init="uniform")),
    ("ffenn-adam", "+ Adam (shipped schedule), EMAX 0.002",
     _F.with_(data="shipped", bias=True, hidden=20, init="uniform", mode="adam",
              max_seconds=ADAM_SECONDS)),
    ("ffenn-emax", "+ EMAX 0.001 (the shipped set-up, time-capped)",
     _F.with_(data="shipped", bias=True, hidden=20, init="uniform", mode="adam",
              emax=ADAM_EMAX["ffenn"], max_seconds=ADAM_SECONDS)),
    ("ffenn-shipped", "shipped weights (seed 0, 1.2 M epochs)", None),
    # The same steps trained by Levenberg-Marquardt, which gets near the lowest E a set-up can
    # reach in seconds: what the data and the architecture allow, apart from the optimiser.
    ("ffenn-data-lm", "all 25 cases, by Levenberg-Marquardt",
     _F.with_(data="shipped", mode="lm", max_seconds=LM_SECONDS)),
    ("ffenn-bias-lm", "+ bias, by Levenberg-Marquardt",
     _F.with_(data="shipped", bias=True, mode="lm", max_seconds=LM_SECONDS)),
    ("ffenn-hidden-lm", "+ 20 hidden units, by Levenberg-Marquardt",
     _F.with_(data="shipped", bias=True, hidden=20, mode="lm", max_seconds=LM_SECONDS)),
    ("faann-thesis", "the thesis's set-up (C2 encoding, 4-5-2 no bias, its init and rule, "
     "EMAX 0.001)", _A),
    ("faann-encoding", "encoding: ours (DI and PI one side each; cases 26, 27, 46)",
     _A.with_(data="shipped")),
    ("faann-bias", "+ bias", _A.with_(data="shipped", bias=True)),
    ("faann-init", "+ continuous uniform init", _A.with_(data="shipped", bias=True,
                                                         init="uniform")),
    ("faann-adam", "+ Adam (shipped schedule), EMAX 0.001",
     _A.with_(data="shipped", bias=True, init="uniform", mode="adam")),
    ("faann-emax", "+ EMAX 0.0005 (the shipped set-up)",
     _A.with_(data="shipped", bias=True, init="uniform", mode="adam",
              emax=ADAM_EMAX["faann"])),
    ("faann-shipped", "shipped weights (seed 0)", None),
    ("faann-thesis-lm", "the thesis's set-up by Levenberg-Marquardt",
     _A.with_(mode="lm", max_seconds=LM_SECONDS)),
    ("faann-encoding-lm", "our encoding, by Levenberg-Marquardt",
     _A.with_(data="shipped", mode="lm", max_seconds=LM_SECONDS)),
    ("faann-bias-lm", "+ bias, by Levenberg-Marquardt",
     _A.with_(data="shipped", bias=True, mode="lm", max_seconds=LM_SECONDS)),
]


def run_row(models, name, seeds):
    _, change, setup = next(row for row in ROWS if row[0] == name)
    if setup is None:  # the shipped weights on the shipped patterns
        net_name = name.split("-")[0]
        kind = "flex" if net_name == "ffenn" else "abd"
        nets = AHNN.load(form="thesis").nets["index"]
        net = nets.flex if kind == "flex" else nets.abd
        ps = load_patterns(patterns_path("index", kind), net_name, "index")
        data = th.Data(ps.X, ps.D, ps.case, ps.train, None)
        records = [{"seed": 0, "E": None, "cycles": None, "reached_emax": True,
                    "stop": "shipped", "seconds": None, **th.measure(net, data)}]
        return {"row": name, "change": change, "setup": "shipped", "runs": records}
    records = []
    for seed in seeds:
        start = time.perf_counter()
        net, result, data = th.train_run(models, setup, seed)
        records.append(th.run_record(seed, result, th.measure(net, data)))
        print(f"{name} seed {seed}: {th.stop_text(records[-1], setup.target)} "
              f"({time.perf_counter() - start:.0f} s with data)", flush=True)
    return {"row": name, "change": change, "setup": th.describe(setup),
            "max_seconds": setup.max_seconds, "runs": records}


def cell(records, split, band):
    values = [r[split]["within"][band] for r in records]
    n = records[0][split]["n"]
    if len(values) == 1:
        return f"{values[0]}/{n}"
    mean = sum(values) / len(values)
    return f"{mean:.0f}/{n} ({min(values)}-{max(values)})"


def table():
    lines = ["| row | change | E reached (per seed) | EMAX reached | train +-1 % | test +-1 % "
             "| test +-3 % | test +-5 % | held-out +-1 % |",
             "|---|---|---|---|---:|---:|---:|---:|---:|"]
    for name, change, _ in ROWS:
        path = OUT / f"{name}.json"
        if not path.exists():
            continue
        row = json.loads(path.read_text())
        runs = row["runs"]
        es = " / ".join("-" if r["E"] is None else f"{r['E']:.4f}" for r in runs)
        reached = ("(shipped)" if runs[0]["stop"] == "shipped" else
                   f"{sum(r['reached_emax'] for r in runs)}/{len(runs)}, "
                   f"{min(r['cycles'] for r in runs)}-{max(r['cycles'] for r in runs)} cycles")
        lines.append(f"| {name} | {change} | {es} | {reached} | {cell(runs, 'train', 0)} | "
                     f"{cell(runs, 'test', 0)} | {cell(runs, 'test', 1)} | "
                     f"{cell(runs, 'test', 2)} | {cell(runs, 'heldout', 0)} |")
    print("\n".join(lines))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", nargs="+", choices=[r[0] for r in ROWS], default=[])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--table", action="store_true")
    args = parser.parse_args()
    models = hand_models(default_spec())
    OUT.mkdir(parents=True, exist_ok=True)
    for name in args.rows:
        row = run_row(models, name, args.seeds)
        (OUT / f"{name}.json").write_text(json.dumps(row, indent=1))
    if args.table:
        table()


if __name__ == "__main__":
    main()
