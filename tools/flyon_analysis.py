#!/usr/bin/python3
"""The analysis behind the loops flown on the estimate (docs/control.md, "Flying on the estimate").

Reads a flight directory written by `quadnav simulate --fly-on estimate --out DIR` (truth.csv,
estimate.csv, sensors.csv, commands.csv) and prints:

  plant DIR       the horizontal and pitch dynamics of the flown model identified by least squares
                  (a_n = -g' t_x - c_v v_n;  q_dot = k U3 / J - c_q q + c_u u), J = I_yy / l, U3 from
                  the rotor speeds with A-1's b; needs only truth.csv
  spectra DIR     the in-loop estimate's errors per frequency band: tilt (as the acceleration g delta
                  it makes), position, velocity, velocity minus the derivative of the position
                  error, and the error of the controller's velocity observer replayed on the flight
  surrogate DIR   a linear per-axis model of the loop (position loop, attitude loop, rotor lag,
                  rotor damping) fed with the flight's own estimate errors; its tracking for the
                  Table 4-1 loops and for the estimate loops, with each error source removed in turn

Run from the repository root, e.g.
  build/apps/quadnav/quadnav simulate --fly-on estimate --out /tmp/est
  /usr/bin/python3 -B tools/flyon_analysis.py spectra /tmp/est
The flight must be the default flight (seed 1) for the numbers docs/control.md quotes; the
estimate's errors hardly depend on which loops flew it (compare the two flights' spectra).
Needs numpy (Debian python3-numpy).
"""

import argparse
import math
import os
import sys

try:
    import numpy as np
except ImportError:  # pragma: no cover
    sys.stderr.write("flyon_analysis.py: error: numpy is missing: install Debian's python3-numpy\n")
    sys.exit(2)

G = 9.806                       # App. A-1
MASS = 0.53                     # App. A-1
J = 6.228e-3 / 0.232            # I_yy / l, App. A-1: U3 [N] -> pitch acceleration
ROTOR_LAG_S = 0.085             # small-signal rotor speed time constant around hover (docs/model.md)
DT = 0.01                       # controller and sensor period
BANDS_HZ = (0.0, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 50.0)


def fail(message):
    sys.stderr.write("flyon_analysis.py: error: %s\n" % message)
    sys.exit(2)


def load(path):
    if not os.path.exists(path):
        fail("no such file: %s" % path)
    with open(path) as f:
        cols = f.readline().strip().split(",")
    data = np.genfromtxt(path, delimiter=",", skip_header=1)
    return {c: data[:, i] for i, c in enumerate(cols)}


def dcm(phi, theta, psi):
    """(3-5): body to NED, one matrix per sample."""
    cf, sf, ct, st, cp, sp = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
    r = np.empty((len(phi), 3, 3))
    r[:, 0, 0], r[:, 0, 1], r[:, 0, 2] = ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp
    r[:, 1, 0], r[:, 1, 1], r[:, 1, 2] = ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp
    r[:, 2, 0], r[:, 2, 1], r[:, 2, 2] = -st, sf * ct, cf * ct
    return r


def band_rms(x):
    """RMS of x (mean removed) in each band of BANDS_HZ, by Parseval on one FFT of the record."""
    x = np.asarray(x) - np.mean(x)
    n = len(x)
    spec = np.fft.rfft(x)
    f = np.fft.rfftfreq(n, DT)
    power = 2.0 * np.abs(spec) ** 2 / n ** 2
    power[0] /= 2.0
    return np.array([math.sqrt(power[(f >= a) & (f < b)].sum()) for a, b in zip(BANDS_HZ[:-1], BANDS_HZ[1:])])


class Flight:
    """A flight's truth, estimate, commands and gyro samples at the common 100 Hz times."""

    def __init__(self, d):
        for f in ("truth.csv", "estimate.csv", "sensors.csv", "commands.csv"):
            if not os.path.exists(os.path.join(d, f)):
                fail("%s has no %s (fly with --fly-on estimate --out DIR)" % (d, f))
        T, E, S, C = (load(os.path.join(d, f)) for f in ("truth.csv", "estimate.csv", "sensors.csv", "commands.csv"))
        key = lambda a: np.round(a * 1e6).astype(np.int64)
        te, tt, tc, ts = key(E["t_s"]), key(T["t_s"]), key(C["t_s"]), key(S["t_s"])
        common = np.intersect1d(np.intersect1d(te, tt), tc)
        ie, it, ic = np.searchsorted(te, common), np.searchsorted(tt, common), np.searchsorted(tc, common)
        self.t = common * 1e-6
        self.T, self.E, self.C, self.it, self.ie, self.ic = T, E, C, it, ie, ic
        self.R_est = dcm(E["phi_rad"][ie], E["theta_rad"][ie], E["psi_rad"][ie])
        self.R_true = dcm(T["phi_rad"][it], T["theta_rad"][it], T["psi_rad"][it])
        self.p_true = np.stack([T["x_m"][it], T["y_m"][it], T["z_m"][it]], 1)
        self.v_true = np.stack([T["vn_m_s"][it], T["ve_m_s"][it], T["vd_m_s"][it]], 1)
        self.p_est = np.stack([E["x_m"][ie], E["y_m"][ie], E["z_m"][ie]], 1)
        v_body = np.stack([E["u_m_s"][ie], E["v_m_s"][ie], E["w_m_s"][ie]], 1)
        self.v_est = np.einsum("nij,nj->ni", self.R_est, v_body)  # (3-4), as nav_state() does
        # Tilt error in the earth frame, in the sense of the x and y loops (a_n = -g U_x, a_e = g U_y):
        # the thrust axis R e3 is (theta, -phi, 1) at psi = 0.
        d3 = self.R_est[:, :, 2] - self.R_true[:, :, 2]
        self.tilt_err = np.stack([d3[:, 0], -d3[:, 1]], 1)
        # Rate error of the attitude loops' D terms: gyro - estimated bias - true rate, in the loops' axes.
        gyro = np.stack([S["gyro_x_rad_s"], S["gyro_y_rad_s"], S["gyro_z_rad_s"]], 1)
        ok = ~np.isnan(gyro[:, 0])
        ig = np.searchsorted(ts[ok], common, side="right") - 1
        bias = np.stack([E["gyro_bias_x_rad_s"][ie], E["gyro_bias_y_rad_s"][ie], E["gyro_bias_z_rad_s"][ie]], 1)
        w_true = np.stack([T["p_rad_s"][it], T["q_rad_s"][it], T["r_rad_s"][it]], 1)
        nw = gyro[ok][ig] - bias - w_true
        psi = T["psi_rad"][it]
        self.rate_err = np.stack([np.cos(psi) * nw[:, 1] + np.sin(psi) * nw[:, 0],
                                  np.cos(psi) * nw[:, 0] - np.sin(psi) * nw[:, 1]], 1)
        self.ref = np.stack([C["x_d_m"][ic], C["y_d_m"][ic], C["z_d_m"][ic]], 1)
        self.U1 = C["U1_N"][ic]
        self.released = self.t >= self.t[0] + 1.0  # the first second after the release left out of spectra

    def tracking(self):
        e = self.p_true - self.ref
        return np.sqrt(np.mean(e ** 2, 0))


# ---- plant ---------------------------------------------------------------------------------------

def cmd_plant(d):
    T = load(os.path.join(d, "truth.csv"))
    t = T["t_s"]
    m = t > t[0] + 1.5
    R = dcm(T["phi_rad"], T["theta_rad"], T["psi_rad"])
    an = np.gradient(T["vn_m_s"], t)
    A = np.stack([R[:, 0, 2], T["vn_m_s"]], 1)[m]
    gx, cv = np.linalg.lstsq(A, an[m], rcond=None)[0]
    q = T["q_rad_s"]
    qd = np.gradient(q, t)
    omega = np.stack([T["omega_%d_rad_s" % i] for i in range(1, 5)], 1)
    b = 3.13e-5  # App. A-1 thrust factor: U3 = b (Omega_1^2 - Omega_3^2) delivered (3-37)
    U3 = b * (omega[:, 0] ** 2 - omega[:, 2] ** 2)
    A = np.stack([U3 / J, q, T["u_m_s"]], 1)[m]
    k, cq, cu = np.linalg.lstsq(A, qd[m], rcond=None)[0]
    print("a_n = %.3f t_x %+.3f v_n            (t_x: x of the body z axis in NED; -g t_x with g = %.3f)" % (gx, cv, G))
    print("q_dot = %.3f U3/J %+.2f q %+.3f u   (J = I_yy / l = %.5f kg m; A-1 b = %.3g)" % (k, cq, cu, J, b))
    print("rotor damping c_q = %.2f 1/s, effectiveness k = %.3f, velocity coupling c_u = %.3f, drag c_v = %.3f 1/s" % (-cq, k, cu, -cv))


# ---- spectra -------------------------------------------------------------------------------------

class ModelObserver:
    """The controller's velocity observer (control/velocity_observer.cpp), replayed on logged data."""

    def __init__(self, w):
        z = math.exp(-w * DT)
        b = 1.0 - z
        self.l = (1.0 - z ** 3, 1.5 * b * b * (1.0 + z) / DT, b ** 3 / DT ** 2)
        self.p = self.v = self.d = None

    def update(self, p_meas, v_meas, a_model):
        if self.p is None:
            self.p, self.v, self.d = p_meas.copy(), v_meas.copy(), np.zeros_like(p_meas)
            return self.v
        acc = a_model + self.d
        self.p = self.p + self.v * DT + 0.5 * acc * DT * DT
        self.v = self.v + acc * DT
        r = p_meas - self.p
        self.p, self.v, self.d = self.p + self.l[0] * r, self.v + self.l[1] * r, self.d + self.l[2] * r
        return self.v


def observer_velocity(fl, w):
    obs = ModelObserver(w)
    out = np.zeros_like(fl.v_est)
    a = np.zeros(3)
    for k in range(len(fl.t)):
        out[k] = obs.update(fl.p_est[k], fl.v_est[k], a)
        a = -(fl.U1[k] / MASS) * fl.R_est[k, :, 2] + np.array([0.0, 0.0, G])  # the thrust of this tick
    return out


def cmd_spectra(fl, w_obs):
    m = fl.released
    head = "band [Hz]        " + " ".join("%5g-%-5g" % (a, b) for a, b in zip(BANDS_HZ[:-1], BANDS_HZ[1:])) + "    rms"
    print(head)
    row = lambda name, x: print("%-16s " % name + " ".join("%11.4f" % v for v in band_rms(x[m])) + "  %7.4f" % math.sqrt(np.mean((x[m] - np.mean(x[m])) ** 2)))
    v_obs = observer_velocity(fl, w_obs)
    for ax, name in ((0, "x"), (1, "y"), (2, "z")):
        if ax < 2:
            row("g*tilt %s [m/s2]" % name, G * fl.tilt_err[:, ax])
            row("tilt %s [deg]" % name, np.degrees(fl.tilt_err[:, ax]))
        npos = fl.p_est[:, ax] - fl.p_true[:, ax]
        nvel = fl.v_est[:, ax] - fl.v_true[:, ax]
        row("pos err %s [m]" % name, npos)
        row("vel err %s [m/s]" % name, nvel)
        row("vel-dpos/dt %s" % name, nvel - np.gradient(npos, DT))
        row("observer %s [m/s]" % name, v_obs[:, ax] - fl.v_true[:, ax])
    for ax, name in ((0, "x"), (1, "y")):
        x = fl.tilt_err[m, ax] - np.mean(fl.tilt_err[m, ax])
        ac = np.correlate(x, x, "full")[len(x) - 1:]
        print("tilt %s error: rms %.2f deg, mean %.2f deg, autocorrelation 1/e after %.2f s" % (
            name, math.degrees(math.sqrt(np.mean(fl.tilt_err[m, ax] ** 2))), math.degrees(np.mean(fl.tilt_err[m, ax])),
            np.argmax(ac / ac[0] < math.exp(-1)) * DT))


# ---- surrogate -----------------------------------------------------------------------------------

# Identified from the complete model by `plant` (default flight): rotor damping and effectiveness of
# the pitch axis, the velocity coupling, translational drag.
C_Q, K_U, C_UV, C_DRAG = 10.6, 0.946, 0.676, 0.144


class Observer:
    """The velocity observer of control::VelocityObserver on one axis: position, velocity and a
    disturbance acceleration, triple pole at exp(-w DT), fed the model's acceleration `a`."""

    def __init__(self, w):
        q = math.exp(-w * DT)
        b = 1.0 - q
        self.l1, self.l2, self.l3 = 1.0 - q ** 3, 1.5 * b * b * (1.0 + q) / DT, b ** 3 / DT ** 2
        self.p, self.v, self.d, self.a = None, 0.0, 0.0, 0.0

    def update(self, x_meas, v_meas):
        if self.p is None:
            self.p, self.v = x_meas, v_meas
        else:
            acc = self.a + self.d
            self.p += self.v * DT + 0.5 * acc * DT * DT
            self.v += acc * DT
            res = x_meas - self.p
            self.p, self.v, self.d = self.p + self.l1 * res, self.v + self.l2 * res, self.d + self.l3 * res
        return self.v


def simulate_axis(fl, axis, pos, att, observer_w=None, dff=False, remove=()):
    """One horizontal axis: x (pitch, a = -g theta) or y (roll, a = +g phi). pos = (kp, ki, kd) in the
    thesis's tilt-per-metre sense (positive); att = (kp, ki, kd) of the roll/pitch PID."""
    n = len(fl.t)
    h = DT / 10
    sgn = 1.0 if axis == 0 else -1.0
    r = fl.ref[:, axis]
    vr = np.r_[np.diff(r) / DT, 0.0]
    zero = np.zeros(n)
    tilt = zero if "tilt" in remove else fl.tilt_err[:, axis]
    npos = zero if "position" in remove else fl.p_est[:, axis] - fl.p_true[:, axis]
    nvel = zero if "velocity" in remove else fl.v_est[:, axis] - fl.v_true[:, axis]
    nrate = zero if "rates" in remove else fl.rate_err[:, axis]
    kp, ki, kd = pos
    akp, aki, akd = att
    p, v, th, w, Ua = r[0], 0.0, 0.0, 0.0, 0.0
    ip = ia = 0.0
    last_thd = None
    err = np.zeros(n)
    obs = Observer(observer_w) if observer_w else None
    for k in range(n):
        err[k] = p - r[k]
        x_meas = p + npos[k]
        v_used = v + nvel[k]
        if obs:
            v_used = obs.update(x_meas, v_used)
        e = x_meas - r[k]
        ip += e * DT
        # U_x += d_n / g and U_y -= d_e / g are both +d / g in this axis's sense (thd = sgn u).
        u = kp * e + kd * (v_used - vr[k]) + ki * ip + (obs.d / G if (obs and dff) else 0.0)
        thd = float(np.clip(sgn * u, -0.349, 0.349))
        thd_rate = 0.0 if last_thd is None else (thd - last_thd) / DT
        last_thd = thd
        th_est = th + tilt[k]
        ea = th_est - thd
        if abs(ea) <= math.radians(1.0):
            ia += ea * DT
        U = -akp * ea - aki * ia - akd * (w + nrate[k] - thd_rate)
        if obs:
            obs.a = -sgn * G * th_est  # the thrust model: weight along the estimated attitude
        for _ in range(10):
            a = -sgn * G * th - C_DRAG * v
            p, v, th = p + v * h, v + a * h, th + w * h
            w += (K_U * Ua / J - C_Q * w + sgn * C_UV * v) * h
            Ua += (U - Ua) / ROTOR_LAG_S * h
    return err


def simulate_z(fl, zpid, observer_w=None, dff=False, remove=()):
    n = len(fl.t)
    h = DT / 10
    r = fl.ref[:, 2]
    vr = np.r_[np.diff(r) / DT, 0.0]
    zero = np.zeros(n)
    npos = zero if "position" in remove else fl.p_est[:, 2] - fl.p_true[:, 2]
    nvel = zero if "velocity" in remove else fl.v_est[:, 2] - fl.v_true[:, 2]
    kp, ki, kd = zpid
    z, vz, F, iz = r[0], 0.0, 0.0, 0.0
    err = np.zeros(n)
    obs = Observer(observer_w) if observer_w else None
    for k in range(n):
        err[k] = z - r[k]
        x_meas = z + npos[k]
        v_used = vz + nvel[k]
        if obs:
            v_used = obs.update(x_meas, v_used)
        e = -(x_meas - r[k])
        if abs(e) <= 0.1:
            iz += e * DT
        r1 = -kp * e - ki * iz - kd * (-(v_used - vr[k]))
        if obs and dff:
            r1 += MASS * obs.d
        if obs:
            obs.a = -r1 / MASS
        for _ in range(10):
            z, vz = z + vz * h, vz - F / MASS * h
            F += (r1 - F) / ROTOR_LAG_S * h
    return err


TABLE41 = dict(pos=(0.09, 0.0, 0.1), att=(0.9, 0.3, 0.2), z=(8.0, 0.5, 10.0), observer_w=None, dff=False)
ESTIMATE = dict(pos=(0.408, 0.0, 0.408), att=(1.2, 0.4, 0.4), z=(8.0, 0.5, 10.0), observer_w=6.0, dff=True)


def surrogate(fl, design, remove=()):
    m = fl.t >= fl.t[0]
    ex = simulate_axis(fl, 0, design["pos"], design["att"], design["observer_w"], design["dff"], remove)
    ey = simulate_axis(fl, 1, design["pos"], design["att"], design["observer_w"], design["dff"], remove)
    ez = simulate_z(fl, design["z"], design["observer_w"], design["dff"], remove)
    rms = [math.sqrt(np.mean(e[m] ** 2)) for e in (ex, ey, ez)]
    return rms + [math.sqrt(sum(x * x for x in rms))]


def cmd_surrogate(fl, which):
    sim = fl.tracking()
    print("flight's own tracking (sim):                          x %.3f y %.3f z %.3f total %.3f m" % (*sim, math.sqrt((sim ** 2).sum())))
    for name, design in (("Table 4-1 loops", TABLE41), ("estimate loops", ESTIMATE)):
        if which and which != name.split()[0].lower():
            continue
        for remove in ((), ("tilt",), ("velocity",), ("position",), ("rates",), ("tilt", "velocity", "position", "rates")):
            label = "no " + " + ".join(remove) + " error" if remove else "the estimate's errors"
            print("%-16s %-45s x %.3f y %.3f z %.3f total %.3f m" % (name, label, *surrogate(fl, design, remove)))


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("command", choices=("plant", "spectra", "surrogate"))
    ap.add_argument("dir", help="flight directory (quadnav simulate --fly-on estimate --out DIR)")
    ap.add_argument("--observer", type=float, default=6.0, help="observer bandwidth for spectra [rad/s]")
    ap.add_argument("--design", choices=("table", "estimate"), default=None, help="surrogate: only this loop set")
    a = ap.parse_args(argv)
    if a.command == "plant":
        cmd_plant(a.dir)
        return
    fl = Flight(a.dir)
    if a.command == "spectra":
        cmd_spectra(fl, a.observer)
    else:
        cmd_surrogate(fl, a.design)


if __name__ == "__main__":
    main(sys.argv[1:])
