//! The run loop shared by every plant: sense, control, lag, damper force, step, metrics, record.

use std::time::Instant;

use mrd::control::Controller;
use mrd::damper::AnyDamper;
use mrd::metrics::{RideMetrics, RideSample, RideSummary};
use mrd::suspension::Suspension;

use crate::params::VehicleParams;
use crate::plant::Plant;
use crate::scenario::Scenario;

/// One row of the time series (every step unless decimated). Units in each field.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Row {
    /// Time, s.
    pub t_s: f64,
    /// Wheel-load variation W from the true tyre loads.
    pub w: f64,
    /// W_hat from the controller's estimate.
    pub w_hat: f64,
    /// Tyre-load change per wheel, N, compression positive.
    pub dn_n: [f64; 4],
    /// The controller's estimate of `dn_n`, N (its own estimator's, or the spring-seat estimate).
    pub dn_hat_n: [f64; 4],
    /// Damper velocity per corner, m/s, extension positive.
    pub v_mps: [f64; 4],
    /// Damper force per corner, N, tension positive.
    pub force_n: [f64; 4],
    /// Effective coil current per corner, A.
    pub current_a: [f64; 4],
    /// Whether a corner's sensors faulted at this step.
    pub fault: [bool; 4],
}

pub use crate::record::{CsvRecorder, MemoryRecorder, Recorder, Tee, CSV_HEADER};

/// What a run produced besides its time series.
#[derive(Clone, Debug, serde::Serialize)]
pub struct RunSummary {
    /// The ride metrics after settling (W, W_hat, DLC, a_w, travel, lift-off); in `summary.json`
    /// their fields stand at the top level.
    #[serde(flatten)]
    pub ride: RideSummary,
    /// Corner-steps whose sensors faulted (fail-safe current applied).
    pub faults: u64,
    /// Faulted steps per corner.
    pub faults_per_corner: [u64; 4],
    /// A damper failure the monitor declared per corner (`coil`, `oil`, or none).
    pub damper_failures: [Option<mrd::monitor::DamperFailure>; 4],
    /// When each was declared, s.
    pub damper_failure_detected_s: [Option<f64>; 4],
    /// Simulated time, s.
    pub sim_s: f64,
    /// Wall time of the simulation loop alone (time spent writing the time series left out), s.
    pub wall_s: f64,
    /// sim_s / wall_s.
    pub real_time_factor: f64,
    /// Steps taken.
    pub steps: u64,
    /// Scenario name.
    pub scenario: String,
    /// Scenario file.
    pub scenario_file: String,
    /// Controller name.
    pub controller: String,
    /// Model name (`reference` or `rapier`).
    pub model: String,
    /// Front and rear damper names.
    pub dampers: [String; 2],
    /// Version of this program.
    pub version: String,
    /// Q_st, N.
    pub q_st_n: f64,
    /// Integration step, s.
    pub dt_s: f64,
    /// The process's peak resident memory so far (Linux `VmHWM`), MB; `None` elsewhere.
    pub peak_rss_mb: Option<f64>,
}

/// The process's peak resident set size (`VmHWM` of `/proc/self/status`), MB.
pub fn peak_rss_mb() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// The damper laws of the four corners for a scenario and controller: the stock linear damper
/// everywhere for `passive`, else the scenario's front and rear laws.
pub fn corner_dampers(s: &Scenario, ctrl: &dyn Controller) -> [AnyDamper; 4] {
    let [f, r] = &s.dampers;
    mrd::suspension::corner_laws(f, r, ctrl)
}

/// The run loop's state: one scenario, one controller, one plant, stepped one physics step at a
/// time through the shared [`Suspension`] step. [`run`] drives it to the end.
pub struct Runner<P: Plant, C: std::ops::DerefMut<Target = dyn Controller>> {
    /// The vehicle model.
    pub plant: P,
    controller: C,
    dt: f64,
    suspension: Suspension,
    metrics: RideMetrics,
    steps: u64,
    wall_s: f64,
    recording_s: f64,
    q_st_n: f64,
    meta: (String, String, String, [String; 2]),
    /// A look-ahead road sensor: the road, how far ahead in time it reads, the vehicle.
    look_ahead: Option<(crate::plant::Road, f64, VehicleParams)>,
}

impl<P: Plant, C: std::ops::DerefMut<Target = dyn Controller>> Runner<P, C> {
    /// A runner at the plant's current state.
    pub fn new(
        plant: P,
        params: &VehicleParams,
        scenario: &Scenario,
        controller: C,
        model: &str,
    ) -> Self {
        let dt = scenario.dt_s;
        let suspension = Suspension::new(
            corner_dampers(scenario, &*controller),
            scenario.lag_tau_s,
            scenario.lag,
            scenario.controller.wheel_load,
        )
        .with_noise(scenario.noise)
        .with_injected_failure(scenario.injected_failure);
        let suspension = if scenario.damper_monitor {
            suspension.with_monitor(params, dt)
        } else {
            suspension
        };
        Self {
            plant,
            dt,
            metrics: RideMetrics::new(
                params.q_st_n(),
                params.static_tyre_load_n(),
                scenario.settle_s,
                dt,
            ),
            suspension,
            steps: 0,
            wall_s: 0.0,
            recording_s: 0.0,
            q_st_n: params.q_st_n(),
            meta: (
                scenario.name.clone(),
                scenario.source.clone(),
                model.to_string(),
                scenario.damper_names.clone(),
            ),
            look_ahead: match &scenario.excitation {
                crate::scenario::Excitation::Road { speed_mps, .. }
                    if scenario.noise.look_ahead_m > 0.0 =>
                {
                    crate::road_for(scenario, params)
                        .ok()
                        .map(|r| (r, scenario.noise.look_ahead_m / speed_mps, *params))
                }
                _ => None,
            },
            controller,
        }
    }

    /// One physics step: sense, the shared suspension step, plant step, metrics. Returns the row.
    pub fn step(&mut self) -> Row {
        let dt = self.dt;
        let t = self.plant.time_s();
        let truth = self.plant.truth();
        let mut sensors = truth.sensors(dt);
        if let Some((road, ahead_s, p)) = &self.look_ahead {
            let (z, _) = road.at(t + ahead_s, p);
            sensors.road_ahead_m = Some([z[0], z[1]]);
        }
        let out = self.suspension.step(&mut *self.controller, t, &sensors);
        let (w, w_hat) = self.metrics.push(&RideSample {
            t_s: t,
            dn_n: truth.dn_n,
            dn_hat_n: out.dn_hat_n,
            seat_accel_mps2: truth.seat_point_accel_mps2,
            travel_m: truth.spring_deflection_m,
            airborne: truth.airborne,
        });
        self.plant.step(&out.force_n, dt);
        self.steps += 1;
        Row {
            t_s: t,
            w,
            w_hat,
            dn_n: truth.dn_n,
            dn_hat_n: out.dn_hat_n,
            v_mps: truth.damper_velocity_mps,
            force_n: out.force_n,
            current_a: out.current_a,
            fault: out.fault,
        }
    }

    /// The effective coil currents at the last step, A.
    pub fn last_current_a(&self) -> [f64; 4] {
        self.suspension.current_a()
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The ride metrics so far.
    pub fn ride(&self) -> RideSummary {
        self.metrics.summary()
    }

    /// The run's summary so far.
    pub fn summary(&self) -> RunSummary {
        let m = self.metrics.summary();
        let sim_s = self.steps as f64 * self.dt;
        let wall_s = (self.wall_s - self.recording_s).max(1e-9);
        let faults = self.suspension.faults();
        RunSummary {
            ride: m,
            faults: faults.iter().sum(),
            faults_per_corner: faults,
            damper_failures: self.suspension.damper_failures().map(|f| f.map(|x| x.0)),
            damper_failure_detected_s: self.suspension.damper_failures().map(|f| f.map(|x| x.1)),
            sim_s,
            wall_s,
            real_time_factor: sim_s / wall_s,
            steps: self.steps,
            scenario: self.meta.0.clone(),
            scenario_file: self.meta.1.clone(),
            controller: self.controller.name().to_string(),
            model: self.meta.2.clone(),
            dampers: self.meta.3.clone(),
            version: env!("CARGO_PKG_VERSION").to_string(),
            q_st_n: self.q_st_n,
            dt_s: self.dt,
            peak_rss_mb: peak_rss_mb(),
        }
    }
}

/// Rows buffered between two hand-overs to the recorder: the clock is read once per batch, not
/// per step, and the batch (256 rows of 188 bytes, 48 kB) stays in the stepping core's cache. A
/// batch of 4096 rows (770 kB) was evicted by the recorder's formatting between two batches, so
/// that every step's row missed the cache where it was stored: the loop with a time series ran
/// at about 2 500x real time against 3 000x without (the paper case); the recorders gather
/// rows into batches of their own size.
const BATCH: usize = 256;

/// Run a scenario on a plant with a controller. `recorder` gets every step's row (and `finish`
/// at the end); `progress`, if given, is told the steps done after each batch.
pub fn run<P: Plant>(
    plant: P,
    params: &VehicleParams,
    scenario: &Scenario,
    controller: &mut (dyn Controller + 'static),
    model: &str,
    recorder: Option<&mut dyn Recorder>,
) -> std::io::Result<(RunSummary, P)> {
    run_with_progress(
        plant,
        params,
        scenario,
        controller,
        model,
        recorder,
        &mut |_| {},
    )
}

/// [`run`], telling `progress` the steps done after each batch of steps.
pub fn run_with_progress<P: Plant>(
    plant: P,
    params: &VehicleParams,
    scenario: &Scenario,
    controller: &mut (dyn Controller + 'static),
    model: &str,
    mut recorder: Option<&mut dyn Recorder>,
    progress: &mut dyn FnMut(u64),
) -> std::io::Result<(RunSummary, P)> {
    let steps = (scenario.duration_s / scenario.dt_s).round() as u64;
    let mut r = Runner::new(plant, params, scenario, controller, model);
    let mut rows: Vec<Row> = Vec::with_capacity(if recorder.is_some() { BATCH } else { 0 });
    let start = Instant::now();
    let mut done = 0u64;
    while done < steps {
        let n = (steps - done).min(BATCH as u64);
        match recorder.as_deref_mut() {
            Some(rec) => {
                rows.clear();
                for _ in 0..n {
                    rows.push(r.step());
                }
                // The simulation's own time: recording (CSV, Parquet, memory) is left out.
                let rec_start = Instant::now();
                rec.record_batch(&rows)?;
                r.recording_s += rec_start.elapsed().as_secs_f64();
            }
            None => {
                for _ in 0..n {
                    r.step();
                }
            }
        }
        done += n;
        progress(done);
    }
    if let Some(rec) = recorder {
        let rec_start = Instant::now();
        rec.finish()?;
        r.recording_s += rec_start.elapsed().as_secs_f64();
    }
    r.wall_s = start.elapsed().as_secs_f64();
    Ok((r.summary(), r.plant))
}
