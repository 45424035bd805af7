"""Training the AHNN's ten networks and evaluating them (thesis 5.4; issue figures in docs/).

Patterns come from :mod:`patterns`; each digit's two networks train on that digit's patterns and
are written to ``data/weights/<digit>_<kind>.npz`` with a metadata record, and the pattern sets
(with their train/held-out split) to ``data/patterns/<digit>_<kind>.npz`` so evaluation can be
repeated on exactly the shipped data.
"""

import time
from pathlib import Path

import numpy as np

from .ahnn import AHNN, KINDS, WEIGHTS_DIR, apply_activations, drive, weights_path
from .anatomy import DIGITS
from .errors import SpecError
from .gainnet import GainNetwork
from .gainnet import inputs as gain_inputs
from .generalisation import FINGERTIP_MM, Tips, kind_goal, letter_transitions, random_pairs
from .network import Network, within_band_counts
from .optimisers import train
from .patterns import NETS, PatternSet, build_patterns, net_for
from .postures import posture_angles
from .thesis import settings as thesis_settings
from .weights import data_hash, save_weights

PATTERNS_DIR = Path(__file__).resolve().parent.parent / "data" / "patterns"
# Hidden units of the shipped networks (their inputs and outputs follow from patterns.NETS).
# The flexion networks have 20: the thesis's 9 cannot fit all 25 cases' patterns, and 15, the
# top of the range it tried, stalls above EMAX (docs/networks.md, "Architecture"). The
# abduction networks keep the thesis's hidden layer.
HIDDEN = {"ffenn": 20, "faann": 5, "thumb_ffenn": 20, "thumb_faann": 5}
# The thesis's stopping errors (data/thesis.toml); thesis mode stops there. The thumb's
# networks, which the thesis did not have, take those of the fingers' networks of their kind.
EMAX = {net: thesis_settings()["faann" if net.endswith("faann") else "ffenn"]["emax"]
        for net in ("ffenn", "faann", "thumb_ffenn", "thumb_faann")}
# Adam (the shipped weights) and Levenberg-Marquardt train to half of them: at the thesis's
# EMAX 0.6-1.7 % of the held-out patterns stay outside +-1 %, at half under 1 % (docs/networks.md).
ADAM_EMAX = {net: e / 2 for net, e in EMAX.items()}
# Adam settings of the shipped weights (mode "adam"); thesis mode uses the thesis's rate 0.1.
ADAM = {"lr": 0.02, "lr_final": 0.0002, "max_cycles": 1_200_000}
THESIS_MAX_CYCLES = 200_000
LM_MAX_CYCLES = 5_000  # Levenberg-Marquardt reaches ADAM_EMAX in 100-600 (docs/networks.md)
RANDOM_PAIR_SEED = 7  # evaluation's random start/goal pairs (training draws none with it)


def patterns_path(digit, kind, directory=PATTERNS_DIR):
    return Path(directory) / f"{digit}_{kind}.npz"


def save_patterns(ps, path):
    np.savez_compressed(path, X=ps.X, D=ps.D, case=ps.case, train=ps.train)


def load_patterns(path, net, digit):
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as f:
            ps = PatternSet(net, digit, f["X"], f["D"], f["case"], f["train"].astype(bool))
    except FileNotFoundError:
        raise SpecError(path, "patterns file not found (run `python -m tendon_hand train`)")\
            from None
    except (OSError, ValueError, KeyError) as exc:
        raise SpecError(path, f"not a readable patterns file ({exc})") from None
    k = len(NETS[net].tendons)
    if ps.X.shape[1:] != (2 * k,) or ps.D.shape != (len(ps.X), k):
        raise SpecError(path, f"patterns of shape {ps.X.shape}/{ps.D.shape} do not fit the "
                        f"{k} tendons of the {net}")
    return ps


COVERAGE = ("add", "only")  # coverage patterns added to the case patterns, or alone


def coverage_pattern_set(models, digit, kind, poses, *, seed=0, coverage="add"):
    """The PatternSet of a digit's network with the coverage patterns (``core.coverage``,
    case numbers 100-102): added to the case patterns (``coverage="add"``) or alone
    ("only"). ``poses``: {command name: HandPose} of the database (``coverage.command_poses``).
    The coverage patterns' train/held-out split is ``coverage.heldout_draw``'s."""
    from .coverage import coverage_pairs, coverage_patterns, heldout_draw, settings

    if coverage not in COVERAGE:
        raise ValueError(f"coverage must be one of {COVERAGE}, got {coverage!r}")
    net_name = net_for(digit, kind)
    model, config = models[digit], settings()
    X, D, C = coverage_patterns(model, coverage_pairs(model, poses, seed), kind,
                                config["steps"])
    train = heldout_draw(C, config["heldout_share"], [config["seed"], seed])
    if coverage == "only":
        return PatternSet(net_name, digit, X, D, C, train)
    ps = build_patterns(models, net_name, digit, seed=seed)
    return PatternSet(net_name, digit, np.concatenate([ps.X, X]), np.concatenate([ps.D, D]),
                      np.concatenate([ps.case, C]), np.concatenate([ps.train, train]))


def train_digit_net(models, digit, kind, *, mode="adam", seed=0, hidden=None,
                    max_seconds=None, max_cycles=None, weights_dir=WEIGHTS_DIR,
                    patterns_dir=PATTERNS_DIR, log=print, coverage=None, poses=None):
    """Build the patterns, train one network, write its weights and patterns; returns a dict.

    ``coverage`` ("add" or "only", with ``poses``): train on :func:`coverage_pattern_set`'s
    patterns; the target E is scaled to their number (the same E per pattern as the case
    patterns' target). ``max_cycles`` replaces the mode's own (the rate decays over it)."""
    net_name = net_for(digit, kind)
    if coverage is None:
        ps = build_patterns(models, net_name, digit, seed=seed)
    else:
        ps = coverage_pattern_set(models, digit, kind, poses, seed=seed, coverage=coverage)
    k = len(NETS[net_name].tendons)
    net = Network(2 * k, hidden or HIDDEN[net_name], k, seed=seed)
    X, D = ps.X[ps.train], ps.D[ps.train]
    options = {"adam": ADAM, "lm": {"max_cycles": LM_MAX_CYCLES}}.get(
        mode, {"max_cycles": THESIS_MAX_CYCLES})
    if max_cycles is not None:
        options = {**options, "max_cycles": max_cycles}
    emax = (EMAX if mode == "thesis" else ADAM_EMAX)[net_name]
    if coverage is not None:
        emax *= len(X) / NETS[net_name].train_size
    result = train(net, X, D, mode=mode, emax=emax, max_seconds=max_seconds, seed=seed,
                   **options)
    meta = {"seed": seed, "data_hash": data_hash(X, D), "digit": digit, "network": net_name,
            "coverage": coverage,
            "tendons": list(NETS[net_name].tendons), "seconds": round(result.seconds, 2),
            **result.metadata()}
    Path(weights_dir).mkdir(parents=True, exist_ok=True)
    Path(patterns_dir).mkdir(parents=True, exist_ok=True)
    save_weights(weights_path(digit, kind, weights_dir), net, meta)
    save_patterns(ps, patterns_path(digit, kind, patterns_dir))
    log(f"{digit:6s} {kind:4s} {mode}: {result.cycles} cycles, E={result.best_E:.5f} "
        f"(EMAX {emax}: {'reached' if result.reached_emax else 'not reached'}), "
        f"{result.seconds:.1f} s")
    return meta


# -- evaluation ---------------------------------------------------------------------------------


def _band_counts(net, X, D, model=None, tendons=None):
    """Patterns within +-1/3/5 % of the desired output. A gain-form network (``model`` and the
    network's ``tendons`` given) is measured on its clipped outputs, its inputs rebuilt
    from the patterns' postures (:func:`pattern_outputs`)."""
    if isinstance(net, GainNetwork):
        err = np.abs(pattern_outputs(net, model, tendons, X) - D).max(axis=1, initial=0.0)
        n1, n3, n5 = (int(np.count_nonzero(err <= b)) for b in (0.01, 0.03, 0.05))
    else:
        n1, n3, n5 = within_band_counts(net, X, D, bands=(0.01, 0.03, 0.05)).values()
    return {"n": len(X), "within_1": int(n1), "within_3": int(n3), "within_5": int(n5)}


def pattern_outputs(net, model, tendons, X):
    """Activations (P, k) of ``net`` for thesis-encoded patterns X (goal, current lengths of
    the network's ``tendons``; the digit's other tendons at rest, as the cases have them)."""
    if not isinstance(net, GainNetwork):
        return np.clip(np.array([net.forward(x) for x in X]).reshape(len(X), -1), 0.0, 1.0)
    k = len(tendons)
    rows = [model.tendon_index(t) for t in tendons]
    G = np.array([model.lengths(model.pose(_full_lengths(model, tendons, x[:k]))) for x in X])
    C = np.array([model.lengths(model.pose(_full_lengths(model, tendons, x[k:]))) for x in X])
    if not len(X):
        return np.zeros((0, k))
    return np.clip(net.forward_batch(*gain_inputs(G, C, rows)), 0.0, 1.0)


def _add(a, b):
    return {k: a.get(k, 0) + v for k, v in b.items()}


def _full_lengths(model, tendons, values):
    n = np.ones(len(model.tendons))
    n[[model.tendon_index(t) for t in tendons]] = values
    return n


def closed_loop(models, skeleton, digit, net, tendons, ps):
    """Apply the network's activations once from each held-out pattern's current posture."""
    model = models[digit]
    tips = Tips(models, skeleton, digit)
    k = len(tendons)
    tip_err, joint_err = [], []
    for x in ps.X[ps.heldout]:
        goal = model.pose(_full_lengths(model, tendons, x[:k]))
        start = model.pose(_full_lengths(model, tendons, x[k:]))
        end = apply_activations(model, start, tendons, pattern_outputs(net, model, tendons,
                                                                        x[None])[0])
        tip_err.append(float(np.linalg.norm(tips(end) - tips(goal))))
        joint_err.append(float(np.max(np.abs(end - goal))))
    return np.array(tip_err), np.array(joint_err)


def random_starts(ahnn, models, skeleton, digit, kind, n, seed):
    """From ``n`` random postures, drive the digit to each command of its kind."""
    model = models[digit]
    rng = np.random.default_rng(seed)
    tips = Tips(models, skeleton, digit)
    if kind == "flex":
        goals = ("OPEN", "CLOSE", "HOOK", "OPPOSE", "TUCK") if digit == "thumb" else (
            "CLOSE", "OPEN", "FF-DIP-STR", "HOOK", "V-SHAPE", "POINT-DOWN")
    else:
        goals = ("ABDUCT", "ADDUCT")
    steps, successes, tries = [], 0, 0
    for _ in range(n):
        start = model.clamp(rng.uniform(model.lo, model.hi))
        for name in goals:
            # The command sets only its own DOFs; the solver reaches them when the command's
            # tendons are set exactly: the goal.
            goal, mixed = kind_goal(ahnn, model, kind, start, posture_angles(model, name))
            path, _ = drive(ahnn, model, start, goal, goal_lengths=mixed, kinds=(kind,))
            tries += 1
            error = np.linalg.norm(tips(path[-1]) - tips(goal))
            if error <= FINGERTIP_MM:
                successes += 1
                steps.append(len(path))
    return {"n": tries, "success_rate": successes / tries,
            "mean_steps": float(np.mean(steps)) if steps else None}


def leave_one_case_out(models, digit, kind, ps, *, seed=0, cases=None, max_seconds=None):
    """Each thesis case left out of training in turn: within +-1 % on its patterns.

    For every case (``cases``, default all of ``ps``'s that come from the case tables, numbers
    below ``patterns.FIRST_EXTRA_CASE``) a fresh network of the shipped size is trained by
    Levenberg-Marquardt to the shipped target on the training patterns of the other cases
    (and the coverage patterns), then measured on all patterns of the case left out, which it
    never saw. Returns {"n", "within_1", "within_3", "per_case": {case: [n, within_1]}}.
    """
    from .patterns import FIRST_EXTRA_CASE

    net_name = net_for(digit, kind)
    k = len(NETS[net_name].tendons)
    numbers = [int(c) for c in np.unique(ps.case) if c < FIRST_EXTRA_CASE] if cases is None \
        else list(cases)
    total = {"n": 0, "within_1": 0, "within_3": 0, "per_case": {}}
    for number in numbers:
        out = ps.case == number
        keep = ps.train & ~out
        net = Network(2 * k, HIDDEN[net_name], k, seed=seed)
        train(net, ps.X[keep], ps.D[keep], mode="lm", emax=ADAM_EMAX[net_name],
              max_cycles=LM_MAX_CYCLES, max_seconds=max_seconds, seed=seed)
        c = _band_counts(net, ps.X[out], ps.D[out])
        total["n"] += c["n"]
        total["within_1"] += c["within_1"]
        total["within_3"] += c["within_3"]
        total["per_case"][number] = [c["n"], c["within_1"]]
    return total


def evaluate(models, skeleton, weights_dir=None, patterns_dir=PATTERNS_DIR,
             random_n=40, seed=1, one_network=False, *, hand=None, database=None,
             pairs_n=None, loco=False, loco_seconds=None, log=None, form=None):
    """All figures of the evaluation, keyed by network (see docs/networks.md).

    ``one_network``: every finger uses the index finger's networks (the thesis's reuse); the
    per-digit entries then give that network's accuracy on each finger's own patterns.
    ``pairs_n`` random start/goal pairs per digit (default ``6 * random_n``, as many drives
    as the random starts make); with ``hand`` and ``database`` the letter transitions of
    every ordered pair of A-Z, 0-9 (``generalisation.letter_transitions``, both networks of a
    digit together: under "transitions" per digit, and in each network's ``per_digit``), and
    under "transitions_heldout_texts" those of the held-out texts that no training text has
    (``coverage.heldout_transitions``);
    ``loco``: leave-one-case-out accuracy (trains a thesis-form network per case: minutes).
    Under "random_pairs_digit", per digit, random pairs driven by both networks toward the
    whole goal. ``form``: the networks' form ("gain" or "thesis", ``AHNN.load``); reported
    under "form".
    """
    ahnn = AHNN.load(weights_dir, one_network=one_network, form=form)
    pairs_n = 6 * random_n if pairs_n is None else pairs_n
    transitions = None
    if hand is not None and database is not None:
        from .coverage import heldout_transitions
        from .generalisation import resolved_poses

        poses = resolved_poses(database, hand)
        transitions = letter_transitions(ahnn, hand, poses, skeleton=skeleton)
        # The held-out texts' letter pairs that no training text has (data/coverage.toml).
        heldout_texts = letter_transitions(
            ahnn, hand, poses, [p for p in heldout_transitions() if set(p) <= set(poses)],
            skeleton=skeleton)
    report = {"form": ahnn.form}
    for net_name in NETS:
        digits = ("thumb",) if net_name.startswith("thumb") else tuple(
            d for d in models if d != "thumb")
        kind = "flex" if "ffenn" in net_name else "abd"
        entry = {"train": {}, "thesis_test": {}, "heldout": {}}
        tips, joints = [], []
        per_digit = {}
        rs = {"n": 0, "successes": 0, "steps": []}
        rp = {"n": 0, "successes": 0, "steps": []}
        lo = {"n": 0, "within_1": 0, "within_3": 0}
        for digit in digits:
            ps = load_patterns(patterns_path(digit, kind, patterns_dir), net_name, digit)
            nets = ahnn.nets[digit]
            net, tendons = (nets.flex, nets.flex_tendons) if kind == "flex" else (
                nets.abd, nets.abd_tendons)
            model = models[digit]
            counts = {"train": _band_counts(net, ps.X[ps.train], ps.D[ps.train], model,
                                            tendons),
                      "thesis_test": _band_counts(net, ps.X, ps.D, model, tendons),
                      "heldout": _band_counts(net, ps.X[ps.heldout], ps.D[ps.heldout], model,
                                              tendons)}
            for key, value in counts.items():
                entry[key] = _add(entry[key], value)
            t, j = closed_loop(models, skeleton, digit, net, tendons, ps)
            tips.append(t)
            joints.append(j)
            r = random_starts(ahnn, models, skeleton, digit, kind, random_n, seed)
            rs["n"] += r["n"]
            rs["successes"] += round(r["success_rate"] * r["n"])
            if r["mean_steps"] is not None:
                rs["steps"] += [r["mean_steps"]] * round(r["success_rate"] * r["n"])
            p = random_pairs(ahnn, models, skeleton, digit, kind, pairs_n,
                             RANDOM_PAIR_SEED + seed)
            rp["n"] += p["n"]
            rp["successes"] += p["successes"]
            if p["mean_steps"] is not None:
                rp["steps"] += [p["mean_steps"]] * p["successes"]
            per_digit[digit] = {**counts, "fingertip_mm_max": round(float(t.max()), 4),
                                "random_start_success": round(r["success_rate"], 4),
                                "random_start_mean_steps": (round(r["mean_steps"], 3)
                                                            if r["mean_steps"] else None),
                                "random_pairs": p}
            if transitions is not None:
                per_digit[digit]["transitions"] = transitions[digit]
            if loco:
                one = leave_one_case_out(models, digit, kind, ps, max_seconds=loco_seconds)
                per_digit[digit]["leave_one_case_out"] = one
                for key in lo:
                    lo[key] += one[key]
                if log is not None:
                    log(f"{digit} {kind}: leave-one-case-out {one['within_1']}/{one['n']}")
        tips, joints = np.concatenate(tips), np.concatenate(joints)
        entry["closed_loop"] = {
            "n": len(tips), "fingertip_mm_p50": round(float(np.percentile(tips, 50)), 4),
            "fingertip_mm_p99": round(float(np.percentile(tips, 99)), 4),
            "fingertip_mm_max": round(float(tips.max()), 4),
            "joint_deg_max": round(float(joints.max()), 4),
            "within_1mm": round(float(np.mean(tips <= FINGERTIP_MM)), 4)}
        entry["random_start"] = {
            "n": rs["n"], "success_rate": round(rs["successes"] / rs["n"], 4),
            "mean_steps": round(float(np.mean(rs["steps"])), 3) if rs["steps"] else None}
        entry["random_pairs"] = {
            "n": rp["n"], "success_rate": round(rp["successes"] / rp["n"], 4) if rp["n"]
            else None,
            "mean_steps": round(float(np.mean(rp["steps"])), 3) if rp["steps"] else None}
        if loco:
            entry["leave_one_case_out"] = lo
        entry["per_digit"] = per_digit
        report[net_name] = entry
    # Both networks of a digit together toward whole random goals, as signing drives a digit
    # (the thumb's EPL, a flexion-network tendon, also moves the abduction: one network alone
    # cannot hold the other's DOFs).
    report["random_pairs_digit"] = {
        digit: random_pairs(ahnn, models, skeleton, digit, None, pairs_n,
                            RANDOM_PAIR_SEED + seed) for digit in DIGITS}
    if transitions is not None:
        report["transitions"] = transitions
        report["transitions_heldout_texts"] = heldout_texts
    return report


def train_all(models, *, mode="adam", seed=0, max_seconds=None, max_cycles=None,
              weights_dir=WEIGHTS_DIR, patterns_dir=PATTERNS_DIR, log=print):
    """Train all ten networks; returns their metadata records."""
    start = time.perf_counter()
    metas = [train_digit_net(models, digit, kind, mode=mode, seed=seed,
                             max_seconds=max_seconds, max_cycles=max_cycles,
                             weights_dir=weights_dir,
                             patterns_dir=patterns_dir, log=log)
             for digit in models for kind in KINDS]
    log(f"trained {len(metas)} networks in {time.perf_counter() - start:.0f} s")
    return metas
