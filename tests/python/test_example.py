"""examples/demo_table.py, run as a user runs it, prints the table that scripts/demo prints from the
files of `quadnav simulate` and `quadnav estimate` (README, "Quick start"): the same figures."""

import os
import subprocess
import sys
import unittest

import support

EXAMPLE = os.path.join(support.SOURCE_DIR, "examples", "demo_table.py")
UKF_CONFIG = os.path.join(support.SOURCE_DIR, "configs", "full-ukf.yaml")


class DemoTable(support.TestCase):
    def test_prints_the_demos_table(self):
        out = support.cli_flight()
        support.cli_estimate("ahrs", "--profile", "thesis", "--filter", "ahrs")
        support.cli_estimate("full", "--profile", "thesis", "--filter", "full")
        support.cli_estimate("full-ukf", "--profile", "thesis", "--filter", "full", "--config", UKF_CONFIG)
        demo = subprocess.run([sys.executable, EXAMPLE, "--from", out], capture_output=True, text=True, check=True).stdout
        python = subprocess.run([sys.executable, EXAMPLE], capture_output=True, text=True, check=True,
                                env=dict(os.environ)).stdout
        table = demo.strip().splitlines()
        self.assertEqual(len(table), 9)
        self.assertTrue(table[0].startswith("estimation RMSE on the default flight"))
        self.assertIn("simulated 'default-flight' (built-in): 60.0 s, 6001 truth rows, 9897 sensor rows", python)
        self.assertEqual(python.strip().splitlines()[-9:], table)


if __name__ == "__main__":
    unittest.main()
