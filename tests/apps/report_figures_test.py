#!/usr/bin/python3
"""The plotting helpers of tools/report.py and tools/plot_sweep.py (issue 17, item 7), on small
synthetic data: what the end-to-end report tests cannot see without reading pixels.

    /usr/bin/python3 -B tests/apps/report_figures_test.py [-v]

- robust y-limits: a few corrupted samples do not set a panel's limits, and are counted; a clean
  signal keeps matplotlib's own limits;
- one legend per figure, above the panels, each label once;
- the chi-square quantiles of the consistency figure's bands;
- the track views: zoomed to the tracks, reaching out to a near floor, a diverged row not drawn;
- the observability figure's names of the unobservable states, from observability.csv's columns;
- the rotor panels: the four differences from the mean add up to zero;
- the sweep figure: points with the runs' spread, drawn from sweep.csv and runs.csv.
"""

import math
import os
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
TOOLS = os.path.join(HERE, "..", "..", "tools")
sys.path.insert(0, TOOLS)

import numpy as np  # noqa: E402

import report  # noqa: E402  (tools/report.py; its main() runs only as a script)

plt = report.plt


def write(path, text):
    with open(path, "w", encoding="utf-8") as f:
        f.write(text)


class RobustLimits(unittest.TestCase):
    def test_injected_outliers_do_not_flatten_the_panel(self):
        fig, ax = plt.subplots()
        t = np.linspace(0.0, 20.0, 2000)
        v = 512.0 + 5.0 * np.sin(t)
        v[[100, 900, 1500]] = [15000.0, -9000.0, 12000.0]  # three corrupted bytes' values
        ax.plot(t, v)
        off = report.robust_ylim(ax)
        lo, hi = ax.get_ylim()
        self.assertEqual(off, 3)
        self.assertGreater(lo, 500.0)
        self.assertLess(hi, 525.0)
        self.assertTrue(any("3 values off scale" in x.get_text() for x in ax.texts))
        plt.close(fig)

    def test_a_clean_signal_keeps_its_limits(self):
        fig, ax = plt.subplots()
        t = np.linspace(0.0, 20.0, 2000)
        ax.plot(t, np.sin(t))
        before = ax.get_ylim()
        self.assertEqual(report.robust_ylim(ax), 0)
        self.assertEqual(ax.get_ylim(), before)
        self.assertEqual(len(ax.texts), 0)
        plt.close(fig)

    def test_symmetric_limits_and_a_floor(self):
        fig, ax = plt.subplots()
        e = np.random.default_rng(1).normal(0.0, 1.0, 5000)
        e[:5] = 500.0
        ax.plot(e)
        report.robust_ylim(ax, symmetric=True)
        lo, hi = ax.get_ylim()
        self.assertAlmostEqual(lo, -hi)
        self.assertLess(hi, 10.0)
        ax.cla()
        ax.plot(np.abs(e))
        report.robust_ylim(ax, floor=0.0)
        self.assertEqual(ax.get_ylim()[0], 0.0)
        plt.close(fig)


class Legend(unittest.TestCase):
    def test_one_legend_per_figure_each_label_once(self):
        fig, axes = report.new_figure(2, 2, "t")
        for ax in axes.flat:
            ax.plot([0, 1], [0, 1], label="estimate")
            ax.plot([0, 1], [1, 0], label="reference")
        report.figure_legend(fig)
        self.assertEqual(len(fig.legends), 1)
        self.assertEqual([t.get_text() for t in fig.legends[0].get_texts()], ["estimate", "reference"])
        self.assertTrue(all(ax.get_legend() is None for ax in axes.flat), "no legend inside the data")
        plt.close(fig)


class ChiSquare(unittest.TestCase):
    def test_quantiles(self):
        # Tables of the chi-square distribution (e.g. NIST/SEMATECH e-Handbook, 1.3.6.7.4).
        for p, dof, q in ((0.975, 1, 5.024), (0.025, 1, 0.000982), (0.975, 3, 9.348), (0.025, 3, 0.216),
                          (0.975, 15, 27.488), (0.025, 15, 6.262), (0.975, 100, 129.561), (0.025, 100, 74.222)):
            self.assertAlmostEqual(report.chi2_quantile(p, dof) / q, 1.0, delta=2e-3, msg=f"{p} {dof}")


class Tracks(unittest.TestCase):
    def table(self, rows):
        d = tempfile.mkdtemp()
        path = os.path.join(d, "t.csv")
        write(path, "t_s,x_m,y_m,z_m\n" + "".join(f"{i},{x},{y},{z}\n" for i, (x, y, z) in enumerate(rows)))
        return report.Table(path)

    def test_view_is_zoomed_to_the_track_and_reaches_a_near_floor(self):
        room = [4.0, 4.0, 4.0]
        tracks = report.track_lines(self.table([(1.5, 1.5, -0.1), (2.5, 2.0, -2.0)]), None, None, room)
        view = report.track_view(tracks, room)
        self.assertEqual(view[2][0], 0.0, "the floor, 0.1 m under the start, is in view")
        self.assertGreater(view[0][0], 1.0)
        self.assertLess(view[0][1], 3.0)

    def test_a_diverged_row_is_not_drawn_and_is_counted(self):
        room = [4.0, 4.0, 4.0]
        tracks = report.track_lines(None, self.table([(1.5, 1.5, -1.0), (400.0, 2.0, -1.0), (2.0, 2.0, -1.0)]),
                                    None, room)
        label, x = tracks[0][0], tracks[0][1]
        self.assertIn("1 rows outside the room not drawn", label)
        self.assertTrue(math.isnan(x[1]))
        view = report.track_view(tracks, room)
        self.assertLess(view[0][1], room[0] + report.TRACK_MARGIN_M + 1e-9)


class Observability(unittest.TestCase):
    def test_unobservable_states_named_from_the_columns(self):
        d = tempfile.mkdtemp()
        path = os.path.join(d, "observability.csv")
        write(path, "t_s,rank,states,condition,unobservable_x_m,unobservable_psi_rad\n"
                    "0,14,15,,0.9,\n0.1,13,15,,0.7,0.7\n0.2,15,15,1000,,\n")
        names = report.unobservable_names(report.Table(path), report.FULL_STATES)
        self.assertEqual(names, ["x", "x, yaw ψ", ""])


class Rotors(unittest.TestCase):
    def test_differences_from_the_mean_add_up_to_zero(self):
        fig, (a, b) = plt.subplots(1, 2)
        t = np.linspace(0, 1, 50)
        report.plot_four(a, b, t, [200 + k + np.sin(t) for k in range(4)], "rotor speed", "rad/s")
        diffs = [line.get_ydata() for line in b.get_lines() if line.get_label().startswith("rotor")]
        self.assertEqual(len(diffs), 4)
        self.assertEqual(len({(line.get_color(), line.get_linestyle()) for line in b.get_lines()[:4]}), 4,
                         "four rotors, four styles")
        np.testing.assert_allclose(np.sum(diffs, axis=0), 0.0, atol=1e-9)
        plt.close(fig)


class Sweep(unittest.TestCase):
    def test_points_with_the_spread_over_runs(self):
        d = tempfile.mkdtemp()
        cols = ("set,mask,n_sensors,rank,rank_min,states,condition,condition_max,position_rmse_median_m,"
                "position_rmse_mean_m,velocity_rmse_median_m_s,velocity_rmse_mean_m_s,attitude_rmse_median_rad,"
                "attitude_rmse_mean_rad,gyro_bias_rmse_median_rad_s,gyro_bias_rmse_mean_rad_s,acc_bias_rmse_median_m_s2,"
                "acc_bias_rmse_mean_m_s2,mean_nees,nees_dof,nees_lower_95,nees_upper_95,runs,diverged_runs\n")
        write(os.path.join(d, "sweep.csv"), cols +
              "X1-Y1-Z1,21,3,14,14,15,1e5,1e6,0.05,0.05,0.2,0.2,0.07,0.07,0.04,0.04,0.4,0.4,40,15,12,18,2,0\n"
              "Z1,16,1,10,7,15,,,,,,,,,,,,,,15,12,18,2,2\n")
        write(os.path.join(d, "runs.csv"),
              "set,mask,run,seed,position_rmse_m,velocity_rmse_m_s,attitude_rmse_rad,gyro_bias_rmse_rad_s,"
              "acc_bias_rmse_m_s2,mean_nees,nees_dof,diverged\n"
              "X1-Y1-Z1,21,0,1,0.04,0.2,0.06,0.04,0.4,30,15,0\nX1-Y1-Z1,21,1,2,0.06,0.2,0.08,0.04,0.4,50,15,0\n"
              "Z1,16,0,1,1.2,1.4,0.12,0.09,0.7,2000,15,1\nZ1,16,1,2,1.3,1.4,0.13,0.09,0.7,3000,15,1\n")
        out = os.path.join(d, "sweep.png")
        r = subprocess.run([sys.executable, "-B", os.path.join(TOOLS, "plot_sweep.py"), os.path.join(d, "sweep.csv"), out],
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(out, "rb") as f:
            self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")


if __name__ == "__main__":
    unittest.main()
