//! The 7-DOF reference model of docs/MODEL.md §1: the analytic twin of the rapier Honker.
//!
//! Coordinates `q = [z, phi, theta, z01, phi01, z02, phi02]` (body heave, roll, pitch; front axle
//! heave and roll; rear axle heave and roll), about static equilibrium:
//!
//! ```text
//! M q'' = - sum_i H_i P_i
//! P_i = k_i U_i + T_i                   (springs and dampers, i = 1..4, tension positive)
//! P_j = min(k_j U_j + c_j V_j, N_st,j)  (tyres, j = 5..8: a tyre cannot pull)
//! U_i = H_i q - zeta_i,  V_i = H_i q' - zeta_i'
//! ```
//!
//! The damper forces are held over a step (they come from the controller and the damper law,
//! computed once per step). Two integrators ([`Integrator`]):
//!
//! - [`Integrator::Exact`] (the default): while no tyre leaves or meets the road the model is
//!   linear, `x' = A x + B u` with `x = [q, q']` and `u` the damper forces and the road's tyre
//!   forces `k_t zeta + c_t zeta'` (a tyre off the road has no stiffness or damping, and its
//!   tension is its static load: gravity then acts on its wheel unopposed). Over one step the damper forces are held and the road is taken as
//!   the straight line between its heights at both ends of the step (its slope feeding the tyre
//!   damping), so the road force is linear in time; the step is then exact:
//!   `x1 = Phi x0 + G_T T + G_0 r0 + G_1 r1`, the matrices from one matrix exponential of the
//!   augmented system (Van Loan's method), computed once per step size and contact
//!   configuration (which tyres are off the road, up to sixteen, each made when the model first
//!   meets it, or taken from the [`ExactSteps`] that the runs of a sweep, tuning or bound share). A
//!   vehicle and contacts alike left and right are stepped as two independent sets,
//!   heave-and-pitch and roll ([`ExactForm`]). A step that would end with other tyres off the
//!   road than it started with is taken by RK4 instead (the clamp evaluated at its stages).
//!   A lift-off that starts and ends inside one step is not seen (at dt 0.5 ms a tyre would have
//!   to leave and regain the road within half a millisecond).
//! - [`Integrator::Rk4`]: classical RK4 at every step, the road and the tyre clamp evaluated at
//!   every stage.
//!
//! Against a fine solution (tests/integrators.rs): on a profile road, straight between its
//! samples, the two are alike (both err in the steps in which a sample is passed); on the smooth
//! rig road RK4 is fourth order and the exact step's straight-line road second order, about
//! 3e-5 of the tyre-load swing at 3 Hz and dt 0.5 ms. On a still road, and in flight, the exact
//! step has no error whatever the step size.

use crate::model::params::VehicleParams;
use crate::model::plant::{Plant, PlantTruth, Road, RoadClock};
use std::sync::{Arc, Mutex};

/// Generalised coordinates and velocities.
pub type State = [f64; 7];

/// How [`ReferenceModel`] advances a step (scenario key `[reference] integrator`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Integrator {
    /// Exact discretisation of the linear model (held damper forces, first-order-hold road),
    /// RK4 on steps with a tyre off the road.
    #[default]
    Exact,
    /// Classical RK4 at every step.
    Rk4,
}

impl Integrator {
    /// The scenario names, in the order of the variants.
    pub const NAMES: [&'static str; 2] = ["exact", "rk4"];

    /// The integrator called `name` in a scenario.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "exact" => Some(Integrator::Exact),
            "rk4" => Some(Integrator::Rk4),
            _ => None,
        }
    }
}

/// How [`Integrator::Exact`] lays out its step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExactForm {
    /// The vehicle is alike left and right: heave-and-pitch (8 states) and roll (6 states)
    /// are stepped apart, half the work of the dense form.
    Split,
    /// All 14 states together (a vehicle that differs left and right).
    Dense,
}

/// Coordinates of the heave-and-pitch motions (body heave and pitch, axle heaves) and of the
/// roll motions (body and axle rolls): a vehicle alike on its left and right moves in the two
/// sets independently, once the corner inputs are split into their axle means and half
/// differences.
const HEAVE: [usize; 4] = [0, 2, 3, 5];
const ROLL: [usize; 3] = [1, 4, 6];

/// Where coordinate `q[k]` is kept in the block-ordered state: the heave set's coordinates
/// first, their velocities, then the roll set's coordinates and velocities.
const X_OF_Q: [usize; 7] = [0, 8, 1, 2, 9, 3, 10];
/// Where velocity `q'[k]` is kept in the block-ordered state.
const X_OF_QD: [usize; 7] = [4, 11, 5, 6, 12, 7, 13];

/// Seven values of the block-ordered state, in physical order (`X_OF_Q` or `X_OF_QD`).
#[inline(always)]
fn gather(x: &[f64; 16], at: &[usize; 7]) -> State {
    let mut out = [0.0; 7];
    for k in 0..7 {
        out[k] = x[at[k]];
    }
    out
}

/// One exact step as columns of `x1 = sum_k col_k in_k`, the inputs being the state, the held
/// damper forces and the road's tyre forces at both ends of the step. Columns are padded to
/// whole SIMD vectors.
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)] // one in the model itself, the others boxed
enum ExactStep {
    /// Left-right alike vehicle: the heave-and-pitch block, inputs `[x (8), T mean (2),
    /// r0 mean (2), r1 mean (2)]` (per axle, front then rear), and the roll block, inputs
    /// `[x (6), T half difference (2), r0 (2), r1 (2)]`.
    Split {
        /// Step size, s.
        dt_s: f64,
        heave: [[f64; 8]; 14],
        roll: [[f64; 8]; 12],
    },
    /// Any vehicle: inputs `[x (14, block order), T (4), r0 (4), r1 (4)]` per corner, rows in
    /// block order (the last two rows zero).
    Dense {
        /// Step size, s.
        dt_s: f64,
        cols: [[f64; 16]; 26],
    },
}

impl ExactStep {
    fn dt_s(&self) -> f64 {
        match self {
            ExactStep::Split { dt_s, .. } | ExactStep::Dense { dt_s, .. } => *dt_s,
        }
    }
}

/// Exact steps shared by the models that hold this value (the runs of a sweep, a tuning, a
/// bound): a step is built the first time one of them meets its vehicle, step size and contact
/// configuration, and copied from here after, the same matrices each would build. Vehicles are
/// told apart by `==` on their parameters. At most [`ExactSteps::KEPT`] are kept; past it the
/// table starts again empty.
#[derive(Debug, Default)]
pub struct ExactSteps {
    table: Mutex<Vec<(VehicleParams, u64, usize, ExactStep)>>,
}

impl ExactSteps {
    /// Steps kept, at most (3.3 kB each: the sixteen configurations of sixteen vehicles).
    pub const KEPT: usize = 256;

    /// A table to share.
    pub fn shared() -> Arc<Self> {
        Arc::default()
    }

    /// How many steps are kept.
    pub fn len(&self) -> usize {
        self.lock().len()
    }

    /// Whether none is kept.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Vec<(VehicleParams, u64, usize, ExactStep)>> {
        // (a run that panicked while holding it left the table whole: entries are only pushed)
        self.table.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The step of `p`, `dt` (s) and `contact`, built by `build` unless kept.
    fn get_or_build(
        &self,
        p: &VehicleParams,
        dt: f64,
        contact: usize,
        build: impl FnOnce() -> ExactStep,
    ) -> ExactStep {
        let key = |e: &(VehicleParams, u64, usize, ExactStep)| {
            e.0 == *p && e.1 == dt.to_bits() && e.2 == contact
        };
        if let Some(e) = self.lock().iter().find(|e| key(e)) {
            return e.3.clone();
        }
        // Built outside the lock: two runs that miss the same step build the same numbers.
        let built = build();
        let mut table = self.lock();
        if table.len() >= Self::KEPT {
            table.clear();
        }
        if !table.iter().any(key) {
            table.push((*p, dt.to_bits(), contact, built.clone()));
        }
        built
    }
}

/// The exact step of contact configuration `c` ([`contact_index`]) if the model has it: the
/// on-road one (`c = 0`) or one of the others.
#[inline(always)]
fn step_of<'a>(
    on_road: &'a Option<ExactStep>,
    off_road: &'a [Option<Box<ExactStep>>; 15],
    c: usize,
) -> Option<&'a ExactStep> {
    if c == 0 {
        on_road.as_ref()
    } else {
        off_road[c - 1].as_deref()
    }
}

/// The 7-DOF vehicle on its road.
#[derive(Clone, Debug)]
pub struct ReferenceModel {
    p: VehicleParams,
    road: Road,
    /// The state in block order ([`X_OF_Q`], [`X_OF_QD`]): heave-and-pitch coordinates and
    /// velocities in `x[0..8]`, roll coordinates and velocities in `x[8..14]`, `x[14..16]` zero;
    /// two of them, the present one `xs[now]` and the next step's, which each step (exact or
    /// RK4) writes and keeps by turning `now`, so that the state it started from stays readable
    /// in the other.
    xs: [[f64; 16]; 2],
    /// The exact step with every tyre on the road (the one most steps take).
    on_road: Option<ExactStep>,
    /// Which of `xs` is the present state (0 or 1).
    now: usize,
    /// Time simulated, s.
    t_s: f64,
    /// The inverse of each coordinate's mass or inertia, 1/kg or 1/(kg m²).
    inv_mass: State,
    /// Each wheel's static load, N.
    n_static: [f64; 4],
    /// Each axle seat's vertical acceleration over the last step, m/s².
    seat_accel: [f64; 4],
    /// Each coordinate's acceleration over the last step, m/s² or rad/s².
    body_accel: State,
    /// The seat's point (x forward, y left of the centre of mass), m.
    seat_point: [f64; 2],
    /// The road's tyre forces `k_t zeta + c_t zeta'` under the wheels at `t_s` (N).
    road_now: [f64; 4],
    /// The road heights under the wheels at `t_s` (m).
    road_z_now: [f64; 4],
    /// Tyre tension forces at `t_s` (N; load change = minus this) and which tyres are off.
    tyres_now: ([f64; 4], [bool; 4]),
    road_clock: RoadClock,
    integrator: Integrator,
    /// The exact steps of the contact configurations with a tyre off the road met so far, by
    /// which tyres are off it (bit `j` for tyre `j`, less one: all four on it is
    /// `on_road`).
    off_road: [Option<Box<ExactStep>>; 15],
    rk4_steps: u64,
    /// The table of exact steps this model shares with others, if any.
    exact_steps: Option<Arc<ExactSteps>>,
}

/// The contact configuration as [`step_of`] takes it: bit `j` set for tyre `j` off the road.
#[inline]
fn contact_index(off: &[bool; 4]) -> usize {
    off.iter().enumerate().map(|(j, &o)| (o as usize) << j).sum()
}

/// Rows of H for the springs/dampers (their nonzero pattern is written out in `forces`).
#[inline]
fn spring_rows(p: &VehicleParams, q: &State) -> [f64; 4] {
    let (b, a1, a2) = (p.seat_half_spacing_m, p.front_axle_offset_m, p.rear_axle_offset_m);
    [
        q[0] + b * q[1] - a1 * q[2] - q[3] - b * q[4],
        q[0] - b * q[1] - a1 * q[2] - q[3] + b * q[4],
        q[0] + b * q[1] + a2 * q[2] - q[5] - b * q[6],
        q[0] - b * q[1] + a2 * q[2] - q[5] + b * q[6],
    ]
}

#[inline]
fn tyre_rows(p: &VehicleParams, q: &State) -> [f64; 4] {
    let b0 = p.half_track_m;
    [q[3] + b0 * q[4], q[3] - b0 * q[4], q[5] + b0 * q[6], q[5] - b0 * q[6]]
}

impl ReferenceModel {
    /// The vehicle at static equilibrium on its road at t = 0.
    pub fn new(p: VehicleParams, road: Road, seat_point_m: [f64; 2]) -> Self {
        let inv_mass = [
            1.0 / p.body_mass_kg,
            1.0 / p.body_roll_inertia_kgm2,
            1.0 / p.body_pitch_inertia_kgm2,
            1.0 / p.front_axle_mass_kg,
            1.0 / p.front_axle_roll_inertia_kgm2,
            1.0 / p.rear_axle_mass_kg,
            1.0 / p.rear_axle_roll_inertia_kgm2,
        ];
        let road0 = road.at(0.0, &p);
        let road_now0 = road_force(&p, &road0);
        let mut m = Self {
            p,
            road,
            xs: [[0.0; 16]; 2],
            on_road: None,
            now: 0,
            t_s: 0.0,
            inv_mass,
            n_static: p.static_tyre_load_n(),
            seat_accel: [0.0; 4],
            body_accel: [0.0; 7],
            seat_point: seat_point_m,
            road_now: road_now0,
            road_z_now: road0.0,
            tyres_now: ([0.0; 4], [false; 4]),
            road_clock: RoadClock::default(),
            integrator: Integrator::default(),
            off_road: Default::default(),
            rk4_steps: 0,
            exact_steps: None,
        };
        // Start on the road as it is at t = 0 (road heights at rest under the wheels).
        let (z, _) = m.road.at(0.0, &m.p);
        let (b0, _) = (m.p.half_track_m, 0);
        let mut q = [0.0; 7];
        q[3] = 0.5 * (z[0] + z[1]);
        q[4] = (z[0] - z[1]) / (2.0 * b0);
        q[5] = 0.5 * (z[2] + z[3]);
        q[6] = (z[2] - z[3]) / (2.0 * b0);
        m.set_state(q, [0.0; 7]);
        m
    }

    /// Generalised coordinates `[z, phi, theta, z01, phi01, z02, phi02]` (m, rad).
    pub fn q(&self) -> State {
        gather(self.x(), &X_OF_Q)
    }

    /// Generalised velocities (m/s, rad/s), in the order of [`Self::q`].
    pub fn qd(&self) -> State {
        gather(self.x(), &X_OF_QD)
    }

    /// The present state in block order.
    #[inline(always)]
    fn x(&self) -> &[f64; 16] {
        &self.xs[self.now & 1]
    }

    /// The present state in block order, to be written.
    #[inline(always)]
    fn x_mut(&mut self) -> &mut [f64; 16] {
        &mut self.xs[self.now & 1]
    }

    /// Put the model in state `q` (m, rad), `qd` (m/s, rad/s), at the present time and road.
    pub fn set_state(&mut self, q: State, qd: State) {
        let x = self.x_mut();
        for k in 0..7 {
            x[X_OF_Q[k]] = q[k];
            x[X_OF_QD[k]] = qd[k];
        }
        self.tyres_now = self.tyre_forces::<true>(&q, &qd, &self.road_now);
    }

    /// The model taking its exact steps from `table`, shared with other models.
    pub fn with_exact_steps(mut self, table: Arc<ExactSteps>) -> Self {
        self.exact_steps = Some(table);
        self
    }

    /// The same model advanced by `integrator`.
    pub fn with_integrator(mut self, integrator: Integrator) -> Self {
        self.integrator = integrator;
        self
    }

    /// The integrator in use.
    pub fn integrator(&self) -> Integrator {
        self.integrator
    }

    /// The form of the exact step with every tyre on the road (`None` before the first such
    /// step).
    pub fn exact_form(&self) -> Option<ExactForm> {
        self.on_road.as_ref().map(|e| match e {
            ExactStep::Split { .. } => ExactForm::Split,
            ExactStep::Dense { .. } => ExactForm::Dense,
        })
    }

    /// Steps taken by RK4 so far (all of them under [`Integrator::Rk4`]; under
    /// [`Integrator::Exact`] the steps in which a tyre leaves or meets the road).
    pub fn rk4_steps(&self) -> u64 {
        self.rk4_steps
    }

    /// The parameters.
    pub fn params(&self) -> &VehicleParams {
        &self.p
    }

    /// Tyre tension forces P_j (N; load change dN_j = -P_j) at a state, the road's tyre forces
    /// `road_n` (N) given; `CLAMP` false leaves out the lift-off clamp (the linear model).
    #[inline]
    fn tyre_forces<const CLAMP: bool>(
        &self,
        q: &State,
        qd: &State,
        road_n: &[f64; 4],
    ) -> ([f64; 4], [bool; 4]) {
        let u = tyre_rows(&self.p, q);
        let v = tyre_rows(&self.p, qd);
        let mut out = [0.0; 4];
        let mut air = [false; 4];
        for j in 0..4 {
            let f = self.p.tyre_rate_npm[j] * u[j] + self.p.tyre_damping_nspm[j] * v[j] - road_n[j];
            // (a select, not a branch: the wheels of a hopping run cross the clamp often)
            air[j] = CLAMP && f >= self.n_static[j];
            out[j] = if air[j] { self.n_static[j] } else { f };
        }
        (out, air)
    }

    /// q'' at a state with damper forces `damper_n` (N) and road tyre forces `road_n` (N);
    /// `CLAMP` as in [`Self::tyre_forces`].
    #[inline]
    fn accel<const CLAMP: bool>(
        &self,
        q: &State,
        qd: &State,
        road_n: &[f64; 4],
        damper_n: &[f64; 4],
    ) -> State {
        let (w, _) = self.tyre_forces::<CLAMP>(q, qd, road_n);
        self.accel_from(q, damper_n, &w)
    }

    /// q'' at positions `q` with damper forces `damper_n` and tyre tension forces `w` (N).
    #[inline]
    fn accel_from(&self, q: &State, damper_n: &[f64; 4], w: &[f64; 4]) -> State {
        let p = &self.p;
        let u = spring_rows(p, q);
        let mut s = [0.0; 4];
        for i in 0..4 {
            s[i] = p.spring_rate_npm[i] * u[i] + damper_n[i];
        }
        let (b, b0, a1, a2) =
            (p.seat_half_spacing_m, p.half_track_m, p.front_axle_offset_m, p.rear_axle_offset_m);
        let gen = [
            -(s[0] + s[1] + s[2] + s[3]),
            -b * (s[0] - s[1] + s[2] - s[3]),
            a1 * (s[0] + s[1]) - a2 * (s[2] + s[3]),
            (s[0] + s[1]) - (w[0] + w[1]),
            b * (s[0] - s[1]) - b0 * (w[0] - w[1]),
            (s[2] + s[3]) - (w[2] + w[3]),
            b * (s[2] - s[3]) - b0 * (w[2] - w[3]),
        ];
        let mut a = [0.0; 7];
        for k in 0..7 {
            a[k] = gen[k] * self.inv_mass[k];
        }
        a
    }

    /// Tyre tension forces (N) and lift-off flags at the present state.
    #[inline]
    fn tyre_forces_now(&self) -> ([f64; 4], [bool; 4]) {
        self.tyres_now
    }

    /// [`Self::tyre_forces`] at a block-ordered state.
    #[inline]
    fn tyre_forces_x<const CLAMP: bool>(
        &self,
        x: &[f64; 16],
        road_n: &[f64; 4],
    ) -> ([f64; 4], [bool; 4]) {
        self.tyre_forces::<CLAMP>(&gather(x, &X_OF_Q), &gather(x, &X_OF_QD), road_n)
    }

    /// One classical RK4 step from the present state; `r1` is the road's tyre force at its end.
    #[inline(never)]
    fn rk4_step(&mut self, damper_n: &[f64; 4], r1: &[f64; 4], dt: f64) {
        let (q0, v0) = (self.q(), self.qd());
        let add = |x: &State, k: &State, h: f64| -> State {
            let mut o = *x;
            for i in 0..7 {
                o[i] += h * k[i];
            }
            o
        };
        // The road at the three RK4 times (stages 2 and 3 share the midpoint).
        let r0 = self.road_now;
        let rh = road_force(&self.p, &self.road.at(self.t_s + 0.5 * dt, &self.p));
        let k1v = self.accel::<true>(&q0, &v0, &r0, damper_n);
        let k1q = v0;
        let q2 = add(&q0, &k1q, 0.5 * dt);
        let v2 = add(&v0, &k1v, 0.5 * dt);
        let k2v = self.accel::<true>(&q2, &v2, &rh, damper_n);
        let q3 = add(&q0, &v2, 0.5 * dt);
        let v3 = add(&v0, &k2v, 0.5 * dt);
        let k3v = self.accel::<true>(&q3, &v3, &rh, damper_n);
        let q4 = add(&q0, &v3, dt);
        let v4 = add(&v0, &k3v, dt);
        let k4v = self.accel::<true>(&q4, &v4, r1, damper_n);
        let (mut q1, mut qd1) = ([0.0; 7], [0.0; 7]);
        for i in 0..7 {
            q1[i] = q0[i] + dt / 6.0 * (k1q[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
            qd1[i] = v0[i] + dt / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
        }
        // Into the other buffer, as the exact step writes, so that the state the step started
        // from stays readable (the measured accelerations take its velocities).
        let next = (self.now + 1) & 1;
        let mut x = self.xs[self.now & 1];
        for k in 0..7 {
            x[X_OF_Q[k]] = q1[k];
            x[X_OF_QD[k]] = qd1[k];
        }
        self.xs[next] = x;
        self.now = next;
        self.rk4_steps += 1;
    }

    /// One exact step of the linear model, the road height at its end `z1` (m) and the road's
    /// tyre force there `r1` (N) given (`per_dt` = 1 / `dt`, 1/s). Returns false, leaving the state as it was, when a tyre
    /// would end the step off the road (the caller then takes the step by RK4).
    ///
    /// Over the step the road is the straight line between its heights at both ends, and the
    /// tyre's damping sees that line's slope: the road force is `k_t zeta(t) + c_t (z1 - z0) / dt`,
    /// linear in time, which the first-order hold then takes exactly. On a profile (itself
    /// straight between its samples) this is exact but for the step in which a sample is passed,
    /// and the damping impulse `c_t (z1 - z0)` is exact always.
    fn exact_step(
        &mut self,
        damper_n: &[f64; 4],
        z1: &[f64; 4],
        r1: &[f64; 4],
        dt: f64,
        per_dt: f64,
    ) -> bool {
        let off = self.tyres_now.1;
        let c = if off == [false; 4] { 0 } else { contact_index(&off) };
        self.ensure_exact(c, &off, dt);
        let (mut ra, mut rb) = ([0.0; 4], [0.0; 4]);
        for j in 0..4 {
            let (k, c) = (self.p.tyre_rate_npm[j], self.p.tyre_damping_nspm[j]);
            let damping = c * (z1[j] - self.road_z_now[j]) * per_dt;
            ra[j] = k * self.road_z_now[j] + damping;
            rb[j] = k * z1[j] + damping;
        }
        if c != 0 {
            for j in (0..4).filter(|&j| off[j]) {
                // A wheel in the air: its tyre's tension is the static load, held (the road
                // input of the linear model carries it with the sign of a road force).
                ra[j] = -self.n_static[j];
                rb[j] = -self.n_static[j];
            }
        }
        let next = (self.now + 1) & 1;
        let [a, b] = &mut self.xs;
        let (x0, x1) = if next == 1 { (&*a, b) } else { (&*b, a) };
        match step_of(&self.on_road, &self.off_road, c).expect("just built") {
            ExactStep::Split { heave, roll, .. } => {
                split_step(heave, roll, x0, damper_n, &ra, &rb, x1)
            }
            ExactStep::Dense { cols, .. } => dense_step(cols, x0, damper_n, &ra, &rb, x1),
        }
        let tyres = self.tyre_forces_x::<true>(&self.xs[next], r1);
        if tyres.1 != off {
            return false;
        }
        self.now = next;
        self.tyres_now = tyres;
        true
    }

    /// Build the exact step of contact configuration `c` (tyres `off` the road) for step `dt`
    /// (s), unless it is built for that step already.
    #[inline(always)]
    fn ensure_exact(&mut self, c: usize, off: &[bool; 4], dt: f64) {
        if step_of(&self.on_road, &self.off_road, c).is_none_or(|e| e.dt_s() != dt) {
            self.fetch_exact(c, off, dt);
        }
    }

    /// [`Self::ensure_exact`]'s step that is not built for this model yet: from its shared
    /// table, or built now.
    #[cold]
    #[inline(never)]
    fn fetch_exact(&mut self, c: usize, off: &[bool; 4], dt: f64) {
        let step = match &self.exact_steps {
            Some(table) => table.get_or_build(&self.p, dt, c, || self.discretise(dt, off)),
            None => self.discretise(dt, off),
        };
        if c == 0 {
            self.on_road = Some(step);
        } else {
            self.off_road[c - 1] = Some(Box::new(step));
        }
    }

    /// The linear model of a contact configuration as `x' = A x + B u`, `x = [q, q']`,
    /// `u = [T, r]`, with the corner inputs given in `basis` (each row one input as its four
    /// corner values): a tyre on the road is never clamped; a tyre `off` the road has no stiffness
    /// or damping, and its tension is minus its road input (which then carries the static load).
    fn linear_model(
        &self,
        basis: &[[f64; 4]; 4],
        off: &[bool; 4],
    ) -> (nalgebra::DMatrix<f64>, nalgebra::DMatrix<f64>) {
        let zero = [0.0; 7];
        let accel = |q: &State, qd: &State, road_n: &[f64; 4], damper_n: &[f64; 4]| {
            let (mut w, _) = self.tyre_forces::<false>(q, qd, road_n);
            for j in 0..4 {
                if off[j] {
                    w[j] = -road_n[j];
                }
            }
            self.accel_from(q, damper_n, &w)
        };
        let mut a = nalgebra::DMatrix::<f64>::zeros(14, 14);
        let mut b = nalgebra::DMatrix::<f64>::zeros(14, 8);
        for k in 0..7 {
            let mut e = [0.0; 7];
            e[k] = 1.0;
            a[(k, 7 + k)] = 1.0;
            let from_q = accel(&e, &zero, &[0.0; 4], &[0.0; 4]);
            let from_qd = accel(&zero, &e, &[0.0; 4], &[0.0; 4]);
            for i in 0..7 {
                a[(7 + i, k)] = from_q[i];
                a[(7 + i, 7 + k)] = from_qd[i];
            }
        }
        for (j, e) in basis.iter().enumerate() {
            let from_damper = accel(&zero, &zero, &[0.0; 4], e);
            let from_road = accel(&zero, &zero, e, &[0.0; 4]);
            for i in 0..7 {
                b[(7 + i, j)] = from_damper[i];
                b[(7 + i, 4 + j)] = from_road[i];
            }
        }
        (a, b)
    }

    /// The exact step for step size `dt` (s) with the tyres `off` the road. `A` and `B` are read
    /// off the linear model column by column; where the vehicle and its contacts are alike left
    /// and right (the cross terms between the heave and the roll sets are exactly zero) the two
    /// sets are discretised apart.
    #[cold]
    #[inline(never)]
    fn discretise(&self, dt: f64, off: &[bool; 4]) -> ExactStep {
        // Corner inputs as per-axle means and half differences: FL = m + d, FR = m - d.
        let basis = [
            [1.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 1.0],
            [1.0, -1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, -1.0],
        ];
        let (a, b) = self.linear_model(&basis, off);
        let states = |set: &[usize]| -> Vec<usize> {
            set.iter().copied().chain(set.iter().map(|k| k + 7)).collect()
        };
        let (hx, rx) = (states(&HEAVE), states(&ROLL));
        // inputs: T mean (0, 1), T half difference (2, 3), r mean (4, 5), r half difference (6, 7)
        let (hu, ru) = ([0, 1, 4, 5], [2, 3, 6, 7]);
        let cross_zero = hx.iter().all(|&i| {
            rx.iter().all(|&k| a[(i, k)] == 0.0 && a[(k, i)] == 0.0)
                && ru.iter().all(|&u| b[(i, u)] == 0.0)
        }) && rx.iter().all(|&i| hu.iter().all(|&u| b[(i, u)] == 0.0));
        if cross_zero {
            let heave = van_loan(
                &a.select_rows(&hx).select_columns(&hx),
                &b.select_rows(&hx).select_columns(&hu),
                dt,
            );
            let roll = van_loan(
                &a.select_rows(&rx).select_columns(&rx),
                &b.select_rows(&rx).select_columns(&ru),
                dt,
            );
            ExactStep::Split { dt_s: dt, heave: columns(&heave), roll: columns(&roll) }
        } else {
            let step = self.linear_step(dt, off);
            // Rows and state columns into block order: physical state k = q[k] (k < 7) or
            // q'[k - 7] goes to x[X_OF_Q[k]] or x[X_OF_QD[k - 7]].
            let to_x = |k: usize| if k < 7 { X_OF_Q[k] } else { X_OF_QD[k - 7] };
            let mut cols = [[0.0; 16]; 26];
            for i in 0..14 {
                for k in 0..14 {
                    cols[to_x(k)][to_x(i)] = step[(i, k)];
                }
                for j in 0..12 {
                    cols[14 + j][to_x(i)] = step[(i, 14 + j)];
                }
            }
            ExactStep::Dense { dt_s: dt, cols }
        }
    }

    /// The linear model's exact step for step size `dt` (s) with the tyres `off` the road, in
    /// physical order: the 14 x 26 matrix `[Phi | G_T | G_r0 | G_r1]` with
    /// `x1 = Phi x0 + G_T T + G_r0 r0 + G_r1 r1`, `x = [q, q']`, `T` the held damper forces (N)
    /// and `r` the road's tyre forces at both ends of the step (N), as [`Integrator::Exact`]
    /// steps it. For gradients of a run (`honker bound`'s adjoint).
    pub fn linear_step(&self, dt: f64, off: &[bool; 4]) -> nalgebra::DMatrix<f64> {
        let corners = [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ];
        let (a, b) = self.linear_model(&corners, off);
        van_loan(&a, &b, dt)
    }

    /// The rows `H_i` of the springs and dampers (i = 1..4) and of the tyres (5..8) over `q`:
    /// damper velocity `v_i = H_i q'`, tyre deflection `H_j q - zeta_j`.
    pub fn corner_rows(&self) -> ([State; 4], [State; 4]) {
        let (mut springs, mut tyres) = ([[0.0; 7]; 4], [[0.0; 7]; 4]);
        for k in 0..7 {
            let mut e = [0.0; 7];
            e[k] = 1.0;
            let (s, t) = (spring_rows(&self.p, &e), tyre_rows(&self.p, &e));
            for i in 0..4 {
                springs[i][k] = s[i];
                tyres[i][k] = t[i];
            }
        }
        (springs, tyres)
    }

    /// Which tyres are off the road now.
    pub fn tyres_off(&self) -> [bool; 4] {
        self.tyres_now.1
    }

    /// Mechanical energy about static equilibrium, J: kinetic plus spring and tyre strain energy
    /// (tyres in contact). Gravity's work cancels against the static preloads while every tyre
    /// stays on the ground.
    pub fn energy_j(&self) -> f64 {
        let p = &self.p;
        let m = [
            p.body_mass_kg,
            p.body_roll_inertia_kgm2,
            p.body_pitch_inertia_kgm2,
            p.front_axle_mass_kg,
            p.front_axle_roll_inertia_kgm2,
            p.rear_axle_mass_kg,
            p.rear_axle_roll_inertia_kgm2,
        ];
        let (q, qd) = (self.q(), self.qd());
        let kin: f64 = (0..7).map(|k| 0.5 * m[k] * qd[k] * qd[k]).sum();
        let u = spring_rows(p, &q);
        let (z, _) = self.road.at(self.t_s, p);
        let ut = tyre_rows(p, &q);
        let spring: f64 = (0..4).map(|i| 0.5 * p.spring_rate_npm[i] * u[i] * u[i]).sum();
        let tyre: f64 = (0..4).map(|j| 0.5 * p.tyre_rate_npm[j] * (ut[j] - z[j]).powi(2)).sum();
        kin + spring + tyre
    }
}

/// One exact step of `x' = A x + B u` over `dt` (s), `u = [T (held), r (first-order hold)]` with
/// `T` and `r` of equal length: the matrix `[Phi | G_T | G_r0 | G_r1]` with
/// `x1 = Phi x0 + G_T T + G_r0 r0 + G_r1 r1`. From Van Loan's augmented matrix:
///
/// ```text
///       | A dt  B dt  0 |          | Phi  E12  E13 |
/// exp ( | 0     0     I | )   =    | 0    I    I   |
///       | 0     0     0 |          | 0    0    I   |
/// ```
///
/// so that `x1 = Phi x0 + E12 u0 + E13 (u1 - u0)`; `T` held means `u1 = u0` in its part.
fn van_loan(
    a: &nalgebra::DMatrix<f64>,
    b: &nalgebra::DMatrix<f64>,
    dt: f64,
) -> nalgebra::DMatrix<f64> {
    let (nx, nu) = (a.nrows(), b.ncols());
    let half = nu / 2;
    let n = nx + 2 * nu;
    let mut m = nalgebra::DMatrix::<f64>::zeros(n, n);
    m.view_mut((0, 0), (nx, nx)).copy_from(&(a * dt));
    m.view_mut((0, nx), (nx, nu)).copy_from(&(b * dt));
    for k in 0..nu {
        m[(nx + k, nx + nu + k)] = 1.0;
    }
    let e = m.exp();
    let mut out = nalgebra::DMatrix::<f64>::zeros(nx, nx + 3 * half);
    out.view_mut((0, 0), (nx, nx)).copy_from(&e.view((0, 0), (nx, nx)));
    for j in 0..half {
        for i in 0..nx {
            // held damper forces: E12 alone
            out[(i, nx + j)] = e[(i, nx + j)];
            // the road at the start of the step: E12 - E13; at its end: E13
            let (e12, e13) = (e[(i, nx + half + j)], e[(i, nx + nu + half + j)]);
            out[(i, nx + half + j)] = e12 - e13;
            out[(i, nx + 2 * half + j)] = e13;
        }
    }
    out
}

/// The columns of `m`, each padded with zeros to `R` rows.
fn columns<const R: usize, const N: usize>(m: &nalgebra::DMatrix<f64>) -> [[f64; R]; N] {
    assert_eq!((m.ncols(), m.nrows() <= R), (N, true), "column layout");
    let mut cols = [[0.0; R]; N];
    for (k, col) in cols.iter_mut().enumerate() {
        for (i, c) in col.iter_mut().take(m.nrows()).enumerate() {
            *c = m[(i, k)];
        }
    }
    cols
}

/// `sum_k cols[k] * input[k]`, four rows at a time (one 256-bit vector each), one block of
/// rows after another: each row adds its terms in column order.
#[inline(always)]
fn apply<const R: usize, const N: usize>(cols: &[[f64; R]; N], input: &[f64; N]) -> [f64; R] {
    let mut x = [0.0f64; R];
    for (xc, rows) in x.chunks_exact_mut(4).zip((0..R).step_by(4)) {
        let mut acc = [0.0f64; 4];
        for (col, &u) in cols.iter().zip(input) {
            let c: &[f64; 4] = col[rows..rows + 4].try_into().expect("four rows");
            for l in 0..4 {
                acc[l] += c[l] * u;
            }
        }
        xc.copy_from_slice(&acc);
    }
    x
}

/// [`apply`] column by column into every row's sum at once: each row still adds its terms in
/// column order (the same bits), but the row blocks' sums are independent chains the core runs
/// side by side instead of one block's chain of `N` additions after another's. Used where the
/// chains are long (the dense form's 26 columns).
#[inline(always)]
fn apply_by_columns<const R: usize, const N: usize>(
    cols: &[[f64; R]; N],
    input: &[f64; N],
) -> [f64; R] {
    let mut x = [0.0f64; R];
    for (col, &u) in cols.iter().zip(input) {
        for (xi, &c) in x.iter_mut().zip(col) {
            *xi += c * u;
        }
    }
    x
}

// The two step kernels below are compiled for AVX2 as well and picked at run time. Rust never
// fuses a multiply and an add on its own, so every version gives the same bits.

/// The exact step of a left-right alike vehicle: heave-and-pitch and roll blocks apart, on the
/// block-ordered state.
#[multiversion::multiversion(targets("x86_64+avx2", "x86_64+avx"))]
fn split_step(
    heave: &[[f64; 8]; 14],
    roll: &[[f64; 8]; 12],
    x: &[f64; 16],
    damper_n: &[f64; 4],
    r0: &[f64; 4],
    r1: &[f64; 4],
    x1: &mut [f64; 16],
) {
    let mut hin = [0.0; 14];
    hin[..8].copy_from_slice(&x[..8]);
    let mut rin = [0.0; 12];
    rin[..6].copy_from_slice(&x[8..14]);
    for (m, v) in [damper_n, r0, r1].into_iter().enumerate() {
        // per axle: mean (heave set) and half difference (roll set) of left and right
        hin[8 + 2 * m] = 0.5 * (v[0] + v[1]);
        hin[9 + 2 * m] = 0.5 * (v[2] + v[3]);
        rin[6 + 2 * m] = 0.5 * (v[0] - v[1]);
        rin[7 + 2 * m] = 0.5 * (v[2] - v[3]);
    }
    let h = apply(heave, &hin);
    let r = apply(roll, &rin);
    x1[..8].copy_from_slice(&h);
    x1[8..].copy_from_slice(&r);
}

/// The exact step of any vehicle: all fourteen states together, on the block-ordered state.
#[multiversion::multiversion(targets("x86_64+avx2", "x86_64+avx"))]
fn dense_step(
    cols: &[[f64; 16]; 26],
    x: &[f64; 16],
    damper_n: &[f64; 4],
    r0: &[f64; 4],
    r1: &[f64; 4],
    x1: &mut [f64; 16],
) {
    // (The state's two padding entries, always zero, have no column: a sum that starts at +0
    // and adds the exact zero of their product is the sum without it, bit for bit.)
    let mut input = [0.0; 26];
    input[..14].copy_from_slice(&x[..14]);
    input[14..18].copy_from_slice(damper_n);
    input[18..22].copy_from_slice(r0);
    input[22..26].copy_from_slice(r1);
    *x1 = apply_by_columns(cols, &input);
}

/// The road's tyre forces `k_t zeta + c_t zeta'` (N) for road heights (m) and rates (m/s).
#[inline]
fn road_force(p: &VehicleParams, road: &([f64; 4], [f64; 4])) -> [f64; 4] {
    let (z, zd) = road;
    let mut r = [0.0; 4];
    for j in 0..4 {
        r[j] = p.tyre_rate_npm[j] * z[j] + p.tyre_damping_nspm[j] * zd[j];
    }
    r
}

impl Plant for ReferenceModel {
    fn time_s(&self) -> f64 {
        self.t_s
    }

    /// The exact step of the contact configuration the model is in (all four tyres on the road,
    /// at rest), built before the run as its first step would build it.
    fn prepare(&mut self, dt: f64) {
        if self.integrator == Integrator::Exact {
            let off = self.tyres_now.1;
            self.ensure_exact(contact_index(&off), &off, dt);
        }
    }

    fn truth(&self) -> PlantTruth {
        let p = &self.p;
        let (q, qd) = (self.q(), self.qd());
        let u = spring_rows(p, &q);
        let v = spring_rows(p, &qd);
        let (w, air) = self.tyre_forces_now();
        let (b, a1, a2) = (p.seat_half_spacing_m, p.front_axle_offset_m, p.rear_axle_offset_m);
        let body_v = [
            qd[0] + b * qd[1] - a1 * qd[2],
            qd[0] - b * qd[1] - a1 * qd[2],
            qd[0] + b * qd[1] + a2 * qd[2],
            qd[0] - b * qd[1] + a2 * qd[2],
        ];
        let axle_v = [qd[3] + b * qd[4], qd[3] - b * qd[4], qd[5] + b * qd[6], qd[5] - b * qd[6]];
        let ba = &self.body_accel;
        let (sx, sy) = (self.seat_point[0], self.seat_point[1]);
        // (A loop, not `array::map`: on this hot path `map` compiled to an out-of-line call.)
        let mut corners = [mrd::control::CornerSensors::default(); 4];
        for (i, c) in corners.iter_mut().enumerate() {
            *c = mrd::control::CornerSensors {
                damper_velocity_mps: v[i],
                spring_deflection_m: u[i],
                spring_force_n: p.spring_rate_npm[i] * u[i],
                seat_accel_mps2: self.seat_accel[i],
                body_velocity_mps: body_v[i],
                axle_velocity_mps: axle_v[i],
            };
        }
        PlantTruth::new(corners, [-w[0], -w[1], -w[2], -w[3]], air, ba[0] + sy * ba[1] - sx * ba[2])
    }

    fn step(&mut self, damper_n: &[f64; 4], dt: f64) {
        let t = self.t_s;
        let per_dt = 1.0 / dt;
        let road1 = self.road.at_next(&mut self.road_clock, t + dt, &self.p);
        let r1 = road_force(&self.p, &road1);
        let exact_done = self.integrator == Integrator::Exact
            && self.exact_step(damper_n, &road1.0, &r1, dt, per_dt);
        if !exact_done {
            self.rk4_step(damper_n, &r1, dt);
        }
        self.t_s = t + dt;
        self.road_now = r1;
        self.road_z_now = road1.0;
        if !exact_done {
            // (exact_step sets tyres_now at the new state itself.)
            self.tyres_now = self.tyre_forces_x::<true>(self.x(), &self.road_now);
        }
        // Measured accelerations: the mean over the step just taken (what a sampled accelerometer
        // gives the controller at the next step: one step old).
        let p = &self.p;
        let b = p.seat_half_spacing_m;
        let mut acc = [0.0; 7];
        // (Both steps leave the state they started from in the other buffer: read there, its
        // velocities need not be held across the step.)
        let v0 = gather(&self.xs[(self.now + 1) & 1], &X_OF_QD);
        let v1 = self.qd();
        for i in 0..7 {
            acc[i] = (v1[i] - v0[i]) * per_dt;
        }
        self.seat_accel =
            [acc[3] + b * acc[4], acc[3] - b * acc[4], acc[5] + b * acc[6], acc[5] - b * acc[6]];
        self.body_accel = acc;
    }
}

#[cfg(test)]
mod tests {
    use super::{van_loan, ExactStep, ExactSteps, ReferenceModel};
    use crate::model::params::VehicleParams;
    use crate::model::plant::{Plant, Road};
    use nalgebra::DMatrix;

    /// Every number of an exact step, as bits.
    fn bits(e: &ExactStep) -> Vec<u64> {
        match e {
            ExactStep::Split { dt_s, heave, roll } => std::iter::once(dt_s)
                .chain(heave.iter().flatten())
                .chain(roll.iter().flatten())
                .map(|x| x.to_bits())
                .collect(),
            ExactStep::Dense { dt_s, cols } => {
                std::iter::once(dt_s).chain(cols.iter().flatten()).map(|x| x.to_bits()).collect()
            }
        }
    }

    /// Two models holding one table share its steps: the second builds none and steps with the
    /// same bits as a model of its own (a lift-off road meets a dense step too); another vehicle
    /// or step size builds its own.
    #[test]
    fn models_holding_one_table_share_their_exact_steps() {
        let p = VehicleParams::default();
        let dt = 0.0005;
        let road = Road::sine(0.05, 2.0 * std::f64::consts::PI * 8.0, [0.0, 3.1, -1.6, 1.6], 0.0);
        let table = ExactSteps::shared();
        let run = |m: ReferenceModel| {
            let mut m = m;
            m.prepare(dt);
            for _ in 0..4000 {
                m.step(&[300.0, -200.0, 150.0, -50.0], dt);
            }
            m.x().to_vec()
        };
        let model = || ReferenceModel::new(p, road.clone(), [0.3, 0.35]);
        let alone = run(model());
        let first = run(model().with_exact_steps(table.clone()));
        let kept = table.len();
        assert!(kept >= 2, "{kept} steps kept: no lift-off met");
        let second = run(model().with_exact_steps(table.clone()));
        assert_eq!(table.len(), kept, "the second model built steps of its own");
        assert!(alone == first && first == second, "the shared steps step other bits");
        let own = model().discretise(dt, &[true, false, false, false]);
        let shared = table.get_or_build(&p, dt, 1, || unreachable!("kept"));
        assert!(bits(&own) == bits(&shared), "the shared dense step differs");
        let heavier = VehicleParams { body_mass_kg: p.body_mass_kg + 1.0, ..p };
        let mut built = 0;
        table.get_or_build(&heavier, dt, 0, || {
            built += 1;
            model().discretise(dt, &[false; 4])
        });
        table.get_or_build(&p, 0.001, 0, || {
            built += 1;
            model().discretise(0.001, &[false; 4])
        });
        assert_eq!(built, 2, "another vehicle or step size took a kept step");
    }

    /// The seat accelerations a step hands on are the mean over that step, `(v1 - v0) / dt` of
    /// the axles' heave and roll rates at the seats, whichever integrator took it: by the exact
    /// step, by RK4 throughout, and by the RK4 steps the exact model takes where a wheel leaves
    /// the road (a 6 Hz rig of 0.05 m lifts them).
    #[test]
    fn the_seat_accelerations_are_the_steps_mean() {
        use super::Integrator;
        let p = VehicleParams::default();
        let dt = 0.0005;
        let road = Road::sine(0.05, 2.0 * std::f64::consts::PI * 6.0, [0.0, 3.1, -1.6, 1.6], 0.0);
        for integrator in [Integrator::Exact, Integrator::Rk4] {
            let mut m =
                ReferenceModel::new(p, road.clone(), [0.3, 0.35]).with_integrator(integrator);
            m.prepare(dt);
            let b = p.seat_half_spacing_m;
            let seat_rates = |m: &ReferenceModel| {
                let v = m.qd();
                [v[3] + b * v[4], v[3] - b * v[4], v[5] + b * v[6], v[5] - b * v[6]]
            };
            for k in 0..4000 {
                let before = seat_rates(&m);
                m.step(&[300.0, -200.0, 150.0, -50.0], dt);
                let after = seat_rates(&m);
                let read = m.truth().sensors.corners.map(|c| c.seat_accel_mps2);
                for i in 0..4 {
                    let mean = (after[i] - before[i]) / dt;
                    // the same differences formed in another order: rounding of a few ulps
                    // of the rates, amplified by 1 / dt
                    let tol = 1e-9 * (1.0 + mean.abs());
                    assert!(
                        (read[i] - mean).abs() <= tol,
                        "{integrator:?}, step {k}, corner {i}: {} m/s² read, {mean} m/s² the step's mean",
                        read[i]
                    );
                }
            }
            if integrator == Integrator::Exact {
                assert!(m.rk4_steps() > 0, "no wheel left the road: no RK4 step checked");
            }
        }
    }

    /// A first-order lag `x' = a x + b T + b r`, `T` held and `r` a ramp from `r0` to `r1` over
    /// the step: the step's matrices against their closed forms,
    /// `Phi = e^(a dt)`, `G_T = b (e^(a dt) - 1) / a`, `G_r1 = b (e^(a dt) - 1 - a dt) / (a^2 dt)`,
    /// `G_r0 = G_T - G_r1`.
    #[test]
    fn a_scalar_lag_matches_its_closed_form() {
        let (a, b, dt) = (-3.0, 2.0, 0.1);
        let m =
            van_loan(&DMatrix::from_element(1, 1, a), &DMatrix::from_row_slice(1, 2, &[b, b]), dt);
        let e = f64::exp(a * dt);
        let g_t = b * (e - 1.0) / a;
        let g_r1 = b * (e - 1.0 - a * dt) / (a * a * dt);
        let want = [e, g_t, g_t - g_r1, g_r1];
        for (k, w) in want.iter().enumerate() {
            // The matrix exponential's Pade approximation is good to a few ulps here.
            assert!(
                (m[(0, k)] - w).abs() < 1e-13,
                "column {k}: {} against the closed form {w}",
                m[(0, k)]
            );
        }
    }

    /// An undamped oscillator `x'' = -w^2 x`: `Phi` is the rotation
    /// `[[cos w dt, sin w dt / w], [-w sin w dt, cos w dt]]`.
    #[test]
    fn an_oscillator_turns_by_its_frequency_times_the_step() {
        let (w, dt) = (2.0 * std::f64::consts::PI * 1.5, 0.01);
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -w * w, 0.0]);
        let b = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 1.0, 1.0]);
        let m = van_loan(&a, &b, dt);
        let (c, s) = ((w * dt).cos(), (w * dt).sin());
        let want = [[c, s / w], [-w * s, c]];
        for i in 0..2 {
            for j in 0..2 {
                assert!(
                    (m[(i, j)] - want[i][j]).abs() < 1e-12,
                    "Phi[{i}][{j}] = {} against {}",
                    m[(i, j)],
                    want[i][j]
                );
            }
        }
        // A force held over the step moves the mass by (1 - cos w dt) / w^2.
        assert!((m[(0, 2)] - (1.0 - c) / (w * w)).abs() < 1e-15, "{}", m[(0, 2)]);
    }
}
