"""Coverage patterns: what the networks must do beyond the cases' paths (docs/networks.md).

The case patterns (:mod:`.patterns`) teach the thesis's movements between six postures. A
user's commands start anywhere and end anywhere in a digit's joint space, so the networks also
learn, per digit, from start/goal pairs of three kinds (settings in ``data/coverage.toml``):

* random: start and goal drawn uniformly over the joint limits;
* handshapes: every command of the database as the goal, from random starts;
* transitions: from each letter's handshape to the next one's, in the training texts.

A pattern's desired output is :func:`teach`'s: the one-step activations of a network's
tendons that, applied through the solver (``ahnn.apply_activations``: flexors first in the
network's order, then extensors, then the flexors' retry), take the digit toward the goal.
The teacher steps as ``AHNN.step`` does (:func:`teach_step`): both networks' activations from
the same state, the flexion network's applied first. The patterns of a pair are the states of
the teacher's own loop from its start (at most ``steps`` of them; with the shipped settings
every pair reaches its goal within two, a test checks it), so the networks learn the states
their own feedback steps lead to. One step cannot always land: the thumb's EPL, a flexion
tendon, also lowers the metacarpal's abduction, which the abduction network (reading only the
APL and AP) cannot foresee.

The teacher's step, per network (eps: a hair):

* finger flexion: the DOR or the EDC set the MCP. The FDP and the FDS flex the DIP and the PIP;
  the INTR extends PIP and DIP by the same fraction of their way to rest, so where one of them
  must extend, the other is first flexed so far that the INTR's fraction brings both home
  (``dip_before = dip_goal * pip_start / pip_goal`` and the like).
* thumb flexion: the EPL extends IP, MCP and the metacarpal's abduction by one fraction, the
  EPB the CMC and then the MCP; the FPL flexes the IP, the FPB the MCP, the OP the CMC. The
  EPL's fraction is the larger one IP or MCP needs; the other is flexed before so that the
  fraction lands it.
* abduction: the DI / APL and the PI / AP to the goal's side; a slack one's activation also
  pays out its antagonist on the way to the midline (``ahnn``'s slack rule).

A joint at most HOLD_DEG above its goal does not set the INTR's or the EPL's fraction where
that fraction would take the other joint home too, or swing the thumb's metacarpal
abduction: it is held (:func:`_hold`). The letter M's PIP, flexed with the DIP straight,
then survives the hair of DIP flexion a network's stray FDP pull leaves.

Where more of a pull would change nothing (its joints end at their limits or at rest: the
fist's flexors, the INTR straightening PIP and DIP fully), the teacher asks for MARGIN times
the exact pull (:func:`teach_step`). A network that errs low there still lands on the limit:
a teacher whose answers are off by 10 % then reaches 1184 of the index's 1186 letter pairs
in four steps instead of 1139 (docs/networks.md).
"""

from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np

from .ahnn import GAIN_NOISE, KINDS, REACHED_DEG, apply_activations
from .generalisation import random_postures, text_pairs
from .patterns import NETS, net_for
from .solver import _blocked, antagonist, slack
from .tomltext import read_data

COVERAGE_PATH = Path(__file__).resolve().parent.parent / "data" / "coverage.toml"
EPS = 1e-9
MARGIN = 1.3  # a pull whose excess changes nothing is asked this much larger
# A joint at most this far above its goal is held where it is when extending it would take
# its partner home too (the INTR's and the EPL's shared fraction; :func:`_hold`).
HOLD_DEG = REACHED_DEG
# Case numbers of the coverage patterns' sources (patterns.FIRST_EXTRA_CASE and up).
SOURCES = {"random": 100, "handshapes": 101, "transitions": 102}


@cache
def settings():
    """data/coverage.toml: sample counts, seeds, the training and held-out texts."""
    return read_data(COVERAGE_PATH)


# -- the teacher --------------------------------------------------------------------------------


def _lengths_change(model, tendon, before, after):
    i = model.tendon_index(tendon)
    return abs(model.length(i, before) - model.length(i, after))


def _hold(x0, xg, yg, ymax, spill=0.0):
    """The goal of joint x for a step whose extensor (the INTR, the thumb's EPL) extends x and
    joint y by one fraction of their way to rest: ``xg``, or ``x0`` (x held where it is)
    where x is at most HOLD_DEG above its goal and the fraction x needs would take y where
    flexing it beforehand cannot land it (``yg`` beyond ``ymax`` after the fraction), or
    would move ``spill`` (the thumb's metacarpal abduction, which this network does not
    restore) by more than HOLD_DEG. Without the hold, the 0.45 degrees of DIP flexion a
    stray FDP pull leaves in the letter M (PIP flexed, DIP straight) take the PIP's 87
    degrees home with them, and the next step flexes it again."""
    if xg < x0 - EPS and x0 - xg <= HOLD_DEG:
        keep = xg / x0
        if keep <= EPS or yg / keep > ymax or (1.0 - keep) * spill > HOLD_DEG:
            return x0
    return xg


def _finger_flex(model, q, goal):
    """{tendon: activation} of FDP FDS DOR EDC INTR (see the module's text)."""
    m0, p0, d0 = q[0], q[1], q[2]
    mg, pg, dg = goal[0], goal[1], goal[2]
    pmax, dmax = model.hi[1], model.hi[2]
    pg, dg = _hold(p0, pg, dg, dmax), _hold(d0, dg, pg, pmax)
    out = dict.fromkeys(("FDP", "FDS", "DOR", "EDC", "INTR"), 0.0)
    p1, d1, f = p0, d0, 0.0
    if pg >= p0 - EPS and dg >= d0 - EPS:
        p1, d1 = max(pg, p0), max(dg, d0)
    elif dg >= d0 - EPS:  # the PIP extends, the DIP flexes
        f = 1.0 - pg / p0
        d1 = min(dg / (1.0 - f), dmax) if f < 1.0 - EPS else d0
    elif pg >= p0 - EPS:  # the DIP extends, the PIP flexes
        f = 1.0 - dg / d0
        p1 = min(pg / (1.0 - f), pmax) if f < 1.0 - EPS else p0
    else:  # both extend: the one with the larger share sets the fraction
        rp, rd = pg / p0, dg / d0
        if rp <= rd:
            f = 1.0 - rp
            d1 = min(dg / rp, dmax) if rp > EPS else d0
        else:
            f = 1.0 - rd
            p1 = min(pg / rd, pmax) if rd > EPS else p0
    s = np.array(q, dtype=float)
    fdp = model.defs[model.tendon_index("FDP")]
    # The FDP is slack once PIP and MCP are flexed (the solver's rule, docs/cases.md).
    blocked = bool(fdp.blocked) and _blocked(model, fdp, fdp.blocked[0], s)
    if d1 > d0 + EPS and not blocked:
        t = s.copy()
        t[2] = d1
        out["FDP"] = _lengths_change(model, "FDP", s, t)
        s = t
    if p1 > p0 + EPS:
        t = s.copy()
        t[1] = p1
        out["FDS"] = _lengths_change(model, "FDS", s, t)
        s = t
    if abs(mg - m0) > EPS:
        t = s.copy()
        t[0] = mg
        out["DOR" if mg > m0 else "EDC"] = _lengths_change(model, "DOR" if mg > m0 else "EDC",
                                                           s, t)
        s = t
    if f > EPS:
        t = s.copy()
        t[1], t[2] = s[1] * (1.0 - f), s[2] * (1.0 - f)
        out["INTR"] = _lengths_change(model, "INTR", s, t)
    return out


def _thumb_flex(model, q, goal):
    """{tendon: activation} of FPL FPB OP EPL EPB (see the module's text)."""
    m0, i0 = q[2], q[4]
    cg, mg, ig = goal[0], goal[2], goal[4]
    mmax, imax = model.hi[2], model.hi[4]
    mg, ig = _hold(m0, mg, ig, imax, q[1]), _hold(i0, ig, mg, mmax, q[1])
    out = dict.fromkeys(("FPL", "FPB", "OP", "EPL", "EPB"), 0.0)
    f = 0.0
    if ig < i0 - EPS:
        f = max(f, 1.0 - ig / i0)
    if mg < m0 - EPS:
        f = max(f, 1.0 - mg / m0)
    keep = 1.0 - f
    i1 = min(max(ig / keep, i0), imax) if keep > EPS else i0
    m1 = min(max(mg / keep, m0), mmax) if keep > EPS else m0
    s = np.array(q, dtype=float)
    if i1 > i0 + EPS:
        t = s.copy()
        t[4] = i1
        out["FPL"] = _lengths_change(model, "FPL", s, t)
        s = t
    if m1 > m0 + EPS:  # the FPB flexes the MCP first
        t = s.copy()
        t[2] = m1
        out["FPB"] = _lengths_change(model, "FPB", s, t)
        s = t
    if cg > s[0] + EPS:
        t = s.copy()
        t[0] = cg
        out["OP"] = _lengths_change(model, "OP", s, t)
        s = t
    if f > EPS:
        t = s.copy()
        t[1], t[2], t[4] = s[1] * keep, s[2] * keep, s[4] * keep
        t = model.clamp(t)
        out["EPL"] = _lengths_change(model, "EPL", s, t)
        s = t
    if s[0] > cg + EPS:
        t = s.copy()
        t[0] = cg
        out["EPB"] = _lengths_change(model, "EPB", s, t)
    return out


def _abduction(model, q, goal, toward, away):
    """{tendon: activation} of an abduction pair: ``toward`` pulls the DOF up, ``away``
    down (finger: DI and PI, both flexors of one side each; thumb: APL and AP). A slack
    tendon's activation first pays out its antagonist back to the midline (``ahnn``)."""
    k = model.dofs.index("cmc_abd" if model.thumb else "abd")
    a0, ag = q[k], goal[k]
    out = {toward: 0.0, away: 0.0}
    if abs(ag - a0) <= EPS:
        return out
    tendon = toward if ag > a0 else away
    s = np.array(q, dtype=float)
    pull = 0.0
    other = antagonist(model, tendon)
    if other is not None and slack(model, s, tendon):
        t = s.copy()
        t[k] = ag if (ag > 0.0) == (a0 > 0.0) else 0.0  # toward the midline, at most to it
        pull = _lengths_change(model, other, s, model.clamp(t))
        s = model.clamp(t)
    t = s.copy()
    t[k] = ag
    out[tendon] = pull + _lengths_change(model, tendon, s, model.clamp(t))
    return out


def teach(model, q, goal, tendons):
    """The one-step activations (array, in the order of ``tendons``, a network's tendons)
    taking the digit of ``model`` from ``q`` toward ``goal`` (both clamped)."""
    q, goal = model.clamp(q), model.clamp(goal)
    if "DI" in tendons:
        acts = _abduction(model, q, goal, "DI", "PI")
    elif "APL" in tendons:
        acts = _abduction(model, q, goal, "APL", "AP")
    elif model.thumb:
        acts = _thumb_flex(model, q, goal)
    else:
        acts = _finger_flex(model, q, goal)
    return np.clip(np.array([acts[t] for t in tendons]), 0.0, 1.0)


def network_tendons(digit):
    """(flexion network's tendons, abduction network's tendons) of ``digit``."""
    return tuple(NETS[net_for(digit, kind)].tendons for kind in KINDS)


def _step(model, q, flex, abd, a_flex, a_abd):
    """Both networks' activations applied from ``q`` as ``AHNN.step`` does, flexion first
    (the teacher's answers are exact: none of them is noise)."""
    q = apply_activations(model, q, flex, a_flex, GAIN_NOISE)
    return apply_activations(model, q, abd, a_abd, GAIN_NOISE)


def teach_step(model, q, goal, cap=1.0):
    """The teacher's step of the whole digit, as ``AHNN.step`` takes it: both networks'
    activations from ``q`` (arrays in the networks' tendon order), then applied, flexion
    first (:func:`_step`). The activations are :func:`teach`'s, each pull raised to MARGIN
    times itself (at most ``cap``) where that leaves the step's end where it was. A gain
    network's labels take ``cap`` = MARGIN: its output is clipped to 1, so a full pull
    (the INTR straightening a fist) taught as 1.3 still lands where one taught as 1 lands
    only if the network hits 1 exactly. Returns (flexion activations, abduction
    activations, the joint angles after the step)."""
    flex, abd = network_tendons(model.digit)
    q, goal = model.clamp(q), model.clamp(goal)
    exact = [teach(model, q, goal, flex), teach(model, q, goal, abd)]
    end = _step(model, q, flex, abd, *exact)
    raised = [a.copy() for a in exact]
    for k, acts in enumerate(exact):
        for i in np.flatnonzero(acts > 0.0):
            trial = [a.copy() for a in exact]
            trial[k][i] = min(cap, acts[i] * MARGIN)
            if np.max(np.abs(_step(model, q, flex, abd, *trial) - end)) <= EPS:
                raised[k][i] = trial[k][i]
    # Each raise alone changes nothing; together they could (one's excess spilling where
    # another stops): then the exact answer.
    if np.max(np.abs(_step(model, q, flex, abd, *raised) - end)) > EPS:
        raised = exact
    return raised[0], raised[1], end


def teacher_path(model, q, goal, steps):
    """[(state, flexion activations, abduction activations)] of the teacher's own loop from
    ``q`` toward ``goal``: at most ``steps`` states, stopping once the digit is within
    ``ahnn.REACHED_DEG`` of the goal or a step leaves it where it was. Also returns the joint
    angles after the last step."""
    out = []
    q, goal = model.clamp(q), model.clamp(goal)
    for _ in range(steps):
        a_flex, a_abd, new = teach_step(model, q, goal)
        out.append((q, a_flex, a_abd))
        if max(map(abs, (new - goal).tolist())) <= REACHED_DEG or \
                max(map(abs, (new - q).tolist())) < 1e-6:
            return out, new
        q = new
    return out, new


# -- the patterns -------------------------------------------------------------------------------


@dataclass
class Pairs:
    """Start/goal pairs of one digit and the source (case number) of each."""

    starts: list
    goals: list
    sources: list


_DIGIT_KEY = {"thumb": 0, "index": 1, "middle": 2, "ring": 3, "pinky": 4}


def coverage_pairs(model, poses, seed=0, *, config=None):
    """The start/goal pairs of one digit: random, handshapes, transitions (data/coverage.toml).

    ``poses``: {command name: HandPose} of the database's commands (the handshapes' goals);
    the transitions are those of the training texts between the poses of their letters.
    """
    config = settings() if config is None else config
    digit = model.digit
    rng = np.random.default_rng([config["seed"], seed, _DIGIT_KEY[digit]])
    starts, goals, sources = [], [], []
    n = config["random_pairs"]
    starts += random_postures(model, rng, n)
    goals += random_postures(model, rng, n)
    sources += [SOURCES["random"]] * n
    for name in sorted(poses):
        k = config["handshape_starts"]
        starts += random_postures(model, rng, k)
        goals += [model.clamp(np.asarray(poses[name].q[digit], dtype=float))] * k
        sources += [SOURCES["handshapes"]] * k
    for a, b in sorted(set(text_pairs(config["texts"]["train"]))):
        if a in poses and b in poses:
            q0 = np.asarray(poses[a].q[digit], dtype=float)
            q1 = np.asarray(poses[b].q[digit], dtype=float)
            if np.max(np.abs(q0 - q1)) > 1e-6:  # the digit moves in this transition
                starts.append(model.clamp(q0))
                goals.append(model.clamp(q1))
                sources.append(SOURCES["transitions"])
    return Pairs(starts, goals, sources)


def command_poses(database, hand):
    """{command name: HandPose} of every command of ``database`` (``handshapes.resolve``)."""
    from .handshapes import resolve

    return {name: resolve(database.get(name), hand) for name in database.names}


def coverage_rows(model, pairs, steps):
    """The teacher's loop of every pair: arrays (pair index, state q, goal, flexion
    activations, abduction activations), one row per state (at most ``steps`` per pair)."""
    P, Q, G, AF, AA = [], [], [], [], []
    for p, (start, goal) in enumerate(zip(pairs.starts, pairs.goals, strict=True)):
        goal = model.clamp(goal)
        path, _ = teacher_path(model, start, goal, steps)
        for q, a_flex, a_abd in path:
            P.append(p)
            Q.append(q)
            G.append(goal)
            AF.append(a_flex)
            AA.append(a_abd)
    return np.array(P, dtype=int), np.array(Q), np.array(G), np.array(AF), np.array(AA)


def coverage_patterns(model, pairs, kind, steps, rows=None):
    """(X, D, source) of ``pairs`` for the digit's network ``kind`` ("flex" or "abd"): every
    state of the teacher's loop (at most ``steps``), input the goal's and the state's lengths
    of the network's tendons, desired output the teacher's activations there. ``rows``:
    :func:`coverage_rows`'s result, if already computed."""
    P, Q, G, AF, AA = coverage_rows(model, pairs, steps) if rows is None else rows
    index = [model.tendon_index(t) for t in network_tendons(model.digit)[KINDS.index(kind)]]
    X = np.array([np.concatenate([model.lengths(g)[index], model.lengths(q)[index]])
                  for q, g in zip(Q, G, strict=True)]).reshape(-1, 2 * len(index))
    D = (AF if kind == "flex" else AA).reshape(-1, len(index))
    return X, D, np.asarray(pairs.sources, dtype=int)[P]


def heldout_transitions(config=None):
    """The ordered letter pairs of the held-out texts that no training text has: measured
    (``evaluate``), never trained on."""
    texts = (settings() if config is None else config)["texts"]
    return sorted(set(text_pairs(texts["heldout"])) - set(text_pairs(texts["train"])))


def heldout_draw(sources, share, seed):
    """Training mask of coverage patterns: per source a seeded draw holds ``share`` out."""
    rng = np.random.default_rng(seed)
    train = np.ones(len(sources), dtype=bool)
    for s in np.unique(sources):
        rows = np.flatnonzero(sources == s)
        out = rng.choice(rows, size=round(share * len(rows)), replace=False)
        train[out] = False
    return train


__all__ = ["SOURCES", "Pairs", "command_poses", "coverage_pairs", "coverage_patterns",
           "coverage_rows", "heldout_draw", "heldout_transitions", "network_tendons", "settings",
           "teach", "teach_step", "teacher_path"]
