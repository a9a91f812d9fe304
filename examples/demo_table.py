#!/usr/bin/python3
"""The estimation RMSE table that scripts/demo prints (README, "Quick start"), from Python: the
built-in default flight simulated, then estimated from its sensors by the AHRS (6-3), the full filter
(6-4) and the full filter on the sigma-point engine (6-6, configs/full-ukf.yaml), thesis profile.

    PYTHONPATH=build/python /usr/bin/python3 examples/demo_table.py        # in memory, with `import quadnav`
    /usr/bin/python3 examples/demo_table.py --from out/default             # the summary.json files of scripts/demo

The table is drawn from the three runs' summaries (summary.json's keys) by rmse_table, which
scripts/demo uses too: the same figures either way.
"""

import argparse
import json
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
UKF_CONFIG = os.path.join(HERE, "..", "configs", "full-ukf.yaml")


def rmse_table(ahrs, full, ukf):
    """The table's lines from the summaries (dicts of summary.json) of the AHRS, full and full UKF runs."""
    deg = 180 / math.pi

    def r(s, k):
        return s["rmse"].get(k)

    lines = ["estimation RMSE on the default flight      AHRS (6-3)   full filter (6-4)   full, UKF (6-6)"]
    for k, name in (("phi_rad", "roll"), ("theta_rad", "pitch"), ("psi_rad", "yaw")):
        lines.append(f"  {name:<10s} [deg]                    {r(ahrs, k) * deg:10.2f}   {r(full, k) * deg:10.2f}"
                     f"          {r(ukf, k) * deg:10.2f}")
    for k in ("gyro_bias_x_rad_s", "gyro_bias_y_rad_s", "gyro_bias_z_rad_s"):
        lines.append(f"  {k:<26s}        {r(ahrs, k):10.4f}   {r(full, k):10.4f}          {r(ukf, k):10.4f}")
    lines.append(f"  position [m]                                  -   {full['rmse_summary']['position_m']:10.3f}"
                 f"          {ukf['rmse_summary']['position_m']:10.3f}")
    lines.append(f"  mean NEES (dof)                      {ahrs['nees']['mean']:7.2f} ({ahrs['nees']['dof']})"
                 f"  {full['nees']['mean']:7.2f} ({full['nees']['dof']})       {ukf['nees']['mean']:7.2f} ({ukf['nees']['dof']})")
    return lines


def summaries_in_memory():
    import quadnav  # noqa: E402  (only this mode needs the module)

    flight = quadnav.simulate()
    print(f"simulated '{flight.name}' ({flight.source}): {flight.summary['duration_s']:.1f} s, "
          f"{len(flight.truth)} truth rows, {len(flight.sensors)} sensor rows")
    runs = [quadnav.estimate(flight.sensors, reference=flight.truth, metadata=flight.metadata, profile="thesis", **kw)
            for kw in ({"filter": "ahrs"}, {"filter": "full"}, {"filter": "full", "config": UKF_CONFIG})]
    return [run.summary for run in runs]


def summaries_from(out):
    def load(name):
        with open(os.path.join(out, name, "summary.json"), encoding="utf-8") as f:
            return json.load(f)
    return [load("ahrs"), load("full"), load("full-ukf")]


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--from", dest="out", help="scripts/demo's output directory (ahrs/, full/, full-ukf/ summary.json)")
    args = p.parse_args(argv)
    summaries = summaries_from(args.out) if args.out else summaries_in_memory()
    print()
    print("\n".join(rmse_table(*summaries)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
