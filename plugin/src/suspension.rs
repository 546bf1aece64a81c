//! One suspension step: what every vehicle model does between reading its sensors and applying
//! its damper forces, written once and called by every path (the 7-DOF reference and the rapier
//! Honker through the command line's run loop, and [`crate::bevy::MrdPlugin`]).
//!
//! Per physics step, for the four corners (FL FR RL RR):
//!
//! 1. the sensor model: measurement noise on the true values and an injected sensor fault
//!    ([`SensorNoise`], seeded, so runs repeat);
//! 2. the controller ([`Controller::step`]): demand, fail-safe current where a sensor is not
//!    finite, projection onto the allowed set Omega(v), inverse characteristic;
//! 3. the coil lag ([`FieldLag`]) from the commanded to the effective current;
//! 4. the damper law at the true damper velocity and the effective current, and its internal
//!    state (hysteresis) advanced over the step ([`DamperLaw::advance`]);
//! 5. the controller's estimate of the tyre-load changes (its own estimator's, or the spring-seat
//!    estimate `dN_i = -(S_i + T_i) + M_s a_s` with the forces actually applied).
//!
//! `passive` replaces the MR dampers by the linear stock damper it names
//! ([`Controller::passive_coefficient_nspm`]); see [`corner_laws`].

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::control::{
    Command, Controller, CornerSensors, Sensors, WheelLoad, WheelLoadConfig, CORNERS,
};
use crate::damper::{AnyDamper, DamperLaw, FieldLag, LinearDamper};
use crate::monitor::{DamperFailure, DamperMonitor, InjectedFailure};
use crate::vehicle::VehicleParams;

/// Measurement noise (standard deviations) and fault injection of the sensors.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SensorNoise {
    /// Damper and corner velocity noise, m/s.
    pub velocity_mps: f64,
    /// Seat acceleration noise, m/s².
    pub accel_mps2: f64,
    /// Spring force noise, N.
    pub force_n: f64,
    /// Spring deflection noise, m.
    pub deflection_m: f64,
    /// Seed of the noise generator.
    pub seed: u64,
    /// A corner (0..4) whose seat accelerometer reads NaN from `fault_from_s` on.
    pub fault_corner: Option<usize>,
    /// When the injected fault starts, s.
    pub fault_from_s: f64,
    /// Range of a look-ahead road sensor ahead of the front axle, m (0: none).
    pub look_ahead_m: f64,
    /// Its noise, m (standard deviation).
    pub look_ahead_noise_m: f64,
}

#[derive(Clone)]
struct Noise {
    rng: ChaCha8Rng,
    cfg: SensorNoise,
    unit: Normal<f64>,
}

impl Noise {
    fn new(cfg: SensorNoise) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(cfg.seed),
            cfg,
            unit: Normal::new(0.0, 1.0).expect("unit normal"),
        }
    }

    #[inline]
    fn draw(&mut self, sigma: f64) -> f64 {
        if sigma > 0.0 {
            sigma * self.unit.sample(&mut self.rng)
        } else {
            0.0
        }
    }

    /// The true sensors as the vehicle's sensors read them at time `t_s`.
    fn measure(&mut self, t_s: f64, truth: &Sensors) -> Sensors {
        let mut s = *truth;
        let c = self.cfg;
        for corner in s.corners.iter_mut() {
            corner.damper_velocity_mps += self.draw(c.velocity_mps);
            corner.spring_deflection_m += self.draw(c.deflection_m);
            corner.spring_force_n += self.draw(c.force_n);
            corner.seat_accel_mps2 += self.draw(c.accel_mps2);
            corner.body_velocity_mps += self.draw(c.velocity_mps);
            corner.axle_velocity_mps += self.draw(c.velocity_mps);
        }
        if let Some(z) = s.road_ahead_m.as_mut() {
            for h in z.iter_mut() {
                *h += self.draw(c.look_ahead_noise_m);
            }
        }
        if let Some(i) = c.fault_corner {
            if i < CORNERS && t_s + 1e-12 >= c.fault_from_s {
                s.corners[i].seat_accel_mps2 = f64::NAN;
            }
        }
        s
    }
}

/// The damper laws of the four corners for a controller: the linear stock damper of
/// `ctrl.passive_coefficient_nspm()` everywhere for `passive`, else `front` on FL FR and `rear`
/// on RL RR.
pub fn corner_laws(front: &AnyDamper, rear: &AnyDamper, ctrl: &dyn Controller) -> [AnyDamper; 4] {
    match ctrl.passive_coefficient_nspm() {
        Some(c) => [0; 4].map(|_| AnyDamper::Linear(LinearDamper::new(c))),
        None => [front.clone(), front.clone(), rear.clone(), rear.clone()],
    }
}

/// The result of one [`Suspension::step`]. Units in each field; corners FL FR RL RR.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepOutput {
    /// Damper force to apply over the step, N, tension positive.
    pub force_n: [f64; CORNERS],
    /// Effective coil current over the step, A.
    pub current_a: [f64; CORNERS],
    /// Whether a corner's sensors faulted at this step (fail-safe current commanded).
    pub fault: [bool; CORNERS],
    /// The controller's estimate of the tyre-load changes, N, compression positive.
    pub dn_hat_n: [f64; CORNERS],
    /// A damper failure the monitor has declared per corner (that corner then sits at its
    /// fail-safe current and counts as faulted).
    pub damper_failure: [Option<DamperFailure>; CORNERS],
    /// The leaf springs' interleaf friction force to apply with the damper's, N, tension
    /// positive (0 without [`Suspension::with_leaf_friction`]).
    pub friction_n: [f64; CORNERS],
}

impl StepOutput {
    /// The force to apply at each corner, N, tension positive: the damper's and the leaf
    /// spring's friction.
    #[inline]
    pub fn applied_n(&self) -> [f64; CORNERS] {
        [0, 1, 2, 3].map(|i| self.force_n[i] + self.friction_n[i])
    }
}

/// The four corners' dampers, coil lags and wheel-load estimate of one vehicle, stepped with its
/// controller.
#[derive(Clone)]
pub struct Suspension {
    laws: [AnyDamper; CORNERS],
    lags: [FieldLag; CORNERS],
    estimator: WheelLoad,
    cmd: Command,
    noise: Option<Noise>,
    faults: [u64; CORNERS],
    monitor: Option<DamperMonitor>,
    injected: Option<InjectedFailure>,
    /// Commanded currents on their way to the coils (A), oldest first, for a command delay.
    delayed: std::collections::VecDeque<[f64; CORNERS]>,
    /// The dampers' forces against their laws (dimensionless).
    force_scale: f64,
    /// The last step's result, written in place by [`Self::step`].
    out: StepOutput,
    /// The leaf springs' interleaf friction, per corner, when they have it.
    friction: Option<[crate::leaf_spring::InterleafFriction; CORNERS]>,
}

impl Suspension {
    /// Dampers `laws` (FL FR RL RR), coil lags of time constant `lag_tau_s` (s; `0` or
    /// `lag = false` for none; none either for a passive law, whose force no current moves)
    /// starting at each damper's fail-safe current, and the spring-seat wheel-load estimate of
    /// `wheel_load` for controllers without their own estimator.
    pub fn new(
        laws: [AnyDamper; CORNERS],
        lag_tau_s: f64,
        lag: bool,
        wheel_load: WheelLoadConfig,
    ) -> Self {
        let lags = [0, 1, 2, 3].map(|i| {
            let mut l = FieldLag::new(lag_tau_s, lag && !laws[i].is_passive());
            l.reset(laws[i].fail_safe_current());
            l
        });
        let mut cmd = Command::default();
        for (c, l) in cmd.corners.iter_mut().zip(laws.iter()) {
            c.current_a = l.fail_safe_current();
        }
        Self {
            laws,
            lags,
            estimator: WheelLoad::new(wheel_load),
            cmd,
            noise: None,
            faults: [0; CORNERS],
            monitor: None,
            injected: None,
            delayed: Default::default(),
            force_scale: 1.0,
            out: StepOutput::default(),
            friction: None,
        }
    }

    /// With interleaf friction in the leaf springs (`[friction N, decay length m]` per corner;
    /// `None` at every corner: linear springs): the friction element of
    /// [`crate::leaf_spring`], stepped on the true spring deflection, its force added to the
    /// damper's in [`StepOutput::applied_n`]. The wheel-load estimate does not see it: the spring
    /// force it reads is the rate times the deflection.
    pub fn with_leaf_friction(mut self, friction: [Option<(f64, f64)>; CORNERS]) -> Self {
        self.friction = friction.iter().any(Option::is_some).then(|| {
            friction.map(|f| {
                let (fc, beta) = f.unwrap_or((0.0, 1.0));
                crate::leaf_spring::InterleafFriction::new(fc, beta)
            })
        });
        self
    }

    /// With a pure delay of `steps` physics steps from sensing to command: each step's commanded
    /// currents reach the coils `steps` steps later (the fail-safe currents before the first).
    pub fn with_command_delay(mut self, steps: usize) -> Self {
        let safe = [0, 1, 2, 3].map(|i| self.laws[i].fail_safe_current());
        self.delayed = std::iter::repeat_n(safe, steps).collect();
        self
    }

    /// With every damper giving `scale` times its law's force (a damper off the controllers'
    /// model of it, dimensionless).
    pub fn with_force_scale(mut self, scale: f64) -> Self {
        self.force_scale = scale;
        self
    }

    /// With the damper-failure monitor of [`crate::monitor`] on the vehicle `p`, stepped every
    /// `dt_s` (s); its floor follows the velocity noise of [`Self::with_noise`] (give that first).
    pub fn with_monitor(mut self, p: &VehicleParams, dt_s: f64) -> Self {
        let sigma = self.noise.as_ref().map_or(0.0, |n| n.cfg.velocity_mps);
        self.monitor = Some(DamperMonitor::new(p, dt_s, sigma));
        self
    }

    /// With a damper failure injected: from `f.from_s` on, corner `f.corner`'s damper gives the
    /// failed force whatever its current.
    pub fn with_injected_failure(mut self, f: Option<InjectedFailure>) -> Self {
        self.injected = f.filter(|f| f.corner < CORNERS);
        self
    }

    /// The damper failures declared so far: kind and time (s) per corner.
    pub fn damper_failures(&self) -> [Option<(DamperFailure, f64)>; CORNERS] {
        self.monitor.as_ref().map_or([None; CORNERS], DamperMonitor::failed)
    }

    /// With measurement noise and fault injection (a model with no noise and no fault is left
    /// out of the step altogether).
    pub fn with_noise(mut self, noise: SensorNoise) -> Self {
        let quiet = noise.velocity_mps == 0.0
            && noise.accel_mps2 == 0.0
            && noise.force_n == 0.0
            && noise.deflection_m == 0.0
            && noise.look_ahead_noise_m == 0.0
            && noise.fault_corner.is_none();
        self.noise = (!quiet).then(|| Noise::new(noise));
        self
    }

    /// The damper laws, FL FR RL RR.
    pub fn laws(&self) -> &[AnyDamper; CORNERS] {
        &self.laws
    }

    /// Effective coil currents now, A.
    pub fn current_a(&self) -> [f64; CORNERS] {
        [0, 1, 2, 3].map(|i| self.lags[i].current_a)
    }

    /// Faulted steps per corner so far.
    pub fn faults(&self) -> [u64; CORNERS] {
        self.faults
    }

    /// One step of `dt` (taken from `truth.dt_s`, s) at time `t_s` (s): `truth` holds the true
    /// sensor values (and the look-ahead reading, if any); the damper forces are those of the
    /// true damper velocities. The result is the suspension's own, until its next step.
    pub fn step(&mut self, ctrl: &mut dyn Controller, t_s: f64, truth: &Sensors) -> &StepOutput {
        let dt = truth.dt_s;
        let noisy = self.noise.as_mut().map(|n| n.measure(t_s, truth));
        let sensors = noisy.as_ref().unwrap_or(truth);
        ctrl.step(sensors, &self.laws, &mut self.cmd);
        // (Written in place: every field is set below, the failures cleared first. Built on the
        // stack and returned, the result was zeroed and then copied out, 150 bytes a step.)
        let out = &mut self.out;
        out.damper_failure = [None; CORNERS];
        if let Some(m) = self.monitor.as_ref() {
            for (i, f) in m.failed().iter().enumerate() {
                if let Some((kind, _)) = f {
                    // A failed damper: its fail-safe current, the other corners keep control.
                    self.cmd.corners[i].current_a = self.laws[i].fail_safe_current();
                    self.cmd.corners[i].fault = true;
                    out.damper_failure[i] = Some(*kind);
                }
            }
        }
        let mut expected = [0.0; CORNERS];
        let mut v_read = [0.0; CORNERS];
        // The corner whose damper has failed by injection at this time, if any.
        let injected = match self.injected {
            Some(f) if t_s + 1e-12 >= f.from_s => Some(f),
            _ => None,
        };
        let mut commanded = [0, 1, 2, 3].map(|i| self.cmd.corners[i].current_a);
        if !self.delayed.is_empty() {
            self.delayed.push_back(commanded);
            commanded = self.delayed.pop_front().expect("one was pushed");
        }
        let mut corners = Corners {
            truth,
            sensors,
            cmd: &self.cmd,
            commanded,
            force_scale: self.force_scale,
            injected,
            monitored: self.monitor.is_some(),
            lags: &mut self.lags,
            faults: &mut self.faults,
            out,
            expected: &mut expected,
            v_read: &mut v_read,
        };
        // The laws' kind matched once a step, not at every corner, where the four are alike: the
        // paper's law at every corner (the shipped MR dampers) or stock dampers at every corner
        // (`passive`). Any other set (MR in front and stock at the rear, the Bingham and
        // Bouc-Wen laws) matches it at each corner.
        match &mut self.laws {
            [AnyDamper::TwoParameter(a), AnyDamper::TwoParameter(b), AnyDamper::TwoParameter(c), AnyDamper::TwoParameter(d)] => {
                corners.step([a, b, c, d], dt)
            }
            [AnyDamper::Linear(a), AnyDamper::Linear(b), AnyDamper::Linear(c), AnyDamper::Linear(d)] => {
                corners.step([a, b, c, d], dt)
            }
            laws => corners.step(laws.each_mut(), dt),
        }
        if let Some(m) = self.monitor.as_mut() {
            if let Some((i, kind)) = m.step(t_s, sensors, &expected, &self.laws, &v_read) {
                log::warn!(
                    "mrd: {} damper failed ({kind:?}) at {t_s:.3} s: it goes to its fail-safe \
                     current, the other corners keep control",
                    crate::control::CORNER_NAMES[i]
                );
            }
        }
        if let Some(f) = self.friction.as_mut() {
            for i in 0..CORNERS {
                self.out.friction_n[i] = f[i].step(truth.corners[i].spring_deflection_m);
            }
        }
        self.out.dn_hat_n = match ctrl.tyre_load_estimate_n() {
            Some(dn) => dn,
            None => self.spring_seat_estimate(sensors, &self.out.force_n),
        };
        &self.out
    }

    /// The spring-seat estimate of the tyre-load changes, N (compression positive):
    /// `dN_i = -(S_i + T_i) + M_s a_s` with the damper forces `force_n` (N) applied; a seat
    /// acceleration or spring force that is not finite counts as zero.
    fn spring_seat_estimate(&self, sensors: &Sensors, force_n: &[f64; CORNERS]) -> [f64; CORNERS] {
        let mut ok = [false; CORNERS];
        let mut acc = [0.0; CORNERS];
        for i in 0..CORNERS {
            let a = sensors.corners[i].seat_accel_mps2;
            ok[i] = a.is_finite();
            acc[i] = if ok[i] { a } else { 0.0 };
        }
        let fs = self.estimator.seat_inertial_forces(&acc, &ok);
        let mut dn = [0.0; CORNERS];
        for i in 0..CORNERS {
            let sf = sensors.corners[i].spring_force_n;
            let sf = if sf.is_finite() { sf } else { 0.0 };
            dn[i] = -(sf + force_n[i]) + fs[i];
        }
        dn
    }
}

/// What the corner loop of [`Suspension::step`] reads and writes besides the laws.
struct Corners<'a> {
    /// The true sensor values (the damper forces are those of the true velocities).
    truth: &'a Sensors,
    /// What the sensors read (noise and faults on the truth).
    sensors: &'a Sensors,
    /// This step's command (faults).
    cmd: &'a Command,
    /// The currents reaching the coils' lag this step (the command, or a delayed one), A.
    commanded: [f64; CORNERS],
    /// The dampers' forces against their laws.
    force_scale: f64,
    /// The damper failure injected at this time, if any.
    injected: Option<InjectedFailure>,
    /// Whether the damper monitor is on (it then wants the forces expected of the readings).
    monitored: bool,
    lags: &'a mut [FieldLag; CORNERS],
    /// Faulted steps per corner so far.
    faults: &'a mut [u64; CORNERS],
    out: &'a mut StepOutput,
    /// The force each damper should give at its measured velocity, N (for the monitor).
    expected: &'a mut [f64; CORNERS],
    /// The measured damper velocities, m/s (for the monitor).
    v_read: &'a mut [f64; CORNERS],
}

impl Corners<'_> {
    /// The four corners over `dt` (s) with laws `laws` of one type: coil lag, damper force at
    /// the true velocity and the effective current, the law's internal state advanced, faults
    /// counted.
    #[inline(always)]
    fn step<L: DamperLaw>(&mut self, laws: [&mut L; CORNERS], dt: f64) {
        let mut v = [0.0; CORNERS];
        // (The currents gathered here and stored into the output once.)
        let mut current = [0.0; CORNERS];
        for i in 0..CORNERS {
            let x = self.truth.corners[i].damper_velocity_mps;
            // A true velocity that is not finite (a broken plant) gives no force rather than NaN.
            v[i] = if x.is_finite() { x } else { 0.0 };
            current[i] = self.lags[i].step(self.commanded[i], dt);
        }
        for i in 0..CORNERS {
            // (a scale of 1 changes no bit)
            self.out.force_n[i] = laws[i].force(v[i], current[i]) * self.force_scale;
        }
        self.out.current_a = current;
        // (`with_injected_failure` keeps only a corner below `CORNERS`.)
        if let Some(f) = self.injected {
            self.out.force_n[f.corner] = f.kind.force(&*laws[f.corner], v[f.corner]);
        }
        if self.monitored {
            for i in 0..CORNERS {
                self.v_read[i] = self.sensors.corners[i].damper_velocity_mps;
                self.expected[i] = laws[i].force(self.v_read[i], current[i]);
            }
        }
        for i in 0..CORNERS {
            laws[i].advance(dt, v[i], current[i]);
            let fault = self.cmd.corners[i].fault;
            self.out.fault[i] = fault;
            self.faults[i] += u64::from(fault);
        }
    }
}

/// Sensors from per-corner arrays (the form the vehicle models give them in).
pub fn sensors_from(dt_s: f64, corners: [CornerSensors; CORNERS]) -> Sensors {
    Sensors { dt_s, corners, road_ahead_m: None }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{controller_by_name, ControllerConfig};
    use crate::damper::DamperFile;

    fn corner(v: f64) -> CornerSensors {
        CornerSensors {
            damper_velocity_mps: v,
            spring_deflection_m: 0.01,
            spring_force_n: 520.0,
            seat_accel_mps2: 1.0,
            body_velocity_mps: 0.1,
            axle_velocity_mps: 0.1 - v,
        }
    }

    /// `passive` drives the linear stock damper: F = c v at every corner, 0 A.
    #[test]
    fn passive_is_the_linear_stock_damper() {
        let cfg = ControllerConfig::default();
        let mut c = controller_by_name("passive", &cfg).unwrap();
        let mr = DamperFile::named_or_file("paper-sim").unwrap().law;
        let mut s = Suspension::new(corner_laws(&mr, &mr, &*c), 0.0075, true, cfg.wheel_load);
        let truth = sensors_from(1e-3, [corner(0.3); 4]);
        let out = s.step(&mut *c, 0.0, &truth);
        for f in out.force_n {
            assert!(
                (f - cfg.passive_c_nspm * 0.3).abs() < 1e-9,
                "stock force {f} N, want c v = {} N",
                cfg.passive_c_nspm * 0.3
            );
        }
    }

    /// The coil lag: a 2 A command reaches 1 - exp(-1) of it after one time constant.
    #[test]
    fn the_coil_lag_is_first_order() {
        let cfg = ControllerConfig::default();
        let mut c = controller_by_name("firm", &cfg).unwrap();
        let mr = DamperFile::named_or_file("paper-sim").unwrap().law;
        let tau = 0.0075;
        let mut s = Suspension::new(corner_laws(&mr, &mr, &*c), tau, true, cfg.wheel_load);
        let truth = sensors_from(1e-4, [corner(0.3); 4]);
        let hi = mr.current_range()[1];
        for k in 0..75 {
            s.step(&mut *c, k as f64 * 1e-4, &truth);
        }
        let want = hi * (1.0 - (-1.0f64).exp());
        let got = s.current_a()[0];
        assert!((got - want).abs() < 1e-9 * hi, "current after tau: {got} A, want {want} A");
    }

    /// A stock damper has no coil: on a vehicle with MR dampers in front and stock ones at the
    /// rear (offroad-1's), `firm` commands the top of each range; the MR corners' current
    /// follows the first-order lag (`I_max (1 - exp(-dt / tau))` after one step), the stock
    /// corners report the command at once, and their force is `c v` whatever it is.
    #[test]
    fn a_stock_damper_has_no_coil_lag() {
        let cfg = ControllerConfig::default();
        let mut c = controller_by_name("firm", &cfg).unwrap();
        let mr = DamperFile::named_or_file("paper-sim").unwrap().law;
        let stock = AnyDamper::stock();
        let (tau, dt) = (0.0075, 1e-4);
        let laws = [mr.clone(), mr.clone(), stock.clone(), stock.clone()];
        let mut s = Suspension::new(laws, tau, true, cfg.wheel_load);
        let out = s.step(&mut *c, 0.0, &sensors_from(dt, [corner(0.3); 4]));
        let lagged = mr.current_range()[1] * (1.0 - (-dt / tau).exp());
        assert!(
            (out.current_a[0] - lagged).abs() < 1e-12,
            "MR corner after one step: {} A, the lag gives {lagged} A",
            out.current_a[0]
        );
        assert_eq!(
            out.current_a[2],
            stock.current_range()[1],
            "stock corner: {} A, commanded {} A",
            out.current_a[2],
            stock.current_range()[1]
        );
        assert!(
            (out.force_n[2] - 6645.0 * 0.3).abs() < 1e-9,
            "stock force {} N, c v = {} N",
            out.force_n[2],
            6645.0 * 0.3
        );
    }

    /// A command delay of `n` steps: the coils see the fail-safe current for the first `n` steps
    /// and each command `n` steps after it was given (here `firm`'s 2 A with no lag, so the
    /// current is the command itself); a force scale multiplies the law's force exactly.
    #[test]
    fn a_command_delay_holds_each_command_back_and_a_force_scale_scales() {
        let cfg = ControllerConfig::default();
        let mut c = controller_by_name("firm", &cfg).unwrap();
        let mr = DamperFile::named_or_file("paper-sim").unwrap().law;
        let n = 20;
        let mut s = Suspension::new(corner_laws(&mr, &mr, &*c), 0.0, false, cfg.wheel_load)
            .with_command_delay(n)
            .with_force_scale(0.8);
        let truth = sensors_from(5e-4, [corner(0.3); 4]);
        for k in 0..2 * n {
            let out = *s.step(&mut *c, k as f64 * 5e-4, &truth);
            let want = if k < n { 0.0 } else { 2.0 };
            assert_eq!(out.current_a, [want; 4], "step {k}");
            let f = 0.8 * mr.force(0.3, want);
            assert_eq!(out.force_n, [f; 4], "step {k}: force against 0.8 F(v, I)");
        }
    }

    /// An injected fault sends its corner to the fail-safe current and counts it.
    #[test]
    fn an_injected_fault_fails_safe() {
        let cfg = ControllerConfig::default();
        let mut c = controller_by_name("wheel-load", &cfg).unwrap();
        let mr = DamperFile::named_or_file("paper-sim").unwrap().law;
        let mut s =
            Suspension::new(corner_laws(&mr, &mr, &*c), 0.0, false, cfg.wheel_load).with_noise(
                SensorNoise { fault_corner: Some(2), fault_from_s: 0.5, ..Default::default() },
            );
        let truth = sensors_from(1e-3, [corner(0.3); 4]);
        let before = *s.step(&mut *c, 0.4, &truth);
        let after = *s.step(&mut *c, 0.5, &truth);
        assert!(!before.fault[2] && after.fault[2], "{before:?} / {after:?}");
        assert_eq!(after.current_a[2], mr.fail_safe_current());
        assert_eq!(s.faults(), [0, 0, 1, 0]);
    }
}
