"""quadnav.observability against `quadnav observe --filter full --ir ...` along the default flight."""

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
