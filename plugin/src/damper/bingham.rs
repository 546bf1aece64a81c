use super::DamperLaw;

/// Bingham plastic damper: `F = (fc_a + fc_b u) sgn(v) + (c_a + c_b u) v`, with `u` the coil
/// current (A). Coulomb friction makes the force jump at `v = 0`; the inverse holds the current
/// there (see [`DamperLaw::current_for`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bingham {
    /// Yield (friction) force at 0 A, N.
    pub fc_a_n: f64,
    /// Yield force gain with current, N/A.
    pub fc_b_n_per_a: f64,
    /// Post-yield viscous coefficient at 0 A, N s/m.
    pub c_a_nspm: f64,
    /// Viscous gain with current, N s/m/A.
    pub c_b_nspm_per_a: f64,
    /// Largest current, A.
    pub max_current_a: f64,
}

impl DamperLaw for Bingham {
    #[inline]
    fn force(&self, v_mps: f64, current_a: f64) -> f64 {
        let u = current_a.clamp(0.0, self.max_current_a);
        let fc = self.fc_a_n + self.fc_b_n_per_a * u;
        let c = self.c_a_nspm + self.c_b_nspm_per_a * u;
        let sgn = if v_mps > 0.0 {
            1.0
        } else if v_mps < 0.0 {
            -1.0
        } else {
            0.0
        };
        fc * sgn + c * v_mps
    }

    fn current_range(&self) -> [f64; 2] {
        [0.0, self.max_current_a]
    }

    #[inline]
    fn current_for(&self, v_mps: f64, wanted_n: f64, hold_a: f64) -> f64 {
        let hold = hold_a.clamp(0.0, self.max_current_a);
        if v_mps.abs() < super::HOLD_VELOCITY_MPS || !wanted_n.is_finite() {
            return hold;
        }
        // |F| = fc_a + c_a |v| + (fc_b + c_b |v|) u: linear in u.
        let gain = self.fc_b_n_per_a + self.c_b_nspm_per_a * v_mps.abs();
        if gain <= 1e-12 {
            return hold;
        }
        let base = self.fc_a_n + self.c_a_nspm * v_mps.abs();
        ((v_mps.signum() * wanted_n - base) / gain).clamp(0.0, self.max_current_a)
    }
}
