//! Damper-failure detection from the body's momentum balance, and the failures a test injects.
//!
//! The body meets the rest of the vehicle only through the four springs and dampers, so over any
//! window of time its change of generalized momentum (heave, roll, pitch) equals the impulse of
//! their forces:
//!
//! ```text
//! M (q'(t) - q'(t - T)) = sum_steps sum_i J_i^T (-(S_i + F_i)) dt,   J_i = [1, y_i, -x_i]
//! ```
//!
//! with `M = diag(m_b, J_x, J_y)`, `S_i` the measured spring forces, `F_i` the damper forces and
//! `(x_i, y_i)` the spring seats about the centre of mass; `q'` comes from the four body corner
//! velocities by least squares. With the damper forces the suspension *expects* (the law at the
//! effective current), the balance leaves a residual `R`; mapped to the corners, `c = J M^-1 R`
//! (m/s). A healthy vehicle leaves `c` at the level of the sensors' noise. A damper whose coil has
//! failed gives its zero-current force instead, one that has lost its oil about none: each such
//! hypothesis predicts its own residual, `c_h = J M^-1 J_i^T (-integral(F_h - F_i) dt)`. When one
//! hypothesis explains the residual (`|c - c_h|^2 < EXPLAINED |c|^2`), both stand out of the noise
//! (`|c|` above [`MIN_RESIDUAL_MPS`] and [`NOISE_SIGMAS`] times the sensors' noise) and it does so for [`PERSISTENT_WINDOWS`] windows of [`WINDOW_S`]
//! running, that corner's damper is declared failed: reported, and sent to its fail-safe current
//! while the other corners keep control.
//!
//! This is a generalized-momentum observer (as robot arms detect collisions), here on the 7-DOF
//! model's body; it needs no model of the tyres or the road.

use serde::Serialize;

use crate::control::{Sensors, CORNERS};
use crate::damper::{AnyDamper, DamperLaw};
use crate::vehicle::VehicleParams;

/// How a damper failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum DamperFailure {
    /// The coil gives no field: the damper stays at its zero-current force.
    Coil,
    /// The oil is gone: the damper gives (nearly) no force.
    Oil,
}

impl DamperFailure {
    /// The names a scenario uses.
    pub const NAMES: [&'static str; 2] = ["coil", "oil"];

    /// The force (N) a damper failed this way gives at `v_mps` (m/s).
    #[inline]
    pub fn force<L: DamperLaw + ?Sized>(self, law: &L, v_mps: f64) -> f64 {
        match self {
            DamperFailure::Coil => law.force(v_mps, law.current_range()[0]),
            DamperFailure::Oil => 0.0,
        }
    }
}

/// A failure injected into one corner's damper from a time on (the test of the monitor).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InjectedFailure {
    /// The corner, 0..4 (FL FR RL RR).
    pub corner: usize,
    /// How it fails.
    pub kind: DamperFailure,
    /// From when, s.
    pub from_s: f64,
}

/// Length of one residual window, s.
pub const WINDOW_S: f64 = 0.2;
/// Windows in a row one hypothesis must explain before a failure is declared.
pub const PERSISTENT_WINDOWS: u32 = 2;
/// The share of the residual's square a hypothesis may leave unexplained.
pub const EXPLAINED: f64 = 0.25;
/// The corner velocity residual (m/s) below which nothing is concluded with exact sensors: above
/// the models' own mismatch of the body's momentum over a window.
pub const MIN_RESIDUAL_MPS: f64 = 0.02;
/// With noisy body velocity sensors (standard deviation sigma, m/s), the floor is at least this
/// many sigmas: the window's two momentum readings leave a corner residual of about
/// `sqrt(6) sigma` in norm from noise alone.
pub const NOISE_SIGMAS: f64 = 10.0;

/// The damper-failure monitor of one vehicle.
#[derive(Clone, Debug)]
pub struct DamperMonitor {
    /// Corner rows `[1, y_i, -x_i]`.
    rows: [[f64; 3]; CORNERS],
    /// `M^-1` diagonal: 1/kg, 1/(kg m²), 1/(kg m²).
    inv_mass: [f64; 3],
    /// Least-squares map from corner velocities to `q'`: `(J^T J)^-1 J^T`, 3 x 4.
    pinv: [[f64; CORNERS]; 3],
    window_steps: u64,
    steps: u64,
    /// Generalized momentum at the window's start, and the impulse since.
    p0: Option<[f64; 3]>,
    impulse: [f64; 3],
    /// Per corner and hypothesis (coil, oil): integral of (F_h - F_expected) dt, N s.
    deviation: [[f64; 2]; CORNERS],
    /// The hypothesis the last window chose, and for how many windows running.
    streak: Option<(usize, usize, u32)>,
    failed: [Option<(DamperFailure, f64)>; CORNERS],
    /// The residual floor, m/s.
    floor_mps: f64,
}

impl DamperMonitor {
    /// A monitor of the vehicle `p` sampled every `dt_s` (s), its body velocity sensors with a
    /// noise of `velocity_noise_mps` (m/s, standard deviation).
    pub fn new(p: &VehicleParams, dt_s: f64, velocity_noise_mps: f64) -> Self {
        let b = p.seat_half_spacing_m;
        let (xf, xr) = (p.front_axle_offset_m, -p.rear_axle_offset_m);
        let rows = [[1.0, b, -xf], [1.0, -b, -xf], [1.0, b, -xr], [1.0, -b, -xr]];
        // (J^T J)^-1 J^T for J = rows (4 x 3): J^T J is diagonal when the seats are symmetric
        // left-right; solved in general by Cramer's rule.
        let mut jtj = [[0.0; 3]; 3];
        for r in &rows {
            for a in 0..3 {
                for c in 0..3 {
                    jtj[a][c] += r[a] * r[c];
                }
            }
        }
        let inv = invert3(jtj);
        let mut pinv = [[0.0; CORNERS]; 3];
        for a in 0..3 {
            for (i, r) in rows.iter().enumerate() {
                pinv[a][i] = (0..3).map(|c| inv[a][c] * r[c]).sum();
            }
        }
        Self {
            rows,
            inv_mass: [
                1.0 / p.body_mass_kg,
                1.0 / p.body_roll_inertia_kgm2,
                1.0 / p.body_pitch_inertia_kgm2,
            ],
            pinv,
            window_steps: ((WINDOW_S / dt_s).round() as u64).max(1),
            steps: 0,
            p0: None,
            impulse: [0.0; 3],
            deviation: [[0.0; 2]; CORNERS],
            streak: None,
            failed: [None; CORNERS],
            floor_mps: MIN_RESIDUAL_MPS.max(NOISE_SIGMAS * velocity_noise_mps),
        }
    }

    /// The failures declared so far: kind and time (s) per corner.
    pub fn failed(&self) -> [Option<(DamperFailure, f64)>; CORNERS] {
        self.failed
    }

    fn momentum(&self, s: &Sensors) -> Option<[f64; 3]> {
        let v: [f64; CORNERS] = [0, 1, 2, 3].map(|i| s.corners[i].body_velocity_mps);
        if v.iter().any(|x| !x.is_finite()) {
            return None;
        }
        Some([0, 1, 2].map(|a| {
            let qd: f64 = (0..CORNERS).map(|i| self.pinv[a][i] * v[i]).sum();
            qd / self.inv_mass[a]
        }))
    }

    /// Take one step: the sensors read at its start, the damper forces expected over it (N) and
    /// the laws with the damper velocities (m/s) they were evaluated at. Returns a failure newly
    /// declared at `t_s` (s).
    pub fn step(
        &mut self,
        t_s: f64,
        s: &Sensors,
        expected_n: &[f64; CORNERS],
        laws: &[AnyDamper; CORNERS],
        v_mps: &[f64; CORNERS],
    ) -> Option<(usize, DamperFailure)> {
        let Some(p) = self.momentum(s) else {
            self.restart();
            return None;
        };
        let mut declared = None;
        match self.p0 {
            None => self.p0 = Some(p),
            Some(p0) if self.steps >= self.window_steps => {
                declared = self.judge(t_s, p0, p);
                self.restart();
                self.p0 = Some(p);
            }
            Some(_) => {}
        }
        let dt = s.dt_s;
        for i in 0..CORNERS {
            let spring = s.corners[i].spring_force_n;
            if !(spring.is_finite() && expected_n[i].is_finite()) {
                self.restart();
                return declared;
            }
            let f = -(spring + expected_n[i]);
            for a in 0..3 {
                self.impulse[a] += self.rows[i][a] * f * dt;
            }
            for (h, kind) in [DamperFailure::Coil, DamperFailure::Oil].iter().enumerate() {
                self.deviation[i][h] += (kind.force(&laws[i], v_mps[i]) - expected_n[i]) * dt;
            }
        }
        self.steps += 1;
        declared
    }

    fn restart(&mut self) {
        self.steps = 0;
        self.p0 = None;
        self.impulse = [0.0; 3];
        self.deviation = [[0.0; 2]; CORNERS];
    }

    /// Corner velocity residuals of a generalized impulse residual `r`: `J M^-1 r`, m/s.
    fn corners_of(&self, r: [f64; 3]) -> [f64; CORNERS] {
        [0, 1, 2, 3].map(|i| (0..3).map(|a| self.rows[i][a] * self.inv_mass[a] * r[a]).sum())
    }

    fn judge(&mut self, t_s: f64, p0: [f64; 3], p: [f64; 3]) -> Option<(usize, DamperFailure)> {
        let r = [0, 1, 2].map(|a| p[a] - p0[a] - self.impulse[a]);
        let c = self.corners_of(r);
        let norm2 = |x: &[f64; CORNERS]| x.iter().map(|v| v * v).sum::<f64>();
        let c2 = norm2(&c);
        let mut best: Option<(usize, usize, f64)> = None;
        if c2.sqrt() > self.floor_mps {
            for i in (0..CORNERS).filter(|&i| self.failed[i].is_none()) {
                for h in 0..2 {
                    // the failed damper's missing force acts on the body as -(F_h - F_expected)
                    let d = -self.deviation[i][h];
                    let ch = self.corners_of([0, 1, 2].map(|a| self.rows[i][a] * d));
                    let left = norm2(&[0, 1, 2, 3].map(|k| c[k] - ch[k]));
                    if norm2(&ch).sqrt() > self.floor_mps
                        && left < EXPLAINED * c2
                        && best.is_none_or(|b| left < b.2)
                    {
                        best = Some((i, h, left));
                    }
                }
            }
        }
        let Some((i, h, _)) = best else {
            self.streak = None;
            return None;
        };
        let n = match self.streak {
            Some((si, sh, n)) if si == i && sh == h => n + 1,
            _ => 1,
        };
        self.streak = Some((i, h, n));
        if n < PERSISTENT_WINDOWS {
            return None;
        }
        let kind = [DamperFailure::Coil, DamperFailure::Oil][h];
        self.failed[i] = Some((kind, t_s));
        self.streak = None;
        Some((i, kind))
    }
}

fn invert3(m: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    let mut inv = [[0.0; 3]; 3];
    for r in 0..3 {
        for c in 0..3 {
            // cofactor of (c, r), over the determinant
            let (r1, r2) = ((c + 1) % 3, (c + 2) % 3);
            let (c1, c2) = ((r + 1) % 3, (r + 2) % 3);
            inv[r][c] = (m[r1][c1] * m[r2][c2] - m[r1][c2] * m[r2][c1]) / det;
        }
    }
    inv
}

#[cfg(test)]
mod tests {
    use super::invert3;

    #[test]
    fn the_three_by_three_inverse_gives_the_identity() {
        let m = [[4.0, 1.0, 0.5], [1.0, 3.0, -0.2], [0.5, -0.2, 2.0]];
        let inv = invert3(m);
        for r in 0..3 {
            for c in 0..3 {
                let x: f64 = (0..3).map(|k| m[r][k] * inv[k][c]).sum();
                let want = if r == c { 1.0 } else { 0.0 };
                assert!((x - want).abs() < 1e-12, "(M M^-1)[{r}][{c}] = {x}");
            }
        }
    }
}
