"""The Python package against the command line it wraps: the same runs, the same currents,
the same damper laws, the same refusals."""

import json
import math
import os
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest

import honker

ROOT = Path(__file__).resolve().parents[2]
PAPER = str(ROOT / "assets/scenarios/paper.toml")


def cli(*args):
    """The `honker` binary CI built (HONKER_BIN), run from the project root."""
    exe = os.environ.get("HONKER_BIN") or str(
        Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / "release/honker"
    )
    return subprocess.run([exe, *args], cwd=ROOT, capture_output=True, text=True)


def cli_summary(*args):
    with tempfile.TemporaryDirectory() as d:
        out = cli("run", *args, "--no-timeseries", "--out", d)
        assert out.returncode == 0, out.stderr
        return json.loads(Path(d, "summary.json").read_text())


def test_run_gives_the_clis_mean_w_bit_for_bit():
    r = honker.run(PAPER, controller="wheel-load")
    theirs = cli_summary("--scenario", PAPER, "--controller", "wheel-load")
    assert r.summary["w_mean"] == theirs["w_mean"], (r.summary["w_mean"], theirs["w_mean"])
    assert list(r.timeseries.columns)[:3] == ["t_s", "w", "w_hat"]
    assert len(r.timeseries) == r.summary["steps"]
    # W recomputed from the tyre-load columns: sqrt(sum dN^2) / Q_st.
    dn = r.timeseries[["dn_fl_n", "dn_fr_n", "dn_rl_n", "dn_rr_n"]].to_numpy()
    w = np.sqrt((dn**2).sum(axis=1)) / r.summary["q_st_n"]
    assert np.max(np.abs(w - r.timeseries["w"].to_numpy())) < 1e-12


def test_set_changes_a_key_as_the_cli_does():
    r = honker.run(PAPER, controller="passive", set={"duration_s": 5.0, "dampers.lag": False})
    theirs = cli_summary(
        "--scenario", PAPER, "--controller", "passive", "--set", "duration_s=5.0", "--set", "dampers.lag=false"
    )
    assert r.summary["w_mean"] == theirs["w_mean"]
    assert r.summary["sim_s"] == pytest.approx(5.0)


def test_a_python_loop_through_controller_gives_the_clis_currents():
    """The reference model stepped from Python, its sensors through `Controller`, gives the
    currents `honker run` records, to 1e-9 A (the same code, the same order of operations)."""
    sets = {"duration_s": 5.0}
    theirs = honker.run(PAPER, controller="clipped-lq", set=sets).timeseries
    vehicle = honker.ReferenceVehicle(PAPER, set=sets)
    ctrl = honker.Controller("clipped-lq", PAPER, set=sets)
    currents = []
    for _ in range(len(theirs)):
        s = vehicle.sensors()
        i, f = ctrl.step(s)
        currents.append(i)
        vehicle.step(f)
    ours = np.asarray(currents)
    want = theirs[["i_fl_a", "i_fr_a", "i_rl_a", "i_rr_a"]].to_numpy()
    assert np.max(np.abs(ours - want)) < 1e-9, np.max(np.abs(ours - want))
    assert np.max(want) > 0.1, "the controller never moved the currents"


def test_the_dampers_force_follows_its_toml_law():
    """paper-sim's two-parameter law computed from its file here (no friction, T0 = 0: F = C(i) v
    on each branch, C linear in current between the table's rows, the steep branch above every
    C), against the package's force; and the inverse returns the current of a force."""
    import tomllib

    law = tomllib.loads((ROOT / "assets/dampers/paper-sim.toml").read_text())
    d = honker.Damper.load("paper-sim")
    assert d.name == law["name"]
    v = np.linspace(-0.6, 0.6, 25)
    for i in (0.0, 0.7, 2.0):
        c_reb = np.interp(i, law["current_a"], law["c_rebound_nspm"])
        c_comp = np.interp(i, law["current_a"], law["c_compression_nspm"])
        want = np.where(v >= 0, c_reb * v, c_comp * v)
        got = d.force(v, i)
        assert got.shape == v.shape
        assert np.max(np.abs(got - want)) <= 1e-9 * np.max(np.abs(want)), (i, got - want)
    lo, hi = d.allowed(v)
    assert np.all(lo <= hi)
    mid = 0.5 * (lo + hi)
    i = d.current_for(mid, v)
    back = d.force(v, i)
    moving = np.abs(v) > 0.01
    assert np.max(np.abs(back[moving] - mid[moving])) < 1e-6 * np.max(np.abs(mid))
    assert d.force(0.3, 2.0) == pytest.approx(66450.0 * 0.3)


def test_bad_input_raises_with_the_one_line_message():
    with pytest.raises(honker.HonkerError, match="duration_s"):
        honker.run(PAPER, set={"duration_s": -1.0})
    with pytest.raises(honker.HonkerError, match="clairvoyant"):
        honker.run(PAPER, controller="clairvoyant")
    with pytest.raises(honker.HonkerError, match="no/such"):
        honker.run("/no/such/scenario.toml")
    with pytest.raises(honker.HonkerError, match="nope"):
        honker.Damper.load("nope")
    ctrl = honker.Controller("wheel-load", PAPER)
    with pytest.raises(honker.HonkerError, match="spring_force_n"):
        ctrl.step({"damper_velocity_mps": [0.0] * 4})


def test_a_bad_sensor_value_sends_its_corner_to_the_fail_safe_current():
    ctrl = honker.Controller("wheel-load", PAPER)
    s = {k: [0.1, 0.1, 0.1, 0.1] for k in ctrl.SENSORS}
    s["seat_accel_mps2"] = [math.nan, 0.0, 0.0, 0.0]
    for _ in range(50):
        i, f = ctrl.step(s)
    assert np.all(np.isfinite(i)) and np.all(np.isfinite(f))
    assert i[0] == honker.Damper.load("paper-sim").current_range[0]


def test_sweep_returns_the_runs_table_the_cli_writes(tmp_path):
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(
        f"""scenario = "{PAPER}"
controllers = ["passive", "wheel-load"]
[vary]
duration_s = [5.0, 6.0]
"""
    )
    table = honker.sweep(str(sweep))
    assert len(table) == 4, table
    mine = cli("sweep", str(sweep), "--out", str(tmp_path / "cli"))
    assert mine.returncode == 0, mine.stderr
    import pandas as pd

    theirs = pd.read_csv(tmp_path / "cli" / "runs.csv")
    assert list(table["w_mean"]) == list(theirs["w_mean"])


def test_compare_gives_one_row_per_controller(tmp_path):
    t = honker.compare(PAPER, ["passive", "wheel-load"], set={"duration_s": 5.0}, out=str(tmp_path))
    assert list(t["controller"]) == ["passive", "wheel-load"]
    assert (tmp_path / "w_bars.png").exists() or any(tmp_path.glob("*.png"))


def test_bound_is_admissible_and_replays_to_its_figure(tmp_path):
    """The bound's commands replayed through `honker run` give the bound's own mean W, and it
    is no worse than the passive-equivalent start it searched from."""
    b = honker.bound(PAPER, set={"duration_s": 6.0}, iterations=30, out=str(tmp_path))
    replay = cli_summary(
        "--scenario", PAPER, "--set", "duration_s=6.0", "--controller", "replay",
        "--commands", str(tmp_path / "commands.csv"),
    )
    assert replay["w_mean"] == pytest.approx(b["optimum_upper_w_mean"], rel=1e-9), (replay, b)
    assert b["optimum_upper_w_mean"] <= b["passive_w_mean"]
