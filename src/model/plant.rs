//! What every vehicle model (the 7-DOF reference, the rapier Honker) offers the run loop: its
//! true state as sensors would see it, and a step under given damper forces.

use std::sync::Arc;

use crate::model::params::VehicleParams;

/// The true state of a plant at the start of a step. Units in each field; corners FL FR RL RR.
///
/// The per-corner readings are kept in the form the controller takes them, so that the run loop
/// hands [`Self::sensors`] on as it is, without copying them into the controller's form each step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlantTruth {
    /// What ideal sensors read of this state, corner by corner: damper velocity (m/s, extension
    /// positive), spring deflection from static (m, extension positive), spring force change
    /// from static (N, tension positive), spring-seat vertical acceleration (mean over the last
    /// step, m/s²), body and axle vertical velocities at the spring seat (m/s). Its `dt_s` is 0
    /// and it has no look-ahead reading: the run loop sets both.
    pub sensors: mrd::control::Sensors,
    /// Tyre-load change from static, N, compression positive.
    pub dn_n: [f64; 4],
    /// Whether each wheel is off the ground.
    pub airborne: [bool; 4],
    /// Vertical body acceleration at the seat point, m/s².
    pub seat_point_accel_mps2: f64,
}

impl PlantTruth {
    /// A truth from its four corners' readings (see [`Self::sensors`]) and the rest.
    pub fn new(
        corners: [mrd::control::CornerSensors; 4],
        dn_n: [f64; 4],
        airborne: [bool; 4],
        seat_point_accel_mps2: f64,
    ) -> Self {
        Self {
            sensors: mrd::suspension::sensors_from(0.0, corners),
            dn_n,
            airborne,
            seat_point_accel_mps2,
        }
    }

    /// What ideal sensors read of this state, for a controller stepping at `dt_s` (s).
    pub fn sensors_at(&self, dt_s: f64) -> mrd::control::Sensors {
        mrd::control::Sensors { dt_s, ..self.sensors }
    }

    /// One reading of the four corners, picked by `read` (FL FR RL RR).
    #[inline]
    fn each(&self, read: impl Fn(&mrd::control::CornerSensors) -> f64) -> [f64; 4] {
        let c = &self.sensors.corners;
        [read(&c[0]), read(&c[1]), read(&c[2]), read(&c[3])]
    }

    /// Damper velocities, m/s, extension positive.
    #[inline]
    pub fn damper_velocity_mps(&self) -> [f64; 4] {
        self.each(|c| c.damper_velocity_mps)
    }

    /// Spring deflections from static, m, extension positive.
    #[inline]
    pub fn spring_deflection_m(&self) -> [f64; 4] {
        self.each(|c| c.spring_deflection_m)
    }
}

/// A vehicle model the run loop can drive.
pub trait Plant {
    /// Simulated time, s.
    fn time_s(&self) -> f64;
    /// The true state now.
    fn truth(&self) -> PlantTruth;
    /// Advance by `dt` (s) with the damper forces `damper_n` (N, tension positive) held.
    fn step(&mut self, damper_n: &[f64; 4], dt: f64);
    /// Get ready to step by `dt` (s): set-up a plant would otherwise do in its first step.
    /// The run loop calls it before its clock starts; the steps are the same without it.
    ///
    /// No default: a plant that wraps another must pass it on, or the wrapped plant's set-up
    /// falls back into its first step, inside the run's clock.
    fn prepare(&mut self, dt: f64);
}

/// A road profile sampled by distance along two tracks.
pub trait TrackProfile: Send + Sync + std::fmt::Debug {
    /// Height (m) and slope (m/m) of track `track` (0 left, 1 right) at distance `x_m` (m).
    fn sample(&self, track: usize, x_m: f64) -> (f64, f64);
}

impl TrackProfile for terrain::Profile {
    fn sample(&self, track: usize, x_m: f64) -> (f64, f64) {
        terrain::Profile::sample(self, track, x_m)
    }
}

/// The road under the four wheels as a function of time.
#[derive(Clone, Debug)]
pub enum Road {
    /// Flat and still.
    Rest,
    /// Four-poster rig: `zeta_i = r(t) A sin(omega t + phase_i)`, r a raised-cosine fade-in.
    Sine {
        /// Amplitude, m.
        amplitude_m: f64,
        /// Angular frequency, rad/s.
        omega_rps: f64,
        /// Phase per wheel, rad.
        phase_rad: [f64; 4],
        /// Fade-in time, s.
        ramp_s: f64,
        /// The phases' sines and cosines, `[sin; cos]` per wheel (precomputed by [`Road::sine`]).
        phase_sin_cos: [[f64; 4]; 2],
    },
    /// A profile driven at constant speed: the front wheels start at `start_m` + wheelbase, the rear
    /// wheels at `start_m`, and meet the same profile a wheelbase later.
    Profile {
        /// The two tracks.
        profile: Arc<dyn TrackProfile>,
        /// Speed, m/s.
        speed_mps: f64,
        /// Rear axle position at t = 0, m.
        start_m: f64,
    },
}

impl Road {
    /// A four-poster sine road: amplitude (m), angular frequency (rad/s), phases (rad), fade-in (s).
    pub fn sine(amplitude_m: f64, omega_rps: f64, phase_rad: [f64; 4], ramp_s: f64) -> Self {
        Road::Sine {
            amplitude_m,
            omega_rps,
            phase_rad,
            ramp_s,
            phase_sin_cos: [phase_rad.map(f64::sin), phase_rad.map(f64::cos)],
        }
    }

    /// Forward speed (m/s) and the rear axle's position at t = 0 (m): a profile's, or zero on a
    /// rig.
    pub fn speed_and_start(&self) -> (f64, f64) {
        match self {
            Road::Profile { speed_mps, start_m, .. } => (*speed_mps, *start_m),
            _ => (0.0, 0.0),
        }
    }

    /// Road heights (m) and their rates (m/s) under FL FR RL RR at time `t` (s).
    #[inline]
    pub fn at(&self, t: f64, p: &VehicleParams) -> ([f64; 4], [f64; 4]) {
        match self {
            Road::Rest => ([0.0; 4], [0.0; 4]),
            Road::Sine { omega_rps, .. } => {
                let (s0, c0) = (omega_rps * t).sin_cos();
                self.sine_at(t, s0, c0)
            }
            Road::Profile { profile, speed_mps, start_m } => {
                let xr = start_m + speed_mps * t;
                let xf = xr + p.wheelbase_m();
                let mut z = [0.0; 4];
                let mut zd = [0.0; 4];
                for (i, (track, x)) in [(0, xf), (1, xf), (0, xr), (1, xr)].into_iter().enumerate()
                {
                    let (h, slope) = profile.sample(track, x);
                    z[i] = h;
                    zd[i] = slope * speed_mps;
                }
                (z, zd)
            }
        }
    }
}

impl Road {
    /// The sine road at `t` (s) given `sin` and `cos` of `omega t`.
    #[inline]
    fn sine_at(&self, t: f64, s0: f64, c0: f64) -> ([f64; 4], [f64; 4]) {
        let Road::Sine { amplitude_m, omega_rps, ramp_s, phase_sin_cos, .. } = self else {
            unreachable!("sine_at on a sine road only")
        };
        let (r, rd) = if *ramp_s > 0.0 && t < *ramp_s {
            let a = std::f64::consts::PI / ramp_s;
            (0.5 * (1.0 - (a * t).cos()), 0.5 * a * (a * t).sin())
        } else {
            (1.0, 0.0)
        };
        let mut z = [0.0; 4];
        let mut zd = [0.0; 4];
        let [sp, cp] = phase_sin_cos;
        let (ra, rw) = (r * amplitude_m, r * omega_rps);
        for i in 0..4 {
            // sin and cos of (omega t + phase_i) by angle addition.
            let (s, c) = (s0 * cp[i] + c0 * sp[i], c0 * cp[i] - s0 * sp[i]);
            z[i] = ra * s;
            zd[i] = amplitude_m * (rd * s + rw * c);
        }
        (z, zd)
    }

    /// [`Road::at`] for a caller that steps through time: on a sine road stepped at a fixed
    /// `dt`, `sin` and `cos` of `omega t` are carried from the step before by one rotation
    /// through `omega dt`, instead of a `sin_cos` each step, and taken afresh every
    /// [`RoadClock::ANCHOR_STEPS`] steps (and whenever the step changes) so that rounding
    /// cannot build up: the phase differs from `omega t` by no more than the rounding that `t`,
    /// a running sum of steps, carries itself.
    #[inline(always)]
    pub fn at_next(
        &self,
        clock: &mut RoadClock,
        t: f64,
        p: &VehicleParams,
    ) -> ([f64; 4], [f64; 4]) {
        let Road::Sine { omega_rps, .. } = self else {
            return self.at(t, p);
        };
        let dt = t - clock.t_s;
        // `t` is a running sum of steps: its rounding makes `dt` wobble by an ulp of `t`.
        let same_step = (dt - clock.dt_s).abs() <= 4.0 * f64::EPSILON * t.abs();
        let (s0, c0) = if clock.steps_left > 0 && same_step {
            clock.steps_left -= 1;
            let [s, c] = clock.sin_cos;
            let [sd, cd] = clock.rotation;
            (s * cd + c * sd, c * cd - s * sd)
        } else {
            if !same_step && dt > 0.0 {
                let (sd, cd) = (omega_rps * dt).sin_cos();
                clock.rotation = [sd, cd];
                clock.dt_s = dt;
            }
            clock.steps_left = RoadClock::ANCHOR_STEPS;
            (omega_rps * t).sin_cos()
        };
        clock.t_s = t;
        clock.sin_cos = [s0, c0];
        self.sine_at(t, s0, c0)
    }
}

/// What [`Road::at_next`] carries from one step to the next.
#[derive(Clone, Copy, Debug, Default)]
pub struct RoadClock {
    /// Time of the last evaluation, s.
    t_s: f64,
    /// The step the rotation is for, s.
    dt_s: f64,
    /// `[sin, cos]` of `omega t_s`.
    sin_cos: [f64; 2],
    /// `[sin, cos]` of `omega dt_s`.
    rotation: [f64; 2],
    /// Rotations left before the next fresh `sin_cos`.
    steps_left: u32,
}

impl RoadClock {
    /// Steps between fresh evaluations of `sin_cos`.
    pub const ANCHOR_STEPS: u32 = 64;
}

impl<T: Plant + ?Sized> Plant for &mut T {
    fn time_s(&self) -> f64 {
        (**self).time_s()
    }
    fn truth(&self) -> PlantTruth {
        (**self).truth()
    }
    fn step(&mut self, damper_n: &[f64; 4], dt: f64) {
        (**self).step(damper_n, dt)
    }
    fn prepare(&mut self, dt: f64) {
        (**self).prepare(dt)
    }
}
