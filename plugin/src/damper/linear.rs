use super::{AllowedSet, DamperLaw};

/// A passive linear (stock hydraulic) damper: `F = c v`, whatever the current.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearDamper {
    /// Damping coefficient, N s/m.
    pub c_nspm: f64,
}

impl LinearDamper {
    /// A linear damper of coefficient `c_nspm` (N s/m).
    pub fn new(c_nspm: f64) -> Self {
        Self { c_nspm }
    }
}

impl DamperLaw for LinearDamper {
    #[inline]
    fn force(&self, v_mps: f64, _current_a: f64) -> f64 {
        self.c_nspm * v_mps
    }
    #[inline]
    fn allowed(&self, v_mps: f64) -> AllowedSet {
        let f = self.c_nspm * v_mps;
        AllowedSet { min_n: f, max_n: f }
    }
    #[inline]
    fn current_for(&self, _v_mps: f64, _wanted_n: f64, _hold_a: f64) -> f64 {
        0.0
    }
    fn is_passive(&self) -> bool {
        true
    }
    fn force_partials(&self, _v_mps: f64, _current_a: f64) -> (f64, f64) {
        (self.c_nspm, 0.0)
    }
}
