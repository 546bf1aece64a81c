//! `honker._honker`: the Python bindings' native module (the `honker` package wraps it in
//! numpy and pandas; see `python/honker/__init__.py`). Every function calls the same code as the
//! command line: a run is `honker::app::jobs::run`, a controller steps through the one
//! suspension step the run loop uses, the reference model is the command line's.

use honker::app::fmu::{corner_sensors, SENSOR_FIELDS};
use honker::app::jobs::{self, RunOptions};
use honker::input::scenario::Scenario;
use honker::model::plant::Plant;
use honker::model::reference::ReferenceModel;
use honker::model::sim::{MemoryRecorder, CSV_HEADER};
use mrd::control::{CornerSensors, Sensors, CORNERS};
use mrd::damper::{AnyDamper, DamperFile, DamperLaw};
use mrd::suspension::Suspension;
use pyo3::create_exception;
use pyo3::prelude::*;

create_exception!(
    honker,
    HonkerError,
    pyo3::exceptions::PyValueError,
    "A scenario, damper file, key or value the simulator refused: the one-line message names the file and field."
);

fn fail(e: impl std::fmt::Display) -> PyErr {
    HonkerError::new_err(e.to_string())
}

/// A scenario file with `sets` (key, TOML value text) applied, as `--set KEY=VALUE` does.
fn scenario(path: &str, sets: &[(String, String)]) -> PyResult<Scenario> {
    let parsed = sets
        .iter()
        .map(|(k, v)| honker::input::scenario::parse_set(&format!("{k}={v}")))
        .collect::<Result<Vec<_>, _>>()
        .map_err(fail)?;
    Scenario::load_with(path, &parsed).map_err(fail)
}

/// One run: its `summary.json` text, the time series' column names and its columns.
#[pyfunction]
#[pyo3(signature = (scenario_path, controller, model, sets, record_every))]
fn run(
    py: Python<'_>,
    scenario_path: &str,
    controller: &str,
    model: &str,
    sets: Vec<(String, String)>,
    record_every: usize,
) -> PyResult<(String, Vec<String>, Vec<Vec<f64>>)> {
    let s = scenario(scenario_path, &sets)?;
    if record_every == 0 {
        return Err(fail("record_every: must be at least 1"));
    }
    py.allow_threads(|| {
        let mut mem = MemoryRecorder::new(record_every);
        let r = jobs::run(&s, controller, model, RunOptions::default().memory(&mut mem))
            .map_err(|e| e.to_string())?;
        let summary = serde_json::to_string(&r).map_err(|e| e.to_string())?;
        let mut columns = vec![Vec::with_capacity(mem.rows.len()); CSV_HEADER.len()];
        for row in &mem.rows {
            for (c, v) in columns.iter_mut().zip(honker::app::record::row_values(row)) {
                c.push(v);
            }
        }
        Ok((summary, CSV_HEADER.iter().map(|h| h.to_string()).collect(), columns))
    })
    .map_err(|e: String| fail(e))
}

/// A sweep file's runs on the thread pool (the GIL released), their table written to
/// `out/runs.csv`; the number of runs.
#[pyfunction]
fn sweep(py: Python<'_>, path: &str, out: &str) -> PyResult<usize> {
    let s = honker::input::sweep::Sweep::load(std::path::Path::new(path)).map_err(fail)?;
    py.allow_threads(|| honker::input::sweep::run(&s, std::path::Path::new(out), None, false))
        .map_err(fail)
}

/// `honker compare`: the controllers on one scenario, figures and time series to `out`; each
/// run's `summary.json` text.
#[pyfunction]
#[pyo3(signature = (scenario_path, controllers, model, sets, out, with_bound))]
fn compare(
    py: Python<'_>,
    scenario_path: &str,
    controllers: Vec<String>,
    model: &str,
    sets: Vec<(String, String)>,
    out: &str,
    with_bound: bool,
) -> PyResult<Vec<String>> {
    let s = scenario(scenario_path, &sets)?;
    let ts = jobs::TimeSeriesOptions { off: true, ..Default::default() };
    let runs = py
        .allow_threads(|| {
            honker::app::compare::compare(
                &s,
                &controllers,
                model,
                std::path::Path::new(out),
                with_bound,
                &ts,
            )
        })
        .map_err(fail)?;
    runs.iter().map(|r| serde_json::to_string(r).map_err(fail)).collect()
}

/// `honker bound`: the best admissible command found with the whole road known, written to
/// `out` (`bound.json`, `commands.csv`) with the GIL released.
#[pyfunction]
#[pyo3(signature = (scenario_path, sets, block_ms, iterations, out))]
fn bound(
    py: Python<'_>,
    scenario_path: &str,
    sets: Vec<(String, String)>,
    block_ms: f64,
    iterations: usize,
    out: &str,
) -> PyResult<()> {
    let s = scenario(scenario_path, &sets)?;
    let opts =
        honker::app::bound::BoundOptions { block_s: block_ms * 1e-3, iterations, start: None };
    py.allow_threads(|| jobs::bound(&s, &opts, std::path::Path::new(out))).map_err(fail)
}

/// A damper law from a shipped name or a damper file.
#[pyclass(module = "honker._honker")]
struct Damper {
    law: AnyDamper,
    #[pyo3(get)]
    name: String,
    #[pyo3(get)]
    lag_tau_s: f64,
}

#[pymethods]
impl Damper {
    #[staticmethod]
    fn load(spec: &str) -> PyResult<Self> {
        let f = DamperFile::named_or_file(spec).map_err(fail)?;
        Ok(Self { law: f.law, name: f.name, lag_tau_s: f.lag_tau_s })
    }

    /// Force, N (tension positive), at damper velocities `v` (m/s) and currents `i` (A).
    fn force(&self, v: Vec<f64>, i: Vec<f64>) -> Vec<f64> {
        v.iter().zip(&i).map(|(&v, &i)| self.law.force(v, i)).collect()
    }

    /// Omega(v): the smallest and the largest force reachable at each velocity, N.
    fn allowed(&self, v: Vec<f64>) -> (Vec<f64>, Vec<f64>) {
        v.iter()
            .map(|&v| {
                let a = self.law.allowed(v);
                (a.min_n, a.max_n)
            })
            .unzip()
    }

    /// The current (A) that gives each force `f` (N) at velocity `v` (m/s), clipped to the
    /// current range (the inverse characteristic the controllers use).
    fn current_for(&self, f: Vec<f64>, v: Vec<f64>) -> Vec<f64> {
        let hold = self.law.fail_safe_current();
        f.iter().zip(&v).map(|(&f, &v)| self.law.current_for(v, f, hold)).collect()
    }

    /// The coil current range, A.
    #[getter]
    fn current_range(&self) -> (f64, f64) {
        let [a, b] = self.law.current_range();
        (a, b)
    }
}

/// A controller with the scenario's dampers, coil lag, sensors and wheel-load estimate: the
/// suspension step of the run loop, stepped by the caller's own model.
#[pyclass(module = "honker._honker", unsendable)]
struct Controller {
    controller: Box<dyn mrd::control::Controller>,
    suspension: Suspension,
    #[pyo3(get)]
    dt_s: f64,
    #[pyo3(get)]
    t_s: f64,
}

fn sensor_values(c: &[CornerSensors; CORNERS]) -> [[f64; CORNERS]; 6] {
    [
        c.map(|c| c.damper_velocity_mps),
        c.map(|c| c.spring_deflection_m),
        c.map(|c| c.spring_force_n),
        c.map(|c| c.seat_accel_mps2),
        c.map(|c| c.body_velocity_mps),
        c.map(|c| c.axle_velocity_mps),
    ]
}

#[pymethods]
impl Controller {
    #[new]
    #[pyo3(signature = (name, scenario_path, sets, dt_s))]
    fn new(
        name: &str,
        scenario_path: &str,
        sets: Vec<(String, String)>,
        dt_s: Option<f64>,
    ) -> PyResult<Self> {
        let mut s = scenario(scenario_path, &sets)?;
        if let Some(dt) = dt_s {
            if !(dt > 0.0 && dt <= 0.01) {
                return Err(fail(format!("dt_s: must be above 0 and at most 0.01 s, found {dt}")));
            }
            s.dt_s = dt;
            s.controller.lq.dt_s = dt;
        }
        let p = jobs::vehicle_params(&s).map_err(fail)?;
        let controller = jobs::make_controller(name, &s, &p).map_err(fail)?;
        let suspension = honker::model::sim::suspension_for(&s, &p, &*controller);
        Ok(Self { controller, suspension, dt_s: s.dt_s, t_s: 0.0 })
    }

    /// The names of the sensor values `step` reads, each four numbers FL FR RL RR.
    #[staticmethod]
    fn sensor_fields() -> Vec<&'static str> {
        SENSOR_FIELDS.to_vec()
    }

    /// One step: the six sensor rows (see `sensor_fields`) in, the effective coil currents (A)
    /// and the damper forces (N) to apply over the step out, and the corners that faulted.
    fn step(
        &mut self,
        values: [[f64; CORNERS]; 6],
    ) -> ([f64; CORNERS], [f64; CORNERS], [bool; CORNERS]) {
        let sensors =
            Sensors { dt_s: self.dt_s, corners: corner_sensors(&values), road_ahead_m: None };
        let out = self.suspension.step(&mut *self.controller, self.t_s, &sensors);
        self.t_s += self.dt_s;
        (out.current_a, out.applied_n(), out.fault)
    }
}

/// The command line's 7-DOF reference model on a scenario's road, stepped from Python.
#[pyclass(module = "honker._honker", unsendable)]
struct ReferenceVehicle {
    model: ReferenceModel,
    #[pyo3(get)]
    dt_s: f64,
}

#[pymethods]
impl ReferenceVehicle {
    #[new]
    #[pyo3(signature = (scenario_path, sets))]
    fn new(scenario_path: &str, sets: Vec<(String, String)>) -> PyResult<Self> {
        let s = scenario(scenario_path, &sets)?;
        let p = jobs::vehicle_params(&s).map_err(fail)?;
        let road = honker::model::road_for(&s, &p).map_err(fail)?;
        let mut model = ReferenceModel::new(p, road, [s.seat_x_m, s.seat_y_m])
            .with_integrator(s.reference_integrator);
        model.prepare(s.dt_s);
        Ok(Self { model, dt_s: s.dt_s })
    }

    /// Time, s.
    #[getter]
    fn t_s(&self) -> f64 {
        self.model.time_s()
    }

    /// What ideal sensors read now: the six rows of `Controller.sensor_fields()`, and the
    /// tyre-load changes (N, compression positive).
    fn sensors(&self) -> ([[f64; CORNERS]; 6], [f64; CORNERS]) {
        let t = self.model.truth();
        (sensor_values(&t.sensors.corners), t.dn_n)
    }

    /// One step of `dt_s` with the forces `forces_n` (N, tension positive) at the corners.
    fn step(&mut self, forces_n: [f64; CORNERS]) {
        self.model.step(&forces_n, self.dt_s);
    }
}

#[pymodule]
fn _honker(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("HonkerError", m.py().get_type::<HonkerError>())?;
    m.add("CSV_HEADER", CSV_HEADER.to_vec())?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(compare, m)?)?;
    m.add_function(wrap_pyfunction!(bound, m)?)?;
    m.add_class::<Damper>()?;
    m.add_class::<Controller>()?;
    m.add_class::<ReferenceVehicle>()?;
    Ok(())
}
