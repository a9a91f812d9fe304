"""quadnav from Python: simulate a flight, estimate a log, step a filter, observability (docs/python.md).

    import quadnav
    flight = quadnav.simulate()                         # the built-in default flight
    run = quadnav.estimate(flight.sensors, reference=flight.truth, metadata=flight.metadata)
    run.summary["rmse_summary"]["position_m"], run.estimate["x_m"], run.verdict

Every function calls the C++ library (the extension _quadnav) that the command line calls: the same
readers, checks, filters, scores and schemas, so a result equals the files `quadnav simulate` and
`quadnav estimate` write. Tables are numpy arrays with column names (Table); a bad input raises
InputError (a ValueError) with the message the command line prints after "quadnav: error: ".
"""

import json
import math
import os

import numpy as np

from . import _quadnav
from ._quadnav import InputError, InternalError

__all__ = ["InputError", "InternalError", "Table", "Metadata", "Flight", "Estimate", "Filter", "Observability",
           "simulate", "estimate", "observability", "samples", "version"]

version = _quadnav.version


class Table:
    """A log as a 2-D float64 array (one row per record, NaN = empty cell) and its column names,
    the columns of the CSV file of the same log (docs/log-format.md). table["x_m"] is a view of one
    column (no copy); table.array the whole array (for a table made by quadnav, the C++ buffer itself)."""

    def __init__(self, columns, array, name="<array>"):
        self.columns = tuple(columns)
        self.array = array
        self.name = name
        self._index = {c: i for i, c in enumerate(self.columns)}

    @classmethod
    def from_dict(cls, columns, name="<array>"):
        """A table from {column name: 1-D array}, all of one length (copied into one array)."""
        names = list(columns)
        arrays = [_real_array(columns[c], f"{name}: column '{c}'") for c in names]
        for c, a in zip(names, arrays):
            if a.ndim != 1 or len(a) != len(arrays[0]):
                raise InputError(f"{name}: column '{c}' must be a 1-D array as long as '{names[0]}' "
                                 f"({len(arrays[0])} rows), has shape {a.shape}")
        array = np.column_stack(arrays) if arrays else np.empty((0, 0))
        return cls(names, array, name)

    def __getitem__(self, column):
        try:
            return self.array[:, self._index[column]]
        except KeyError:
            raise KeyError(f"{self.name}: no column '{column}' (has {', '.join(self.columns)})") from None

    def __contains__(self, column):
        return column in self._index

    def __len__(self):
        return self.array.shape[0]

    def keys(self):
        return self.columns

    def to_dict(self):
        """{column: view of the column}."""
        return {c: self[c] for c in self.columns}

    def __repr__(self):
        return f"Table({self.name!r}, {len(self)} rows x {len(self.columns)} columns: {', '.join(self.columns[:6])}" + (
            ", ...)" if len(self.columns) > 6 else ")")


class Metadata:
    """A log's metadata (meta.yaml, docs/log-format.md) as its YAML text; `name` stands in for the file in messages."""

    def __init__(self, yaml, name="<metadata>"):
        self.yaml = yaml
        self.name = name

    @classmethod
    def read(cls, path):
        with open(path, encoding="utf-8") as f:
            return cls(f.read(), os.fspath(path))

    def __repr__(self):
        return f"Metadata({self.name!r})"


class Flight:
    """A simulated flight: sensors, truth and commands tables (sensors.csv, truth.csv and commands.csv of
    `quadnav simulate`), its metadata (meta.yaml) and the tracking figures (summary)."""

    def __init__(self, d):
        self.name, self.source, self.seed = d["name"], d["source"], d["seed"]
        label = f"<simulated: {self.name}>"
        self.sensors = Table(*d["sensors"], name=label)
        self.truth = Table(*d["truth"], name=label)
        self.commands = Table(*d["commands"], name=label)
        self.metadata = Metadata(d["metadata"], f"<metadata of {self.name}>")
        self.summary = d["summary"]

    def __repr__(self):
        return f"Flight({self.name!r}, {self.summary['duration_s']:.1f} s, {len(self.sensors)} sensor rows)"


class Estimate:
    """A run of a filter over a log: estimate (estimate.csv's table), errors (errors.csv's, with a
    reference; else None), summary (summary.json as a dict), verdict (the run's last line), and what
    the setup noted or overrode and the input rows skipped ((line, reason); row i of an array is line i + 2)."""

    def __init__(self, d):
        self.estimate = Table(*d["estimate"], name="estimate")
        self.errors = Table(*d["errors"], name="errors") if d["errors"] is not None else None
        self.summary = json.loads(d["summary_json"])
        self.verdict = d["verdict"]
        self.notes, self.overrides = list(d["notes"]), list(d["overrides"])
        self.skipped_sensors, self.skipped_reference = list(d["skipped_sensors"]), list(d["skipped_reference"])

    def __repr__(self):
        return f"Estimate({self.summary['filter']}, {len(self.estimate)} rows; {self.verdict})"


def _real_array(a, what):
    a = np.asarray(a)
    if a.dtype.kind not in "fiub":
        raise InputError(f"{what}: the array's dtype {a.dtype} is not a real number type")
    return a.astype(np.float64, copy=False)


def _table_args(x, what):
    """(path, name, columns, array) for the extension: a file, a Table or a dict of columns."""
    if x is None:
        return None, "", [], None
    if isinstance(x, (str, os.PathLike)):
        return os.fspath(x), "", [], None
    if isinstance(x, dict):
        x = Table.from_dict(x, name=f"<{what}>")
    if not isinstance(x, Table):
        raise InputError(f"{what}: a path, a quadnav.Table or a dict of columns, not {type(x).__name__}")
    array = _real_array(x.array, x.name)
    if array.ndim != 2:
        raise InputError(f"{x.name}: the array must be 2-D (rows x columns), is {array.ndim}-D")
    return None, x.name, list(x.columns), array


def _ir_text(ir):
    """An IR set ("X1,Y1,Z1", a list of names, or None) as the extension's text ("": every IR sensor)."""
    return ir if isinstance(ir, str) else ",".join(ir) if ir else ""


def _options(filter, profile, config, ir, metadata, override_metadata):
    """The RunOptions of the arguments; with no metadata, the extension reads the one beside a log given
    as a path (as the CLI: meta.yaml beside sensors.csv)."""
    o = _quadnav.RunOptions()
    o.filter = filter
    o.profile = profile or ""
    o.config = os.fspath(config) if config is not None else ""
    o.ir = _ir_text(ir)
    if isinstance(metadata, Metadata):
        o.meta_yaml, o.meta_name = metadata.yaml, metadata.name
    elif metadata is not None:
        o.meta_path = os.fspath(metadata)
    o.override_metadata = override_metadata
    return o


def simulate(scenario=None, seed=None, duration_s=None):
    """Flies a scenario (a YAML file's path, YAML text containing a newline, or None: the built-in
    default flight, configs/scenario.yaml) as `quadnav simulate` does, on the truth. seed and
    duration_s override the scenario's. Returns a Flight."""
    path = yaml = None
    if scenario is not None:
        if isinstance(scenario, str) and "\n" in scenario:
            yaml = scenario
        else:
            path = os.fspath(scenario)
    return Flight(_quadnav.simulate(path, yaml, seed, duration_s))


def estimate(sensors, reference=None, filter="full", profile=None, config=None, ir=None, metadata=None,
             override_metadata=False):
    """Runs the AHRS (filter="ahrs", 6-3) or the 15-state filter ("full", 6-4) over a sensor log, as
    `quadnav estimate` does with the same options (--profile robust|thesis, --config FILE, --ir X1,Y1,Z1,
    --meta, --override-metadata). sensors and reference: a path (sensors.csv, truth.csv), a Table or a
    dict of columns; metadata: a Metadata, a path, or None (a path's meta.yaml beside it, else none).
    Returns an Estimate."""
    sp, sn, sc, sa = _table_args(sensors, "sensors")
    rp, rn, rc, ra = _table_args(reference, "reference")
    options = _options(filter, profile, config, ir, metadata, override_metadata)
    return Estimate(_quadnav.estimate(sp, sn, sc, sa, rp, rn, rc, ra, options))


def samples(table, start=0):
    """The rows of a sensors table from `start` as keyword arguments of Filter.step: t_s, gyro, acc,
    mag (3 values, NaN where the sensor did not sample) and ir (X1 ... Z2)."""
    cols = {c: i for i, c in enumerate(table.columns)}
    nan3 = np.full(3, math.nan)

    def group(names):
        return [cols[c] for c in names] if all(c in cols for c in names) else None

    gyro = group(["gyro_x_rad_s", "gyro_y_rad_s", "gyro_z_rad_s"])
    acc = group(["acc_x_m_s2", "acc_y_m_s2", "acc_z_m_s2"])
    mag_x = [c for c in table.columns if c.startswith("mag_x_")]
    mag = group([mag_x[0], "mag_y_" + mag_x[0][6:], "mag_z_" + mag_x[0][6:]]) if mag_x else None
    ir = [cols.get(f"ir_{s}_m") for s in ("x1", "x2", "y1", "y2", "z1", "z2")]
    a = table.array
    for k in range(start, len(table)):
        row = a[k]
        yield {"t_s": float(row[cols["t_s"]]),
               "gyro": row[gyro] if gyro else nan3, "acc": row[acc] if acc else nan3, "mag": row[mag] if mag else nan3,
               "ir": np.array([row[i] if i is not None else math.nan for i in ir])}


class Filter:
    """A filter stepped sample by sample. Filter(sensors, ...) takes estimate()'s arguments (no reference)
    and starts the filter as estimate() does: initialised over the log's init window (its first
    init_window_s, the vehicle at rest), that window's rows held; step() it from next_row on. A filter
    stepped over every row of the log gives estimate()'s rows bit for bit.

        f = quadnav.Filter(flight.sensors, metadata=flight.metadata)
        for s in quadnav.samples(flight.sensors, start=f.next_row):
            if f.step(**s):
                print(f.state[:3], f.sigma[:3])
    """

    def __init__(self, sensors, filter="full", profile=None, config=None, ir=None, metadata=None,
                 override_metadata=False):
        sp, sn, sc, sa = _table_args(sensors, "sensors")
        self._f = _quadnav.Filter(sp, sn, sc, sa, _options(filter, profile, config, ir, metadata, override_metadata))
        self.next_row = self._f.next_row
        self.columns = tuple(self._f.columns)  # of row (estimate.csv's)
        self.states = tuple(self._f.states)

    def step(self, t_s, gyro=None, acc=None, mag=None, ir=None):
        """One sample at t_s [s]: gyro [rad/s], acc [m/s^2] (specific force), mag (the log's unit) as 3 values
        (NaN or None: not sampled), ir as 6 ranges [m] (X1, X2, Y1, Y2, Z1, Z2; NaN: no reading).
        Returns False (and changes nothing) when the sample is older than the filter."""
        def vec(v, n, what):
            if v is None:
                return None
            v = _real_array(v, what)
            if v.shape != (n,):
                raise InputError(f"'{what}': must hold {n} values, has shape {v.shape}")
            return v
        return self._f.step(float(t_s), vec(gyro, 3, "gyro"), vec(acc, 3, "acc"), vec(mag, 3, "mag"), vec(ir, 6, "ir"))

    @property
    def row(self):
        """The last step's estimate.csv row (state, sigma, NIS, innovations, validity, status), as `columns`."""
        return self._f.row

    @property
    def state(self):
        return self._f.state

    @property
    def covariance(self):
        return self._f.covariance

    @property
    def sigma(self):
        return np.sqrt(np.diag(self._f.covariance))

    @property
    def attitude(self):
        """q_ned_body as (w, x, y, z)."""
        return self._f.attitude

    @property
    def validity(self):
        """{"position": bool, "velocity": bool, "attitude": bool} of the last step."""
        return self._f.validity


class Observability:
    """Rank and condition number of the full filter's observability matrix (6-18, 6-19) at points
    along a flight, for one IR set: t_s, rank (int), condition (inf where sigma_min = 0) arrays;
    every_n, the rows between points of a trajectory (0 for a flown scenario)."""

    def __init__(self, d):
        self.ir, self.states, self.every_n = d["ir"], d["states"], d["every_n"]
        self.t_s, self.condition = d["t_s"], d["condition"]
        self.rank = d["rank"].astype(np.int64)

    @property
    def min_rank(self):
        return int(self.rank.min())

    @property
    def max_rank(self):
        return int(self.rank.max())

    @property
    def median_condition(self):
        """As `quadnav observe` reports it: the upper median of the points' condition numbers."""
        c = np.sort(self.condition)
        return float(c[len(c) // 2])

    def __repr__(self):
        return (f"Observability(IR {self.ir}: rank {self.min_rank}..{self.max_rank} of {self.states}, "
                f"median condition {self.median_condition:.3g}, {len(self.t_s)} points)")


def observability(ir=None, scenario=None, seed=None, every_s=1.0, trajectory=None, metadata=None, every_n=0):
    """Observability of the full filter with the IR set `ir` ("X1,Y1,Z1" or a list; None: every IR sensor
    of the flight) at the true state: every every_s seconds along a flown scenario (a path, or None: the
    built-in default flight), as `quadnav observe --filter full --ir ...`; or, with `trajectory` (a
    truth.csv's path, a Table or a dict of columns), at every every_n-th row of a logged flight (0: about
    10 Hz) in the world of its metadata (a Metadata, a path, or None: a path's meta.yaml beside it, else the
    scenario's), as `quadnav observe --filter full --trajectory TRUTH.csv --out DIR`'s observability.csv.
    Returns an Observability."""
    ir = _ir_text(ir)
    path = os.fspath(scenario) if scenario is not None else None
    tp, tn, tc, ta = _table_args(trajectory, "trajectory")
    options = _options("full", None, None, None, metadata, False)
    if every_n < 0:
        raise InputError(f"'every_n': must be >= 0 (0: about 10 Hz), is {every_n}")
    return Observability(_quadnav.observability(path, seed, ir, float(every_s), tp, tn, tc, ta, options, int(every_n)))
