"""quadnav.simulate against `quadnav simulate`: the same flight's tables bit for bit, buffers shared
with numpy, the same error messages (docs/python.md)."""

import os
import tempfile
import unittest

import numpy as np

import quadnav
import support


class Simulate(support.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.flight = quadnav.simulate()

    def test_tables_equal_the_files_of_quadnav_simulate(self):
        out = support.cli_flight()
        for name, table in (("sensors", self.flight.sensors), ("truth", self.flight.truth),
                            ("commands", self.flight.commands)):
            csv = support.read_table(os.path.join(out, name + ".csv"))
            self.assertEqual(table.columns, csv.columns, name)
            self.assertSameCells(table.array, csv.array, name)
        with open(os.path.join(out, "meta.yaml"), encoding="utf-8") as f:
            self.assertEqual(self.flight.metadata.yaml, f.read())
        self.assertEqual(self.flight.summary["sensor_rows"], len(self.flight.sensors))
        self.assertGreater(len(self.flight.sensors), 9000)  # 60 s of the default flight

    def test_tables_are_the_cpp_buffers_not_copies(self):
        t = self.flight.truth
        self.assertFalse(t.array.flags.owndata)  # numpy holds the C++ vector through a capsule
        self.assertIsNotNone(t.array.base)
        self.assertTrue(np.shares_memory(t["x_m"], t.array))
        self.assertEqual(t.array.dtype, np.float64)
        self.assertTrue(t.array.flags.c_contiguous)

    def test_seed_chooses_the_noise(self):
        a = quadnav.simulate(seed=7, duration_s=2.0)
        b = quadnav.simulate(seed=7, duration_s=2.0)
        c = quadnav.simulate(seed=8, duration_s=2.0)
        self.assertSameCells(a.sensors.array, b.sensors.array, "same seed")
        self.assertFalse(np.array_equal(a.sensors["gyro_x_rad_s"], c.sensors["gyro_x_rad_s"]))
        self.assertAlmostEqual(a.summary["duration_s"], 2.0)

    def test_a_bad_scenario_raises_the_message_quadnav_prints(self):
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "bad.yaml")
            with open(path, "w", encoding="utf-8") as f:
                f.write("duration_s: 2.0\nseeed: 3\ntrajectory:\n  waypoints:\n    - {t_s: 0.0, x_m: 1.5, y_m: 1.5, z_m: -1.0}\n")
            code, _, err = support.run_cli("simulate", path, "--out", os.path.join(d, "out"), check=False)
            self.assertEqual(code, 2)
            with self.assertRaises(quadnav.InputError) as e:
                quadnav.simulate(path)
        self.assertIsInstance(e.exception, ValueError)
        self.assertEqual("quadnav: error: " + str(e.exception), err.strip())
        self.assertIn("seeed", str(e.exception))


if __name__ == "__main__":
    unittest.main()
