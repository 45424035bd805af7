"""Histograms of the networks' output errors, as the thesis's Figures 5-2 (FFENN) and 5-4
(FAANN): a) training patterns, b) the thesis-style test set (all patterns), c) held-out.

Writes docs/images/<network>_errors.png from the shipped weights and patterns.
Run with the dev venv (needs matplotlib): ``.venv/bin/python tools/plot_networks.py``.
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from tendon_hand.core.ahnn import AHNN  # noqa: E402
from tendon_hand.core.patterns import NETS, net_digits  # noqa: E402
from tendon_hand.core.training import load_patterns, patterns_path  # noqa: E402

TITLES = {"ffenn": "FFENN (fingers II-V)", "faann": "FAANN (fingers II-V)",
          "thumb_ffenn": "Thumb flexion/extension", "thumb_faann": "Thumb abduction/adduction"}


def errors(ahnn, net_name):
    kind = "flex" if "ffenn" in net_name else "abd"
    out = {"train": [], "thesis test": [], "held-out": []}
    for digit in net_digits(net_name):
        ps = load_patterns(patterns_path(digit, kind), net_name, digit)
        net = getattr(ahnn.nets[digit], kind)
        e = (ps.D - net.forward(ps.X)) * 100.0  # percent of the normalised range
        worst = e[np.arange(len(e)), np.abs(e).argmax(axis=1)]  # each pattern's largest
        out["train"].append(worst[ps.train])
        out["thesis test"].append(worst)
        out["held-out"].append(worst[ps.heldout])
    return {k: np.concatenate(v) for k, v in out.items()}


def main():
    ahnn = AHNN.load(form="thesis")
    for net_name in NETS:
        data = errors(ahnn, net_name)
        fig, axes = plt.subplots(1, 3, figsize=(12, 3.4), sharey=False)
        for ax, (label, e) in zip(axes, data.items(), strict=True):
            bins = np.arange(-5.0, 5.01, 0.25)
            ax.hist(np.clip(e, -5, 5), bins=bins, color="#b5654a", edgecolor="white")
            for band in (1, 3):
                ax.axvline(band, color="0.4", lw=0.8, ls="--")
                ax.axvline(-band, color="0.4", lw=0.8, ls="--")
            within = np.mean(np.abs(e) <= 1.0)
            ax.set_title(f"{label}: n={len(e)}, {within:.1%} within ±1 %", fontsize=9)
            ax.set_xlabel("largest output error of a pattern (% of range)")
        axes[0].set_ylabel("patterns")
        fig.suptitle(TITLES[net_name])
        fig.tight_layout()
        path = ROOT / "docs" / "images" / f"{net_name}_errors.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        print(path)


if __name__ == "__main__":
    main()
