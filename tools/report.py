#!/usr/bin/python3
"""Figures and report.md of a quadnav run directory (issue 6; docs/report.md).

Usage: /usr/bin/python3 tools/report.py DIR [--out OUTDIR] [--reference REF.csv]
                                        [--sensors SENSORS.csv] [--room X,Y,Z] [--quiet]

Looks at what DIR holds and draws what it can:
  simulate  (truth.csv, commands.csv, sensors.csv)  states, 3-D track, top view, commands, sensors
  estimate  (estimate.csv, summary.json)            states vs reference (F-1/H-1), errors with
            sigma bands and running RMSE (F-2/H-2), measurements vs the filter's predictions
            (F-3/H-3), NEES and NIS over time against their chi-square bands, observability over
            time with the unobservable direction named (F-4/H-4, from observability.csv); report.md
            states the verdict (also of a simulate --fly-on estimate run), the states and errors
            figures shade where estimate.csv's <group>_valid is 0
  calibrate (sensors.csv, calibration.json)         raw and calibrated signals (C-1, C-2)
  decode    (raw.csv, errors.json)                  raw signals (C-1)
Every figure is written as PNG (1600 x 1000 pixels: 16 x 10 in at 100 dpi) and PDF, each file
under a temporary name renamed when complete. Exit codes: 0 ok, 2 bad input (nothing known in
DIR, unreadable file) or matplotlib/numpy missing, 1 internal failure.
"""

import argparse
import json
import math
import os
import sys

from atomic_file import Interrupted, raise_on_signals, write_atomically

FIG_SIZE_IN = (16.0, 10.0)
FIG_DPI = 100  # 1600 x 1000 pixels (--dpi changes it, e.g. for the README's smaller copies)
DEG = 180.0 / math.pi

# the filters' default gate probability (estimation/ekf.hpp): the gate is chi2_quantile(GATE_P, dof)
GATE_P = 0.999


class BadInput(Exception):
    """A user-input problem: reported as one line, exit code 2."""


def fail(msg, code=2):
    print(f"quadnav report: error: {msg}", file=sys.stderr)
    sys.exit(code)


try:
    import numpy as np
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.patches
    import matplotlib.ticker
    import matplotlib.pyplot as plt
except ImportError as e:  # a clear message, not a traceback (issue 6)
    fail(f"{e.name or 'matplotlib/numpy'} is missing: install Debian's python3-matplotlib and "
         "python3-numpy and run with /usr/bin/python3")


# --------------------------------------------------------------------------------------------
# Reading


class Table:
    """A numeric CSV with a header; empty cells are NaN."""

    def __init__(self, path):
        self.path = path
        try:
            with open(path, encoding="utf-8") as f:
                header = f.readline().strip()
                if not header:
                    raise BadInput(f"{path}: empty file or no header")
                self.columns = header.split(",")
                rows = []
                for line_no, line in enumerate(f, start=2):
                    line = line.strip()
                    if not line:
                        continue
                    cells = line.split(",")
                    if len(cells) != len(self.columns):
                        continue  # a damaged row: the C++ readers skip it too
                    try:
                        rows.append([float(c) if c else math.nan for c in cells])
                    except ValueError:
                        continue
        except OSError as e:
            raise BadInput(f"{path}: cannot read: {e.strerror}") from None
        self.data = np.array(rows, dtype=float).reshape(len(rows), len(self.columns))
        self.index = {c: i for i, c in enumerate(self.columns)}

    def has(self, *names):
        return all(n in self.index for n in names)

    def __getitem__(self, name):
        return self.data[:, self.index[name]]

    def __len__(self):
        return self.data.shape[0]


def read_json(path):
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except OSError as e:
        raise BadInput(f"{path}: cannot read: {e.strerror}") from None
    except json.JSONDecodeError as e:
        raise BadInput(f"{path}:{e.lineno}: not valid JSON: {e.msg}") from None


# --------------------------------------------------------------------------------------------
# Output


class Writer:
    def __init__(self, out, quiet, pdf=True):
        self.out = out
        self.quiet = quiet
        self.pdf = pdf
        self.figures = []  # (stem, caption, note for report.md or None)

    def _atomic(self, name, write):
        return write_atomically(os.path.join(self.out, name), write)

    def figure(self, fig, stem, caption, note=None):
        for ext in ("png", "pdf") if self.pdf else ("png",):
            self._atomic(f"{stem}.{ext}", lambda f, e=ext: fig.savefig(f, format=e, dpi=FIG_DPI))
        plt.close(fig)
        self.figures.append((stem, caption, note))
        if not self.quiet:
            print(f"  {stem}.png/.pdf  {caption}")

    def text(self, name, text):
        return self._atomic(name, lambda f: f.write(text.encode("utf-8")))


def new_figure(rows, cols, title, sharex=True, **kw):
    fig, axes = plt.subplots(rows, cols, figsize=FIG_SIZE_IN, dpi=FIG_DPI, sharex=sharex, squeeze=False, **kw)
    fig.suptitle(title, y=0.985)
    return fig, axes


def finish(fig):
    # Fixed margins: tight_layout would cost half of the report's run time. The band between the
    # title and the panels holds the figure's legend (figure_legend).
    fig.subplots_adjust(left=0.06, right=0.985, bottom=0.06, top=0.895, hspace=0.32, wspace=0.22)


def figure_legend(fig, extra=(), ncol=None):
    """One legend for the whole figure, between its title and its panels (outside the data): every
    labelled line, band or marker of every panel, each label once, then the `extra` handles."""
    entries = {}
    for ax in fig.axes:
        for handle, label in zip(*ax.get_legend_handles_labels()):
            entries.setdefault(label, handle)
    for handle in extra:
        entries.setdefault(handle.get_label(), handle)
    if entries:
        fig.legend(list(entries.values()), list(entries), loc="upper center", bbox_to_anchor=(0.5, 0.955),
                   ncol=ncol or min(len(entries), 8), fontsize=8, frameon=False, markerscale=2.0)


def finish_grid(fig, axes, used, extra=()):
    """A grid of time-series panels: t on the bottom row, the panels past the `used` first hidden,
    the margins, and the figure's one legend (with the `extra` handles)."""
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    for j in range(used, axes.size):
        axes.flat[j].set_visible(False)
    finish(fig)
    figure_legend(fig, extra)


def robust_ylim(ax, extra=(), floor=None, symmetric=False, pct=0.5, pad=0.08):
    """Y-limits from the 0.5 ... 99.5 percentiles of the panel's lines (and the `extra` arrays, e.g. a
    band) when some values lie more than that range's span beyond it: a few wild rows (a corrupted
    byte, a divergence, the first σ of a filter) cannot flatten the panel. The values left off scale
    are counted in the panel's top left corner. Returns that count (0: the limits are matplotlib's)."""
    parts = [np.asarray(line.get_ydata(), dtype=float) for line in ax.get_lines()]
    parts += [np.asarray(e, dtype=float) for e in extra]
    v = np.concatenate([p[np.isfinite(p)] for p in parts]) if parts else np.array([])
    if v.size < 20 or ax.get_yscale() != "linear":
        return 0
    both = np.concatenate([v, -v]) if symmetric else v
    lo, hi = (float(q) for q in np.percentile(both, [pct, 100.0 - pct]))
    span = hi - lo if hi > lo else max(abs(hi), 1.0) * 0.1
    if both.min() >= lo - span and both.max() <= hi + span:
        return 0
    lo, hi = lo - pad * span, hi + pad * span
    if floor is not None:
        lo = max(lo, floor)
    ax.set_ylim(lo, hi)
    off = int(np.sum((v < lo) | (v > hi)))
    ax.text(0.005, 0.97, f"{off} values off scale", transform=ax.transAxes, fontsize=7, va="top", color="0.3",
            bbox={"fc": "w", "ec": "none", "alpha": 0.8, "pad": 1.0}, zorder=5)
    return off


# --------------------------------------------------------------------------------------------
# States: (column, label, scale to display unit, display unit)

FULL_STATES = [
    ("x_m", "x", 1.0, "m"), ("y_m", "y", 1.0, "m"), ("z_m", "z", 1.0, "m"),
    ("u_m_s", "u", 1.0, "m/s"), ("v_m_s", "v", 1.0, "m/s"), ("w_m_s", "w", 1.0, "m/s"),
    ("acc_bias_x_m_s2", "acc bias x", 1.0, "m/s²"), ("acc_bias_y_m_s2", "acc bias y", 1.0, "m/s²"),
    ("acc_bias_z_m_s2", "acc bias z", 1.0, "m/s²"),
    ("phi_rad", "roll φ", DEG, "deg"), ("theta_rad", "pitch θ", DEG, "deg"), ("psi_rad", "yaw ψ", DEG, "deg"),
    ("gyro_bias_x_rad_s", "gyro bias p", DEG, "deg/s"), ("gyro_bias_y_rad_s", "gyro bias q", DEG, "deg/s"),
    ("gyro_bias_z_rad_s", "gyro bias r", DEG, "deg/s"),
]
ANGLES = {"phi_rad", "theta_rad", "psi_rad"}


def states_of(est):
    return [s for s in FULL_STATES if est.has(s[0])]


# --------------------------------------------------------------------------------------------
# Validity of the state groups (docs/reliability.md, "Validity and the verdict"): estimate.csv's
# <group>_valid columns, drawn as grey spans over the panels of the group's states.

VALIDITY_GROUPS = ("position", "velocity", "attitude")
GROUP_OF_STATE = {"x_m": "position", "y_m": "position", "z_m": "position",
                  "u_m_s": "velocity", "v_m_s": "velocity", "w_m_s": "velocity",
                  "phi_rad": "attitude", "theta_rad": "attitude", "psi_rad": "attitude"}
INVALID_STYLE = {"color": "0.55", "alpha": 0.3, "lw": 0}


class Validity:
    """The intervals [from, to] in which each state group of estimate.csv is invalid (its flag 0;
    an empty cell counts as valid): from the first invalid row to the next row, the first valid
    one, or the last row's time when the run ends invalid. A group without its column (an AHRS has
    no position, a log older than issue 14 has no flags) is absent from `spans`."""

    def __init__(self, est):
        t = est["t_s"]
        self.duration_s = float(t[-1] - t[0]) if len(t) else 0.0
        self.spans = {}
        for g in VALIDITY_GROUPS:
            if not est.has(f"{g}_valid"):
                continue
            flags = est[f"{g}_valid"]
            if np.all(np.isnan(flags)):
                continue  # the column is there but empty: the run recorded no validity (--fly-on onboard)
            bad = (flags == 0.0).astype(np.int8)
            edges = np.diff(bad, prepend=0, append=0)
            starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
            self.spans[g] = [(float(t[a]), float(t[min(b, len(t) - 1)])) for a, b in zip(starts, ends)]

    def invalid_s(self, group):
        return sum(max(0.0, b - a) for a, b in self.spans.get(group, []))

    def any_invalid(self):
        return any(self.spans.values())


def shade_invalid(ax, validity, col):
    """Grey spans over a panel of state `col` where its group is invalid; the group, or None."""
    group = GROUP_OF_STATE.get(col)
    if validity is None or not validity.spans.get(group):
        return None
    for a, b in validity.spans[group]:
        ax.axvspan(a, b, zorder=0, **INVALID_STYLE)
    return group


def mark_invalid(fig, title, shaded):
    """The legend's "invalid" entry (returned, for figure_legend) when any panel of the figure is
    shaded, and the title naming the shaded groups; without shading both are as they always were."""
    if not shaded:
        return []
    fig.suptitle(f"{title}; grey: {' and '.join(g for g in VALIDITY_GROUPS if g in shaded)} invalid", y=0.985)
    return [matplotlib.patches.Patch(label="invalid", **INVALID_STYLE)]


def shading_note(validity, shaded, groups):
    """report.md's line under a figure: how many invalid intervals are shaded, per group drawn."""
    if validity is None:
        return None
    drawn = [g for g in VALIDITY_GROUPS if g in groups]
    if not any(g in validity.spans for g in drawn):
        return "estimate.csv has no validity columns for these states (a log older than issue 14): nothing shaded."
    counts = [f"{g} {len(validity.spans[g]) if g in shaded else 0}" for g in drawn if g in validity.spans]
    return "Shaded invalid intervals (grey): " + ", ".join(counts) + "."


def grid_for(n):
    return (n // 3 + (n % 3 > 0), 3) if n > 4 else (n, 1)


def ref_on(ref, col, t):
    """Reference column at times t (linear interpolation; NaN outside its span). Angles are
    unwrapped before and wrapped after, so that +-pi crossings do not interpolate through 0."""
    tr, v = ref["t_s"], ref[col]
    ok = ~np.isnan(v)
    if ok.sum() < 2:
        return np.full(len(t), np.nan)
    tr, v = tr[ok], v[ok]
    if col in ANGLES:
        v = np.unwrap(v)
    out = np.interp(t, tr, v, left=np.nan, right=np.nan)
    if col in ANGLES:
        out = wrap(out)
    return out


def wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def plot_states(w, est, ref, kind, validity=None):
    states = states_of(est)
    rows, cols = grid_for(len(states))
    thesis = "H-1" if kind == "full" else "F-1"
    title = f"{kind} filter: states, reference (blue) and estimate (red) (as thesis {thesis})"
    fig, axes = new_figure(rows, cols, title)
    t = est["t_s"]
    shaded = set()
    for i, (col, label, scale, unit) in enumerate(states):
        ax = axes.flat[i]
        if ref is not None and ref.has(col):
            ax.plot(ref["t_s"], ref[col] * scale, color="tab:blue", lw=1.0, label="reference")
        ax.plot(t, est[col] * scale, color="tab:red", lw=0.8, label="estimate")
        shaded.add(shade_invalid(ax, validity, col))
        robust_ylim(ax)
        ax.set_ylabel(f"{label} [{unit}]")
        ax.grid(True, alpha=0.3)
    shaded.discard(None)
    finish_grid(fig, axes, len(states), mark_invalid(fig, title, shaded))
    w.figure(fig, "states", f"States: reference vs {kind}-filter estimate (thesis {thesis})",
             shading_note(validity, shaded, {GROUP_OF_STATE.get(s[0]) for s in states}))


def plot_errors(w, est, ref, kind, score_from_s, validity=None):
    states = [s for s in states_of(est) if ref.has(s[0]) and est.has("sigma_" + s[0])]
    if not states:
        return
    rows, cols = grid_for(len(states))
    thesis = "H-2" if kind == "full" else "F-2"
    title = f"{kind} filter: error (blue), ±σ and ±3σ (red), running RMSE (green) (as thesis {thesis})"
    fig, axes = new_figure(rows, cols, title)
    t = est["t_s"]
    shaded = set()
    for i, (col, label, scale, unit) in enumerate(states):
        ax = axes.flat[i]
        e = est[col] - ref_on(ref, col, t)
        if col in ANGLES:
            e = wrap(e)
        s = est["sigma_" + col]
        ok = ~np.isnan(e) & (t >= score_from_s)
        run = np.full(len(t), np.nan)
        if ok.any():
            sq = np.where(ok, e * e, 0.0)
            n = np.cumsum(ok)
            with np.errstate(invalid="ignore", divide="ignore"):
                run = np.where(n > 0, np.sqrt(np.cumsum(sq) / np.maximum(n, 1)), np.nan)
            run[t < score_from_s] = np.nan
        ax.fill_between(t, -3 * s * scale, 3 * s * scale, color="tab:red", alpha=0.10, lw=0, label="±3σ",
                        rasterized=True)
        ax.plot(t, s * scale, color="tab:red", lw=0.8, label="±σ")
        ax.plot(t, -s * scale, color="tab:red", lw=0.8)
        ax.plot(t, e * scale, color="tab:blue", lw=0.6, label="error")
        ax.plot(t, run * scale, color="tab:green", lw=1.2, label="running RMSE")
        shaded.add(shade_invalid(ax, validity, col))
        robust_ylim(ax, extra=[3 * s[ok] * scale], symmetric=True)
        ax.set_ylabel(f"{label} error [{unit}]")
        ax.grid(True, alpha=0.3)
    shaded.discard(None)
    finish_grid(fig, axes, len(states), mark_invalid(fig, title, shaded))
    w.figure(fig, "errors", f"Estimation error with ±σ/±3σ bands and running RMSE (thesis {thesis})",
             shading_note(validity, shaded, {GROUP_OF_STATE.get(s[0]) for s in states}))


# estimate.csv's status_<kind> codes (records/estimate_csv.hpp, MeasurementStatus; empty: no sample)
STATUS = {"accepted": 1, "rejected by the gate": 2, "rejected by a check": 3, "invalid": 4, "ambiguous": 5}


def spans(t, mask, join_s):
    """The [t0, t1] runs where mask holds, runs closer than join_s merged (a run of one row is dt wide)."""
    out = []
    idx = np.flatnonzero(mask)
    if idx.size == 0:
        return out
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    start = prev = idx[0]
    for i in idx[1:]:
        if t[i] - t[prev] > join_s:
            out.append((t[start], t[prev] + dt))
            start = i
        prev = i
    out.append((t[start], t[prev] + dt))
    return out


def plot_against_reference(w, est, errs, summary):
    """Real data (any run scored against a reference): the attitude error of the BROAD metric, the
    filter's own attitude and position NEES per row against one row's 99 % bound, and when the filter
    fused what: rest phases, magnetic-disturbance phases (magnetometer refused), every refused sample
    per measurement kind. From errors.csv (the run's own scores) and estimate.csv's status columns."""
    t = errs["t_s"]
    kinds = [c[len("status_"):] for c in est.columns if c.startswith("status_")]
    has_position = errs.has("nees_position") and np.isfinite(errs["nees_position"]).any()
    rows = 3 + (1 if has_position else 0)
    title = f"{(summary or {}).get('filter', '?')} filter against the reference: error, consistency, phases and refused samples"
    fig, axes = new_figure(rows, 1, title)
    axes = axes[:, 0]
    # 1. Attitude error, BROAD metric.
    ax = axes[0]
    for col, label, colour in (("attitude_total_rad", "attitude error: total", "tab:blue"),
                               ("attitude_heading_rad", "heading", "tab:orange"),
                               ("attitude_inclination_rad", "inclination", "tab:green")):
        if errs.has(col):
            ax.plot(t, errs[col] * DEG, lw=0.6, color=colour, label=label)
    robust_ylim(ax, floor=0.0)
    agg = (summary or {}).get("rmse_summary", {})
    rmse = agg.get("attitude_total_rad")
    ax.set_title("attitude error (BROAD metric)" + (f": total RMSE {rmse * DEG:.2f} deg" if isinstance(rmse, (int, float)) else ""),
                 fontsize=9)
    ax.set_ylabel("error [deg]")
    # 2. Consistency: the NEES of each row, log scale, with one row's 99 % bound.
    ax = axes[1]
    cons = (summary or {}).get("consistency", {})
    # Colours unlike the other panels' (the figure has one legend).
    panels = [("nees_attitude", "attitude", "navy")] + ([("nees_position", "position", "tab:purple")] if has_position else [])
    for col, label, colour in panels:
        c = cons.get(label, {})
        share = c.get("inside_99")
        lab = f"NEES {label}" + (f" ({100 * share:.1f} % inside, mean {c.get('mean_nees', float('nan')):.2f})"
                       if isinstance(share, (int, float)) else "")
        ax.plot(t, np.clip(errs[col], 1e-4, None), lw=0.5, color=colour, label=lab, rasterized=True)
    ax.axhline(chi2_quantile(0.99, 3), color="tab:red", lw=1.0, ls="--", label="99 % bound of a row (3 dof)")
    ax.set_yscale("log")
    ax.set_ylabel("NEES (3 dof)")
    ax.set_title("the filter's own σ against its error: a consistent filter has 99 % of the rows under the bound",
                 fontsize=9)
    # 3. Position error with the filter's 3σ of the norm (full filter against a positioned reference).
    if has_position:
        ax = axes[2]
        e = np.sqrt(sum(errs[f"e_{c}"] ** 2 for c in ("x_m", "y_m", "z_m")))
        s3 = 3.0 * np.sqrt(sum(np.interp(t, est["t_s"], est[f"sigma_{c}"]) ** 2 for c in ("x_m", "y_m", "z_m")))
        ax.fill_between(t, 0, s3, color="tab:red", alpha=0.12, lw=0, label="3σ (of the 3-D norm)", rasterized=True)
        ax.plot(t, e, lw=0.6, color="tab:brown", label="position error (3-D)")
        robust_ylim(ax, extra=[s3], floor=0.0)
        pos = agg.get("position_m")
        ax.set_title("position error" + (f": RMSE {100 * pos:.1f} cm" if isinstance(pos, (int, float)) else ""), fontsize=9)
        ax.set_ylabel("error [m]")
    # 4. Phases and refused samples, one line per measurement kind.
    ax = axes[-1]
    te = est["t_s"]
    join = 0.1
    if "rest" in kinds:
        for a, b in spans(te, est["status_rest"] == STATUS["accepted"], join):
            ax.axvspan(a, b, color="tab:green", alpha=0.15, lw=0, label="rest (zero-rate updates)")
    if "mag" in kinds:
        refused = (est["status_mag"] == STATUS["rejected by the gate"]) | (est["status_mag"] == STATUS["rejected by a check"])
        for a, b in spans(te, refused, join):
            ax.axvspan(a, b, color="tab:orange", alpha=0.15, lw=0, label="magnetometer refused (disturbance)")
    marks = (("rejected by the gate", "x", "tab:red"), ("rejected by a check", "|", "tab:orange"),
             ("invalid", ".", "0.4"), ("ambiguous", "+", "tab:purple"))
    for y, k in enumerate(kinds):
        code = est[f"status_{k}"]
        for name, marker, colour in marks:
            sel = code == STATUS[name]
            if sel.any():
                ax.scatter(te[sel], np.full(int(sel.sum()), y), marker=marker, s=12, color=colour, lw=0.8,
                           rasterized=True, label=name)
    ax.set_yticks(range(len(kinds)))
    ax.set_yticklabels([f"{k} ({int(np.sum(est[f'status_{k}'] >= 2))} refused)" for k in kinds], fontsize=8)
    ax.set_ylim(-0.7, len(kinds) - 0.3)
    ax.set_title("when the filter fused what: shaded phases, refused samples marked", fontsize=9)
    for a in axes:
        a.grid(True, alpha=0.3)
        a.set_xlim(float(te[0]), float(te[-1]))
    axes[-1].set_xlabel("t [s]")
    finish(fig)
    figure_legend(fig, ncol=6)
    fig.subplots_adjust(left=0.09, top=0.88)  # room for the kinds' labels and the two-row legend
    w.figure(fig, "reference", "Against the reference: error, consistency, rest and disturbance phases, refused samples")


def reference_section(summary, est, errs):
    """report.md's real-data section: consistency and what the filter refused, in numbers."""
    md = ["## Against the reference\n"]
    cons = summary.get("consistency", {}) if summary else {}
    if cons:
        md.append("| summary.json `consistency` | `rows` (scored) | `mean_nees` (3 dof) | `inside_99` (share of the rows "
                  "inside the 99 % bound of a row) |\n| --- | ---: | ---: | ---: |")
        for name, c in cons.items():
            md.append(f"| {name} | {c.get('rows')} | {fmt_num(c.get('mean_nees'))} | {fmt_num(c.get('inside_99'))} |")
        md.append("\nA consistent filter has about 99 % of its rows inside and a mean NEES of about 3; far fewer "
                  "inside means its σ is too small to trust, a mean far below 3 a σ too large to be useful.\n")
    kinds = [c[len("status_"):] for c in est.columns if c.startswith("status_")]
    if kinds:
        te = est["t_s"]
        dt = float(np.median(np.diff(te))) if len(te) > 1 else 0.0
        md.append("| measurement | samples | accepted | rejected by the gate | rejected by a check | invalid | ambiguous | "
                  "time refused [s] |\n| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
        for k in kinds:
            code = est[f"status_{k}"]
            counts = [int(np.sum(code == STATUS[n])) for n in STATUS]
            md.append(f"| {k} | {int(np.sum(np.isfinite(code)))} | " + " | ".join(str(c) for c in counts) +
                      f" | {fmt_num(sum(b - a for a, b in spans(te, code >= 2, 0.1)), 3)} |")
        if "rest" in kinds:
            rest_s = sum(b - a for a, b in spans(te, est["status_rest"] == STATUS["accepted"], 0.1))
            md.append(f"\nAt rest (zero-rate updates fused) {fmt_num(rest_s, 3)} s of {fmt_num(float(te[-1] - te[0]) + dt, 3)} s.")
        md.append("")
    skipped = summary.get("skipped_input_rows", 0) if summary else 0
    md.append(f"{skipped} input rows were rejected by the log reader (malformed, out of order or out of range; "
              "`quadnav estimate` names each).\n")
    return md


# --------------------------------------------------------------------------------------------
# Consistency over time: NEES and NIS of each row, their 1-s means and the 95 % band of such a mean

CONSISTENCY_WINDOW_S = 1.0


def chi2_cdf(x, dof):
    """P(X <= x) of a chi-square variable: the regularised lower incomplete gamma P(dof/2, x/2) by
    its series (Numerical Recipes 6.2), enough for the few hundred dof of a windowed mean."""
    a, h = dof / 2.0, x / 2.0
    if h <= 0.0:
        return 0.0
    term = total = 1.0 / a
    n = 1
    while term > total * 1e-14 and n < 100000:
        term *= h / (a + n)
        total += term
        n += 1
    return min(1.0, math.exp(-h + a * math.log(h) - math.lgamma(a)) * total)


def chi2_quantile(p, dof):
    """The chi-square quantile at probability p (bisection on chi2_cdf, to 1e-10 relative)."""
    lo, hi = 0.0, dof + 20.0 * math.sqrt(2.0 * dof) + 50.0
    while hi - lo > 1e-10 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if chi2_cdf(mid, dof) < p else (lo, mid)
    return 0.5 * (lo + hi)


def consistency_panel(ax, t, values, dof, name, per_row):
    """One statistic (NEES or NIS of `dof` degrees of freedom) per row as dots and its mean over
    CONSISTENCY_WINDOW_S as a line, log scale, with the 95 % band a consistent filter keeps: of one
    row, chi2(0.025 / 0.975, dof), when `per_row` (the NEES: its rows' errors are correlated in time,
    so a mean over them is not a mean of independent draws); else of the mean of the N rows of a
    window, chi2(0.025 / 0.975, N dof) / N (the NIS: a consistent filter's innovations are white).
    Returns the share of the rows (per_row) or of the windows' means inside the band."""
    ok = np.isfinite(values) & (values > 0)
    t, v = t[ok], values[ok]
    if v.size < 2:
        ax.set_title(f"{name}: no values", fontsize=9)
        return None
    dt = float(np.median(np.diff(t)))
    n = min(v.size, max(1, int(round(CONSISTENCY_WINDOW_S / dt))) if dt > 0 else 1)
    mean = np.convolve(v, np.ones(n) / n, mode="valid")
    m = 1 if per_row else n
    lo, hi = chi2_quantile(0.025, m * dof) / m, chi2_quantile(0.975, m * dof) / m
    tested = v if per_row else mean
    inside = float(np.mean((tested >= lo) & (tested <= hi)))
    ax.plot(t, v, ".", ms=1.0, color="tab:blue", alpha=0.35, label="one row", rasterized=True)
    ax.plot(t[n - 1:], mean, color="tab:blue", lw=1.0, label=f"mean over {CONSISTENCY_WINDOW_S:g} s")
    ax.axhspan(lo, hi, color="tab:purple" if per_row else "tab:green", alpha=0.18, lw=0,
               label="95 % band of one row (NEES)" if per_row else f"95 % band of the {CONSISTENCY_WINDOW_S:g}-s mean (NIS)")
    ax.axhline(dof, color="tab:green", lw=0.8, ls="--", label="expected value = dof")
    ax.set_yscale("log")
    ax.set_ylim(max(float(np.percentile(v, 0.1)), 1e-3 * dof), 2.0 * max(float(np.percentile(v, 99.9)), hi))
    ax.set_ylabel(f"{name} [-]")
    what = "rows" if per_row else f"{CONSISTENCY_WINDOW_S:g}-s means"
    ax.set_title(f"{name} ({dof} dof): mean {np.mean(v):.3g}, {100 * inside:.0f} % of the {what} in the band", fontsize=9)
    ax.grid(True, alpha=0.3, which="both")
    return inside


def plot_consistency(w, est, errs, kind, summary):
    """NEES (errors.csv: the state's error against the reference, with its dof) and the NIS of every
    measurement kind (estimate.csv) over time against their chi-square bands."""
    panels = []  # (times, values, dof, name)
    if errs is not None and errs.has("nees", "nees_dof"):
        dof = errs["nees_dof"][np.isfinite(errs["nees_dof"])]
        if dof.size:
            panels.append((errs["t_s"], errs["nees"], int(np.median(dof)), "NEES", True))
    meas = (summary or {}).get("measurements", {})
    for k, comps in measurement_kinds(est):
        dof = meas.get(k, {}).get("dof")  # the filter's own count (a heading-only magnetometer update has 1)
        panels.append((est["t_s"], est[f"nis_{k}"], dof if isinstance(dof, int) and dof > 0 else max(1, len(comps)),
                       f"NIS {k}", False))
    if not panels:
        return
    rows, cols = grid_for(len(panels))
    fig, axes = new_figure(rows, cols, f"{kind} filter: consistency over time, NEES and NIS against their χ² bands")
    shares = []
    for ax, (t, v, dof, name, per_row) in zip(axes.flat, panels):
        shares.append((name, dof, per_row, consistency_panel(ax, t, v, dof, name, per_row)))
    finish_grid(fig, axes, len(panels))
    note = "Inside the 95 % band: " + ", ".join(
        f"{name} ({dof} dof) {fmt_num(100 * share, 3)} % of the {'rows' if per_row else f'{CONSISTENCY_WINDOW_S:g}-s means'}"
        for name, dof, per_row, share in shares if share is not None) + "."
    w.figure(fig, "consistency", "Consistency over time: NEES and NIS with their χ² bands", note)


# The sensors.csv columns of each component of a measurement kind of estimate.csv: what the filter
# was given (the magnetometer triad is normalised first, as the filters do, 5-3-3).
def measured_columns(sensors, kind, comps):
    if kind == "acc":
        return [f"acc_{c}_m_s2" for c in comps], False
    if kind == "rest":
        return [f"gyro_{c}_rad_s" for c in comps], False
    if kind == "mag" and comps:
        mag_cols = [c for c in sensors.columns if c.startswith("mag_x_")]
        if mag_cols:
            unit = mag_cols[0][len("mag_x_"):]
            return [f"mag_{c}_{unit}" for c in comps], True
    if kind.startswith("ir_") and not comps:
        return [f"{kind}_m"], False
    return None, False


def measurement_kinds(est):
    """(kind, components) of every measurement with innovations in estimate.csv, in column order."""
    kinds = []
    for col in est.columns:
        if not col.startswith("nis_"):
            continue
        k = col[len("nis_"):]
        comps = [c[len(f"innov_{k}_"):] for c in est.columns if c.startswith(f"innov_{k}_")]
        if comps or est.has(f"innov_{k}"):
            kinds.append((k, comps))
    return kinds


def plot_measurements(w, est, sensors, summary, kind):
    """Measurements (blue dots) against the filter's own prediction h(x̂) = z - y at the same row
    (red), y the innovation estimate.csv records for each update, as the thesis's "original and
    corrected measurement"; samples over the gate marked. A measurement whose z is not a sensors.csv
    column (the heading of heading-only magnetometer updates) is drawn as its innovation with ±σ
    (σ² = S, the innovation variance)."""
    thesis = "H-3" if kind == "full" else "F-3"
    t_est = est["t_s"]
    # Match sensor rows to estimate rows by time (both come from the same clock; 0.5 ms tolerance).
    t_sen = sensors["t_s"]
    idx = np.searchsorted(t_sen, t_est)
    idx = np.clip(idx, 0, len(t_sen) - 1)
    prev = np.clip(idx - 1, 0, len(t_sen) - 1)
    idx = np.where(np.abs(t_sen[prev] - t_est) < np.abs(t_sen[idx] - t_est), prev, idx)
    matched = np.abs(t_sen[idx] - t_est) < 5e-4
    meas = summary.get("measurements", {}) if summary else {}
    units = {"acc": "m/s²", "rest": "rad/s", "mag": "-"}
    panels = []  # (title, unit, measured, predicted or None, innovation, sigma, nis column, dof, kind name)
    for k, comps in measurement_kinds(est):
        cols, normalise = measured_columns(sensors, k, comps)
        dof = max(1, len(comps))
        unit = units.get(k, "m" if k.startswith("ir_") else "-")
        if cols is None or not all(sensors.has(c) for c in cols):
            y = est[f"innov_{k}"]
            panels.append((f"{k} innovation", "rad" if k == "mag" else unit, None, None, y,
                           np.sqrt(est[f"innov_var_{k}"]), f"nis_{k}", dof, k))
            continue
        z = np.stack([np.where(matched, sensors[c][idx], np.nan) for c in cols], axis=1)
        if normalise:
            with np.errstate(invalid="ignore", divide="ignore"):
                z = z / np.linalg.norm(z, axis=1, keepdims=True)
        for i, c in enumerate(comps or [""]):
            y = est[f"innov_{k}_{c}"] if c else est[f"innov_{k}"]
            title = f"{k} {c}".strip() if not k.startswith("ir_") else f"IR {k[3:].upper()}"
            if k == "mag":
                title += " (normalised)"
            panels.append((title, unit, z[:, i], z[:, i] - y, y, None, f"nis_{k}", dof, k))
    if not panels:
        return
    rows, cols = grid_for(len(panels))
    fig, axes = new_figure(rows, cols, f"{kind} filter: measurement (blue) and prediction h(x̂) (red); × over the χ² gate (as thesis {thesis})")
    for i, (title, unit, m, pred, y, sigma, nis_col, dof, mkind) in enumerate(panels):
        ax = axes.flat[i]
        shown = y if m is None else m
        have = ~np.isnan(shown) & ~np.isnan(y)
        if m is None:
            ax.plot(t_est[have], y[have], ".", color="tab:blue", ms=1.5, label="innovation y")
            ax.fill_between(t_est, -sigma, sigma, color="tab:red", alpha=0.2, lw=0, label="±σ (√S)")
        else:
            ax.plot(t_est[have], m[have], ".", color="tab:blue", ms=1.5, label="measured")
            ax.plot(t_est[have], pred[have], color="tab:red", lw=0.7, label="predicted")
        n_over = 0
        if est.has(nis_col):
            over = have & (est[nis_col] > chi2_quantile(GATE_P, dof))
            n_over = int(over.sum())
            if n_over:
                rejected = meas.get(mkind, {}).get("rejected", 0)
                lab = "rejected by the gate" if rejected else "NIS > χ²(0.999) (gate off)"
                ax.plot(t_est[over], shown[over], "x", color="k", ms=4, label=lab)
        robust_ylim(ax)
        ax.set_ylabel(f"{title} [{unit}]")
        ax.set_title(f"{title}: {int(have.sum())} samples, {n_over} over the gate", fontsize=9)
        ax.grid(True, alpha=0.3)
    finish_grid(fig, axes, len(panels))
    w.figure(fig, "measurements", f"Measurements vs predictions, samples over the gate marked (thesis {thesis})")


UNOBSERVABLE_COLOURS = ("tab:orange", "tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan")


def unobservable_names(obs, states):
    """Per row of observability.csv, the labels of the states in W's unobservable direction: its
    unobservable_<state> cells that are set (quadnav observe writes a state's share of the null space
    where the state is part of it), in the file's state order; "" where W has full rank. None for a
    file from before those columns."""
    cols = [(c, c[len("unobservable_"):]) for c in obs.columns if c.startswith("unobservable_")]
    if not cols:
        return None
    label = {col: lab for col, lab, _, _ in states}
    names = []
    for i in range(len(obs)):
        names.append(", ".join(label.get(state, state) for c, state in cols if np.isfinite(obs[c][i])))
    return names


def plot_observability(w, obs, kind):
    thesis = "H-4" if kind == "full" else "F-4"
    fig, axes = new_figure(2, 1, f"observability of the linearised filter along the flight (as thesis {thesis})")
    t = obs["t_s"]
    rank = obs["rank"]
    n = int(np.nanmax(obs["states"])) if obs.has("states") else None
    ax = axes[0, 0]
    ax.step(t, rank, where="post", color="tab:blue", label="rank of W")
    # Where W loses rank, the states of its null space, one colour per direction (most time first).
    names = unobservable_names(obs, FULL_STATES)
    deficient = int(np.sum(rank < n)) if n else 0
    note = f"Rank below {n} at {deficient} of {len(t)} points." if n else None
    if names is None and deficient:
        note += " observability.csv names no unobservable direction (written before quadnav observe did)."
    if names is not None:
        dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
        by_set = {}
        for i, name in enumerate(names):
            if name:
                by_set.setdefault((int(rank[i]), name), []).append(i)
        ordered = sorted(by_set.items(), key=lambda kv: -len(kv[1]))
        if ordered:
            note += " Unobservable there: " + "; ".join(
                f"{name} (rank {r}, {len(rows)} points, {fmt_num(t[rows[0]], 4)}–{fmt_num(t[rows[-1]], 4)} s)"
                for (r, name), rows in ordered) + "."
        for k, ((r, name), rows) in enumerate(ordered[:len(UNOBSERVABLE_COLOURS)]):
            mask = np.zeros(len(t), dtype=bool)
            mask[rows] = True
            for a, b in spans(t, mask, 1.5 * dt):
                ax.axvspan(a, b, color=UNOBSERVABLE_COLOURS[k], alpha=0.2, lw=0,
                           label=f"rank {r}, unobservable: {name}")
        if len(ordered) > len(UNOBSERVABLE_COLOURS):
            rest = sum(len(v) for _, v in ordered[len(UNOBSERVABLE_COLOURS):])
            ax.text(0.005, 0.03, f"{rest} more points in {len(ordered) - len(UNOBSERVABLE_COLOURS)} other directions",
                    transform=ax.transAxes, fontsize=7, color="0.35")
    if n:
        ax.axhline(n, color="k", ls="--", lw=0.8, label=f"states = {n} (observable)")
        ax.set_ylim(min(np.nanmin(rank), n) - 1.5, n + 0.8)
    ax.yaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    ax.set_ylabel("rank W (6-19) [-]")
    ax.grid(True, alpha=0.3)
    ax = axes[1, 0]
    c = obs["condition"]
    inf = np.isnan(c)
    if not inf.all():
        with np.errstate(divide="ignore", invalid="ignore"):
            ax.plot(t, np.log10(c), color="tab:red", lw=0.8, label="log10 condition number")
    if inf.all():
        ax.text(0.5, 0.5, "σ_min = 0 at every point: the condition number is infinite", transform=ax.transAxes,
                ha="center", va="center", fontsize=10, color="0.3")
        ax.set_yticks([])
    elif inf.any():
        ax.plot(t[inf], np.full(inf.sum(), np.nanmax(np.log10(c))), "x", color="k", label="σ_min = 0 (infinite)")
    ax.set_ylabel("log10 condition number of W [-]")
    ax.set_xlabel("t [s]")
    ax.grid(True, alpha=0.3)
    finish(fig)
    figure_legend(fig, ncol=4)
    w.figure(fig, "observability", f"Observability rank and condition number over time (thesis {thesis})", note)


def room_box(ax, room, view):
    """The room's twelve edges, each clipped to the view ((lo, hi) in x, y and height): the walls,
    floor and ceiling near the track, none drawn outside the axes."""
    size = (room[0], room[1], room[2])
    for axis in range(3):  # the edges along this axis
        others = [k for k in range(3) if k != axis]
        lo, hi = max(0.0, view[axis][0]), min(size[axis], view[axis][1])
        if lo >= hi:
            continue
        for a in (0.0, size[others[0]]):
            for b in (0.0, size[others[1]]):
                if not (view[others[0]][0] <= a <= view[others[0]][1] and view[others[1]][0] <= b <= view[others[1]][1]):
                    continue
                p = [[0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]
                p[axis] = [lo, hi]
                p[others[0]] = [a, a]
                p[others[1]] = [b, b]
                ax.plot(*p, color="0.45", lw=1.0, label="room walls")


TRACK_MARGIN_M = 0.5  # rows further outside the room than this are not drawn (a diverged estimate)


def track_points(tab, room, cols=("x_m", "y_m", "z_m")):
    """x, y and height (-z) of a table's rows, NaN where a row lies more than TRACK_MARGIN_M outside the
    room (so that a divergence does not shrink the room to a dot), and how many rows that hid."""
    x, y, h = tab[cols[0]], tab[cols[1]], -tab[cols[2]]
    inside = np.ones(len(x), dtype=bool)
    for v, size in ((x, room[0]), (y, room[1]), (h, room[2])):
        with np.errstate(invalid="ignore"):
            inside &= ~((v < -TRACK_MARGIN_M) | (v > size + TRACK_MARGIN_M))
    hidden = int(np.sum(~inside & np.isfinite(x + y + h)))
    return np.where(inside, x, np.nan), np.where(inside, y, np.nan), np.where(inside, h, np.nan), hidden


def track_lines(truth, est, commands, room):
    """(label, x, y, height, colour, width, style) of each track the figures draw, and its first and
    last drawn rows for the start and end markers. Height = -z (NED z is down)."""
    tracks = []
    for name, tab, colour, lw, ls, cols in (
            ("truth", truth, "tab:blue", 1.4, "-", ("x_m", "y_m", "z_m")),
            ("estimate", est, "tab:red", 0.7, "-", ("x_m", "y_m", "z_m")),
            ("commanded", commands, "0.3", 0.8, "--", ("x_d_m", "y_d_m", "z_d_m"))):
        if tab is None or not tab.has(*cols):
            continue
        x, y, h, hidden = track_points(tab, room, cols)
        if not np.isfinite(x).any():
            continue
        label = name + (f" ({hidden} rows outside the room not drawn)" if hidden else "")
        tracks.append((label, x, y, h, colour, lw, ls))
    return tracks


def track_view(tracks, room):
    """The part of the room the figures show, (lo, hi) in x, y and height: the tracks' extent with a
    margin (15 % of the largest extent, at least 0.2 m), reaching out to a wall, the floor or the
    ceiling when that is within 0.3 m of it, never beyond a wall the tracks stay inside of, never more
    than TRACK_MARGIN_M outside the room."""
    x = np.concatenate([t[1] for t in tracks])
    y = np.concatenate([t[2] for t in tracks])
    h = np.concatenate([t[3] for t in tracks])
    lows, highs = [np.nanmin(v) for v in (x, y, h)], [np.nanmax(v) for v in (x, y, h)]
    pad = max(0.15 * max(b - a for a, b in zip(lows, highs)), 0.2)
    view = []
    for a, b, size in zip(lows, highs, room):
        lo, hi = a - pad, b + pad
        # Inside the room the view stops at its wall (reaching out to it when near); a track outside
        # it gets its margin, up to TRACK_MARGIN_M.
        lo = 0.0 if a >= 0.0 and lo < 0.3 else max(lo, -TRACK_MARGIN_M)
        hi = size if b <= size and hi > size - 0.3 else min(hi, size + TRACK_MARGIN_M)
        view.append((lo, hi))
    return view


def ends(v):
    """Indices of the first and the last finite value of v."""
    ok = np.flatnonzero(np.isfinite(v))
    return ok[0], ok[-1]


def end_markers(ax, tracks, coords):
    """A circle at each track's first drawn row and a square at its last, in the track's colour;
    `coords` picks the plotted coordinates from (x, y, height)."""
    for label, x, y, h, colour, _, _ in tracks:
        a, b = ends(x)
        for i, marker in ((a, "o"), (b, "s")):
            ax.plot(*[[c[i]] for c in coords(x, y, h)], marker=marker, ms=8, color=colour, mec="k", mew=0.8, ls="none")
    # One legend entry per marker shape, in black (the colours are the tracks').
    ax.plot([], [], "o", ms=8, mfc="w", mec="k", label="start")
    ax.plot([], [], "s", ms=8, mfc="w", mec="k", label="end")


def emptiest_corner(tracks, coords, bx, by, width, height):
    """The inset's [x0, y0, width, height] in axes fractions at the corner of the view (bx, by) that
    the fewest track points fall in."""
    pts = [coords(x, y, h) for _, x, y, h, _, _, _ in tracks]
    fa = (np.concatenate([p[0] for p in pts]) - bx[0]) / (bx[1] - bx[0])
    fb = (np.concatenate([p[1] for p in pts]) - by[0]) / (by[1] - by[0])
    corners = [(x0, y0) for y0 in (0.98 - height, 0.02) for x0 in (0.98 - width, 0.02)]
    with np.errstate(invalid="ignore"):
        counts = [int(np.sum((fa >= x0) & (fa <= x0 + width) & (fb >= y0) & (fb <= y0 + height))) for x0, y0 in corners]
    x0, y0 = corners[int(np.argmin(counts))]
    return [x0, y0, width, height]


def plot_track(w, truth, est, commands, room):
    """3-D track in the room (I-5) and a top and side view: the room's walls as the axes' limits,
    the same scale on every axis, start and end of every track marked."""
    tracks = track_lines(truth, est, commands, room)
    if not [t for t in tracks if not t[0].startswith("commanded")]:
        return
    fig = plt.figure(figsize=FIG_SIZE_IN, dpi=FIG_DPI)
    fig.suptitle(f"3-D track (as thesis I-5) zoomed to the flight, in the {room[0]:g} × {room[1]:g} × {room[2]:g} m "
                 "room (its edges grey where in view); height = -z", y=0.985)
    view = track_view(tracks, room)
    # The whole figure for the one axes; its box has the view's proportions (one scale on every axis).
    ax = fig.add_axes([0.0, 0.03, 1.0, 0.88], projection="3d")
    room_box(ax, room, view)
    for label, x, y, h, colour, lw, ls in tracks:
        # The estimate under the truth: it is the noisier line.
        ax.plot(x, y, h, color=colour, lw=lw, ls=ls, label=label, zorder=3 if label.startswith("truth") else 2)
    end_markers(ax, tracks, lambda x, y, h: (x, y, h))
    ax.set_xlim(*view[0])
    ax.set_ylim(*view[1])
    ax.set_zlim(*view[2])
    ax.set_box_aspect([b - a for a, b in view], zoom=1.05)
    ax.set_xlabel("x (north) [m]")
    ax.set_ylabel("y (east) [m]")
    ax.set_zlabel("height -z [m]")
    figure_legend(fig)
    w.figure(fig, "track3d", "3-D track in the room box (thesis I-5)")

    # The top and the side view zoomed to the tracks (they fill their axes), each with the room's
    # walls where they come into view and, in a corner, the whole room with the zoomed part framed.
    views = ((lambda x, y, h: (y, x), (room[1], room[0]), ("y (east) [m]", "x (north) [m]"), "top view"),
             (lambda x, y, h: (x, h), (room[0], room[2]), ("x (north) [m]", "height -z [m]"), "side view from the west"))
    boxes = [(view[1], view[0]), (view[0], view[2])]
    fig, axes = plt.subplots(1, 2, figsize=FIG_SIZE_IN, dpi=FIG_DPI, squeeze=False,
                             gridspec_kw={"width_ratios": [bx[1] - bx[0] for bx, _ in boxes]})
    fig.suptitle(f"the track from above (x north up, y east right) and from the west, zoomed to it in the "
                 f"{room[0]:g} × {room[1]:g} × {room[2]:g} m room; inset: the view in the room", y=0.985)
    for ax, (coords, (wx, wy), (lx, ly), name), (bx, by) in zip(axes[0], views, boxes):
        walls = ([0, 0, wx, wx, 0], [0, wy, wy, 0, 0])
        ax.plot(*walls, color="0.45", lw=1.5, label="room walls")
        for label, x, y, h, colour, lw, ls in tracks:
            ax.plot(*coords(x, y, h), color=colour, lw=max(lw, 0.8), ls=ls, label=label)
        end_markers(ax, tracks, coords)
        seen = (min(bx[1], wx) - max(bx[0], 0.0)) * (min(by[1], wy) - max(by[0], 0.0)) / (wx * wy)
        if seen < 0.5:  # the view shows less than half the room: the inset shows where it lies
            inset = ax.inset_axes(emptiest_corner(tracks, coords, bx, by, 0.2,
                                                  0.2 * wy / wx * (bx[1] - bx[0]) / (by[1] - by[0])))
            inset.plot(*walls, color="0.45", lw=1.5)
            for _, x, y, h, colour, _, ls in tracks:
                inset.plot(*coords(x, y, h), color=colour, lw=0.6, ls=ls)
            inset.add_patch(matplotlib.patches.Rectangle((bx[0], by[0]), bx[1] - bx[0], by[1] - by[0], fill=False,
                                                         ec="k", lw=0.8, ls=":"))
            inset.set_xlim(-0.01 * wx, 1.01 * wx)
            inset.set_ylim(-0.01 * wy, 1.01 * wy)
            inset.set_aspect("equal")
            inset.set_axis_off()
        ax.set_xlim(*bx)
        ax.set_ylim(*by)
        ax.set_aspect("equal")
        ax.set_xlabel(lx)
        ax.set_ylabel(ly)
        ax.set_title(name, fontsize=9)
        ax.grid(True, alpha=0.3)
    fig.subplots_adjust(left=0.05, right=0.99, bottom=0.06, top=0.9, wspace=0.12)
    figure_legend(fig)
    w.figure(fig, "topview", "Top and side view of the track in the room")


ROTOR_STYLES = (("tab:blue", "-"), ("tab:orange", "--"), ("tab:green", "-."), ("tab:purple", ":"))


def plot_four(ax_mean, ax_diff, t, series, name, unit, commands=None):
    """Four rotors' nearly equal signals told apart: their mean (with the commands' mean, dashed) in
    one panel, each rotor's difference from the mean, in its own colour and line style, in the next."""
    v = np.stack(series)
    mean = np.nanmean(v, axis=0)
    ax_mean.plot(t, mean, color="k", lw=0.9, label="mean of the four rotors")
    if commands is not None:
        ax_mean.plot(t, np.nanmean(np.stack(commands), axis=0), color="0.5", lw=0.8, ls="--", label="mean of the commands")
    ax_mean.set_ylabel(f"mean {name} [{unit}]")
    for i, (row, (colour, ls)) in enumerate(zip(v, ROTOR_STYLES)):
        ax_diff.plot(t, row - mean, color=colour, ls=ls, lw=0.9, label=f"rotor {i + 1}")
    ax_diff.axhline(0.0, color="0.5", lw=0.6)
    ax_diff.set_ylabel(f"{name} − mean [{unit}]")


def plot_commands(w, cmd):
    fig, axes = new_figure(4, 2, "control commands (4-2 ... 4-10), rotor speeds and motor voltages")
    t = cmd["t_s"]
    ax = axes[0, 0]
    if cmd.has("U1_N"):
        ax.plot(t, cmd["U1_N"], lw=0.8, color="tab:gray", label="U1")
    ax.set_ylabel("U1 thrust [N]")
    ax = axes[0, 1]
    # Colours unlike the rotors' (ROTOR_STYLES): the figure has one legend.
    for c, lab, colour in (("U2_N", "U2", "tab:cyan"), ("U3_N", "U3", "tab:olive")):
        if cmd.has(c):
            ax.plot(t, cmd[c], lw=0.8, label=lab, color=colour)
    ax.set_ylabel("U2, U3 [N]")
    ax = axes[1, 0]
    if cmd.has("U4_N_m"):
        ax.plot(t, cmd["U4_N_m"], lw=0.8, color="tab:brown", label="U4")
    ax.set_ylabel("U4 yaw moment [N m]")
    ax = axes[1, 1]
    for c, lab, colour in (("phi_d_rad", "φ_d", "tab:pink"), ("theta_d_rad", "θ_d", "tab:red"),
                           ("psi_d_rad", "ψ_d", "darkgoldenrod")):
        if cmd.has(c):
            ax.plot(t, cmd[c] * DEG, lw=0.8, label=lab, color=colour)
    ax.set_ylabel("commanded attitude [deg]")
    rotors = range(1, 5)
    if all(cmd.has(f"omega_{i}_rad_s") for i in rotors):
        commanded = [cmd[f"omega_cmd_{i}_rad_s"] for i in rotors] if all(cmd.has(f"omega_cmd_{i}_rad_s") for i in rotors) else None
        plot_four(axes[2, 0], axes[2, 1], t, [cmd[f"omega_{i}_rad_s"] for i in rotors], "rotor speed", "rad/s", commanded)
    if all(cmd.has(f"u_motor_{i}_V") for i in rotors):
        plot_four(axes[3, 0], axes[3, 1], t, [cmd[f"u_motor_{i}_V"] for i in rotors], "motor voltage", "V")
    for a in axes.flat:
        a.grid(True, alpha=0.3)
    for a in axes[-1]:
        a.set_xlabel("t [s]")
    finish(fig)
    figure_legend(fig, ncol=9)
    w.figure(fig, "commands", "Control commands U1..U4, commanded attitude, rotor speeds and motor voltages (mean and each rotor's difference)")


# One colour per channel name across a figure's panels, so that one legend names them all: the
# triads' axes alike in every sensor, each IR ranger, battery and RC its own.
CHANNEL_COLOURS = {"x": "tab:blue", "y": "tab:orange", "z": "tab:green",
                   "X1": "tab:red", "X2": "tab:purple", "Y1": "tab:brown", "Y2": "tab:pink", "Z1": "tab:gray",
                   "Z2": "tab:olive", "battery": "tab:cyan", "RC throttle": "k", "RC roll": "navy",
                   "RC pitch": "goldenrod", "RC yaw": "darkseagreen"}


def channel_name(col):
    """The legend's name of a sensors.csv or raw.csv column: the triad's axis, the IR ranger, or
    battery / RC and its channel."""
    parts = col.split("_")
    if parts[0] in ("gyro", "acc", "mag"):
        return parts[1]
    if parts[0] == "ir":
        return parts[1].upper()
    if parts[0] == "rc":
        return "RC " + parts[1]
    return col


def plot_channel_groups(w, tab, groups, stem, title, caption):
    """One panel per group of channels ((name, columns, scale, unit)), every channel coloured by its
    name, one legend for the figure, y-limits that a few corrupted samples cannot flatten."""
    groups = [g for g in groups if g[1]]
    if not groups:
        return False
    fig, axes = new_figure(len(groups), 1, title)
    t = tab["t_s"]
    for ax, (name, cols, scale, unit) in zip(axes[:, 0], groups):
        for c in cols:
            v = tab[c]
            ok = ~np.isnan(v)
            label = channel_name(c)
            ax.plot(t[ok], v[ok] * scale, lw=0.6, label=label, color=CHANNEL_COLOURS.get(label))
        robust_ylim(ax)
        ax.set_ylabel(f"{name} [{unit}]")
        ax.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("t [s]")
    finish(fig)
    figure_legend(fig, ncol=14)
    w.figure(fig, stem, caption)
    return True


def plot_signals(w, tab, stem, title, caption):
    """Sensor signals in SI (sensors.csv: simulated or calibrated)."""
    def unit(cols, default):
        return default or (cols[0].split("_", 2)[2] if cols and cols[0].count("_") >= 2 else "-")
    groups = []
    for name, prefix, scale, default in (("gyro", "gyro_", DEG, "deg/s"), ("accelerometer", "acc_", 1.0, "m/s²"),
                                         ("magnetometer", "mag_", 1.0, None), ("IR range", "ir_", 1.0, "m")):
        cols = [c for c in tab.columns if c.startswith(prefix)]
        groups.append((name, cols, scale, unit(cols, default)))
    return plot_channel_groups(w, tab, groups, stem, title, caption)


def plot_raw(w, raw):
    groups = [
        ("gyro", ["gyro_x", "gyro_y", "gyro_z"]),
        ("accelerometer", ["acc_x", "acc_y", "acc_z"]),
        ("magnetometer", ["mag_x", "mag_y", "mag_z"]),
        ("IR", [c for c in raw.columns if c.startswith("ir_")]),
        ("battery and RC", ["battery", "rc_throttle", "rc_roll", "rc_pitch", "rc_yaw"]),
    ]
    groups = [(g, [c for c in cols if raw.has(c)], 1.0, "counts") for g, cols in groups]
    return plot_channel_groups(w, raw, groups, "raw", "raw downlink values (table 8-2) (as thesis C-1)",
                               "Raw downlink counts (thesis C-1)")


# --------------------------------------------------------------------------------------------
# report.md


def fmt_num(v, digits=4):
    if v is None:
        return "-"
    try:
        v = float(v)
    except (TypeError, ValueError):
        return str(v)
    if not math.isfinite(v):
        return "-"
    return f"{v:.{digits}g}"


VERDICT_MEANING = {
    "ok": "Nothing in the run's checks says the estimate cannot be trusted.",
    "degraded": "The estimate is usable with care: a state group was invalid for a while, the fault "
                "handling acted, or a consistency check was exceeded for a stretch (the reasons are below).",
    "invalid": "The estimate cannot be trusted (the reasons are below): do not read the figures as the "
               "filter's accuracy.",
}


# The unit a summary.json key's suffix names (docs/log-format.md: units carried in names).
KEY_UNITS = (("_m_s2", "m/s²"), ("_rad_s", "rad/s"), ("_m_s", "m/s"), ("_rad", "rad"), ("_deg", "deg"), ("_m", "m"),
             ("_s", "s"))


def key_unit(key):
    return next((unit for suffix, unit in KEY_UNITS if key.endswith(suffix)), "-")


def md_cell(text):
    return str(text).replace("|", "\\|").replace("\n", " ") or "-"


def verdict_section(holder, whose, validity):
    """report.md's verdict: the verdict, the profile, what it means for the figures, the reasons,
    the events (time, what, why) and the invalid intervals of each state group. `holder` is the
    summary.json object with `verdict` (an estimate's, or a simulate's `estimation`), or None."""
    verdict = (holder or {}).get("verdict")
    if not isinstance(verdict, str):
        text = ("summary.json has no `verdict` (a log older than issue 14, or no summary.json): nothing in "
                "this run says whether the estimate can be trusted.")
        if validity is not None and not validity.spans:
            text += " estimate.csv has no validity columns either: the figures shade nothing."
        return [f"## Verdict of {whose}: no verdict recorded\n", text + "\n"] + validity_lines(validity)
    detail = holder.get("verdict_detail") or {}
    md = [f"## Verdict of {whose}: {verdict}\n",
          f"**Verdict: {verdict}** ({holder.get('profile', 'unrecorded')} profile). "
          f"{VERDICT_MEANING.get(verdict, 'This report does not know that verdict.')}\n"]
    if validity is not None and verdict != "ok":
        if validity.any_invalid():
            md.append("In the time-series figures below (states, errors) grey spans mark where a state group "
                      "(position, velocity, attitude) was invalid: what is drawn there is what the filter "
                      "computed, not a usable estimate. The 3-D track and the top view draw every row of the "
                      "estimate, the invalid ones included, and every RMSE and NEES in this report counts "
                      "every scored row, invalid or not.\n")
        elif validity.spans:
            md.append("No state group was flagged invalid, so the figures shade nothing: the verdict comes from "
                      "the reasons below (a consistency check, the fault handling), which no shading shows.\n")
        else:
            md.append("estimate.csv has no validity columns: the figures shade nothing.\n")
    reasons = detail.get("reasons") or []
    if reasons:
        md.append("Reasons:\n\n" + "\n".join(f"- {r}" for r in reasons) + "\n")
    events = detail.get("events") or []
    count = detail.get("event_count", len(events))
    if events:
        md.append("| t [s] | what | why |\n| ---: | --- | --- |")
        for e in events:
            t = e.get("t_s")
            t = f"{t:.3f}" if isinstance(t, (int, float)) else "-"
            md.append(f"| {t} | {md_cell(e.get('what', ''))} | {md_cell(e.get('why', ''))} |")
        md.append("")
        if isinstance(count, int) and count > len(events):
            md.append(f"The first {len(events)} of {count} events (summary.json keeps the first {len(events)}).\n")
    elif verdict != "ok":
        md.append("No events recorded.\n")
    return md + validity_lines(validity)


def validity_lines(validity):
    """Per state group with a validity column: its invalid time and intervals (the shaded spans)."""
    if validity is None or not validity.spans:
        return []
    if not validity.any_invalid():
        groups = list(validity.spans)
        names = ", ".join(groups[:-1]) + " and " + groups[-1] if len(groups) > 1 else groups[0]
        return [f"From estimate.csv's validity columns: {names} valid at every row.\n"]
    lines = []
    for g, spans in validity.spans.items():
        if not spans:
            lines.append(f"- {g} valid at every row")
            continue
        shown = ", ".join(f"{a:.3f}–{b:.3f} s" for a, b in spans[:5]) + (", …" if len(spans) > 5 else "")
        lines.append(f"- {g} invalid for {validity.invalid_s(g):.3f} s of {validity.duration_s:.3f} s in "
                     f"{len(spans)} interval{'s' if len(spans) != 1 else ''} ({shown})")
    return ["From estimate.csv's validity columns:\n\n" + "\n".join(lines) + "\n"]


def summary_tables(summary, sim_summary, calib, decode_errors, ref_path, rel=lambda p: p):
    md = []
    if summary:
        md.append(f"## Estimate: {summary.get('filter', '?')} filter\n")
        md.append(f"{summary.get('rows', '?')} rows, {summary.get('scored_rows', '?')} scored against "
                  f"`{ref_path or 'no reference'}`, {summary.get('skipped_input_rows', 0)} input rows skipped.\n")
        # Names and units as summary.json has them: the key, its value, the unit its suffix names.
        rm = summary.get("rmse", {})
        if rm:
            md.append("| state | summary.json `rmse` key | RMSE | unit |\n| --- | --- | ---: | --- |")
            for col, label, _, _ in FULL_STATES:
                if col in rm:
                    md.append(f"| {label} | `{col}` | {fmt_num(rm[col])} | {key_unit(col)} |")
            md.append("")
        agg = summary.get("rmse_summary", {})
        if agg:
            # The attitude RMSE is the error's whole angle (BROAD metric) in every command; the Euler
            # angles' RMS is shown as what it is (older summaries: attitude_rad).
            meaning = {"position_m": "position (3-D)", "attitude_total_rad": "attitude (the error's whole angle, BROAD metric)",
                       "attitude_total_deg": "the same in degrees", "euler_rms_rad": "Euler angles (RMS of the 3)",
                       "attitude_rad": "Euler angles (RMS of the 3)", "attitude_heading_rad": "heading",
                       "attitude_inclination_rad": "inclination"}
            md.append("| aggregate | summary.json `rmse_summary` key | RMSE | unit |\n| --- | --- | ---: | --- |")
            for key, v in agg.items():
                md.append(f"| {meaning.get(key, key.replace('_', ' '))} | `{key}` | "
                          f"{fmt_num(v if isinstance(v, (int, float)) else None)} | {key_unit(key)} |")
            md.append("")
        nees = summary.get("nees", {})
        if nees:
            md.append(f"Mean NEES (`nees.mean`) {fmt_num(nees.get('mean'))} over {nees.get('dof')} states "
                      f"(95 % bounds of a consistent filter, `lower_95` … `upper_95`: [{fmt_num(nees.get('lower_95'))}, "
                      f"{fmt_num(nees.get('upper_95'))}]).\n")
        meas = summary.get("measurements", {})
        if meas:
            md.append("| summary.json `measurements` | `accepted` | `rejected` | `invalid` | `mean_nis` | `dof` | "
                      "[`nis_lower_95`, `nis_upper_95`] |\n"
                      "| --- | ---: | ---: | ---: | ---: | ---: | --- |")
            for k, m in meas.items():
                md.append(f"| {k} | {m.get('accepted')} | {m.get('rejected')} | {m.get('invalid')} | "
                          f"{fmt_num(m.get('mean_nis'))} | {m.get('dof')} | "
                          f"[{fmt_num(m.get('nis_lower_95'))}, {fmt_num(m.get('nis_upper_95'))}] |")
            md.append("")
    if sim_summary:
        md.append(f"## Simulation: {sim_summary.get('scenario', '?')} ({sim_summary.get('source', '?')})\n")
        tr = sim_summary.get("tracking", {})
        cn = sim_summary.get("counts", {})
        md.append("| quantity (summary.json key) | value | unit |\n| --- | ---: | --- |")
        est_loop = sim_summary.get("estimation")
        rows = [("duration_s", sim_summary.get("duration_s")), ("seed", sim_summary.get("seed", "-")),
                ("model", sim_summary.get("model", "-")), ("fly_on", sim_summary.get("fly_on", "-"))]
        if isinstance(est_loop, dict):
            rows += [("estimation.position_rmse_m", est_loop.get("position_rmse_m")),
                     ("estimation.attitude_rmse_deg", est_loop.get("attitude_rmse_deg"))]
        rows += [(f"tracking.{k}", tr.get(k)) for k in ("rms_m", "max_m", "final_error_m")]
        for key, v in rows:
            shown = fmt_num(v) if isinstance(v, (int, float)) and not isinstance(v, bool) and key != "seed" else (v if v is not None else "-")
            md.append(f"| `{key}` | {shown} | {key_unit(key)} |")
        for k, v in cn.items():
            md.append(f"| `counts.{k}` | {v} | - |")
        md.append("")
    if calib:
        md.append("## Calibration\n")
        source = calib.get('source', '?')
        if isinstance(source, str) and os.path.isabs(source):
            source = rel(source)  # relative to the report, as its inputs
        md.append(f"Source `{source}`: {calib.get('rows_in', '?')} rows in, "
                  f"{calib.get('rows_out', '?')} out, {calib.get('faulty_samples', 0)} faulty samples; "
                  f"static segment: {calib.get('static_segment', {}).get('mode', '?')}.\n")
    if decode_errors:
        packs = decode_errors.get("packs", {})
        errs = decode_errors.get("decoder_errors", {})
        md.append("## Telemetry decode\n")
        md.append(f"{decode_errors.get('bytes', '?')} bytes, {decode_errors.get('frames_ok', '?')} frames ok; "
                  f"{packs.get('records', '?')} records ({packs.get('complete', '?')} complete, "
                  f"{packs.get('partial', '?')} partial, {packs.get('lost', '?')} lost).\n")
        if errs:
            md.append("| decoder error | count |\n| --- | ---: |")
            for k, v in errs.items():
                md.append(f"| {k.replace('_', ' ')} | {v} |")
            md.append("")
    return md


# --------------------------------------------------------------------------------------------


def main():
    global FIG_DPI
    ap = argparse.ArgumentParser(description="Figures and report.md of a quadnav run directory")
    ap.add_argument("dir")
    ap.add_argument("--out", help="output directory (default: DIR/report)")
    ap.add_argument("--reference", help="truth.csv or reference.csv the estimate is compared with")
    ap.add_argument("--sensors", help="sensors.csv the estimate was run on (for the measurement figure)")
    ap.add_argument("--room", default="4,4,4", help="room size x,y,z [m] (default 4,4,4, App. A-2)")
    ap.add_argument("--room-source", default="the App. A-2 default",
                    help="where the room came from, for report.md (quadnav report passes the log's metadata)")
    ap.add_argument("--room-fallback", action="store_true",
                    help="--room is only a default: take the room an estimate ran with (summary.json's setup.room_m) first")
    ap.add_argument("--dpi", type=int, default=FIG_DPI, help=f"pixels per inch of the {FIG_SIZE_IN[0]:g} x "
                    f"{FIG_SIZE_IN[1]:g} in figures (default {FIG_DPI})")
    ap.add_argument("--no-pdf", action="store_true", help="PNG only")
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args()

    if not 20 <= a.dpi <= 600:
        raise BadInput(f"--dpi: expected 20 ... 600, got {a.dpi}")
    FIG_DPI = a.dpi
    d = a.dir
    if not os.path.isdir(d):
        raise BadInput(f"{d}: not a directory")
    try:
        room = [float(v) for v in a.room.split(",")]
        if len(room) != 3 or not all(math.isfinite(v) and v > 0 for v in room):
            raise ValueError
    except ValueError:
        raise BadInput(f"--room: expected three positive sizes x,y,z in metres, got '{a.room}'") from None

    def here(name):
        p = os.path.join(d, name)
        return p if os.path.isfile(p) else None

    parent = os.path.dirname(os.path.abspath(d))

    def near(name):
        """DIR/name, else the parent's (the demo's layout: out/default/{truth.csv, full/})."""
        p = here(name)
        if p:
            return p, "in DIR"
        q = os.path.join(parent, name)
        return (q, "in DIR/..") if os.path.isfile(q) else (None, None)

    estimate_p, summary_p = here("estimate.csv"), here("summary.json")
    summary = read_json(summary_p) if summary_p else None
    ran_in = ((summary or {}).get("setup") or {}).get("room_m") if isinstance(summary, dict) else None
    if a.room_fallback and isinstance(ran_in, list) and len(ran_in) == 3 and all(
            isinstance(v, (int, float)) and math.isfinite(v) and v > 0 for v in ran_in):
        room = [float(v) for v in ran_in]
        a.room_source = f"the room the estimate ran with, summary.json's setup.room_m; {a.room_source} otherwise"
    is_estimate = estimate_p is not None
    est_summary = summary if (is_estimate and summary and "filter" in summary) else None
    sim_summary = summary if (summary and "scenario" in summary) else None
    calib_p, decode_p = here("calibration.json"), here("errors.json")

    truth_p = here("truth.csv")
    ref_p, ref_how = None, None
    if is_estimate:
        if a.reference:
            ref_p, ref_how = a.reference, "--reference"
            if not os.path.isfile(ref_p):
                raise BadInput(f"{ref_p}: reference not found (--reference)")
        elif est_summary and isinstance(est_summary.get("reference"), str) and os.path.isfile(est_summary["reference"]):
            ref_p, ref_how = est_summary["reference"], "summary.json"
        else:
            for name in ("truth.csv", "reference.csv"):
                ref_p, ref_how = near(name)
                if ref_p:
                    break
    sensors_p = None
    if a.sensors:
        sensors_p = a.sensors
        if not os.path.isfile(sensors_p):
            raise BadInput(f"{sensors_p}: sensors file not found (--sensors)")
    elif is_estimate and est_summary and isinstance(est_summary.get("sensors"), str) and os.path.isfile(est_summary["sensors"]):
        sensors_p = est_summary["sensors"]
    elif is_estimate:
        sensors_p, _ = near("sensors.csv")
    else:
        sensors_p = here("sensors.csv")
    raw_p = here("raw.csv")
    if raw_p is None and calib_p:
        src = read_json(calib_p).get("source")
        if isinstance(src, str) and os.path.isfile(src):
            raw_p = src
    commands_p = here("commands.csv") or (near("commands.csv")[0] if is_estimate else None)
    obs_p = here("observability.csv")

    known = [p for p in (estimate_p, truth_p, commands_p, sensors_p, raw_p, obs_p, calib_p) if p]
    if not known:
        raise BadInput(f"{d}: nothing to report (no estimate.csv, truth.csv, commands.csv, sensors.csv, "
                       "raw.csv or observability.csv)")

    out = a.out or os.path.join(d, "report")
    try:
        os.makedirs(out, exist_ok=True)
    except OSError as e:
        raise BadInput(f"{out}: cannot create the output directory: {e.strerror}") from None
    w = Writer(out, a.quiet, pdf=not a.no_pdf)
    if not a.quiet:
        print(f"report of {d} -> {out}")

    est = Table(estimate_p) if estimate_p else None
    kind = (est_summary or {}).get("filter") or ("full" if est is not None and est.has("x_m") else "ahrs")
    ref = Table(ref_p) if ref_p else None
    truth = Table(truth_p) if truth_p else (ref if ref is not None and ref.has("x_m") else None)
    commands = Table(commands_p) if commands_p else None
    sensors = Table(sensors_p) if sensors_p else None
    for tab in (est, ref, truth, commands, sensors):
        if tab is not None and len(tab) == 0:
            raise BadInput(f"{tab.path}: no data rows")

    # errors.csv: the run's own scores against the reference, one row per scored row (quadnav estimate).
    errors_p = here("errors.csv") if is_estimate else None
    errs = Table(errors_p) if errors_p else None
    if errs is not None and (len(errs) == 0 or not errs.has("t_s", "nees_attitude")):
        errs = None
    validity = Validity(est) if est is not None else None
    if est is not None:
        plot_states(w, est, ref, kind, validity)
        if ref is not None:
            # Scoring starts after the initialisation window (replay: score_after_s); the running
            # RMSE starts at the first row the summary could have scored.
            plot_errors(w, est, ref, kind, float(est["t_s"][0]), validity)
        if sensors is not None:
            plot_measurements(w, est, sensors, est_summary, kind)
        if errs is not None:
            plot_against_reference(w, est, errs, est_summary)
        plot_consistency(w, est, errs, kind, est_summary)
    elif truth is not None:
        fig_states_truth(w, truth)
    if obs_p:
        plot_observability(w, Table(obs_p), kind if est is not None else "full")
    plot_track(w, truth, est if (est is not None and kind == "full") else None, commands, room)
    if commands is not None and commands.has("t_s"):
        plot_commands(w, commands)
    if raw_p:
        plot_raw(w, Table(raw_p))
    if sensors is not None and est is None:
        if calib_p:
            plot_signals(w, sensors, "calibrated", "calibrated and preprocessed signals (SI) (as thesis C-2)",
                         "Calibrated signals in SI (thesis C-2)")
        else:
            plot_signals(w, sensors, "sensors", "sensor signals (sensors.csv)", "Sensor signals (sensors.csv)")

    if not w.figures:
        raise BadInput(f"{d}: found {', '.join(os.path.basename(p) for p in known)} but nothing to draw from them")

    # Paths relative to the report's own directory: the report and its run move together.
    def rel(p):
        return os.path.relpath(p, out)
    md = [f"# quadnav report: `{rel(d)}`\n"]
    md.append("Inputs: " + ", ".join(f"`{rel(p)}`" for p in known) +
              (f"; reference `{rel(ref_p)}` ({ref_how})" if ref_p else "") + ".\n")
    md.append(f"Room {room[0]:g} × {room[1]:g} × {room[2]:g} m ({a.room_source}).\n")
    md.append(f"Figures are {int(FIG_SIZE_IN[0] * FIG_DPI)} × {int(FIG_SIZE_IN[1] * FIG_DPI)} px PNG"
              + ("" if a.no_pdf else " (with a PDF of each alongside)") + "; the figures draw angles in degrees, everything else in SI; the tables "
              "name each number by its summary.json key, in that key's unit (radians for angles). "
              "Frames: NED room frame, FRD body, Euler 3-2-1 (docs/conventions.md).\n")
    # The verdict: an estimate's, else the in-loop estimate's of a simulate --fly-on estimate run.
    in_loop = sim_summary.get("estimation") if sim_summary else None
    in_loop = in_loop if isinstance(in_loop, dict) and not est_summary else None
    if est is not None or in_loop:
        md.extend(verdict_section(est_summary or in_loop, "the in-loop estimate" if in_loop else "the estimate",
                                  validity))
    md.extend(summary_tables(est_summary, sim_summary, read_json(calib_p) if calib_p else None,
                             read_json(decode_p) if decode_p else None, rel(ref_p) if ref_p else None, rel))
    if errs is not None:
        md.extend(reference_section(est_summary, est, errs))
    md.append("## Figures\n")
    for stem, caption, note in w.figures:
        md.append(f"### {caption}\n\n![{caption}]({stem}.png)\n" + ("" if a.no_pdf else f"\n[PDF]({stem}.pdf)\n") +
                  (f"\n{note}\n" if note else ""))
    w.text("report.md", "\n".join(md) + "\n")
    if not a.quiet:
        print(f"wrote {os.path.join(out, 'report.md')} ({len(w.figures)} figures)")


def fig_states_truth(w, truth):
    states = [s for s in FULL_STATES if truth.has(s[0])]
    if not states:
        return
    rows, cols = grid_for(len(states))
    fig, axes = new_figure(rows, cols, "simulated states (truth.csv)")
    for i, (col, label, scale, unit) in enumerate(states):
        ax = axes.flat[i]
        ax.plot(truth["t_s"], truth[col] * scale, color="tab:blue", lw=0.8)
        robust_ylim(ax)
        ax.set_ylabel(f"{label} [{unit}]")
        ax.grid(True, alpha=0.3)
    finish_grid(fig, axes, len(states))
    w.figure(fig, "states", "True states of the simulated flight (truth.csv)")


if __name__ == "__main__":
    raise_on_signals()  # quadnav forwards SIGTERM/SIGINT here
    try:
        main()
    except BadInput as e:
        fail(str(e))
    except Interrupted as e:
        print(f"report.py: interrupted by signal {e.signum}; no partial file left", file=sys.stderr)
        sys.exit(128 + e.signum)
