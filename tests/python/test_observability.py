"""quadnav.observability against `quadnav observe --filter full --ir ...` along the default flight,
flown or as a logged trajectory (--trajectory truth.csv)."""

import os
import re
import unittest

import numpy as np

import quadnav
import support


class Observability(support.TestCase):
    def test_equals_quadnav_observe(self):
        for ir in ("X1,Y1,Z1", "Z1", None):
            with self.subTest(ir=ir):
                o = quadnav.observability(ir=ir)
                args = ["--ir", ir] if ir else []
                _, out, _ = support.run_cli("observe", "--filter", "full", *args)
                m = re.search(r"full, IR (\S+): rank (\d+) \(min\) \.\. (\d+) \(max\) of (\d+), condition number median "
                              r"(\S+), max (\S+)", out)
                self.assertIsNotNone(m, out)
                self.assertEqual(o.ir, m.group(1))
                self.assertEqual((o.min_rank, o.max_rank, o.states), tuple(int(m.group(i)) for i in (2, 3, 4)))
                self.assertEqual(f"{o.median_condition:.3g}", m.group(5))
                self.assertEqual(f"{o.condition.max():.3g}", m.group(6))
                self.assertEqual(o.rank.dtype, np.int64)
                self.assertEqual(len(o.t_s), len(o.rank))

    def test_along_a_logged_trajectory_equals_observability_csv(self):
        flight = support.cli_flight()
        truth = os.path.join(flight, "truth.csv")
        out = os.path.join(flight, "observability")
        support.run_cli("-q", "observe", "--filter", "full", "--ir", "X1,Y1,Z1", "--trajectory", truth, "--out", out)
        csv = support.read_table(os.path.join(out, "observability.csv"))
        for name, trajectory, metadata in (("file", truth, None),
                                           ("table", quadnav.simulate().truth, quadnav.Metadata.read(truth[:-9] + "meta.yaml"))):
            with self.subTest(trajectory=name):
                o = quadnav.observability(ir="X1,Y1,Z1", trajectory=trajectory, metadata=metadata)
                self.assertEqual(o.every_n, 10)  # 100-Hz truth: about 10 Hz
                np.testing.assert_array_equal(o.t_s, csv["t_s"])
                np.testing.assert_array_equal(o.rank, csv["rank"])
                # The CSV leaves an infinite condition number empty.
                np.testing.assert_array_equal(np.where(np.isinf(o.condition), np.nan, o.condition), csv["condition"])

    def test_a_trajectory_without_body_rates_is_an_input_error(self):
        t = quadnav.simulate(duration_s=1.0).truth
        keep = {c: t[c] for c in t.columns if not c.endswith("_rad_s") or c.startswith("gyro_bias")}
        with self.assertRaisesRegex(quadnav.InputError, "'p_rad_s, q_rad_s, r_rad_s': missing or incomplete"):
            quadnav.observability(trajectory=keep)

    def test_more_rangers_observe_more(self):
        # Point by point along the flight: a subset of the rangers never observes more states, one
        # ranger leaves states unobservable everywhere, all six observe all 15 states somewhere.
        one, three, six = (quadnav.observability(ir=ir) for ir in (["Z1"], "X1,Y1,Z1", "X1,X2,Y1,Y2,Z1,Z2"))
        self.assertTrue((one.rank <= three.rank).all() and (three.rank <= six.rank).all())
        self.assertLess(one.max_rank, 15)
        self.assertEqual(six.max_rank, 15)
        self.assertTrue(np.isinf(one.condition).all())  # sigma_min = 0: unobservable

    def test_an_unknown_ranger_is_an_input_error(self):
        with self.assertRaisesRegex(quadnav.InputError, "'ir': "):
            quadnav.observability(ir="X1,Q7")
        with self.assertRaisesRegex(quadnav.InputError, "'every_s': "):
            quadnav.observability(every_s=0.0)


if __name__ == "__main__":
    unittest.main()
