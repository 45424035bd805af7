"""The thesis's network experiment, like for like (sections 5.4.1-5.4.2, Appendices B, C2).

``python -m tendon_hand train --thesis`` trains, for several seeds, the networks the thesis
describes on the data it describes; ``evaluate --thesis`` measures them as the thesis did and
sets its figures beside ours. The settings and the thesis's figures are in
``data/thesis.toml``; docs/networks.md has the results and the ablation from this set-up to the
shipped one.

What the thesis fixes, and we follow:
  * FFENN data: its first input-output set, the 18 cases with one active tendon (5.4.1.2),
    patterns along each case's path, duplicates removed, the training patterns drawn from the
    test set (5.4.1.2: "from the testing data, patterns were chosen"), so the test figures
    include the training patterns;
  * 10-9-5 and 4-5-2 with no bias (net = sum w_i z_i), F(net) = 1.02 / (1 + exp(-net));
  * initial weights from the 11 values -0.5, -0.4, ..., 0.5 (Appendix B), W drawn before V;
  * the modified back-propagation of Appendix B (per pattern: V, a fresh forward pass, then
    W) at N = 0.1, E summed over the cycle as the weights change, stopping at E < EMAX
    (0.002 FFENN, 0.001 FAANN), the lowest-E weights kept;
  * FAANN data in Appendix C2's encoding: goal ABDUCT is (DI, PI) = (0, 0), goal ADDUCT
    (1, 1); DI and PI move together; the desired output is DI's remaining shortening toward
    ABDUCT (the current DI) or PI's remaining lengthening toward ADDUCT (1 - the current PI).

What it leaves open, and what we chose: ``CHOICES`` below (``evaluate --thesis`` prints it).
"""

from dataclasses import dataclass, replace
from functools import cache
from pathlib import Path

import numpy as np

from .cases import load_cases
from .errors import SpecError
from .network import Network, within_band_counts
from .optimisers import THESIS_LR, train
from .patterns import assemble, build_patterns, case_patterns, training_draw
from .postures import posture_angles
from .solver import cascade
from .tomltext import read_data
from .weights import data_hash, load_weights, save_weights

THESIS_PATH = Path(__file__).resolve().parent.parent / "data" / "thesis.toml"
BANDS = (0.01, 0.03, 0.05)

CHOICES = (
    "Cases: Table 5-1's postures are our reconstruction (docs/cases.md); the first set is the "
    "18 single-tendon cases 1-7, 9, 12-13, 15-22 (5.4.1.2).",
    "Sampling: 46 samples per move (834 patterns after duplicates; the thesis had 826), "
    "evenly spaced in the moving tendon's length; FAANN 654 postures per case (1308).",
    "Training draw: 317 (FFENN) and 328 (FAANN) patterns, exactly the thesis's counts, drawn "
    "per case from equal stretches of its path (the thesis says only that they were chosen "
    "from the test set).",
    "Pattern order: the thesis trained in file order; its excerpts (Appendix C) are mixed "
    "across cases, so the training patterns are shuffled once per seed and then visited in "
    "that fixed order every cycle.",
    "Initial weights: numpy's generator stands in for C's rand(); same 11 values, W then V.",
    "C2 encoding on our finger: the thesis's ADDUCT is the midline (lengths 1, 1, as OPEN); "
    "DI and PI are both our DI's normalised length (1 at the midline, 0 at full abduction); "
    "case 27 runs case 26's path back. Appendix A gives no routine for DI and PI, so the "
    "thesis length model changes the FFENN's lengths only.",
    "Finger: the index finger's patterns (the thesis does not say which finger it recorded).",
    "Time cap: the thesis trained until E < EMAX however long it took; we stop after "
    "--max-seconds and report 'EMAX not reached after N cycles' with the E reached.",
    "One network for every finger (5.4.3): trained on the index finger, measured on each "
    "finger's own patterns.",
)


@cache
def settings():
    """data/thesis.toml as a dict."""
    return read_data(THESIS_PATH)


def network_shape(net):
    """(n_in, n_hidden, n_out) of the thesis's ``net`` ("ffenn" or "faann"): the goal and the
    current length of each of its tendons in, its hidden units, one activation per tendon out."""
    cfg = settings()[net]
    k = len(cfg["tendons"])
    return (2 * k, cfg["hidden"], k)


def thesis_network(n_in, n_hidden, n_out, seed=0, *, bias=False):
    """A network with the thesis's initial weights: each from the 11 values -0.5 ... 0.5.

    Appendix B draws W (output layer) first, then V, each value ``(rand() % 11 - 5) / 10``;
    here ``numpy.random.default_rng(seed)`` picks the index into ``init_values``.
    """
    values = np.array(settings()["init_values"], dtype=float)
    rng = np.random.default_rng(seed)
    W = values[rng.integers(0, len(values), size=(n_out, n_hidden + bias))]
    V = values[rng.integers(0, len(values), size=(n_hidden, n_in + bias))]
    return Network.from_weights(V, W, bias=bias, seed=seed)


# -- data -----------------------------------------------------------------------------------


def first_set_cases():
    """The FFENN's first input-output set: the cases with one active tendon (5.4.1.2)."""
    numbers = set(settings()["ffenn"]["cases"])
    return [c for c in load_cases()["finger"] if c.number in numbers]


def c2_patterns(model, case, tendons, samples):
    """One case of Table 5-2 in Appendix C2's encoding: (X, D), X = (goal DI, PI, current DI,
    PI), D = (DI, PI) activations.

    The postures are case 26's path through the solver (OPEN to ABDUCT by the DI); case 27
    (ABDUCT to ADDUCT) runs it back to the midline, which the thesis calls ADDUCT. Both lengths
    are our DI's (1 at the midline, 0 at full abduction): they move together.
    """
    di = model.tendon_index("DI")
    start = posture_angles(model, "OPEN")
    begin = model.length(di, start)
    target = model.length(di, posture_angles(model, "ABDUCT"))
    c = np.array([model.length(di, cascade(model, start, "DI", begin + s * (target - begin)))
                  for s in np.linspace(0.0, 1.0, samples + 1)])
    if case.number == 26:  # goal ABDUCT: the DI must still shorten by its current length
        goal, out = np.zeros(2), np.column_stack([c, np.zeros_like(c)])
    elif case.number == 27:  # goal ADDUCT: the PI must still lengthen to 1
        c = c[::-1]
        goal, out = np.ones(2), np.column_stack([np.zeros_like(c), 1.0 - c])
    else:
        raise ValueError(f"case {case.number} is not in Table 5-2")
    X = np.column_stack([np.tile(goal, (len(c), 1)), c, c])
    return X, out


@dataclass(frozen=True)
class Data:
    """One data set of the experiment: patterns, training mask and training order."""

    X: np.ndarray
    D: np.ndarray
    case: np.ndarray
    train: np.ndarray
    order: np.ndarray  # training patterns' indices in the order they are presented

    @property
    def heldout(self):
        return ~self.train


def thesis_data(models, net, digit="index", seed=0, *, lengths="ours"):
    """The thesis's data set of ``net`` ("ffenn" first set, or "faann" in C2's encoding)."""
    cfg = settings()[net]
    model = models[digit]
    if net == "ffenn":
        cases, patterns = first_set_cases(), case_patterns
        if lengths == "thesis":
            from .projection import projection_patterns

            patterns = projection_patterns
    elif net == "faann":
        cases = [c for c in load_cases()["abduction"] if c.number in cfg["cases"]]
        patterns = c2_patterns
    else:
        raise ValueError(f"net must be 'ffenn' or 'faann', got {net!r}")
    if lengths not in ("ours", "thesis"):
        raise ValueError(f"lengths must be 'ours' or 'thesis', got {lengths!r}")
    key = (id(model), net, lengths)
    if _PATTERNS.get(key, (None,))[0] is not model:
        X, D, C, _ = assemble(model, cases, tuple(cfg["tendons"]), cfg["samples_per_move"],
                              cfg["train_size"], patterns=patterns)
        _PATTERNS[key] = (model, X, D, C)
    _, X, D, C = _PATTERNS[key]
    tr = training_draw(C, cfg["train_size"], seed, exact=True)
    return _with_order(X, D, C, tr, seed)


_PATTERNS = {}  # (id(model), net, lengths) -> (model, X, D, C): the draw is the seed's part


def shipped_data(models, net, digit="index", seed=0):
    """The shipped data set of ``net`` (all 25 cases / our FAANN encoding), same order rule."""
    ps = build_patterns(models, net, digit, seed=0)  # the shipped draw is seed 0
    return _with_order(ps.X, ps.D, ps.case, ps.train, seed)


def _with_order(X, D, C, tr, seed):
    order = np.flatnonzero(tr)
    order = order[np.random.default_rng([seed, 1]).permutation(len(order))]
    return Data(X, D, C, tr, order)


# -- one run --------------------------------------------------------------------------------


@dataclass(frozen=True)
class Setup:
    """One row of the experiment: what is trained on what, and how."""

    net: str = "ffenn"  # "ffenn" or "faann"
    data: str = "thesis"  # "thesis" (first set / C2) or "shipped" (25 cases / our encoding)
    lengths: str = "ours"  # "ours" or "thesis" (Appendix A projections; FFENN thesis data)
    bias: bool = False
    hidden: int | None = None  # None: the thesis's 9 / 5
    init: str = "thesis"  # "thesis" (11 discrete values) or "uniform" (shipped)
    mode: str = "thesis"  # "thesis", "adam" (the shipped schedule) or "lm"
    emax: float | None = None  # None: the thesis's
    max_seconds: float = 60.0

    def with_(self, **changes):
        return replace(self, **changes)

    @property
    def n_hidden(self):
        return self.hidden or settings()[self.net]["hidden"]

    @property
    def target(self):
        return self.emax if self.emax is not None else settings()[self.net]["emax"]


def make_data(models, setup, seed, digit="index"):
    if setup.data == "thesis":
        return thesis_data(models, setup.net, digit, seed, lengths=setup.lengths)
    if setup.data == "shipped":
        return shipped_data(models, setup.net, digit, seed)
    raise ValueError(f"data must be 'thesis' or 'shipped', got {setup.data!r}")


def make_network(setup, seed, n_in, n_out):
    if setup.init == "thesis":
        return thesis_network(n_in, setup.n_hidden, n_out, seed, bias=setup.bias)
    if setup.init == "uniform":
        return Network(n_in, setup.n_hidden, n_out, bias=setup.bias, seed=seed)
    raise ValueError(f"init must be 'thesis' or 'uniform', got {setup.init!r}")


def train_run(models, setup, seed, digit="index"):
    """Train one network of ``setup``; returns (Network, TrainResult, Data)."""
    from .training import ADAM

    data = make_data(models, setup, seed, digit)
    net = make_network(setup, seed, data.X.shape[1], data.D.shape[1])
    X, D = data.X[data.order], data.D[data.order]
    if setup.mode == "thesis":
        options = {"mode": "thesis", "lr": THESIS_LR, "max_cycles": 10**9}
    elif setup.mode == "adam":
        options = {"mode": "adam", **ADAM}
    elif setup.mode == "lm":
        options = {"mode": "lm", "max_cycles": 10**6}
    else:
        raise ValueError(f"mode must be 'thesis', 'adam' or 'lm', got {setup.mode!r}")
    result = train(net, X, D, emax=setup.target, max_seconds=setup.max_seconds, seed=seed,
                   **options)
    return net, result, data


def band_counts(net, X, D):
    """[within +-1 %, +-3 %, +-5 %] of the patterns (every output within the band)."""
    if len(X) == 0:
        return [0, 0, 0]
    return [int(v) for v in within_band_counts(net, X, D, bands=BANDS).values()]


def measure(net, data):
    """The thesis's measures (training set, test set = every pattern) and ours (held-out)."""
    return {"train": {"n": int(data.train.sum()), "within": band_counts(
                net, data.X[data.train], data.D[data.train])},
            "test": {"n": len(data.X), "within": band_counts(net, data.X, data.D)},
            "heldout": {"n": int(data.heldout.sum()), "within": band_counts(
                net, data.X[data.heldout], data.D[data.heldout])}}


def run_record(seed, result, counts):
    """A JSON-ready record of one run; ``result`` a TrainResult or a run file's metadata."""
    get = result.get if isinstance(result, dict) else lambda key: getattr(result, key)
    return {"seed": seed, "E": round(get("best_E"), 6), "cycles": get("cycles"),
            "reached_emax": get("reached_emax"), "stop": get("stop"),
            "seconds": round(get("seconds"), 1), **counts}


def summarise(records):
    """Over seeds: for each set and band, the counts per seed, their mean, min and max."""
    out = {"seeds": [r["seed"] for r in records],
           "E": [r["E"] for r in records],
           "cycles": [r["cycles"] for r in records],
           "reached_emax": sum(r["reached_emax"] for r in records)}
    for split in ("train", "test", "heldout"):
        n = records[0][split]["n"]
        per_band = {}
        for b, name in zip(range(3), ("within_1", "within_3", "within_5"), strict=True):
            values = [r[split]["within"][b] for r in records]
            per_band[name] = {"per_seed": values, "mean": round(float(np.mean(values)), 1),
                              "min": min(values), "max": max(values)}
        out[split] = {"n": n, **per_band}
    return out


def thesis_figures(net):
    cfg = settings()[net]
    return {"train": {"n": cfg["train_size"], "within": cfg["train_within"]},
            "test": {"n": cfg["test_size"], "within": cfg["test_within"]}}


def describe(setup):
    """One line saying what a setup is."""
    cfg = settings()[setup.net]
    shape = f"{len(cfg['tendons']) * 2}-{setup.n_hidden}-{len(cfg['tendons'])}"
    data = {"thesis": "first set" if setup.net == "ffenn" else "C2 encoding",
            "shipped": "25 cases" if setup.net == "ffenn" else "our encoding"}[setup.data]
    if setup.lengths == "thesis":
        data += ", thesis lengths"
    return (f"{setup.net} {data}, {shape} {'with' if setup.bias else 'no'} bias, "
            f"{setup.init} init, {setup.mode}, EMAX {setup.target:g}")


# -- train --thesis / evaluate --thesis ------------------------------------------------------

FINGER_ORDER = ("index", "middle", "ring", "pinky")


def run_path(directory, net, seed):
    return Path(directory) / f"{net}_seed{seed}.npz"


def train_thesis(models, seeds=(0, 1, 2), *, max_seconds=120.0, lengths="ours",
                 nets=("ffenn", "faann"), directory="thesis_runs", log=print):
    """Train the thesis's networks (index finger, as the thesis) for each seed; writes one
    weight file per network and seed into ``directory``; returns the run records."""
    Path(directory).mkdir(parents=True, exist_ok=True)
    records = []
    for net_name in nets:
        setup = Setup(net=net_name, lengths=lengths if net_name == "ffenn" else "ours",
                      max_seconds=max_seconds)
        for seed in seeds:
            net, result, data = train_run(models, setup, seed)
            record = run_record(seed, result, measure(net, data))
            meta = {"thesis_setup": vars(setup), "seed": seed, "data_hash": data_hash(
                data.X[data.order], data.D[data.order]), "digit": "index", "network": net_name,
                **result.metadata(), "stop": result.stop, "seconds": round(result.seconds, 1)}
            save_weights(run_path(directory, net_name, seed), net, meta)
            log(f"{net_name} seed {seed}: {stop_text(record, setup.target)}")
            records.append(record)
    return records


def stop_text(record, emax):
    if record["reached_emax"]:
        return (f"E {record['E']:.5f} < EMAX {emax:g} after {record['cycles']} cycles, "
                f"{record['seconds']} s")
    return (f"EMAX {emax:g} not reached after {record['cycles']} cycles ({record['stop']}, "
            f"{record['seconds']} s): E {record['E']:.5f}")


def load_runs(directory, net):
    """[(seed, Network, Setup, metadata)] of the runs of ``net`` in ``directory``."""
    runs = []
    for path in sorted(Path(directory).glob(f"{net}_seed*.npz")):
        network, meta = load_weights(path)
        if "thesis_setup" not in meta:
            raise SpecError(path, "not a thesis run (no thesis_setup in its metadata)")
        runs.append((int(meta["seed"]), network, Setup(**meta["thesis_setup"]), meta, path))
    return sorted(runs, key=lambda run: run[0])


def evaluate_thesis(models, directory="thesis_runs"):
    """The like-for-like report: per network, the thesis's figures and ours over the seeds,
    the runs, and one network on every finger (see docs/networks.md)."""
    report = {"choices": list(CHOICES)}
    for net_name in ("ffenn", "faann"):
        runs = load_runs(directory, net_name)
        if not runs:
            continue
        records, per_finger = [], {f: [] for f in FINGER_ORDER}
        for seed, network, setup, meta, path in runs:
            data = make_data(models, setup, seed)
            if data_hash(data.X[data.order], data.D[data.order]) != meta.get("data_hash"):
                raise SpecError(path, "its training data differ from what the generator "
                                "builds now (retrain with train --thesis)")
            record = run_record(seed, meta, measure(network, data))
            records.append(record)
            for finger in FINGER_ORDER:
                other = make_data(models, setup, seed, finger)
                per_finger[finger].append(measure(network, other)["test"]["within"])
        report[net_name] = {
            "setup": describe(runs[0][2]), "emax": runs[0][2].target,
            "thesis": thesis_figures(net_name), "ours": summarise(records), "runs": records,
            "one_network_all_fingers": {
                f: {"n": len(make_data(models, runs[0][2], runs[0][0], f).X),
                    "test_within_1": [c[0] for c in v], "test_within_3": [c[1] for c in v]}
                for f, v in per_finger.items()}}
    if len(report) == 1:
        raise SpecError(directory, "no thesis runs here (run `python -m tendon_hand train "
                        "--thesis` first)")
    report["shipped_index_on_every_finger"] = shipped_reuse(models)
    return report


def shipped_reuse(models):
    """The shipped index networks on every finger's shipped patterns (all of them)."""
    from .ahnn import AHNN
    from .training import load_patterns, patterns_path

    ahnn = AHNN.load(form="thesis")
    out = {}
    for net_name, kind in (("ffenn", "flex"), ("faann", "abd")):
        index = ahnn.nets["index"].flex if kind == "flex" else ahnn.nets["index"].abd
        rows = {}
        for finger in FINGER_ORDER:
            ps = load_patterns(patterns_path(finger, kind), net_name, finger)
            own = ahnn.nets[finger].flex if kind == "flex" else ahnn.nets[finger].abd
            rows[finger] = {"n": len(ps.X), "index_net_within_1": band_counts(index, ps.X,
                                                                             ps.D)[0],
                            "own_net_within_1": band_counts(own, ps.X, ps.D)[0]}
        out[net_name] = rows
    return out
