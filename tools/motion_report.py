"""Print how natural the signed motion is over every ordered letter/digit pair (docs/motion.md).

    python tools/motion_report.py [--fps 24] [--letters ABC...] [--json FILE] [--worst 10]
                                  [--form gain|thesis] [--weights-dir DIR]

Plans each ordered pair of the shipped letters and digits as a two-letter text (1296 pairs
for A-Z and 0-9), measures the transition between them per digit with core/motion.py
(velocity peaks, stalls, joint speeds against the human bound) and prints a table per digit,
then the transitions with the most peaks and the fastest joints. ``--json`` also writes the
summary and every record.
"""

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from tendon_hand.core import motion  # noqa: E402
from tendon_hand.core.ahnn import AHNN, FORMS  # noqa: E402
from tendon_hand.core.commands import load_database  # noqa: E402
from tendon_hand.core.solver import Hand  # noqa: E402
from tendon_hand.core.spec import default_spec  # noqa: E402


def table(summary):
    head = (f"{'digit':7s} {'moved':>6s} {'1 peak':>7s} {'max pk':>6s} {'stall':>6s} "
            f"{'>human':>7s} {'joint/human p50':>15s} {'max':>6s} {'speed p50':>10s} "
            f"{'max':>7s}")
    lines = [head, "-" * len(head)]
    for digit, s in summary.items():
        if digit == "pairs" or not s.get("moved"):
            continue
        lines.append(f"{digit:7s} {s['moved']:6d} {s['one_peak']:7.1%} {s['peaks_max']:6d} "
                     f"{s['with_stall']:6.1%} {s['over_human']:7.1%} "
                     f"{s['human_share_p50']:15.2f} {s['human_share_max']:6.2f} "
                     f"{s['peak_speed_p50_deg_s']:10.0f} {s['peak_speed_max_deg_s']:7.0f}")
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--fps", type=float, default=24.0)
    parser.add_argument("--letters", help="only pairs of these letters (default: all)")
    parser.add_argument("--json", help="write the summary and records to this file")
    parser.add_argument("--worst", type=int, default=10, help="worst transitions listed")
    parser.add_argument("--form", choices=FORMS, default=None,
                        help="the networks' form (default: the shipped default)")
    parser.add_argument("--weights-dir", default=None,
                        help="the networks' weight files (default: the shipped ones)")
    args = parser.parse_args()
    db, _ = load_database()
    hand = Hand(default_spec())
    chars = list(args.letters.upper()) if args.letters else motion.letters_and_digits(db)
    pairs = [(x, y) for x in chars for y in chars]
    start = time.perf_counter()
    shown = [-1]

    def progress(share):
        if int(share * 10) > shown[0]:
            shown[0] = int(share * 10)
            print(f"  {share:4.0%} of {len(pairs)} pairs, {time.perf_counter() - start:.0f} s",
                  file=sys.stderr, flush=True)

    records = motion.pair_motion(db, hand, pairs, fps=args.fps, progress=progress,
                                 ahnn=AHNN.load(args.weights_dir, form=args.form))
    summary = motion.summarise(records, pairs=len(pairs))
    print(f"{len(pairs)} ordered pairs at {args.fps:g} fps, human bound: a joint's range in "
          f"{motion.HUMAN_FASTEST_S * 1000:.0f} ms with a minimum-jerk profile "
          f"({time.perf_counter() - start:.0f} s)")
    print(table(summary))
    print("\nby the last phase a transition needed (network, more network steps, the lengths "
          "set):")
    print(table(motion.summarise(records, by="phase")).replace("digit  ", "phase  ", 1))
    worst = sorted(records, key=lambda r: (-r["peaks"], -r["stalls"]))[:args.worst]
    print("\nmost peaks: " + ", ".join(f"{r['from']}{r['to']} {r['digit']} {r['peaks']}"
                                       f"{' stall' if r['stalls'] else ''}" for r in worst))
    fastest = sorted(records, key=lambda r: -r["human_share"])[:args.worst]
    print("fastest joints (share of the human bound): " + ", ".join(
        f"{r['from']}{r['to']} {r['digit']} {r['human_share']:.2f}" for r in fastest))
    if args.json:
        by_phase = motion.summarise(records, by="phase")
        Path(args.json).write_text(json.dumps({"fps": args.fps, "summary": summary,
                                               "by_phase": by_phase, "records": records},
                                              indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
