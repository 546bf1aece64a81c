//! The run loop shared by every plant: sense, control, lag, damper force, step, metrics, record.

use std::time::Instant;

use mrd::control::Controller;
use mrd::damper::AnyDamper;
use mrd::metrics::{RideMetrics, RideSample, RideSummary};
use mrd::suspension::Suspension;

use crate::input::scenario::Scenario;
use crate::model::params::VehicleParams;
use crate::model::plant::Plant;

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

pub use crate::app::record::{CsvRecorder, MemoryRecorder, Recorder, Tee, CSV_HEADER};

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
    /// Plans whose solver did not converge (`mpc`: the interior-point solver's fallback taken).
    pub solver_failures: u64,
    /// A damper failure the monitor declared per corner (`coil`, `oil`, or none).
    pub damper_failures: [Option<mrd::monitor::DamperFailure>; 4],
    /// When each was declared, s.
    pub damper_failure_detected_s: [Option<f64>; 4],
    /// Simulated time, s.
    pub sim_s: f64,
    /// Wall time of the simulation loop alone (time spent writing the time series left out), s.
    pub wall_s: f64,
    /// sim_s / wall_s: simulated seconds per second of the loop (dimensionless).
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

/// The suspension step a scenario's runs take with `controller` on the vehicle `params`: its
/// dampers, coil lag, wheel-load estimate, sensor noise and faults, command delay, damper force
/// scale, leaf-spring friction and damper monitor (the run loop's, and the Python package's
/// `Controller`).
pub fn suspension_for(
    scenario: &Scenario,
    params: &VehicleParams,
    controller: &dyn Controller,
) -> Suspension {
    let dt = scenario.dt_s;
    let suspension = Suspension::new(
        corner_dampers(scenario, controller),
        scenario.lag_tau_s,
        scenario.lag,
        scenario.controller.wheel_load,
    )
    .with_noise(scenario.noise)
    .with_injected_failure(scenario.injected_failure)
    .with_command_delay(scenario.plant.delay_steps(dt))
    .with_force_scale(scenario.plant.damper_force_scale)
    .with_leaf_friction(crate::model::leaf_friction(scenario));
    if scenario.damper_monitor {
        suspension.with_monitor(params, dt)
    } else {
        suspension
    }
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
    look_ahead: Option<(crate::model::plant::Road, f64, VehicleParams)>,
}

impl<P: Plant, C: std::ops::DerefMut<Target = dyn Controller>> Runner<P, C> {
    /// A runner at the plant's current state.
    pub fn new(
        mut plant: P,
        params: &VehicleParams,
        scenario: &Scenario,
        controller: C,
        model: &str,
    ) -> Self {
        let dt = scenario.dt_s;
        plant.prepare(dt);
        let suspension = suspension_for(scenario, params, &*controller);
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
                crate::input::scenario::Excitation::Road { speed_mps, .. }
                    if scenario.noise.look_ahead_m > 0.0 =>
                {
                    crate::model::road_for(scenario, params)
                        .ok()
                        .map(|r| (r, scenario.noise.look_ahead_m / speed_mps, *params))
                }
                _ => None,
            },
            controller,
        }
    }

    /// One physics step: sense, the shared suspension step, plant step, metrics. Returns the row.
    ///
    /// Always inlined into the loops that call it, so that the row stays out of memory.
    #[inline(always)]
    pub fn step(&mut self) -> Row {
        let dt = self.dt;
        let t = self.plant.time_s();
        // The plant's read-out handed on as it is: its corners are already the controller's.
        let mut truth = self.plant.truth();
        truth.sensors.dt_s = dt;
        if let Some((road, ahead_s, p)) = &self.look_ahead {
            let (z, _) = road.at(t + ahead_s, p);
            truth.sensors.road_ahead_m = Some([z[0], z[1]]);
        }
        let out = self.suspension.step(&mut *self.controller, t, &truth.sensors);
        // The plant stepped before the metrics, which nothing in the step waits for: their
        // square roots then come after the next state's work in the core's queue, not before it.
        self.plant.step(&out.applied_n(), dt);
        let (w, w_hat) = self.metrics.push(&RideSample {
            t_s: t,
            dn_n: truth.dn_n,
            dn_hat_n: out.dn_hat_n,
            seat_accel_mps2: truth.seat_point_accel_mps2,
            travel_m: truth.spring_deflection_m(),
            airborne: truth.airborne,
        });
        self.steps += 1;
        Row {
            t_s: t,
            w,
            w_hat,
            dn_n: truth.dn_n,
            dn_hat_n: out.dn_hat_n,
            v_mps: truth.damper_velocity_mps(),
            force_n: out.force_n,
            current_a: out.current_a,
            fault: out.fault,
        }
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
            solver_failures: self.controller.solver_failures(),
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
pub(crate) const BATCH: usize = 256;

/// Run a scenario on a plant with a controller: the run loop every path takes. `recorder` gets
/// every step's row (and `finish` at the end); `progress` is told the steps done after each
/// batch. Returns the summary and the plant as the run left it.
pub fn run<P: Plant>(
    plant: P,
    params: &VehicleParams,
    scenario: &Scenario,
    controller: &mut (dyn Controller + 'static),
    model: &str,
    recorder: Option<&mut dyn Recorder>,
    progress: &mut dyn FnMut(u64),
) -> std::io::Result<(RunSummary, P)> {
    let steps = scenario.steps();
    let mut r = Runner::new(plant, params, scenario, controller, model);
    let start = Instant::now();
    match recorder {
        Some(rec) => run_recorded(&mut r, steps, rec, progress)?,
        None => {
            let mut done = 0u64;
            while done < steps {
                let n = (steps - done).min(BATCH as u64);
                for _ in 0..n {
                    r.step();
                }
                done += n;
                progress(done);
            }
        }
    }
    r.wall_s = start.elapsed().as_secs_f64();
    Ok((r.summary(), r.plant))
}

/// A step slower than this (s) runs with its recorder on a thread of its own; a faster one hands
/// its rows over in the loop's own thread. A CSV row costs about a microsecond to write: beside
/// the rapier Honker's step the recorder's thread hides it; beside the reference model's much
/// faster step the loop would wait for it all the same.
const STEP_S_FOR_A_RECORDER_THREAD: f64 = 1e-6;

/// Step `r` for `steps` steps handing every row to `rec`: the first two batches in the loop's
/// thread, timing the step on the second, then the rest there too or, for a step slower than
/// [`STEP_S_FOR_A_RECORDER_THREAD`], with the recorder on a thread of its own
/// ([`record_alongside`]). The rows, and so the files, are the same either way.
fn run_recorded<P: Plant, C: std::ops::DerefMut<Target = dyn Controller>>(
    r: &mut Runner<P, C>,
    steps: u64,
    rec: &mut dyn Recorder,
    progress: &mut dyn FnMut(u64),
) -> std::io::Result<()> {
    let mut rows: Vec<Row> = Vec::with_capacity(BATCH);
    let mut done = 0u64;
    let mut alongside = false;
    while done < steps {
        let n = (steps - done).min(BATCH as u64);
        rows.clear();
        // (the step is timed on the second batch only: the first builds the model's step
        // matrices and warms the caches)
        let t0 = (done == BATCH as u64).then(Instant::now);
        for _ in 0..n {
            rows.push(r.step());
        }
        let loop_s = t0.map(|t| t.elapsed().as_secs_f64());
        // The simulation's own time: recording (CSV, Parquet, memory) is left out.
        let rec_start = Instant::now();
        rec.record_batch(&rows)?;
        r.recording_s += rec_start.elapsed().as_secs_f64();
        done += n;
        progress(done);
        if loop_s.is_some_and(|s| s > STEP_S_FOR_A_RECORDER_THREAD * n as f64) {
            alongside = true;
            break;
        }
    }
    if alongside {
        record_alongside(r, steps - done, done, rec, progress)
    } else {
        let rec_start = Instant::now();
        rec.finish()?;
        r.recording_s += rec_start.elapsed().as_secs_f64();
        Ok(())
    }
}

/// Batches of rows on their way between the run loop and the recorder's thread.
const IN_FLIGHT: usize = 4;

/// Step `r` for `steps` more steps (`done` taken so far) while `rec` takes the rows on a thread
/// of its own ([`record_beside`]), and finish `rec`.
fn record_alongside<P: Plant, C: std::ops::DerefMut<Target = dyn Controller>>(
    r: &mut Runner<P, C>,
    steps: u64,
    mut done: u64,
    rec: &mut dyn Recorder,
    progress: &mut dyn FnMut(u64),
) -> std::io::Result<()> {
    let end = done + steps;
    let (result, waited_s) = record_beside(rec, |batch| {
        let n = (end - done).min(BATCH as u64);
        for _ in 0..n {
            batch.push(r.step());
        }
        done += n;
        progress(done);
        done < end
    });
    r.recording_s += waited_s;
    result
}

/// Rows made by `fill` go to `rec` on a thread of its own (formatting and writing the time
/// series on the other core as the loop goes on), then `rec` is finished. `fill` adds the next
/// batch of rows to the (empty) batch it is given and says whether more are to come. The loop
/// waits only when [`IN_FLIGHT`] batches are waiting for the recorder; that wait, and the
/// recorder's finishing after the last batch, are returned as the recording's time (s), not the
/// simulation's. A recorder's error stops the loop and is returned.
pub(crate) fn record_beside(
    rec: &mut dyn Recorder,
    mut fill: impl FnMut(&mut Vec<Row>) -> bool,
) -> (std::io::Result<()>, f64) {
    use std::sync::mpsc::sync_channel;
    rec.set_parallel(false);
    let (full_tx, full_rx) = sync_channel::<Vec<Row>>(IN_FLIGHT);
    // Every batch there is fits in the channel back, so the recorder never waits on it.
    let (empty_tx, empty_rx) = sync_channel::<Vec<Row>>(IN_FLIGHT + 1);
    for _ in 0..=IN_FLIGHT {
        empty_tx.send(Vec::with_capacity(BATCH)).expect("the channel holds every batch");
    }
    std::thread::scope(|scope| {
        let recorder = scope.spawn(move || -> std::io::Result<()> {
            for mut batch in full_rx {
                rec.record_batch(&batch)?;
                batch.clear();
                // (the loop may have stopped: then the batch is not needed)
                let _ = empty_tx.send(batch);
            }
            rec.finish()
        });
        let mut waited_s = 0.0;
        loop {
            let t0 = Instant::now();
            let Ok(mut batch) = empty_rx.recv() else {
                break; // the recorder stopped on an error: it is returned below
            };
            waited_s += t0.elapsed().as_secs_f64();
            let more = fill(&mut batch);
            let t1 = Instant::now();
            if full_tx.send(batch).is_err() {
                break;
            }
            waited_s += t1.elapsed().as_secs_f64();
            if !more {
                break;
            }
        }
        drop(full_tx);
        let t2 = Instant::now();
        let result = recorder
            .join()
            .unwrap_or_else(|_| Err(std::io::Error::other("the time-series recorder panicked")));
        (result, waited_s + t2.elapsed().as_secs_f64())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::reference::ReferenceModel;

    /// The paper case on the reference model with `wheel-load`, ready to step.
    fn runner() -> Runner<ReferenceModel, Box<dyn Controller>> {
        let s = Scenario::load(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/paper.toml"),
        )
        .unwrap();
        let p = crate::app::jobs::vehicle_params(&s).unwrap();
        let road = crate::model::road_for(&s, &p).unwrap();
        let plant = ReferenceModel::new(p, road, [s.seat_x_m, s.seat_y_m]);
        let ctrl = crate::app::jobs::make_controller("wheel-load", &s, &p).unwrap();
        Runner::new(plant, &p, &s, ctrl, "reference")
    }

    /// A recorder whose disk fills after `room` rows.
    struct FillsUp {
        room: usize,
        finished: bool,
    }

    impl Recorder for FillsUp {
        fn record(&mut self, _: &Row) -> std::io::Result<()> {
            if self.room == 0 {
                return Err(std::io::Error::other("disk full"));
            }
            self.room -= 1;
            Ok(())
        }
        fn finish(&mut self) -> std::io::Result<()> {
            self.finished = true;
            Ok(())
        }
    }

    /// A recorder on its own thread gets every row the loop makes, in order, and the loop's
    /// progress reaches the last step (three batches and a part one).
    #[test]
    fn rows_recorded_beside_the_loop_are_the_loops_rows_in_order() {
        let steps = 3 * BATCH as u64 + 17;
        let mut by_hand = runner();
        let want: Vec<Row> = (0..steps).map(|_| by_hand.step()).collect();
        let mut r = runner();
        let mut mem = MemoryRecorder::new(1);
        let mut last = 0;
        record_alongside(&mut r, steps, 0, &mut mem, &mut |d| last = d).unwrap();
        assert_eq!(r.steps(), steps);
        assert_eq!(last, steps);
        assert_eq!(mem.rows.len(), want.len());
        assert!(mem.rows == want, "the rows differ from the loop's");
    }

    /// A recorder that fails stops the run with its error, soon after, without finishing.
    #[test]
    fn a_recorder_that_fails_beside_the_loop_stops_it_with_its_error() {
        let steps = 100 * BATCH as u64;
        let mut r = runner();
        let mut rec = FillsUp { room: 2 * BATCH, finished: false };
        let e = record_alongside(&mut r, steps, 0, &mut rec, &mut |_| {}).unwrap_err();
        assert_eq!(e.to_string(), "disk full");
        assert!(!rec.finished);
        // the loop runs on by at most the batches in flight (and the one it is filling)
        assert!(
            r.steps() <= (3 + IN_FLIGHT as u64 + 1) * BATCH as u64,
            "{} steps taken after the recorder failed at step {}",
            r.steps(),
            2 * BATCH
        );
    }
}
