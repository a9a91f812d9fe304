#!/usr/bin/python3
"""Two causes the full filter's attitude on semi-real trial 16 might have, put to the test (issue 15
item 5; docs/estimation.md, "Error-state full filter": "a lever arm ... or a time offset ... would act
as the remaining error does; neither is modelled").

    tools/broad_timing_probe.py [--build DIR] [--data DIR] [CONFIG]   (default configs/real-imu-full.yaml)

1. The fit: the accelerometer against the optical reference, per trial, by least squares on the rows
   where the reference is complete (2 s cut at each end):
       f_imu(t) = R_ned_body(t + d)^T (a_ned(t + d) - g) + b + omega_dot x r + omega x (omega x r)
   with a_ned the twice-differentiated optical position, omega the gyro (both through the same
   centred 40-ms moving average, so neither is delayed against the other), for the time offsets d
   of -2 .. +2 IMU rows: the bias b, the lever arm r and the RMS residual at each d.
2. The runs: `quadnav estimate ... --filter full` on the trial with
   - the IR columns moved by k = -2 .. +2 rows against the IMU (the ranges were computed from the
     optical pose, so an IMU-optical offset is a range-IMU offset), and
   - the accelerometer corrected for a lever arm (f - omega_dot x r - omega x (omega x r)) with the
     arm fitted on the other trial and on the trial itself,
   printing each run's position RMSE and BROAD total attitude (summary.json), run and read by
   broad_full_table.py's run() and figures().
"""

import argparse
import concurrent.futures
import csv
import os
import tempfile

import numpy as np

from broad_full_table import ROOT, TRIALS, figures, run

GRAVITY_NED = np.array([0.0, 0.0, 9.81])
WINDOW_S = 0.04
SHIFTS = (-2, -1, 0, 1, 2)


def read_columns(path):
    with open(path, encoding="utf-8") as f:
        header = f.readline().strip().split(",")
    data = np.genfromtxt(path, delimiter=",", skip_header=1)
    return {h: data[:, i] for i, h in enumerate(header)}


def smooth(x, w):
    return np.convolve(x, np.ones(w) / w, mode="same")


def rotation(q):
    """R_ned_body of each row's (w, x, y, z)."""
    w, x, y, z = q.T
    return np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
                     np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
                     np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], -2)


def skew(v):
    z = np.zeros(len(v))
    return np.stack([np.stack([z, -v[:, 2], v[:, 1]], -1), np.stack([v[:, 2], z, -v[:, 0]], -1),
                     np.stack([-v[:, 1], v[:, 0], z], -1)], -2)


def lever_terms(gyro, dt):
    """omega_dot x . + omega x (omega x .) as one 3 x 3 matrix a row (the arm's specific force is A r)."""
    w = max(1, int(round(WINDOW_S / dt)))
    om = np.stack([smooth(gyro[:, i], w) for i in range(3)], 1)
    om_dot = np.gradient(om, dt, axis=0)
    return skew(om_dot) + np.einsum("nij,njk->nik", skew(om), skew(om))


def fit(stem, s, arm_terms):
    """{shift: (bias, arm, rms)} of the accelerometer model above, on the trial's sensor columns s
    (arm_terms: lever_terms of its gyro)."""
    ref = read_columns(stem + ".reference.csv")
    dt = float(np.median(np.diff(s["t_s"])))
    w = max(1, int(round(WINDOW_S / dt)))
    p = np.stack([ref["x_m"], ref["y_m"], ref["z_m"]], 1)
    q = np.stack([ref["qw"], ref["qx"], ref["qy"], ref["qz"]], 1)
    complete = np.all(np.isfinite(p), 1) & np.all(np.isfinite(q), 1)
    p_s = np.stack([smooth(np.nan_to_num(p[:, i]), w) for i in range(3)], 1)
    a_ned = np.gradient(np.gradient(p_s, dt, axis=0), dt, axis=0)
    f_ref = np.einsum("nji,nj->ni", rotation(np.nan_to_num(q)), a_ned - GRAVITY_NED)
    acc = np.stack([s["acc_x_m_s2"], s["acc_y_m_s2"], s["acc_z_m_s2"]], 1)
    acc_s = np.stack([smooth(acc[:, i], w) for i in range(3)], 1)
    # Rows whose whole smoothing window (twice differentiated: 4 windows) has a reference.
    use = np.convolve(complete.astype(float), np.ones(4 * w), mode="same") >= 4 * w - 0.5
    cut = int(2.0 / dt)
    use[:cut] = False
    use[-cut:] = False
    out = {}
    for k in SHIFTS:
        f_k = np.roll(f_ref, -k, 0)  # the reference k rows later against each IMU row
        y = (acc_s - f_k)[use].reshape(-1)
        m = np.concatenate([np.tile(np.eye(3), (int(use.sum()), 1, 1)), arm_terms[use]], 2).reshape(-1, 6)
        sol, *_ = np.linalg.lstsq(m, y, rcond=None)
        out[k] = (sol[:3], sol[3:], float(np.sqrt(np.mean((y - m @ sol) ** 2))))
    return out


def write_variant(rows, arm_terms, path, ir_shift=0, arm=None):
    """The trial's sensors.csv (rows: its cells, header first) with the IR columns moved by ir_shift
    rows and the accelerometer less arm_terms . arm."""
    header, body = rows[0], rows[1:]
    col = {h: i for i, h in enumerate(header)}
    new = [list(r) for r in body]
    if ir_shift:
        ir = [i for h, i in col.items() if h.startswith("ir_")]
        for j in range(len(body)):
            src = j - ir_shift
            for i in ir:
                new[j][i] = body[src][i] if 0 <= src < len(body) else ""
    if arm is not None:
        corr = np.einsum("nij,j->ni", arm_terms, arm)
        for j, r in enumerate(new):
            for a, c in enumerate(("acc_x_m_s2", "acc_y_m_s2", "acc_z_m_s2")):
                r[col[c]] = repr(float(r[col[c]]) - corr[j, a])
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(header)
        w.writerows(new)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--data", default=os.path.join(ROOT, "..", "shared", "data", "broad-ranges"))
    ap.add_argument("config", nargs="?", default=os.path.join(ROOT, "configs", "real-imu-full.yaml"))
    a = ap.parse_args()
    with open(a.config, encoding="utf-8") as f:
        config_text = f.read()
    stems = {t: os.path.join(a.data, name) for t, name in TRIALS.items()}
    # Each trial's sensors.csv read once: its columns for the fit, its cells for the variants.
    columns, cells, arm_terms = {}, {}, {}
    for t, stem in stems.items():
        columns[t] = read_columns(stem + ".sensors.csv")
        with open(stem + ".sensors.csv", encoding="utf-8") as f:
            cells[t] = list(csv.reader(f))
        gyro = np.stack([columns[t][c] for c in ("gyro_x_rad_s", "gyro_y_rad_s", "gyro_z_rad_s")], 1)
        arm_terms[t] = lever_terms(gyro, float(np.median(np.diff(columns[t]["t_s"]))))
    fits = {t: fit(stem, columns[t], arm_terms[t]) for t, stem in stems.items()}
    print("1. accelerometer against the optical reference: bias, lever arm, RMS residual per IMU-row offset")
    for t, by_shift in fits.items():
        for k, (b, r, rms) in by_shift.items():
            print(f"  trial {t}  reference {k:+d} rows: RMS {rms:.3f} m/s^2, bias [{b[0]:+.3f} {b[1]:+.3f} {b[2]:+.3f}] m/s^2,"
                  f" arm [{r[0]:+.4f} {r[1]:+.4f} {r[2]:+.4f}] m")

    jobs = []
    for t in stems:
        other = "16" if t == "10" else "10"
        for k in SHIFTS:
            jobs.append((t, f"IR moved {k:+d} rows", dict(ir_shift=k)))
        for src in (other, t):
            jobs.append((t, f"accelerometer less the arm of trial {src}", dict(arm=fits[src][0][1])))

    def one(job):
        t, label, kw = job
        with tempfile.TemporaryDirectory(prefix="quadnav-timing-") as work:
            sensors = os.path.join(work, "sensors.csv")
            write_variant(cells[t], arm_terms[t], sensors, **kw)
            return t, label, figures(run(a.build, a.data, t, config_text, work, sensors=sensors, window=None))  # the whole log, as when it was written

    print("2. the full filter (summary.json): position RMSE, BROAD total attitude, verdict")
    with concurrent.futures.ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as pool:
        for t, label, f in pool.map(one, jobs):
            print(f"  trial {t}  {label:<42s} {f['pos_cm']:5.2f} cm  {f['att_deg']:.3f} deg  {f['verdict']}")


if __name__ == "__main__":
    main()
