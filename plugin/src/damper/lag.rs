/// The coil's field build-up: a first-order lag from the commanded to the effective current.
///
/// The paper states the field takes 20-25 ms to go from minimum to maximum; a first-order lag with
/// time constant 7.5 ms reaches 95 % in 22.5 ms. The discretisation is exact for a command held
/// over a step (`i += (cmd - i) (1 - exp(-dt / tau))`), so the lag reaches 63.2 % at one time
/// constant whatever the step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FieldLag {
    /// Time constant, s. Default 0.0075.
    pub tau_s: f64,
    /// When false, the effective current follows the command at once.
    pub enabled: bool,
    /// Effective (field) current now, A.
    pub current_a: f64,
    /// The step and its factor `1 - exp(-dt / tau)` last used (cached: steps rarely change).
    cached: (f64, f64),
}

impl Default for FieldLag {
    fn default() -> Self {
        Self { tau_s: 0.0075, enabled: true, current_a: 0.0, cached: (0.0, 0.0) }
    }
}

impl FieldLag {
    /// A lag of time constant `tau_s` (s); `tau_s <= 0` switches it off.
    pub fn new(tau_s: f64, enabled: bool) -> Self {
        Self { tau_s, enabled: enabled && tau_s > 0.0, current_a: 0.0, cached: (0.0, 0.0) }
    }

    /// Advance by `dt_s` (s) towards `commanded_a` (A), returning the effective current (A).
    #[inline]
    pub fn step(&mut self, commanded_a: f64, dt_s: f64) -> f64 {
        if !self.enabled {
            self.current_a = commanded_a;
        } else {
            if self.cached.0 != dt_s {
                self.cached = (dt_s, 1.0 - (-dt_s / self.tau_s).exp());
            }
            let k = self.cached.1;
            self.current_a += (commanded_a - self.current_a) * k;
        }
        self.current_a
    }

    /// Set the effective current at once (a reset or a power loss), A.
    pub fn reset(&mut self, current_a: f64) {
        self.current_a = current_a;
    }
}
