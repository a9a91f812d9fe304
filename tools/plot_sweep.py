#!/usr/bin/python3
"""Figure ranking the IR sensor sets of a `quadnav sweep` (sweep.csv -> PNG).

    /usr/bin/python3 tools/plot_sweep.py OUT/sweep.csv OUT/sweep.png

Sets are sorted by median position RMSE over the runs (best at the top); bars show the median,
dots the mean, colours the observability rank of W (6-19) along the flight (15 = full). A second
panel shows the attitude RMSE, a third the mean NEES against its 95 % chi-square band.
"""

import csv
import math
import sys

from atomic_file import Interrupted, raise_on_signals, write_atomically


def number(text):
    return float(text) if text != "" else math.nan


def main(argv):
    if len(argv) != 3:
        print("usage: plot_sweep.py SWEEP.csv OUT.png", file=sys.stderr)
        return 2
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib.patches import Patch
    except ImportError:
        print("plot_sweep.py: matplotlib is not installed (Debian: python3-matplotlib)", file=sys.stderr)
        return 2
    try:
        with open(argv[1], newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        print(f"plot_sweep.py: cannot read {argv[1]}: {e}", file=sys.stderr)
        return 2
    if not rows:
        print(f"plot_sweep.py: {argv[1]} has no sets", file=sys.stderr)
        return 2

    key = lambda r: (math.inf if math.isnan(number(r["position_rmse_median_m"])) else number(r["position_rmse_median_m"]))
    rows.sort(key=key)
    names = [r["set"] for r in rows]
    states = int(rows[0]["states"])
    ranks = [int(r["rank"]) for r in rows]

    def colour(rank):
        if rank >= states:
            return "tab:green"
        if rank == states - 1:
            return "tab:orange"
        return "tab:red"

    colours = [colour(k) for k in ranks]
    y = list(range(len(rows)))
    height = max(3.0, 0.22 * len(rows) + 1.5)
    fig, axes = plt.subplots(1, 3, figsize=(13, height), sharey=True)

    pos_med = [number(r["position_rmse_median_m"]) for r in rows]
    pos_mean = [number(r["position_rmse_mean_m"]) for r in rows]
    axes[0].barh(y, pos_med, color=colours)
    axes[0].plot(pos_mean, y, "k.", markersize=4, label="mean")
    axes[0].set_xscale("log")
    axes[0].set_xlabel("position RMSE [m] (bar: median, dot: mean)")

    att_med = [math.degrees(number(r["attitude_rmse_median_rad"])) for r in rows]
    att_mean = [math.degrees(number(r["attitude_rmse_mean_rad"])) for r in rows]
    axes[1].barh(y, att_med, color=colours)
    axes[1].plot(att_mean, y, "k.", markersize=4)
    axes[1].set_xscale("log")
    axes[1].set_xlabel("attitude RMSE [deg] (rotation angle)")

    nees = [number(r["mean_nees"]) for r in rows]
    lo = [number(r["nees_lower_95"]) for r in rows]
    hi = [number(r["nees_upper_95"]) for r in rows]
    axes[2].plot(nees, y, "o", color="tab:blue", markersize=3)
    for yi, a, b in zip(y, lo, hi):
        if not (math.isnan(a) or math.isnan(b)):
            axes[2].plot([a, b], [yi, yi], color="0.6", linewidth=2)
    axes[2].set_xscale("log")
    axes[2].set_xlabel(f"mean NEES [-] ({states} states; grey: 95 % band)")

    for r, yi in zip(rows, y):
        d = int(r["diverged_runs"])
        if d:
            axes[0].annotate(f"{d} diverged", (axes[0].get_xlim()[0], yi), fontsize=6, color="tab:red", va="center")

    axes[0].set_yticks(y)
    axes[0].set_yticklabels([f"{n} ({k})" for n, k in zip(names, ranks)], fontsize=7)
    axes[0].invert_yaxis()
    for ax in axes:
        ax.grid(True, axis="x", which="both", alpha=0.3)
    legend = [Patch(color="tab:green", label=f"rank {states} (observable)"),
              Patch(color="tab:orange", label=f"rank {states - 1}"),
              Patch(color="tab:red", label=f"rank < {states - 1}")]
    axes[0].legend(handles=legend, loc="lower right", fontsize=7)
    runs = rows[0]["runs"]
    fig.suptitle(f"IR sensor sets ranked by median position RMSE ({runs} runs per set; label: set (rank of W))")
    fig.tight_layout()
    # Under a temporary name, renamed when complete: a killed run leaves no whole-looking PNG.
    write_atomically(argv[2], lambda f: fig.savefig(f, dpi=110, format="png"))
    print(f"wrote {argv[2]}")
    return 0


if __name__ == "__main__":
    raise_on_signals()
    try:
        sys.exit(main(sys.argv))
    except Interrupted as e:
        sys.exit(128 + e.signum)
