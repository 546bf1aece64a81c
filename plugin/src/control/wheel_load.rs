use super::{Controller, Dampers, Demand, Demands, Sensors, CORNERS};

/// The lumped axle mass at the spring seats, `M_s`, in the wheel-load estimate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SeatMass {
    /// `M_s = diag(m01/2, m01/2, m02/2, m02/2)`: half the axle at each seat (docs/MODEL.md §3,
    /// reconstructed; the default).
    Diagonal,
    /// The axle's heave mass and roll inertia mapped exactly onto its two seats at `y = ±b`:
    /// `M = [[m/4 + J/4b², m/4 - J/4b²], [m/4 - J/4b², m/4 + J/4b²]]` per axle.
    Exact,
}

/// Options of the paper's wheel-load controller. Units in each field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelLoadConfig {
    /// How the axle mass is lumped at the spring seats.
    pub seat_mass: SeatMass,
    /// Front axle mass with its wheels, kg.
    pub front_axle_mass_kg: f64,
    /// Rear axle mass with its wheels, kg.
    pub rear_axle_mass_kg: f64,
    /// Front axle roll inertia, kg m².
    pub front_axle_roll_inertia_kgm2: f64,
    /// Rear axle roll inertia, kg m².
    pub rear_axle_roll_inertia_kgm2: f64,
    /// Half the lateral spacing of the spring seats, m.
    pub seat_half_spacing_m: f64,
    /// Cut-off of a first-order low-pass on the seat accelerations, Hz; 0 switches it off.
    pub accel_filter_hz: f64,
}

impl Default for WheelLoadConfig {
    fn default() -> Self {
        Self {
            seat_mass: SeatMass::Diagonal,
            front_axle_mass_kg: 100.0,
            rear_axle_mass_kg: 100.0,
            front_axle_roll_inertia_kgm2: 64.0,
            rear_axle_roll_inertia_kgm2: 64.0,
            seat_half_spacing_m: 0.515,
            accel_filter_hz: 0.0,
        }
    }
}

/// The paper's controller (Makowski & Knap 2018; docs/MODEL.md §3): at every step, choose each damper's
/// force inside what it can give so that the estimated variation of the vertical wheel loads,
/// `W_hat = sqrt(sum dN_i²) / Q_st`, is smallest.
///
/// The wheel-load change is estimated at the spring seats: `dN_i ≈ -(S_i + T_i) + F_s,i` with
/// `F_s = M_s a_s` the inertial force of the axle lumped at the seats. The damper forces that
/// would zero every estimate are `T_w = -S + F_s`; since the criterion is a sum of squares and the
/// allowed set is a box, the optimum is the projection `T*_i = clamp(T_w,i, Omega_i(V_i))`.
#[derive(Clone, Debug)]
pub struct WheelLoad {
    cfg: WheelLoadConfig,
    filtered: [f64; CORNERS],
    primed: bool,
}

impl WheelLoad {
    /// A wheel-load controller with these options.
    pub fn new(cfg: WheelLoadConfig) -> Self {
        Self { cfg, filtered: [0.0; CORNERS], primed: false }
    }

    /// Its options.
    pub fn config(&self) -> &WheelLoadConfig {
        &self.cfg
    }

    /// `F_s = M_s a_s` for the four seats, N (up positive), from seat accelerations (m/s²).
    /// A seat whose partner's acceleration is unusable uses its own diagonal term only.
    pub fn seat_inertial_forces(&self, a: &[f64; CORNERS], ok: &[bool; CORNERS]) -> [f64; CORNERS] {
        let c = &self.cfg;
        let mut f = [0.0; CORNERS];
        for axle in 0..2 {
            let (m, j) = if axle == 0 {
                (c.front_axle_mass_kg, c.front_axle_roll_inertia_kgm2)
            } else {
                (c.rear_axle_mass_kg, c.rear_axle_roll_inertia_kgm2)
            };
            let (l, r) = (2 * axle, 2 * axle + 1);
            match c.seat_mass {
                SeatMass::Diagonal => {
                    f[l] = 0.5 * m * a[l];
                    f[r] = 0.5 * m * a[r];
                }
                SeatMass::Exact => {
                    let b = c.seat_half_spacing_m;
                    let d = 0.25 * m + j / (4.0 * b * b);
                    let o = 0.25 * m - j / (4.0 * b * b);
                    let al = if ok[l] { a[l] } else { 0.0 };
                    let ar = if ok[r] { a[r] } else { 0.0 };
                    f[l] = d * al + o * ar;
                    f[r] = o * al + d * ar;
                }
            }
        }
        f
    }
}

impl Controller for WheelLoad {
    fn name(&self) -> &str {
        "wheel-load"
    }

    #[inline(always)]
    fn demand(&mut self, s: &Sensors, _d: &Dampers, healthy: &[bool; CORNERS], out: &mut Demands) {
        let alpha = (self.cfg.accel_filter_hz > 0.0 && s.dt_s > 0.0 && self.primed)
            .then(|| 1.0 - (-2.0 * std::f64::consts::PI * self.cfg.accel_filter_hz * s.dt_s).exp());
        // Filtered in a local copy, stored once: read back from `self` right after four stores
        // one by one, the copy waited for the stores to complete.
        let mut a = self.filtered;
        for i in 0..CORNERS {
            if healthy[i] {
                let raw = s.corners[i].seat_accel_mps2;
                a[i] = match alpha {
                    Some(alpha) => a[i] + alpha * (raw - a[i]),
                    // No filter (or its first sample): the measured acceleration itself.
                    None => raw,
                };
            }
        }
        self.filtered = a;
        self.primed = true;
        let fs = self.seat_inertial_forces(&a, healthy);
        for i in 0..CORNERS {
            out[i] = Demand::Force(-s.corners[i].spring_force_n + fs[i]);
        }
    }

    fn reset(&mut self) {
        self.filtered = [0.0; CORNERS];
        self.primed = false;
    }
}
