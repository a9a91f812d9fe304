"""quadnav.estimate and quadnav.Filter against `quadnav estimate` on the default flight: the same
estimate.csv and summary.json bit for bit, a stepped filter equal to the batch run, and bad input
raising quadnav.InputError with the message the program prints (docs/python.md)."""

import json
import math
import os
import tempfile
import unittest

import numpy as np

import quadnav
import support

# Keys of summary.json that name the run's inputs (files for the CLI, the tables' names here).
INPUT_KEYS = ("sensors", "reference", "setup")


class Estimate(support.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.flight = quadnav.simulate()

    def check_equals_cli(self, run, out, compare_inputs=False):
        csv = support.read_table(os.path.join(out, "estimate.csv"))
        self.assertEqual(run.estimate.columns, csv.columns)
        self.assertSameCells(run.estimate.array, csv.array, "estimate.csv")
        errors = support.read_table(os.path.join(out, "errors.csv"))
        self.assertSameCells(run.errors.array, errors.array, "errors.csv")
        with open(os.path.join(out, "summary.json"), encoding="utf-8") as f:
            summary = json.load(f)
        if not compare_inputs:
            for k in INPUT_KEYS:
                summary.pop(k, None)
                run.summary.pop(k, None)
        self.assertEqual(run.summary, summary)

    def test_full_filter_on_tables_equals_quadnav_estimate(self):
        run = quadnav.estimate(self.flight.sensors, reference=self.flight.truth, metadata=self.flight.metadata,
                               profile="thesis")
        self.check_equals_cli(run, support.cli_estimate("full", "--profile", "thesis", "--filter", "full"))
        self.assertTrue(run.verdict.startswith("verdict:"), run.verdict)
        self.assertLess(run.summary["rmse_summary"]["position_m"], 0.1)

    def test_ahrs_on_files_equals_quadnav_estimate(self):
        flight = support.cli_flight()
        run = quadnav.estimate(os.path.join(flight, "sensors.csv"), reference=os.path.join(flight, "truth.csv"),
                               filter="ahrs", profile="thesis")
        # The same files: the summary names the same inputs and the same metadata (meta.yaml beside them).
        self.check_equals_cli(run, support.cli_estimate("ahrs", "--profile", "thesis", "--filter", "ahrs"),
                              compare_inputs=True)

    def test_estimate_rows_are_one_buffer_handed_to_numpy(self):
        run = quadnav.estimate(self.flight.sensors, metadata=self.flight.metadata, filter="ahrs")
        self.assertFalse(run.estimate.array.flags.owndata)
        self.assertTrue(np.shares_memory(run.estimate["phi_rad"], run.estimate.array))
        self.assertIsNone(run.errors)

    def test_arrays_of_any_layout_are_read_in_place_alike(self):
        # Column-major, and a strided view into a wider array: the same table, the same run.
        t = self.flight.sensors
        wide = np.full((len(t), 2 * len(t.columns)), -7.0)
        wide[:, ::2] = t.array
        base = quadnav.estimate(t, metadata=self.flight.metadata, filter="ahrs").estimate.array
        for name, array in (("fortran", np.asfortranarray(t.array)), ("strided", wide[:, ::2])):
            with self.subTest(layout=name):
                self.assertFalse(array.flags.c_contiguous)
                run = quadnav.estimate(quadnav.Table(t.columns, array), metadata=self.flight.metadata, filter="ahrs")
                self.assertSameCells(run.estimate.array, base, name)

    def test_stepped_filter_equals_the_batch_run(self):
        for kind in ("full", "ahrs"):
            with self.subTest(filter=kind):
                batch = quadnav.estimate(self.flight.sensors, metadata=self.flight.metadata, filter=kind, profile="thesis")
                f = quadnav.Filter(self.flight.sensors, metadata=self.flight.metadata, filter=kind, profile="thesis")
                self.assertEqual(f.columns, batch.estimate.columns)
                self.assertGreater(f.next_row, 0)  # the init window's rows were held
                rows = []
                for s in quadnav.samples(self.flight.sensors, start=f.next_row):
                    if f.step(**s):
                        rows.append(f.row)
                self.assertSameCells(np.array(rows), batch.estimate.array, kind)
                n = len(f.states)
                self.assertEqual(f.covariance.shape, (n, n))
                np.testing.assert_array_equal(f.state, batch.estimate.array[-1, 1:1 + n])
                np.testing.assert_array_equal(f.sigma, batch.estimate.array[-1, 1 + n:1 + 2 * n])
                self.assertAlmostEqual(float(np.linalg.norm(f.attitude)), 1.0, places=12)

    def test_a_filter_started_on_the_logs_head_alone_steps_as_the_batch_run(self):
        # As on a live stream: start on the first rows (the init window and a little more), step the rest.
        t = self.flight.sensors
        head = quadnav.Table(t.columns, t.array[:200].copy(), name="head")
        f = quadnav.Filter(head, metadata=self.flight.metadata)
        self.assertLess(f.next_row, 200)
        rows = [f.row for s in quadnav.samples(t, start=f.next_row) if f.step(**s)]
        batch = quadnav.estimate(t, metadata=self.flight.metadata)
        self.assertSameCells(np.array(rows), batch.estimate.array, "head-started")

    def test_a_sample_older_than_the_filter_is_not_used(self):
        f = quadnav.Filter(self.flight.sensors, metadata=self.flight.metadata)
        first = next(quadnav.samples(self.flight.sensors, start=f.next_row))
        self.assertTrue(f.step(**first))
        state = f.state
        self.assertFalse(f.step(**dict(first, t_s=first["t_s"] - 0.01)))
        np.testing.assert_array_equal(f.state, state)

    def test_bad_steps_raise_input_errors(self):
        f = quadnav.Filter(self.flight.sensors, metadata=self.flight.metadata)
        with self.assertRaisesRegex(quadnav.InputError, "'gyro': must hold 3 values"):
            f.step(1.0, gyro=[0.0, 0.0])
        with self.assertRaisesRegex(quadnav.InputError, "'acc': .*beyond the limit"):
            f.step(1.0, acc=[0.0, math.inf, 0.0])
        with self.assertRaisesRegex(quadnav.InputError, "'t_s': must be finite"):
            f.step(math.nan, gyro=[0.0, 0.0, 0.0])

    def test_missing_columns_raise_the_message_quadnav_prints(self):
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "sensors.csv")
            t = self.flight.sensors
            keep = [c for c in t.columns if not c.startswith("gyro_")]
            with open(path, "w", encoding="utf-8") as f:
                f.write(",".join(keep) + "\n0.0," + ",".join("1" for _ in keep[1:]) + "\n")
            code, _, err = support.run_cli("estimate", path, "--out", os.path.join(d, "out"), check=False)
            self.assertEqual(code, 2)
            table = quadnav.Table(keep, np.ones((1, len(keep))), name=path)
            with self.assertRaises(quadnav.InputError) as e:
                quadnav.estimate(table)
        self.assertEqual("quadnav: error: " + str(e.exception), err.strip())
        self.assertIn("missing gyro columns", str(e.exception))

    def test_a_duplicate_column_raises_the_message_quadnav_prints(self):
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "sensors.csv")
            columns = list(self.flight.sensors.columns) + ["gyro_y_rad_s"]
            with open(path, "w", encoding="utf-8") as f:
                f.write(",".join(columns) + "\n" + ",".join("0" for _ in columns) + "\n")
            _, _, err = support.run_cli("estimate", path, "--out", os.path.join(d, "out"), check=False)
        with self.assertRaises(quadnav.InputError) as e:
            quadnav.estimate(quadnav.Table(columns, np.zeros((1, len(columns))), name=path))
        self.assertEqual("quadnav: error: " + str(e.exception), err.strip())
        self.assertIn("'gyro_y_rad_s': duplicate column", str(e.exception))

    def test_a_bad_config_raises_the_message_quadnav_prints(self):
        flight = support.cli_flight()
        with tempfile.TemporaryDirectory() as d:
            config = os.path.join(d, "bad.yaml")
            with open(config, "w", encoding="utf-8") as f:
                f.write("init_window_s: -1\n")
            code, _, err = support.run_cli("estimate", os.path.join(flight, "sensors.csv"), "--config", config,
                                           "--out", os.path.join(d, "out"), check=False)
            self.assertEqual(code, 2)
            with self.assertRaises(quadnav.InputError) as e:
                quadnav.estimate(os.path.join(flight, "sensors.csv"), config=config)
        self.assertEqual("quadnav: error: " + str(e.exception), err.strip())

    def test_an_infinite_cell_skips_its_row_with_the_readers_reason(self):
        flight = support.cli_flight()
        csv = os.path.join(flight, "sensors.csv")
        with open(csv, encoding="utf-8") as f:
            lines = f.read().splitlines()
        gyro = lines[0].split(",").index("gyro_x_rad_s")
        cells = lines[40].split(",")
        cells[gyro] = "inf"
        lines[40] = ",".join(cells)  # line 41 of the file, row 39 of the table
        with tempfile.TemporaryDirectory() as d:
            bad = os.path.join(d, "sensors.csv")
            with open(bad, "w", encoding="utf-8") as f:
                f.write("\n".join(lines) + "\n")
            _, out, _ = support.run_cli("estimate", bad, "--meta", os.path.join(flight, "meta.yaml"), "--filter", "ahrs",
                                        "--out", os.path.join(d, "out"))
        array = self.flight.sensors.array.copy()
        array[39, gyro] = math.inf
        run = quadnav.estimate(quadnav.Table(self.flight.sensors.columns, array, name=bad),
                               metadata=self.flight.metadata, filter="ahrs")
        self.assertEqual(run.skipped_sensors, [(41, "column 'gyro_x_rad_s': non-finite value 'inf'")])
        self.assertIn(f"skipped {bad}:41: column 'gyro_x_rad_s': non-finite value 'inf'", out)
        self.assertEqual(run.summary["skipped_input_rows"], 1)

    def test_arrays_of_the_wrong_shape_or_type_are_input_errors(self):
        t = self.flight.sensors
        with self.assertRaisesRegex(quadnav.InputError, "one column per name"):
            quadnav.estimate(quadnav.Table(t.columns, t.array[:, :-1], name="cut"))
        with self.assertRaisesRegex(quadnav.InputError, "is not a real number type"):
            quadnav.estimate({"t_s": ["a", "b"]})
        with self.assertRaisesRegex(quadnav.InputError, "as long as 't_s'"):
            quadnav.estimate({"t_s": [0.0, 1.0], "gyro_x_rad_s": [0.0]})
        with self.assertRaisesRegex(quadnav.InputError, "'filter': 'ekf': ahrs or full"):
            quadnav.estimate(t, metadata=self.flight.metadata, filter="ekf")


if __name__ == "__main__":
    unittest.main()
