#!/usr/bin/python3
"""The error-state full filter on the two semi-real BROAD trials (10, 16 of ../shared/data/broad-ranges):
per-trial table and leave-one-out (issue 15 items 2, 4, 5).

    tools/broad_full_table.py [--build DIR] [--data DIR] [CONFIG]   the table of CONFIG (default configs/real-imu-full.yaml)
    tools/broad_full_table.py [--build DIR] [--data DIR] --loo      leave-one-out over a grid around it
    tools/broad_full_table.py [--build DIR] [--data DIR] --steps    the profile's real-data settings one by one

Each run is `quadnav estimate TRIAL.sensors.csv --reference TRIAL.reference.csv --filter full --window
reference` (the span in which the optical system saw the body, the only one with ranges) with the
trial's room.yaml followed by the config, as docs/estimation.md ("Error-state full filter") gives it;
the figures are those of the run's summary.json (position RMSE, BROAD total attitude, the 3-dof
position and attitude consistency: mean NEES and the share of rows inside one row's 99 % bound, the
verdict), so this script computes no score of its own.

--loo: the grid scales the IMU's white noise (gyro_noise_var and acc_noise_var, C = 50, 100, 200 where
the profile has 100) and sets full.gyro_scale_sigma (0, 0.01, 0.02, 0.04). For each trial, the point that
meets the position targets on the other trial (<= 3 cm, >= 95 % inside, mean NEES >= 1) with the
lowest attitude RMSE there is scored on the held-out trial. 24 runs, about 1 min on 2 cores.
"""

import argparse
import concurrent.futures
import itertools
import json
import os
import re
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TRIALS = {"10": "10_undisturbed_slow_translation_A", "16": "16_undisturbed_fast_translation_B"}
VQF = {"10": 1.80, "16": 0.74}  # published method, default parameters (issue 15)
C_GRID = (50, 100, 200)
SCALE_GRID = (0.0, 0.01, 0.02, 0.04)
VEC = re.compile(r"^(\s*(gyro_noise_var|acc_noise_var): \[)([^\]]*)(\].*)$")


# --steps: the profile with one more of its real-data settings each (docs/estimation.md, "Error-state
# full filter": what it took), as key edits of the profile's text.
STEPS = (("the thesis's hold, IMU as logged, scale 0.02", {"gyro_hold": "previous", "imu_delay_s": "0", "gyro_scale_sigma": "0.02"}),
         ("+ gyro_hold: current", {"imu_delay_s": "0", "gyro_scale_sigma": "0.02"}),
         ("+ imu_delay_s: 0.0024", {"gyro_scale_sigma": "0.02"}),
         ("+ gyro_scale_sigma: 0.01 (the profile)", {}))


def with_keys(text, keys):
    """The profile with each key's value replaced (the key must be in it)."""
    for key, value in keys.items():
        text, n = re.subn(rf"^(\s*{key}:\s*)[^#\s]+", rf"\g<1>{value}", text, flags=re.M)
        if n != 1:
            sys.exit(f"broad_full_table: {key} is not in the profile once")
    return text


def variant(text, c, scale):
    """The profile with its IMU white noise at C = c (the file's is 100) and gyro_scale_sigma = scale."""
    out = []
    for line in text.splitlines():
        m = VEC.match(line)
        if m:
            values = [float(v) * c / 100.0 for v in m.group(3).split(",")]
            line = m.group(1) + ", ".join(f"{v:.6g}" for v in values) + m.group(4)
        if re.match(r"^\s*gyro_scale_sigma:", line):
            line = re.sub(r"gyro_scale_sigma: [0-9.eE+-]+", f"gyro_scale_sigma: {scale:g}", line)
        out.append(line)
    return "\n".join(out) + "\n"


def run(build, data, trial, config_text, work, sensors=None, window="reference"):
    """summary.json of the full filter on one trial with the given config text (on SENSORS instead
    of the trial's sensors.csv when given: tools/broad_timing_probe.py's variants)."""
    stem = os.path.join(data, TRIALS[trial])
    cfg = os.path.join(work, f"{trial}.yaml")
    with open(stem + ".room.yaml", encoding="utf-8") as f:
        room = f.read()
    with open(cfg, "w", encoding="utf-8") as f:
        f.write(room + config_text)
    out = os.path.join(work, "out")
    proc = subprocess.run([os.path.join(build, "apps", "quadnav", "quadnav"), "-q", "estimate", sensors or stem + ".sensors.csv",
                           "--reference", stem + ".reference.csv", "--filter", "full", "--config", cfg, "--out", out]
                          + (["--window", window] if window else []),
                          capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        sys.exit(f"broad_full_table: quadnav estimate on trial {trial} failed ({proc.returncode}): {proc.stderr.strip()}")
    with open(os.path.join(out, "summary.json"), encoding="utf-8") as f:
        return json.load(f)


def figures(s):
    pos = s["consistency"]["position"]
    att = s["consistency"]["attitude"]
    return {"pos_cm": 100.0 * s["rmse_summary"]["position_m"], "pos_nees": pos["mean_nees"], "pos_in": 100.0 * pos["inside_99"],
            "att_deg": s["rmse_summary"]["attitude_total_deg"], "att_nees": att["mean_nees"], "att_in": 100.0 * att["inside_99"],
            "verdict": s["verdict"]}


def position_targets(f):
    return f["pos_cm"] <= 3.0 and f["pos_in"] >= 95.0 and f["pos_nees"] >= 1.0


def row(trial, f):
    return (f"| {trial} | {f['pos_cm']:.1f} cm | {f['pos_nees']:.2f}, {f['pos_in']:.1f} % | {f['att_deg']:.2f} deg "
            f"(VQF {VQF[trial]:.2f}) | {f['att_nees']:.2f}, {f['att_in']:.1f} % | {f['verdict']} |")


HEADER = ("| trial | position RMSE | position NEES, inside 99 % | attitude (BROAD total) | attitude NEES, inside 99 % | verdict |\n"
          "| --- | --- | --- | --- | --- | --- |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config", nargs="?", default=os.path.join(ROOT, "configs", "real-imu-full.yaml"))
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--data", default=os.path.join(os.path.dirname(ROOT), "shared", "data", "broad-ranges"))
    ap.add_argument("--loo", action="store_true")
    ap.add_argument("--steps", action="store_true", help="the profile's real-data settings one by one, with and without --window")
    a = ap.parse_args()
    for t in TRIALS.values():
        if not os.path.isfile(os.path.join(a.data, t + ".sensors.csv")):
            sys.exit(f"broad_full_table: {os.path.join(a.data, t + '.sensors.csv')}: not found (--data)")
    with open(a.config, encoding="utf-8") as f:
        text = f.read()
    if a.steps:
        with tempfile.TemporaryDirectory() as work:
            print("| settings | trial | window | position | attitude (BROAD total) | verdict |\n| --- | --- | --- | --- | --- | --- |")
            for name, keys in STEPS:
                for trial in TRIALS:
                    for window in ("reference", None):
                        f = figures(run(a.build, a.data, trial, with_keys(text, keys), work, window=window))
                        print(f"| {name} | {trial} | {window or 'whole log'} | {f['pos_cm']:.1f} cm | {f['att_deg']:.2f} deg | {f['verdict']} |")
        return
    if not a.loo:
        with tempfile.TemporaryDirectory() as work:
            print(f"{a.config}\n\n{HEADER}")
            for trial in TRIALS:
                print(row(trial, figures(run(a.build, a.data, trial, text, work))))
        return
    points = list(itertools.product(C_GRID, SCALE_GRID))
    jobs = [(p, trial) for p in points for trial in TRIALS]

    def one(job):
        (c, scale), trial = job
        with tempfile.TemporaryDirectory() as work:
            return job, figures(run(a.build, a.data, trial, variant(text, c, scale), work))

    with concurrent.futures.ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as pool:
        results = dict(pool.map(one, jobs))
    print("grid (C, gyro_scale_sigma): per trial position cm / attitude deg / position inside % / attitude inside %")
    for p in points:
        print(f"  C {p[0]:3d}, scale {p[1]:.2f}: " + "; ".join(
            f"{t} {results[(p, t)]['pos_cm']:.1f} / {results[(p, t)]['att_deg']:.2f} / {results[(p, t)]['pos_in']:.1f} / "
            f"{results[(p, t)]['att_in']:.1f}" for t in TRIALS))
    print(f"\nleave-one-out: chosen on the other trial, scored on the held-out one\n\n| held out | C | gyro scale | "
          + HEADER.split("| trial | ", 1)[1].replace("\n| --- |", "\n| --- | --- | --- |", 1))
    for held in TRIALS:
        other = next(t for t in TRIALS if t != held)
        ok = [p for p in points if position_targets(results[(p, other)])]
        if not ok:
            print(f"| {held} | no grid point meets the position targets on trial {other} |")
            continue
        best = min(ok, key=lambda p: results[(p, other)]["att_deg"])
        print(f"| {held} | {best[0]} | {best[1]:.2f} | " + row(held, results[(best, held)]).split("| ", 2)[2])


if __name__ == "__main__":
    main()
