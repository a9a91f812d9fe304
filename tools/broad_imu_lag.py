#!/usr/bin/python3
"""How far the BROAD IMU's samples lag the optical reference, on the four real trials (issue 15;
docs/estimation.md, "Error-state full filter").

    tools/broad_imu_lag.py [--data DIR]   (DIR holds broad/ and broad-ranges/; default ../shared/data)

For each trial, over the rows the reference marks as moving:
- gyro: the optical body rate of each reference step, 2 Im(q_k^-1 q_k+1) / dt (the rate at the
  step's middle, t_k + dt/2), against the gyro read at t_k + dt/2 + d (linear interpolation between
  rows), for d = 0 ... 3 rows: the RMS difference per d and the d where a parabola through the
  smallest three has its minimum;
- accelerometer (the two semi-real trials, whose reference has a position): the velocity change over
  60 rows of the accelerometer turned by the optical attitude plus gravity, against that of the
  optical position (a cubic Savitzky-Golay derivative over 17 rows), with the accelerometer read at
  t + d: the same minimum.
A d > 0 means the sample stamped t describes the motion at t - d. It measures the data; no filter
runs.
"""

import argparse
import os

import numpy as np

from broad_timing_probe import read_columns, rotation

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TRIALS = {"07": "broad/07_undisturbed_fast_rotation_B", "33": "broad/33_disturbed_attached_magnet_2cm",
          "10": "broad-ranges/10_undisturbed_slow_translation_A", "16": "broad-ranges/16_undisturbed_fast_translation_B"}
DT = 0.0035
SHIFTS = np.arange(0.0, 3.001, 0.125)


def vectors(columns, stem):
    """The three columns STEM_x.., STEM_y.., STEM_z.. (e.g. gyro_ -> gyro_x_rad_s ...) as rows."""
    names = [next(n for n in columns if n.startswith(f"{stem}{axis}_")) for axis in "xyz"]
    return np.stack([columns[n] for n in names], 1)


def read_at(a, d):
    """a read d rows later (linear between rows): row k holds a(t_k + d dt); NaN past the end."""
    i, fr = int(np.floor(d)), d - np.floor(d)
    out = np.full_like(a, np.nan)
    n = len(a) - i - 1
    out[:n] = (1 - fr) * a[i:i + n] + fr * a[i + 1:i + 1 + n]
    return out


def minimum(values):
    k = int(np.clip(np.argmin(values), 1, len(values) - 2))
    c = np.polyfit(SHIFTS[k - 1:k + 2], values[k - 1:k + 2], 2)
    return -c[1] / (2 * c[0])


def gyro_lag(s, r):
    q = np.stack([r[c] for c in ("qw", "qx", "qy", "qz")], 1)
    conj = q * np.array([1, -1, -1, -1])
    w0, v0, w1, v1 = conj[:-1, 0], conj[:-1, 1:], q[1:, 0], q[1:, 1:]
    vec = w0[:, None] * v1 + w1[:, None] * v0 + np.cross(v0, v1)  # Im(q_k^-1 q_k+1)
    scal = w0 * w1 - np.sum(v0 * v1, 1)
    rate = np.vstack([2 * vec * np.sign(scal)[:, None] / DT, np.full((1, 3), np.nan)])
    moving = r["moving"] == 1
    gyro = vectors(s, "gyro_")
    rms = []
    for d in SHIFTS:
        e = read_at(gyro, d + 0.5) - rate
        ok = moving & np.all(np.isfinite(e), 1)
        rms.append(np.sqrt(np.mean(e[ok] ** 2)))
    return np.array(rms)


def acc_lag(s, r):
    p = np.stack([r[c] for c in ("x_m", "y_m", "z_m")], 1)
    rot = rotation(np.stack([r[c] for c in ("qw", "qx", "qy", "qz")], 1))
    acc = vectors(s, "acc_")
    half = 8
    t = np.arange(-half, half + 1) * DT
    c = np.linalg.pinv(np.vander(t, 4, increasing=True))[1]
    v = np.stack([np.convolve(p[:, k], c[::-1], mode="same") for k in range(3)], 1)
    moving = r["moving"] == 1
    n = 60
    rms = []
    for d in SHIFTS:
        a = np.einsum("nij,nj->ni", rot, read_at(acc, d)) + np.array([0.0, 0.0, 9.81])
        res = []
        for i in range(half, len(p) - n - half, n):
            if moving[i] and np.all(np.isfinite(v[[i, i + n]])) and np.all(np.isfinite(a[i:i + n])):
                res.append(a[i:i + n].sum(0) * DT - (v[i + n] - v[i]))
        res = np.array(res)
        rms.append(np.sqrt(np.mean((res - res.mean(0)) ** 2)))
    return np.array(rms)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default=os.path.join(os.path.dirname(ROOT), "shared", "data"))
    a = ap.parse_args()
    print("| trial | gyro lag | gyro RMS at 0 / at the lag | accelerometer lag | velocity change RMS at 0 / at the lag |")
    print("| --- | --- | --- | --- | --- |")
    for name, stem in TRIALS.items():
        path = os.path.join(a.data, stem)
        if not os.path.isfile(path + ".sensors.csv"):
            raise SystemExit(f"broad_imu_lag: {path}.sensors.csv: not found (--data)")
        s = read_columns(path + ".sensors.csv")
        r = read_columns(path + ".reference.csv")
        g = gyro_lag(s, r)
        dg = minimum(g)
        cells = [f"{dg:.2f} rows ({1e3 * dg * DT:.1f} ms)", f"{g[0]:.3f} / {np.interp(dg, SHIFTS, g):.3f} rad/s"]
        if "x_m" in r:
            acc = acc_lag(s, r)
            da = minimum(acc)
            cells += [f"{da:.2f} rows ({1e3 * da * DT:.1f} ms)", f"{acc[0]:.3f} / {np.interp(da, SHIFTS, acc):.3f} m/s"]
        else:
            cells += ["(no position)", ""]
        print(f"| {name} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
