//! Semi-active controllers behind one trait.
//!
//! Every physics step a controller reads [`Sensors`] (per corner, FL FR RL RR) and the four damper
//! laws, and writes a [`Command`]: per corner the wanted force, the force the damper can give
//! (the wanted force projected onto the allowed set Omega(v)) and the coil current (from the
//! inverse characteristic).
//!
//! A controller only says what it wants ([`Controller::demand`]); the provided
//! [`Controller::step`] does the rest the same way for all of them: a corner whose sensors are
//! not all finite goes to its damper's fail-safe current (0 A) and counts a fault, the demand is
//! projected onto Omega, and the current is found by the inverse law, holding the last current
//! where the velocity is too small to tell. A step allocates nothing (`nmpc`: its solver one
//! workspace a plan) and never panics.
//!
//! Shipped: [`WheelLoad`] (the paper's), [`Passive`], [`ConstantCurrent`] (`soft` 0 A, `firm` 2 A),
//! [`Skyhook`], [`Groundhook`], [`Hybrid`], the model-based [`ClippedLq`] ([`lq`]) and [`Mpc`], and
//! [`Nmpc`] (nonlinear MPC: the damper law and Omega at every predicted step, the road from a
//! look-ahead sensor), and [`Replay`], which plays a command series (`honker bound`'s, or one brought from elsewhere). Build one by name with [`controller_by_name`].

mod baselines;
pub mod lq;
pub mod mpc;
pub mod nmpc;
pub mod replay;
mod wheel_load;

pub use baselines::{ConstantCurrent, Groundhook, Hybrid, Passive, Skyhook, SkyhookMode};
pub use lq::{ClippedLq, LqConfig};
pub use mpc::{Mpc, MpcConfig};
pub use nmpc::{Nmpc, NmpcConfig};
pub use replay::{CommandSeries, Replay};
pub use wheel_load::{SeatMass, WheelLoad, WheelLoadConfig};

use crate::damper::{AnyDamper, DamperLaw};

/// Number of suspension corners: FL, FR, RL, RR.
pub const CORNERS: usize = 4;
/// Corner names in order.
pub const CORNER_NAMES: [&str; CORNERS] = ["FL", "FR", "RL", "RR"];

/// What the controller sees of one corner.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CornerSensors {
    /// Damper velocity, m/s, extension (rebound) positive.
    pub damper_velocity_mps: f64,
    /// Spring deflection from the static position, m, extension positive.
    pub spring_deflection_m: f64,
    /// Spring force change from static, N, tension positive (`S_i = k_i U_i`).
    pub spring_force_n: f64,
    /// Vertical acceleration of the spring seat on the axle, m/s², up positive (one step old on a
    /// real vehicle: it is measured, not predicted).
    pub seat_accel_mps2: f64,
    /// Vertical velocity of the body at the corner, m/s, up positive.
    pub body_velocity_mps: f64,
    /// Vertical velocity of the axle at the corner (spring seat), m/s, up positive.
    pub axle_velocity_mps: f64,
}

impl CornerSensors {
    /// Whether every field is a finite number.
    #[inline]
    pub fn is_finite(&self) -> bool {
        self.readings().iter().all(|x| x.is_finite())
    }

    /// Every reading of the corner, in the fields' order (their units as the fields').
    #[inline(always)]
    pub fn readings(&self) -> [f64; 6] {
        [
            self.damper_velocity_mps,
            self.spring_deflection_m,
            self.spring_force_n,
            self.seat_accel_mps2,
            self.body_velocity_mps,
            self.axle_velocity_mps,
        ]
    }

    /// Relative velocity body minus axle at the corner, m/s (extension positive).
    #[inline]
    pub fn relative_velocity_mps(&self) -> f64 {
        self.body_velocity_mps - self.axle_velocity_mps
    }
}

/// The sensors of all four corners at one step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sensors {
    /// Controller step, s.
    pub dt_s: f64,
    /// Per corner, FL FR RL RR.
    pub corners: [CornerSensors; CORNERS],
    /// A look-ahead road sensor's reading, where the vehicle has one: the road height under the
    /// front-left and front-right wheel tracks at its range ahead of the front axle, m (`None`
    /// without one; `clipped-lq` previews the front axle with it, see
    /// [`lq::LqConfig::look_ahead_m`]).
    pub road_ahead_m: Option<[f64; 2]>,
}

/// What a controller wants of one corner.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Demand {
    /// A damper force, N (tension positive); projected onto Omega(v).
    Force(f64),
    /// A coil current, A; clipped to the damper's range.
    Current(f64),
    /// The largest current.
    Max,
    /// The smallest current.
    Min,
}

/// One corner's output.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CornerCommand {
    /// The force the controller wanted, N (tension positive); for current demands, the force that
    /// current gives.
    pub wanted_n: f64,
    /// The force the damper can give nearest to it, inside Omega(v), N.
    pub force_n: f64,
    /// Commanded coil current, A.
    pub current_a: f64,
    /// True when a sensor of this corner was not finite at this step (fail-safe current applied).
    pub fault: bool,
}

/// The four corners' output of one step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Command {
    /// Per corner, FL FR RL RR.
    pub corners: [CornerCommand; CORNERS],
    /// Corners that faulted at this step.
    pub faults: u32,
}

/// A vehicle's four dampers, FL FR RL RR.
pub type Dampers = [AnyDamper; CORNERS];

/// What a controller wants of each of the four corners.
pub type Demands = [Demand; CORNERS];

/// A semi-active suspension controller for four corners.
pub trait Controller: Send + Sync {
    /// The controller's name, as the command line spells it.
    fn name(&self) -> &str;

    /// What the controller wants of each corner, knowing the dampers' laws. `healthy[i]` is
    /// false where a sensor of corner `i` is not finite; the demand for such a corner is ignored
    /// (fail-safe current).
    fn demand(
        &mut self,
        sensors: &Sensors,
        dampers: &Dampers,
        healthy: &[bool; CORNERS],
        out: &mut Demands,
    );

    /// Told the command the step gave (currents and forces inside the allowed sets), for a
    /// controller whose estimator needs the forces applied.
    fn applied(&mut self, _sensors: &Sensors, _dampers: &Dampers, _out: &Command) {}

    /// For the stock passive damper: the linear coefficient (N s/m) that replaces the MR dampers.
    /// `None` for controllers that drive MR dampers.
    fn passive_coefficient_nspm(&self) -> Option<f64> {
        None
    }

    /// Clear any internal state (filters).
    fn reset(&mut self) {}

    /// Plans whose solver did not converge so far (its fallback taken instead), for a controller
    /// that solves an optimisation each step (`mpc`); 0 for the others.
    fn solver_failures(&self) -> u64 {
        0
    }

    /// The tyre-load changes (N, compression positive) the controller estimated at its last
    /// step, for controllers that estimate them (`clipped-lq`'s Kalman filter); `None` for the
    /// others, whose wheel loads are estimated at the spring seats (see [`WheelLoad`]).
    fn tyre_load_estimate_n(&self) -> Option<[f64; CORNERS]> {
        None
    }

    /// One control step: demand, fault handling, projection onto Omega, inverse characteristic.
    /// `out` holds the previous step's command on entry (its currents are the ones held at low
    /// velocity) and this step's on return.
    fn step(&mut self, sensors: &Sensors, dampers: &[AnyDamper; CORNERS], out: &mut Command) {
        let healthy = healthy_corners(sensors);
        let mut demands = [Demand::Min; CORNERS];
        self.demand(sensors, dampers, &healthy, &mut demands);
        apply_demands(sensors, dampers, &healthy, &demands, out);
        self.applied(sensors, dampers, out);
    }
}

/// Which corners have every sensor finite.
#[inline]
pub fn healthy_corners(sensors: &Sensors) -> [bool; CORNERS] {
    sensors.corners.map(|c| c.is_finite())
}

/// The common part of every controller's step: a corner that is not `healthy` goes to its
/// damper's fail-safe current and counts a fault; a force demand is projected onto Omega(v)
/// through the clipped inverse characteristic, holding the last current (`out`'s on entry) where
/// the velocity is too small to tell; a current demand is clipped to the damper's range.
///
/// The laws' kind is matched once a step where the four are alike (the paper's law at every
/// corner, or stock dampers at every corner); any other set matches it at each corner.
#[inline(always)]
pub fn apply_demands(
    sensors: &Sensors,
    dampers: &[AnyDamper; CORNERS],
    healthy: &[bool; CORNERS],
    demands: &[Demand; CORNERS],
    out: &mut Command,
) {
    use AnyDamper::{Linear, TwoParameter};
    match dampers {
        [TwoParameter(a), TwoParameter(b), TwoParameter(c), TwoParameter(d)] => {
            project([a, b, c, d], sensors, healthy, demands, out)
        }
        [Linear(a), Linear(b), Linear(c), Linear(d)] => {
            project([a, b, c, d], sensors, healthy, demands, out)
        }
        laws => project(laws.each_ref(), sensors, healthy, demands, out),
    }
}

/// [`apply_demands`] with laws of one type.
#[inline(always)]
fn project<L: DamperLaw>(
    dampers: [&L; CORNERS],
    sensors: &Sensors,
    healthy: &[bool; CORNERS],
    demands: &[Demand; CORNERS],
    out: &mut Command,
) {
    out.faults = 0;
    for i in 0..CORNERS {
        let law = dampers[i];
        let v = sensors.corners[i].damper_velocity_mps;
        let cmd = &mut out.corners[i];
        if !healthy[i] {
            let safe = law.fail_safe_current();
            let f = if v.is_finite() { law.force(v, safe) } else { 0.0 };
            *cmd = CornerCommand { wanted_n: 0.0, force_n: f, current_a: safe, fault: true };
            out.faults += 1;
            continue;
        }
        let hold = cmd.current_a;
        // (wanted force, force given, current): one evaluation of the law per arm.
        let (wanted, force, current) = match demands[i] {
            // The inverse clips to the current range, so the force it gives with its current is
            // the projection of the wanted force onto Omega(v).
            Demand::Force(f) if f.is_finite() => {
                let (current, force) = law.current_and_force_for(v, f, hold);
                (f, force, current)
            }
            Demand::Force(_) => {
                // A controller produced a non-finite force from finite sensors: fail safe.
                let safe = law.fail_safe_current();
                *cmd = CornerCommand {
                    wanted_n: 0.0,
                    force_n: law.force(v, safe),
                    current_a: safe,
                    fault: true,
                };
                out.faults += 1;
                continue;
            }
            Demand::Current(c) => {
                let [lo, hi] = law.current_range();
                let c = if c.is_finite() { c.clamp(lo, hi) } else { law.fail_safe_current() };
                let f = law.force(v, c);
                (f, f, c)
            }
            Demand::Max => {
                let hi = law.current_range()[1];
                let f = law.force(v, hi);
                (f, f, hi)
            }
            Demand::Min => {
                let lo = law.current_range()[0];
                let f = law.force(v, lo);
                (f, f, lo)
            }
        };
        *cmd = CornerCommand { wanted_n: wanted, force_n: force, current_a: current, fault: false };
    }
}

/// Gains and options of every shipped controller, with the defaults used by the command line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerConfig {
    /// Options of the paper's wheel-load controller.
    pub wheel_load: WheelLoadConfig,
    /// Stock damper coefficient for `passive`, N s/m.
    pub passive_c_nspm: f64,
    /// Skyhook gain, N s/m.
    pub skyhook_c_nspm: f64,
    /// Skyhook law: on-off or continuous clipped.
    pub skyhook_mode: SkyhookMode,
    /// Groundhook gain, N s/m.
    pub groundhook_c_nspm: f64,
    /// Hybrid gain, N s/m.
    pub hybrid_c_nspm: f64,
    /// Hybrid weight of the skyhook part (0..1); the groundhook part has `1 - alpha`.
    pub hybrid_alpha: f64,
    /// Options of `clipped-lq` (the vehicle, step, lag and speed it is designed for); `mpc`
    /// shares them.
    pub lq: LqConfig,
    /// Physics steps per prediction block of `mpc`.
    pub mpc_block_steps: usize,
    /// Prediction blocks in `mpc`'s horizon.
    pub mpc_horizon: usize,
    /// Leading blocks of `mpc`'s plan boxed by Omega at today's velocities.
    pub mpc_constrained_blocks: usize,
    /// Physics steps per plan step of `nmpc`.
    pub nmpc_step_steps: usize,
    /// `nmpc`'s horizon, s.
    pub nmpc_horizon_s: f64,
    /// `nmpc`'s solver iterations a plan.
    pub nmpc_iterations: usize,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        Self {
            wheel_load: WheelLoadConfig::default(),
            passive_c_nspm: 6645.0,
            // Critical damping of a quarter of the sprung mass on a leaf spring:
            // 2 sqrt(52000 * 2350 / 4) = 11 054 N s/m.
            skyhook_c_nspm: 11_000.0,
            skyhook_mode: SkyhookMode::OnOff,
            // Critical damping of a wheel on its tyre: 2 sqrt(284000 * 50) = 7536 N s/m.
            groundhook_c_nspm: 7_500.0,
            hybrid_c_nspm: 11_000.0,
            hybrid_alpha: 0.5,
            lq: LqConfig::default(),
            mpc_block_steps: MpcConfig::default().block_steps,
            mpc_horizon: MpcConfig::default().horizon,
            mpc_constrained_blocks: MpcConfig::default().constrained_blocks,
            nmpc_step_steps: NmpcConfig::default().step_steps,
            nmpc_horizon_s: NmpcConfig::default().horizon_s,
            nmpc_iterations: NmpcConfig::default().iterations,
        }
    }
}

/// Names [`controller_by_name`] knows.
pub const CONTROLLER_NAMES: [&str; 10] = [
    "passive",
    "wheel-load",
    "clipped-lq",
    "mpc",
    "nmpc",
    "soft",
    "firm",
    "skyhook",
    "groundhook",
    "hybrid",
];

/// Build a shipped controller by its command-line name; `None` for an unknown name or a
/// controller whose design fails (see [`try_controller_by_name`] for why).
pub fn controller_by_name(name: &str, cfg: &ControllerConfig) -> Option<Box<dyn Controller>> {
    try_controller_by_name(name, cfg).ok()
}

/// Build a shipped controller by its command-line name, or say why not in one line.
pub fn try_controller_by_name(
    name: &str,
    cfg: &ControllerConfig,
) -> Result<Box<dyn Controller>, crate::Error> {
    Ok(match name {
        "clipped-lq" => Box::new(ClippedLq::new(cfg.lq)?),
        "mpc" => Box::new(Mpc::new(MpcConfig {
            lq: cfg.lq,
            block_steps: cfg.mpc_block_steps,
            horizon: cfg.mpc_horizon,
            constrained_blocks: cfg.mpc_constrained_blocks,
        })?),
        "nmpc" => Box::new(Nmpc::new(NmpcConfig {
            lq: cfg.lq,
            step_steps: cfg.nmpc_step_steps,
            horizon_s: cfg.nmpc_horizon_s,
            iterations: cfg.nmpc_iterations,
        })?),
        "passive" => Box::new(Passive::new(cfg.passive_c_nspm)),
        "wheel-load" => Box::new(WheelLoad::new(cfg.wheel_load)),
        "soft" => Box::new(ConstantCurrent::soft()),
        "firm" => Box::new(ConstantCurrent::firm()),
        "skyhook" => Box::new(Skyhook::new(cfg.skyhook_c_nspm, cfg.skyhook_mode)),
        "groundhook" => Box::new(Groundhook::new(cfg.groundhook_c_nspm)),
        "hybrid" => Box::new(Hybrid::new(cfg.hybrid_c_nspm, cfg.hybrid_alpha)),
        _ => {
            return Err(crate::Error::Invalid(format!(
                "unknown controller `{name}` (known: {})",
                CONTROLLER_NAMES.join(", ")
            )))
        }
    })
}

#[cfg(test)]
mod tests {
    use super::{healthy_corners, CornerSensors, Sensors};

    /// A corner of the six readings `v`, in [`CornerSensors::readings`]' order.
    fn corner(v: [f64; 6]) -> CornerSensors {
        let c = CornerSensors {
            damper_velocity_mps: v[0],
            spring_deflection_m: v[1],
            spring_force_n: v[2],
            seat_accel_mps2: v[3],
            body_velocity_mps: v[4],
            axle_velocity_mps: v[5],
        };
        assert_eq!(c.readings().map(f64::to_bits), v.map(f64::to_bits), "field order");
        c
    }

    /// The corners' health against its definition, each corner's own six readings by
    /// `f64::is_finite`: one odd reading in any field of any corner (an infinity of either sign,
    /// a NaN, or the largest numbers, whose sum overflows though each is finite), two odd
    /// readings in different corners, and infinities of both signs whose sum is a NaN.
    #[test]
    fn a_corner_is_healthy_when_its_own_readings_are_finite() {
        let odd = [f64::INFINITY, f64::NEG_INFINITY, f64::NAN, f64::MAX, f64::MIN, 1e300, 0.0];
        for a in 0..24 {
            for b in 0..24 {
                for &x in &odd {
                    for &y in &[f64::NEG_INFINITY, f64::MAX, 0.3] {
                        let mut v = [[0.25; 6]; 4];
                        v[a / 6][a % 6] = x;
                        if b != a {
                            v[b / 6][b % 6] = y;
                        }
                        let s = Sensors { corners: v.map(corner), ..Sensors::default() };
                        let want = v.map(|c| c.iter().all(|r| r.is_finite()));
                        assert_eq!(healthy_corners(&s), want, "readings {v:?}");
                    }
                }
            }
        }
    }

    /// A corner is finite exactly when each of its six readings is, by `f64::is_finite`, with the
    /// odd one out in every field: numbers at the ends of the range (the largest, the smallest
    /// subnormal, both zeros) pass; infinities and NaNs (quiet, signalling, negative) fail.
    #[test]
    fn a_corner_is_finite_when_each_reading_is() {
        let odd = [
            0.0,
            -0.0,
            f64::MAX,
            f64::MIN,
            f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
            1.5,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -f64::NAN,
            f64::from_bits(0x7ff0_0000_0000_0001),
        ];
        for field in 0..6 {
            for &x in &odd {
                let mut v = [0.25; 6];
                v[field] = x;
                let c = corner(v);
                assert_eq!(
                    c.is_finite(),
                    x.is_finite(),
                    "field {field} = {x:e} ({:#018x})",
                    x.to_bits()
                );
            }
        }
    }
}
