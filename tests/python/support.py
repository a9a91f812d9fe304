"""What the Python tests share: the built program (QUADNAV_EXE, set by ctest), its runs of the default
flight in a temporary directory (once per test process), and reading its CSV files as quadnav.Table."""

import os
import subprocess
import tempfile
import unittest

import numpy as np

import quadnav

EXE = os.environ.get("QUADNAV_EXE", "")
SOURCE_DIR = os.environ.get("QUADNAV_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))


def run_cli(*args, check=True):
    """`quadnav ARGS`: (exit code, stdout, stderr)."""
    p = subprocess.run([EXE, *args], capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError(f"quadnav {' '.join(args)} exited {p.returncode}: {p.stderr}")
    return p.returncode, p.stdout, p.stderr


def read_table(path):
    """A CSV file of quadnav (header, numbers, empty cells) as a Table (NaN = empty cell)."""
    with open(path, encoding="utf-8") as f:
        columns = f.readline().strip().split(",")
    array = np.genfromtxt(path, delimiter=",", skip_header=1, dtype=np.float64, missing_values="", filling_values=np.nan)
    return quadnav.Table(columns, array.reshape(-1, len(columns)), name=path)


_work = None


def cli_flight():
    """The default flight as `quadnav simulate --out DIR` writes it (DIR, shared by the tests of a process)."""
    global _work
    if _work is None:
        _work = tempfile.TemporaryDirectory(prefix="quadnav_python_test_")
        run_cli("-q", "simulate", "--out", os.path.join(_work.name, "flight"))
    return os.path.join(_work.name, "flight")


def cli_estimate(name, *args):
    """`quadnav estimate` over the CLI's default flight with its truth as reference: its output directory."""
    flight = cli_flight()
    out = os.path.join(flight, name)
    if not os.path.exists(os.path.join(out, "summary.json")):
        run_cli("-q", "estimate", os.path.join(flight, "sensors.csv"), "--reference", os.path.join(flight, "truth.csv"),
                *args, "--out", out)
    return out


class TestCase(unittest.TestCase):
    def setUp(self):
        if not EXE or not os.access(EXE, os.X_OK):
            self.fail("QUADNAV_EXE must name the built quadnav program (ctest sets it)")

    def assertSameCells(self, a, b, what):
        """Two arrays equal cell for cell, bit for bit, NaN (empty) where the other is NaN."""
        self.assertEqual(a.shape, b.shape, what)
        same = (a == b) | (np.isnan(a) & np.isnan(b))
        if not same.all():
            i, j = np.argwhere(~same)[0]
            self.fail(f"{what}: {int((~same).sum())} cells differ, first at row {i}, column {j}: {a[i, j]!r} != {b[i, j]!r}")
