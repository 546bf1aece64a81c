"""The Honker 2000 with magnetorheological dampers, from Python.

Runs give their ``summary.json`` as a dict and their time series as a pandas DataFrame; the
damper laws, the controllers and the 7-DOF reference model are the command line's own, for use
in your own loops::

    import honker
    r = honker.run("assets/scenarios/paper.toml", controller="wheel-load")
    r.summary["w_mean"], r.timeseries.plot(x="t_s", y="w")

Every refusal (a bad file, key or value) raises :class:`HonkerError` with the command line's
one-line message.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple

import json

import numpy as np
import pandas as pd

from . import _honker
from ._honker import HonkerError

__all__ = ["run", "Run", "sweep", "compare", "bound", "Damper", "Controller", "ReferenceVehicle", "HonkerError", "CORNERS"]

#: The corners, in the order of every per-corner array.
CORNERS = ("FL", "FR", "RL", "RR")


def _sets(set: Optional[Mapping[str, Any]]) -> list:
    """``{key: value}`` as ``--set KEY=VALUE`` pairs: values are written as TOML."""
    out = []
    for k, v in (set or {}).items():
        if isinstance(v, bool):
            text = "true" if v else "false"
        elif isinstance(v, str):
            text = json.dumps(v)
        else:
            text = repr(float(v)) if isinstance(v, float) else str(v)
        out.append((str(k), text))
    return out


@dataclass
class Run:
    """A run's results: ``summary`` (the keys of ``summary.json``) and ``timeseries`` (the
    columns of ``timeseries.csv``, one row per recorded step)."""

    summary: Dict[str, Any]
    timeseries: pd.DataFrame

    def timeseries_polars(self):
        """The time series as a polars DataFrame (polars must be installed)."""
        import polars as pl

        return pl.from_pandas(self.timeseries)


def run(
    scenario: str,
    controller: str = "wheel-load",
    model: str = "reference",
    set: Optional[Mapping[str, Any]] = None,
    record_every: int = 1,
) -> Run:
    """Run ``scenario`` (a scenario file) with ``controller`` on ``model`` (``reference``,
    ``rapier`` or ``bevy``), the keys in ``set`` changed as ``--set`` changes them, exactly as
    ``honker run`` does. The simulation runs with the GIL released."""
    summary, header, columns = _honker.run(
        str(scenario), controller, model, _sets(set), int(record_every)
    )
    frame = pd.DataFrame({h: np.asarray(c) for h, c in zip(header, columns)})
    for c in header:
        if c.startswith("fault"):
            frame[c] = frame[c].astype(np.int64)
    return Run(json.loads(summary), frame)


def sweep(path: str, out: Optional[str] = None) -> pd.DataFrame:
    """Run a sweep file (``honker sweep``) in parallel with the GIL released: its runs table
    (``runs.csv``, one row per run) as a DataFrame; the table stays in ``out`` when given."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        where = str(out) if out is not None else tmp
        _honker.sweep(str(path), where)
        return pd.read_csv(f"{where}/runs.csv")


def compare(
    scenario: str,
    controllers: Sequence[str] = ("passive", "wheel-load", "clipped-lq"),
    model: str = "reference",
    set: Optional[Mapping[str, Any]] = None,
    out: str = "out/compare",
    bound: bool = False,
) -> pd.DataFrame:
    """``honker compare``: the controllers on one scenario (with ``bound``, the semi-active
    bound beside them), its figures drawn to ``out``; one row per run, the keys of
    ``summary.json``."""
    runs = _honker.compare(str(scenario), list(controllers), model, _sets(set), str(out), bool(bound))
    return pd.DataFrame([json.loads(r) for r in runs])


def bound(
    scenario: str,
    set: Optional[Mapping[str, Any]] = None,
    block_ms: float = 5.0,
    iterations: int = 800,
    out: str = "out/bound",
) -> Dict[str, Any]:
    """``honker bound``: the best admissible command found with the whole road known (an upper
    bound on what any controller can do with these dampers), searched with the GIL released;
    ``bound.json`` as a dict. Its commands stay in ``out/commands.csv``, for
    ``honker run --controller replay --commands``."""
    _honker.bound(str(scenario), _sets(set), float(block_ms), int(iterations), str(out))
    with open(f"{out}/bound.json") as f:
        return json.load(f)


class Damper:
    """A damper law: a shipped name (``paper-sim``, ``hardware-like``, ``stock``, ...) or a
    damper file. Every method takes numbers or numpy arrays and broadcasts them."""

    def __init__(self, inner: Any):
        self._d = inner

    @classmethod
    def load(cls, spec: str) -> "Damper":
        """The damper a shipped name or a file names."""
        return cls(_honker.Damper.load(str(spec)))

    @property
    def name(self) -> str:
        return self._d.name

    @property
    def current_range(self) -> Tuple[float, float]:
        """The coil current range, A."""
        return self._d.current_range

    @property
    def lag_tau_s(self) -> float:
        """The coil field lag's time constant, s."""
        return self._d.lag_tau_s

    def force(self, v, current):
        """Force, N (tension positive), at damper velocity ``v`` (m/s, extension positive)
        and coil current ``current`` (A)."""
        v, i = np.broadcast_arrays(np.asarray(v, float), np.asarray(current, float))
        out = np.asarray(self._d.force(v.ravel().tolist(), i.ravel().tolist()))
        return out.reshape(v.shape) if v.shape else float(out[0])

    def allowed(self, v):
        """Omega(v): the smallest and the largest force (N) reachable at ``v`` (m/s)."""
        v = np.asarray(v, float)
        lo, hi = self._d.allowed(v.ravel().tolist())
        if not v.shape:
            return lo[0], hi[0]
        return np.asarray(lo).reshape(v.shape), np.asarray(hi).reshape(v.shape)

    def current_for(self, force, v):
        """The current (A) giving ``force`` (N) at ``v`` (m/s), clipped to the range."""
        f, v = np.broadcast_arrays(np.asarray(force, float), np.asarray(v, float))
        out = np.asarray(self._d.current_for(f.ravel().tolist(), v.ravel().tolist()))
        return out.reshape(f.shape) if f.shape else float(out[0])


class Controller:
    """A shipped controller with a scenario's dampers, coil lag and sensors, stepped by your
    own model: each ``step`` is the suspension step ``honker run`` takes (controller, coil lag,
    damper law), so the same sensors give the command line's currents."""

    def __init__(
        self,
        name: str,
        scenario: str = "assets/scenarios/paper.toml",
        set: Optional[Mapping[str, Any]] = None,
        dt: Optional[float] = None,
    ):
        self._c = _honker.Controller(name, str(scenario), _sets(set), dt)

    #: The sensor values ``step`` reads, each four numbers FL FR RL RR.
    SENSORS = tuple(_honker.Controller.sensor_fields())

    @property
    def dt(self) -> float:
        """The step, s."""
        return self._c.dt_s

    def step(self, sensors: Mapping[str, Sequence[float]]):
        """One step from ``sensors`` (a mapping of :attr:`SENSORS` to four values each; a value
        that is not finite sends its corner to the fail-safe current): the effective coil
        currents (A) and the forces (N, tension positive) to apply over the step, FL FR RL RR."""
        rows = []
        for k in self.SENSORS:
            if k not in sensors:
                raise HonkerError(f"sensors: `{k}` missing (give {', '.join(self.SENSORS)})")
            row = np.asarray(sensors[k], float).ravel()
            if row.shape != (4,):
                raise HonkerError(f"sensors: `{k}` must be four values FL FR RL RR, found {row.size}")
            rows.append(row.tolist())
        currents, forces, _fault = self._c.step(rows)
        return np.asarray(currents), np.asarray(forces)


class ReferenceVehicle:
    """The 7-DOF reference model on a scenario's road (the command line's ``--model
    reference``), stepped by your own loop."""

    def __init__(self, scenario: str, set: Optional[Mapping[str, Any]] = None):
        self._v = _honker.ReferenceVehicle(str(scenario), _sets(set))

    @property
    def t(self) -> float:
        """Time, s."""
        return self._v.t_s

    @property
    def dt(self) -> float:
        """The step, s."""
        return self._v.dt_s

    def sensors(self) -> Dict[str, np.ndarray]:
        """What ideal sensors read now, as :meth:`Controller.step` takes it, and ``dn_n`` (the
        tyre-load changes, N, compression positive)."""
        rows, dn = self._v.sensors()
        out = {k: np.asarray(r) for k, r in zip(Controller.SENSORS, rows)}
        out["dn_n"] = np.asarray(dn)
        return out

    def step(self, forces_n: Sequence[float]) -> None:
        """One step with ``forces_n`` (N, tension positive) at the four corners."""
        self._v.step([float(f) for f in forces_n])
