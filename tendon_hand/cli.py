"""Command line: ``python -m tendon_hand COMMAND ...`` (see ``--help``).

Commands that need Blender (sign, pose: tendon_hand/cli_blender.py) import bpy only when run;
the others are pure core. Every error a user can cause, a bad argument included, ends with a
one-line message on stderr and exit status 2.
"""

import argparse
import json
import sys

from .core import framing, look
from .core.anatomy import DIGITS, FINGERS
from .core.errors import InputError, TendonHandError


def _spec(args):
    from .core.spec import default_spec, load_spec

    return load_spec(args.spec) if args.spec else default_spec()


def _cmd_cases(args):
    from .core.cases import case_report
    from .core.tendons import hand_models

    models = hand_models(_spec(args))
    fingers = [args.digit] if args.digit in FINGERS else list(FINGERS)
    rows = []
    for finger in fingers:
        rows += [r for r in case_report(models, finger) if r["digit"] == finger]
    if args.digit in (None, "thumb"):
        rows += [r for r in case_report(models, "index") if r["digit"] == "thumb"]
    if args.json:
        print(json.dumps(rows, indent=1))
    else:
        for r in rows:
            mark = "reached" if r["reached"] else "NOT REACHED"
            print(f"{r['digit']:6s} case {r['case']:2d}  {r['start']:>10s} -> {r['end']:<10s} "
                  f"{'+'.join(r['order']):10s} {mark} (max error {r['max_error_deg']:.4f} deg)")
        missed = sum(not r["reached"] for r in rows)
        print(f"{len(rows) - missed} of {len(rows)} cases reached")
    return 0 if all(r["reached"] for r in rows) else 1


def _cmd_postures(args):
    from .core.postures import tendon_length_database
    from .core.tendons import hand_models

    db = tendon_length_database(hand_models(_spec(args)))
    if args.digit:
        db = {args.digit: db[args.digit]}
    if args.json:
        print(json.dumps(db, indent=1))
    else:
        for digit, postures in db.items():
            for name, row in postures.items():
                lengths = " ".join(f"{t}={v:.3f}" for t, v in row["lengths"].items())
                angles = " ".join(f"{k}={v:.1f}" for k, v in row["angles"].items())
                print(f"{digit:6s} {name:11s} {lengths}\n{'':18s}{angles}")
    return 0


def _cmd_spec(args):
    from .core.spec import to_toml

    text = to_toml(_spec(args))
    if args.out:
        from pathlib import Path

        Path(args.out).write_text(text, encoding="utf-8")
    else:
        print(text)
    return 0


def _cmd_train(args):
    if args.thesis:
        return _train_thesis(args)
    if args.seeds != [0, 1, 2] or args.lengths != "ours":
        raise InputError("--seeds and --lengths go with --thesis")
    if args.form == "gain":
        return _train_gain(args)
    if args.restarts is not None:
        raise InputError("--restarts goes with --form gain")
    from .core.ahnn import KINDS
    from .core.tendons import hand_models
    from .core.training import train_digit_net

    spec = _spec(args)
    models = hand_models(spec)
    poses = None
    if args.coverage:
        from .core.commands import load_database
        from .core.coverage import command_poses
        from .core.solver import Hand

        hand = Hand(spec)
        models, poses = hand.models, command_poses(load_database()[0], hand)
    digits = [args.digit] if args.digit else list(models)
    kinds = [args.kind] if args.kind else list(KINDS)
    for digit in digits:
        for kind in kinds:
            train_digit_net(models, digit, kind, mode=args.mode, seed=args.seed,
                            hidden=args.hidden, max_seconds=args.max_seconds,
                            coverage=args.coverage, poses=poses, **_dirs(args))
    return 0


def _train_gain(args):
    """The gain-form networks of each digit (``core.gaintraining``), both kinds together."""
    if args.kind or args.coverage or args.mode != "adam" or args.hidden or args.patterns_dir:
        raise InputError("--kind, --coverage, --mode, --hidden and --patterns-dir go with "
                         "--form thesis (the gain form trains both networks of a digit on "
                         "the coverage pairs; docs/networks.md)")
    from pathlib import Path

    from .core.ahnn import KINDS, weights_dir, weights_path
    from .core.commands import load_database
    from .core.coverage import command_poses, coverage_pairs, settings
    from .core.gaintraining import RESTARTS, train_digit
    from .core.solver import Hand
    from .core.weights import save_weights

    hand = Hand(_spec(args))
    poses, config = command_poses(load_database()[0], hand), settings()
    directory = Path(args.weights_dir) if args.weights_dir else weights_dir("gain")
    directory.mkdir(parents=True, exist_ok=True)
    restarts = RESTARTS if args.restarts is None else args.restarts
    for digit in [args.digit] if args.digit else list(hand.models):
        model = hand.models[digit]
        best, tried = None, []
        # Each restart draws its own pairs, held-out share and initial weights; the one
        # whose networks reach the most of its held-out pairs is kept.
        for seed in range(args.seed, args.seed + restarts):
            pairs = coverage_pairs(model, poses, seed=seed, config=config)
            nets, metas = train_digit(model, pairs, heldout_share=config["heldout_share"],
                                      seed=[config["seed"], seed], max_seconds=args.max_seconds,
                                      log=lambda line: print(line, file=sys.stderr))
            reached = metas["flex"]["heldout_pairs_reached"]
            tried.append({"seed": seed, "heldout_pairs_reached": reached})
            if best is None or reached > best[0]:
                best = (reached, nets, metas)
        for kind in KINDS:
            save_weights(weights_path(digit, kind, directory), best[1][kind],
                         {**best[2][kind], "restarts": tried})
    return 0


_THESIS_NETS = {"flex": ("ffenn",), "abd": ("faann",), None: ("ffenn", "faann")}


def _thesis_conflicts(args, options):
    """Options of the shipped training that --thesis sets itself: a one-line error."""
    given = [flag for flag, value in options if value]
    if given:
        raise InputError(f"--thesis sets its own {', '.join(given)} (docs/networks.md)")


def _runs_dir(args):
    """--runs-dir, or the checkout's bench/thesis_runs, or ./thesis_runs."""
    if args.runs_dir:
        return args.runs_dir
    from pathlib import Path

    bench = Path(__file__).resolve().parent.parent / "bench"
    return str(bench / "thesis_runs") if bench.is_dir() else "thesis_runs"


def _train_thesis(args):
    from .core.tendons import hand_models
    from .core.thesis import train_thesis

    _thesis_conflicts(args, (("--mode", args.mode != "adam"), ("--hidden", args.hidden),
                             ("--digit", args.digit), ("--seed", args.seed != 0),
                             ("--weights-dir", args.weights_dir),
                             ("--patterns-dir", args.patterns_dir),
                             ("--coverage", args.coverage), ("--form", args.form),
                             ("--restarts", args.restarts)))
    train_thesis(hand_models(_spec(args)), seeds=args.seeds, lengths=args.lengths,
                 max_seconds=args.max_seconds or 120.0, nets=_THESIS_NETS[args.kind],
                 directory=_runs_dir(args))
    return 0


def _evaluate_thesis(args):
    from .core.tendons import hand_models
    from .core.thesis import evaluate_thesis, stop_text

    _thesis_conflicts(args, (("--weights-dir", args.weights_dir),
                             ("--patterns-dir", args.patterns_dir),
                             ("--one-network", args.one_network), ("--form", args.form)))
    report = evaluate_thesis(hand_models(_spec(args)), _runs_dir(args))
    if args.json:
        print(json.dumps(report, indent=1))
        return 0
    for net in ("ffenn", "faann"):
        if net not in report:
            continue
        entry = report[net]
        ours, thesis = entry["ours"], entry["thesis"]
        print(f"{net}: {entry['setup']}; seeds {ours['seeds']}")
        for run in entry["runs"]:
            print(f"  seed {run['seed']}: {stop_text(run, entry['emax'])}")
        for split in ("train", "test", "heldout"):
            o = ours[split]
            cells = "  ".join(f"+-{b}%: {o[f'within_{b}']['mean']:7.1f} "
                              f"[{o[f'within_{b}']['min']}-{o[f'within_{b}']['max']}]"
                              for b in (1, 3, 5))
            t = thesis.get(split)
            mark = (f"  thesis: {'/'.join(str(v) for v in t['within'])} of {t['n']}"
                    if t else "")
            print(f"  {split:8s} n={o['n']:5d}  {cells}{mark}")
        reuse = entry["one_network_all_fingers"]
        print("  one network on every finger (test within +-1 %): " + ", ".join(
            f"{f} {min(r['test_within_1'])}-{max(r['test_within_1'])}/{r['n']}"
            for f, r in reuse.items()))
    print("choices where the thesis leaves them open:")
    for choice in report["choices"]:
        print(f"  - {choice}")
    return 0


def _cmd_evaluate(args):
    if args.thesis:
        return _evaluate_thesis(args)
    from .core.skeleton import build_skeleton
    from .core.tendons import hand_models
    from .core.training import evaluate

    spec = _spec(args)
    hand = database = None
    if not args.no_transitions:
        from .core.commands import load_database
        from .core.solver import Hand

        hand, (database, _) = Hand(spec), load_database()
    report = evaluate(hand_models(spec), build_skeleton(spec), random_n=args.random_starts,
                      one_network=args.one_network, hand=hand, database=database,
                      loco=args.loco, log=lambda line: print(line, file=sys.stderr),
                      form=args.form, **_dirs(args))
    if args.json:
        print(json.dumps(report, indent=1))
    else:
        print(f"networks: {report['form']} form")
        for net, entry in report.items():
            if net in ("form", "transitions", "transitions_heldout_texts",
                       "random_pairs_digit"):
                continue
            print(net)
            for split in ("train", "thesis_test", "heldout"):
                c = entry[split]
                print(f"  {split:12s} n={c['n']:5d}  within 1%: {c['within_1'] / c['n']:7.2%}"
                      f"  3%: {c['within_3'] / c['n']:7.2%}  5%: {c['within_5'] / c['n']:7.2%}")
            cl, rs, rp = entry["closed_loop"], entry["random_start"], entry["random_pairs"]
            print(f"  closed loop  n={cl['n']}  fingertip p50 {cl['fingertip_mm_p50']:.3f} mm"
                  f"  p99 {cl['fingertip_mm_p99']:.3f}  max {cl['fingertip_mm_max']:.3f}"
                  f"  joint max {cl['joint_deg_max']:.2f} deg")
            print(f"  random start n={rs['n']}  success {rs['success_rate']:.1%}"
                  f"  mean steps {rs['mean_steps']}")
            print(f"  random pairs n={rp['n']}  success {rp['success_rate']:.1%}"
                  f"  mean steps {rp['mean_steps']}")
            if "leave_one_case_out" in entry:
                lo = entry["leave_one_case_out"]
                print(f"  leave one case out n={lo['n']}  within 1%: "
                      f"{lo['within_1'] / lo['n']:.2%}  3%: {lo['within_3'] / lo['n']:.2%}")
        for digit, p in report["random_pairs_digit"].items():
            print(f"{digit:6s} random pairs, both networks: n={p['n']}  success "
                  f"{p['success_rate']:.1%}  mean steps {p['mean_steps']}")
        for digit, t in report.get("transitions", {}).items():
            print(f"{digit:6s} letter transitions: {t['reached']}/{t['moved']} reached "
                  f"({t['share_pairs']:.1%} of {t['pairs']} pairs), fingertip p50 "
                  f"{t['fingertip_mm_p50']} p99 {t['fingertip_mm_p99']} mm")
        for digit, t in report.get("transitions_heldout_texts", {}).items():
            print(f"{digit:6s} held-out texts' transitions: {t['reached']}/{t['moved']} "
                  f"reached, fingertip p99 {t['fingertip_mm_p99']} mm")
    return 0


def _dirs(args):
    out = {}
    if args.weights_dir:
        out["weights_dir"] = args.weights_dir
    if args.patterns_dir:
        out["patterns_dir"] = args.patterns_dir
    return out


def _positive(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text}")
    return value


def _count(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {text}")
    return value


def _cmd_blender(args):
    from . import cli_blender  # imports bpy when it runs, not before

    return cli_blender.run(args)


def _cmd_batch(args):
    import os

    if args.spec:
        raise InputError("--spec: a batch job names its hand in the JOBS file (the "
                         "'measurements' field, docs/datasets.md)")

    from .batch import BLAS_THREAD_VARIABLES  # imports no numpy

    for name in BLAS_THREAD_VARIABLES:
        os.environ.setdefault(name, "1")  # before numpy loads (tendon_hand/batch/runner.py)
    from .batch.runner import run_batch  # bpy only in the workers, only if a job needs it

    return run_batch(args.jobs, args.out, shard=args.shard, workers=args.workers,
                     engine=args.engine, address=args.address, progress=not args.quiet)


def _number(text):
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None


def _add_scene_options(p, what):
    """The options ``sign`` and ``pose`` share: outputs, hand, render size."""
    p.add_argument("--out", help="write the scene to this .blend file")
    p.add_argument("--landmarks", help="write the 21 hand landmarks of every frame (MediaPipe "
                   "order, metres) to this .json file")
    p.add_argument("--render", help=f"render {what}: a .mp4 video (H.264), "
                   f"{'a .png still of the pose, ' if what == 'the pose' else ''}or a folder "
                   "of PNG frames")
    p.add_argument("--resolution", default="480", help="render size, N or WxH (default 480)")
    p.add_argument("--frames", help="render only frames FIRST-LAST (e.g. 1-3)")
    p.add_argument("--fps", type=_number, default=24.0, help="frames per second (default 24)")
    p.add_argument("--left", action="store_true", help="a left hand (default: right)")
    p.add_argument("--framing", type=_number, default=framing.SHARE, metavar="SHARE",
                   help="share of the picture the hand takes, "
                   f"{framing.SHARE_RANGE[0]:g}-{framing.SHARE_RANGE[1]:g}; the camera "
                   f"stands back to make it so (default {framing.SHARE:g}, docs/tracker.md)")
    p.add_argument("--background", default=look.BACKGROUND,
                   help=f"backdrop colour: {', '.join(look.BACKGROUNDS)} or an sRGB #rrggbb "
                   f"(default {look.BACKGROUND})")
    p.add_argument("--skin", choices=tuple(look.SKIN_TONES), default=look.SKIN_TONE,
                   help=f"skin tone (default {look.SKIN_TONE})")
    p.add_argument("--engine", choices=tuple(look.ENGINES), default=look.ENGINE,
                   help=f"render engine (default {look.ENGINE}; cycles: area lights, "
                   "slower)")
    p.add_argument("--bake-bones", action="store_true", help="also key the bone rotations "
                   "(the .blend then plays without the extension)")
    p.add_argument("--commands", action="append", metavar="FILE",
                   help="a hand commands file read after the shipped one and your own (the "
                   "one Save Pose as Hand Command writes in Blender); may be repeated")
    p.set_defaults(func=_cmd_blender)


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error message (exit status 2)."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def build_parser():
    from .core.ahnn import FORMS

    parser = _Parser(prog="python -m tendon_hand",
                     description="Tendon Hand: a hand moved by its tendons.")
    parser.add_argument("--spec", help="hand measurements file (TOML or the thesis table); "
                        "default: the shipped hand")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("cases", help="run the movement cases of Tables 5-1 and 5-2")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument("--digit", choices=DIGITS, help="only this digit")
    p.set_defaults(func=_cmd_cases)

    p = sub.add_parser("postures", help="print the Finger Tendon-Length Database")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument("--digit", choices=DIGITS, help="only this digit")
    p.set_defaults(func=_cmd_postures)

    for name, helptext in (("train", "train the AHNN's networks and write their weights"),
                           ("evaluate", "evaluate the shipped (or given) networks")):
        p = sub.add_parser(name, help=helptext)
        p.add_argument("--weights-dir", help="weights folder (default: the shipped one)")
        p.add_argument("--patterns-dir", help="patterns folder (default: the shipped one)")
        p.add_argument("--thesis", action="store_true",
                       help="the thesis's experiment like for like: its first FFENN set, "
                            "10-9-5 and 4-5-2 without bias, its initial weights and "
                            "back-propagation (docs/networks.md)")
        p.add_argument("--form", choices=FORMS, default=None,
                       help="the networks' form: gain (the shipped default: activations in "
                            "proportion to the length change left) or thesis (its design, "
                            "lengths straight to activations); docs/networks.md")
        p.add_argument("--runs-dir", default=None,
                       help="with --thesis: folder of the runs' weight files (default: "
                            "bench/thesis_runs in a source checkout, the measured runs of "
                            "docs/networks.md; else ./thesis_runs)")
        if name == "train":
            p.add_argument("--mode", choices=("thesis", "adam", "lm"), default="adam",
                           help="training algorithm (default: adam; docs/networks.md)")
            p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
            p.add_argument("--hidden", type=_count, default=None,
                           help="hidden units of the networks trained (default: 20 flexion, "
                                "5 abduction; the thesis's flexion networks had 9, which do "
                                "not fit all 25 cases: docs/networks.md)")
            p.add_argument("--max-seconds", type=_positive, default=None,
                           help="time limit per network (default: until its target E, "
                                "docs/networks.md; with --thesis 120 s; with --form gain "
                                "per training: the first and each DAgger round)")
            p.add_argument("--restarts", type=_count, default=None,
                           help="with --form gain: trainings per digit, seeds --seed and up; "
                                "the one reaching the most held-out pairs is kept (default 2)")
            p.add_argument("--digit", choices=DIGITS, help="only this digit")
            p.add_argument("--kind", choices=("flex", "abd"), help="only this network kind")
            p.add_argument("--coverage", choices=("add", "only"), default=None,
                           help="train on the coverage patterns too (add) or alone (only); "
                                "docs/networks.md, Coverage patterns")
            p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2],
                           help="with --thesis: seeds to train (default 0 1 2)")
            p.add_argument("--lengths", choices=("ours", "thesis"), default="ours",
                           help="with --thesis: the FFENN's length model, ours or the "
                                "thesis's x-projections (Appendix A)")
            p.set_defaults(func=_cmd_train)
        else:
            p.add_argument("--json", action="store_true", help="print JSON")
            p.add_argument("--random-starts", type=_count, default=40,
                           help="random starting postures per digit (default 40)")
            p.add_argument("--loco", action="store_true",
                           help="also leave-one-case-out accuracy (trains a network per "
                                "case by Levenberg-Marquardt: minutes)")
            p.add_argument("--no-transitions", action="store_true",
                           help="skip the letter-to-letter transitions (1296 pairs)")
            p.add_argument("--one-network", action="store_true",
                           help="every finger uses the index finger's networks, as the "
                                "thesis reused one network (per-digit figures in --json)")
            p.set_defaults(func=_cmd_evaluate)

    p = sub.add_parser("sign", help="fingerspell a text in ASL into a .blend, landmarks and "
                       "renders (needs bpy)")
    p.add_argument("text", help="text to fingerspell (letters, digits, spaces, punctuation)")
    p.add_argument("--rate", type=_number, help="letters per second (default: the database's)")
    p.add_argument("--hold", type=_number, help="share of each letter's time held (default: "
                   "the database's)")
    _add_scene_options(p, "the animation")

    p = sub.add_parser("pose", help="move the hand into a hand command (FIST, A ...) into a "
                       ".blend, landmarks and renders (needs bpy)")
    p.add_argument("name", help="hand command name, e.g. FIST, POINT, A")
    p.add_argument("--transition", type=_count, default=12,
                   help="frames of the move from the open hand (default 12)")
    _add_scene_options(p, "the pose")

    p = sub.add_parser("batch", help="run a JOBS file (JSON Lines or CSV) of sign/pose jobs "
                       "into a dataset folder, resumable (docs/datasets.md)")
    p.add_argument("jobs", help="the JOBS file: .jsonl (one JSON object a line) or .csv")
    p.add_argument("--out", required=True, help="dataset folder: one folder per job and the "
                   "manifest")
    p.add_argument("--shard", default="0/1", help="run only shard I of N (0 <= I < N), "
                   "e.g. a Kubernetes Indexed Job's or a SLURM array's index (default 0/1)")
    p.add_argument("--workers", type=_count, default=1, help="worker processes (local) or "
                   "Ray actors (default 1)")
    p.add_argument("--engine", choices=("local", "ray"), default="local",
                   help="local processes, or a Ray cluster (pip install 'tendon-hand[ray]')")
    p.add_argument("--address", help="the Ray cluster to join (default: a local one)")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.set_defaults(func=_cmd_batch)

    p = sub.add_parser("spec", help="print (or write) the hand measurements as TOML")
    p.add_argument("--out", help="write to this file instead of printing")
    p.set_defaults(func=_cmd_spec)
    return parser


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except TendonHandError as exc:
        print(f"{parser.prog}: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"{parser.prog}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{parser.prog}: interrupted", file=sys.stderr)
        return 130
