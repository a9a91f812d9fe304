#!/usr/bin/python3
"""Figure ranking the IR sensor sets of a `quadnav sweep` (sweep.csv -> PNG).

    /usr/bin/python3 tools/plot_sweep.py OUT/sweep.csv OUT/sweep.png

Sets are sorted by median position RMSE over the runs (best at the top). Each set is a row of
points: every run's value (runs.csv beside sweep.csv; a diverged run as a red x), the spread of the
runs as a line from the smallest to the largest, and the median as a large marker coloured by the
observability rank of W (6-19) along the flight (15 = full). Panels: position RMSE, attitude RMSE
(the error's rotation angle) and mean NEES against its 95 % chi-square band. Without runs.csv the
median and the mean alone are drawn. One legend for the figure, above the panels.
"""

import csv
import math
import os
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
        from matplotlib.lines import Line2D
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
    # Every run's values, by set (runs.csv of the same sweep, beside sweep.csv).
    runs_path = os.path.join(os.path.dirname(os.path.abspath(argv[1])), "runs.csv")
    per_set = {}
    if os.path.isfile(runs_path):
        with open(runs_path, newline="") as f:
            for r in csv.DictReader(f):
                per_set.setdefault(r["set"], []).append(r)
    y = list(range(len(rows)))
    height = max(4.0, 0.24 * len(rows) + 2.0)
    fig, axes = plt.subplots(1, 3, figsize=(14, height), sharey=True)

    def panel(ax, median_key, mean_key, run_key, scale, label):
        """One quantity: each run's value, the runs' spread (min to max), the median by rank colour."""
        values = []
        for yi, r, c in zip(y, rows, colours):
            runs = per_set.get(r["set"], [])
            ok = [(scale(number(u[run_key])), u.get("diverged") == "1") for u in runs if u.get(run_key, "") != ""]
            good = [v for v, d in ok if not d and math.isfinite(v)]
            bad = [v for v, d in ok if d and math.isfinite(v)]
            if ok:
                vs = [v for v, _ in ok if math.isfinite(v)]
                if vs:
                    ax.plot([min(vs), max(vs)], [yi, yi], color="0.55", lw=1.2, zorder=1, label="spread over the runs (min … max)")
                ax.plot(good, [yi] * len(good), "o", ms=2.5, color="0.35", zorder=2, label="one run")
                ax.plot(bad, [yi] * len(bad), "x", ms=4, color="tab:red", zorder=2, label="one run, diverged")
            med = scale(number(r[median_key]))
            if math.isfinite(med):
                ax.plot([med], [yi], "D", ms=6, color=c, mec="k", mew=0.5, zorder=3)
            elif not per_set:
                mean = scale(number(r[mean_key]))
                if math.isfinite(mean):
                    ax.plot([mean], [yi], "k.", ms=4, label="mean")
            values += [v for v, _ in ok if math.isfinite(v)] + ([med] if math.isfinite(med) else [])
        positive = [v for v in values if v > 0]
        if positive and max(positive) / min(positive) > 20:
            ax.set_xscale("log")  # points, not bars: a log axis shows decades of RMSE honestly
        ax.set_xlabel(label)

    panel(axes[0], "position_rmse_median_m", "position_rmse_mean_m", "position_rmse_m", lambda v: v, "position RMSE [m]")
    panel(axes[1], "attitude_rmse_median_rad", "attitude_rmse_mean_rad", "attitude_rmse_rad", math.degrees,
          "attitude RMSE [deg] (the error's rotation angle)")
    panel(axes[2], "mean_nees", "mean_nees", "mean_nees", lambda v: v, f"mean NEES [-] ({states} states; ◆: over all runs)")
    for yi, r in zip(y, rows):
        lo, hi = number(r["nees_lower_95"]), number(r["nees_upper_95"])
        if not (math.isnan(lo) or math.isnan(hi)):
            axes[2].fill_betweenx([yi - 0.35, yi + 0.35], lo, hi, color="tab:green", alpha=0.25, lw=0,
                                  label="95 % band of a consistent filter's mean NEES")
    axes[2].set_xscale("log")

    def tick(r, n, k):
        d = int(r["diverged_runs"])
        return f"{n} ({k})" + (f", {d}/{r['runs']} diverged" if d else "")

    axes[0].set_yticks(y)
    axes[0].set_yticklabels([tick(r, n, k) for r, n, k in zip(rows, names, ranks)], fontsize=7)
    axes[0].set_ylim(len(rows) - 0.5, -0.5)  # best at the top, no empty rows around the sets
    for ax in axes:
        ax.grid(True, axis="x", which="both", alpha=0.3)
    # One legend for the figure, above the panels: the medians' rank colours, then the runs' marks.
    entries = {f"median, rank {states} (observable)": Line2D([], [], marker="D", ls="none", color="tab:green", mec="k"),
               f"median, rank {states - 1}": Line2D([], [], marker="D", ls="none", color="tab:orange", mec="k"),
               f"median, rank < {states - 1}": Line2D([], [], marker="D", ls="none", color="tab:red", mec="k")}
    for ax in axes:
        for handle, label in zip(*ax.get_legend_handles_labels()):
            entries.setdefault(label, handle)
    runs = rows[0]["runs"]
    # Title, legend and panels stacked from the top at fixed distances in inches, whatever the height.
    fig.suptitle(f"IR sensor sets ranked by median position RMSE ({runs} runs per set; label: set (rank of W))",
                 y=1.0 - 0.08 / height, va="top")
    fig.legend(list(entries.values()), list(entries), loc="upper center", ncol=4, fontsize=8, frameon=False,
               bbox_to_anchor=(0.5, 1.0 - 0.38 / height))
    fig.tight_layout(rect=(0, 0, 1, 1.0 - 0.85 / height))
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
