"""Plots the Kelvin-Helmholtz mode amplitude M(t) of `sph run kh-2d` runs
(their mode.csv) against McNally et al.'s (2012) converged reference, log M
against t (matplotlib).

    python docs/figures/kh_mode.py "label=out/kh-new/mode.csv" "label=out/kh-old/mode.csv" docs/figures/kh-2d-mode.png
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

# McNally et al. (2012), Fig. 4: the Pencil Code at 4096^2 (as in
# src/gas/problems/kelvin_helmholtz.rs, REFERENCE).
REFERENCE = [(0.5, 0.01050), (1.0, 0.04749), (1.2, 0.07978), (1.5, 0.14795)]


def read_mode(path: Path):
    rows = [line.split(",") for line in path.read_text().splitlines()[1:] if line.strip()]
    return [float(r[0]) for r in rows], [float(r[1]) for r in rows]


def main() -> None:
    runs, out = sys.argv[1:-1], Path(sys.argv[-1])
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for run in runs:
        label, path = run.split("=", 1)
        t, m = read_mode(Path(path))
        ax.plot(t, m, label=label)
    ax.plot(*zip(*REFERENCE), "ko", label="McNally et al. (2012), converged")
    ax.set_yscale("log")
    ax.set_xlabel("t")
    ax.set_ylabel("mode amplitude M")
    ax.set_title("kh-2d: the seeded mode against the converged reference")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    main()
