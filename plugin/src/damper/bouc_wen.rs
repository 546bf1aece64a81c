use super::DamperLaw;

/// Parameters of the modified Bouc-Wen model (Spencer, Dyke, Sain & Carlson 1997), in SI units.
///
/// ```text
/// F  = c1 y' + k1 (x - x0)
/// y' = (alpha z + c0 x' + k0 (x - y)) / (c0 + c1)
/// z' = -gamma |x' - y'| z |z|^(n-1) - beta (x' - y') |z|^n + A (x' - y')
/// alpha = alpha_a + alpha_b u,  c1 = c1a + c1b u,  c0 = c0a + c0b u
/// ```
///
/// `u` is the command voltage of the original paper; here `u = volts_per_amp * I` maps the coil
/// current onto it (a reconstruction: 2 A -> 2.25 V, the original damper's range). Spencer's own
/// first-order filter on `u` (eta = 190 1/s) is kept as `eta_per_s` for reference; this project
/// models the field build-up with [`FieldLag`](super::FieldLag) instead.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoucWenParams {
    /// Viscous coefficient at large velocity, 0 V, N s/m.
    pub c0a_nspm: f64,
    /// Its gain with voltage, N s/m/V.
    pub c0b_nspm_per_v: f64,
    /// Stiffness at large velocity, N/m.
    pub k0_npm: f64,
    /// Viscous coefficient for the roll-off at low velocity, 0 V, N s/m.
    pub c1a_nspm: f64,
    /// Its gain with voltage, N s/m/V.
    pub c1b_nspm_per_v: f64,
    /// Accumulator stiffness, N/m.
    pub k1_npm: f64,
    /// Accumulator initial displacement, m.
    pub x0_m: f64,
    /// Evolutionary coefficient at 0 V, N/m.
    pub alpha_a_npm: f64,
    /// Its gain with voltage, N/m/V.
    pub alpha_b_npm_per_v: f64,
    /// Hysteresis shape gamma, 1/m^2.
    pub gamma_per_m2: f64,
    /// Hysteresis shape beta, 1/m^2.
    pub beta_per_m2: f64,
    /// Hysteresis scale A, dimensionless.
    pub a: f64,
    /// Hysteresis exponent n (dimensionless).
    pub n: f64,
    /// Spencer's voltage filter rate, 1/s (informative; see [`FieldLag`](super::FieldLag)).
    pub eta_per_s: f64,
    /// Command voltage per ampere of coil current, V/A.
    pub volts_per_amp: f64,
    /// Largest coil current, A.
    pub max_current_a: f64,
    /// Largest internal step of the implicit integration, s.
    pub max_substep_s: f64,
}

impl Default for BoucWenParams {
    /// Spencer et al. (1997) identified parameters, converted from N, cm, V to SI.
    fn default() -> Self {
        Self {
            c0a_nspm: 2100.0,
            c0b_nspm_per_v: 350.0,
            k0_npm: 4690.0,
            c1a_nspm: 28_300.0,
            c1b_nspm_per_v: 295.0,
            k1_npm: 500.0,
            x0_m: 0.143,
            alpha_a_npm: 14_000.0,
            alpha_b_npm_per_v: 69_500.0,
            gamma_per_m2: 3.63e6,
            beta_per_m2: 3.63e6,
            a: 301.0,
            n: 2.0,
            eta_per_s: 190.0,
            volts_per_amp: 1.125,
            max_current_a: 2.0,
            max_substep_s: 1e-4,
        }
    }
}

/// The modified Bouc-Wen damper with its internal state (stroke `x`, internal displacement `y`,
/// evolutionary variable `z`).
///
/// The `z` equation is stiff (its rate reaches `gamma |x'| |z|` ~ 1e4 1/s at 0.5 m/s), so
/// [`advance`](DamperLaw::advance) integrates it with backward Euler (Newton on the scalar
/// implicit equation) over substeps no longer than `max_substep_s`. Backward Euler is L-stable:
/// no step size makes it blow up, and the substep bounds the error; a test shows the energy per
/// cycle converging as the step halves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoucWen {
    /// Parameters.
    pub params: BoucWenParams,
    /// Damper stroke from its reference, m (extension positive).
    pub x_m: f64,
    /// Internal displacement, m.
    pub y_m: f64,
    /// Evolutionary (hysteretic) variable, m.
    pub z_m: f64,
}

impl BoucWen {
    /// A damper at rest at its reference stroke.
    pub fn new(params: BoucWenParams) -> Self {
        Self { params, x_m: 0.0, y_m: 0.0, z_m: 0.0 }
    }

    #[inline]
    fn coeffs(&self, current_a: f64) -> (f64, f64, f64) {
        let p = &self.params;
        let u = p.volts_per_amp * current_a.clamp(0.0, p.max_current_a);
        (
            p.alpha_a_npm + p.alpha_b_npm_per_v * u,
            p.c0a_nspm + p.c0b_nspm_per_v * u,
            p.c1a_nspm + p.c1b_nspm_per_v * u,
        )
    }

    /// z' for relative velocity `w` (m/s) at `z` (m), and its derivative with respect to z given
    /// `dw_dz`.
    #[inline]
    fn z_rate(&self, z: f64, w: f64, dw_dz: f64) -> (f64, f64) {
        let p = &self.params;
        let az = z.abs();
        // (n = 2, Spencer's and the fit's: a power of 1 is the value itself, and `powf` is most
        // of a step's time)
        let zn1 = if p.n == 2.0 { az } else { az.powf(p.n - 1.0) };
        let zn = zn1 * az;
        let f = -p.gamma_per_m2 * w.abs() * z * zn1 - p.beta_per_m2 * w * zn + p.a * w;
        let sw = w.signum();
        let df = p.a * dw_dz
            - p.gamma_per_m2 * (sw * dw_dz * z * zn1 + w.abs() * p.n * zn1)
            - p.beta_per_m2 * (dw_dz * zn + w * p.n * zn1 * z.signum());
        (f, df)
    }
}

impl DamperLaw for BoucWen {
    #[inline]
    fn force(&self, v_mps: f64, current_a: f64) -> f64 {
        let p = &self.params;
        let (alpha, c0, c1) = self.coeffs(current_a);
        let yd = (alpha * self.z_m + c0 * v_mps + p.k0_npm * (self.x_m - self.y_m)) / (c0 + c1);
        c1 * yd + p.k1_npm * (self.x_m - p.x0_m)
    }

    fn current_range(&self) -> [f64; 2] {
        [0.0, self.params.max_current_a]
    }

    fn advance(&mut self, dt_s: f64, v_mps: f64, current_a: f64) {
        if dt_s.is_nan() || dt_s <= 0.0 || !v_mps.is_finite() {
            return;
        }
        let p = self.params;
        let (alpha, c0, c1) = self.coeffs(current_a);
        let subs = (dt_s / p.max_substep_s).ceil().max(1.0) as usize;
        let h = dt_s / subs as f64;
        let denom = c0 + c1;
        let dw_dz = -alpha / denom;
        for _ in 0..subs {
            let x1 = self.x_m + h * v_mps;
            let spring = p.k0_npm * (x1 - self.y_m);
            let w_of = |z: f64| (c1 * v_mps - alpha * z - spring) / denom;
            let mut z = self.z_m;
            for _ in 0..8 {
                let (f, df) = self.z_rate(z, w_of(z), dw_dz);
                let g = z - self.z_m - h * f;
                let dg = 1.0 - h * df;
                let step = g / dg;
                z -= step;
                if step.abs() < 1e-14 {
                    break;
                }
            }
            let yd = (alpha * z + c0 * v_mps + spring) / denom;
            self.y_m += h * yd;
            self.z_m = z;
            self.x_m = x1;
        }
    }
}
