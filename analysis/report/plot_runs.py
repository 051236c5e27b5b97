#!/usr/bin/python3
"""Plot single-run results written by `ppsim run --out FILE.h5` (layout in docs/output.md).

Usage: plot_runs.py OUT.png RUN1.h5 [RUN2.h5 ...]
Left: the path of every body's centre of mass in the vertical plane of the release heading (X, Y),
one colour per body or line (shifted per file), one line style per file (the paper's Fig. 9 style). Right: each line's tension over time.
"""
import os
import sys

import h5py
import matplotlib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ppsim_report import layout as L  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(argv):
    if len(argv) < 3:
        print(__doc__, file=sys.stderr)
        return 2
    out, files = argv[1], argv[2:]
    fig, (ax_xy, ax_f) = plt.subplots(1, 2, figsize=(12, 5))
    styles = ["-", "--", ":", "-."]
    for k, path in enumerate(files):
        style = styles[k % len(styles)]
        label = os.path.splitext(os.path.basename(path))[0]
        with h5py.File(path, "r") as f:
            run = f[f"{L.TRAJECTORIES}/0"]
            t = run[L.TRAJECTORY_TIME][:]
            for j, (name, body) in enumerate(run[L.BODIES].items()):
                p = body[L.BODY_POSITION][:]
                ax_xy.plot(p[:, 0], p[:, 1], f"C{(j + k) % 10}", ls=style, lw=1.2, label=f"{label}: {name}")
            for j, (name, line) in enumerate(run.get(L.LINES, {}).items()):
                ax_f.plot(t, line[L.LINE_TENSION][:] / 1e3, f"C{(j + k) % 10}", ls=style, lw=1.0, label=f"{label}: {name}")
    ax_xy.set_xlabel("X [m]")
    ax_xy.set_ylabel("Y (up) [m]")
    ax_xy.set_title("Centre-of-mass paths")
    ax_xy.set_aspect("equal", adjustable="datalim")
    ax_xy.grid(True, alpha=0.3)
    ax_xy.legend(fontsize=7)
    ax_f.set_xlabel("t [s]")
    ax_f.set_ylabel("tension [kN]")
    ax_f.set_title("Line tension")
    ax_f.grid(True, alpha=0.3)
    ax_f.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"  wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
