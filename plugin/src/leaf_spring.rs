//! Interleaf friction of a multi-leaf spring: the leaves rub, so the spring's force follows a
//! hysteresis loop around its rate line instead of the line itself.
//!
//! The model is Fancher et al.'s (UMTRI, 1980), used for truck leaf springs since: the force lies
//! between two envelopes, the rate line shifted up and down by the friction force `F_c`, and
//! approaches the envelope of the direction of travel exponentially with the deflection travelled
//! since the last reversal, over a decay length `beta`. Taken apart from the rate line (which the
//! vehicle models keep as the spring's rate), what is left is a friction element:
//!
//! ```text
//! f(s) = F_c + (f(s0) - F_c) exp(-(s - s0) / beta)      while the stroke s extends
//! f(s) = -F_c + (f(s0) + F_c) exp(-(s0 - s) / beta)     while it compresses
//! ```
//!
//! in the damper's convention (stroke `s` m, extension positive; force N, positive when it
//! resists extension). The recursion is exact for any step along a stroke that does not reverse
//! within the step. A slow sinusoidal stroke of amplitude `X` settles on a loop whose area, the
//! energy the friction takes per cycle, is
//!
//! ```text
//! E = 4 F_c X - 2 D beta (1 - exp(-2 X / beta)),   D = 2 F_c / (1 + exp(-2 X / beta))
//! ```
//!
//! (`D`: the gap to the new envelope at a reversal). Small strokes (`X << beta`) see a stiffness
//! `F_c / beta` and little loss; large ones a Coulomb force `F_c`.

/// The interleaf friction of one leaf spring, with its state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InterleafFriction {
    /// The friction force the envelopes lie apart from the rate line, N (`F_c`, >= 0).
    pub friction_n: f64,
    /// The decay length of the approach to an envelope, m (`beta`, > 0).
    pub decay_m: f64,
    /// The stroke at the last step, m (extension positive).
    stroke_m: f64,
    /// The friction force at the last step, N (positive resisting extension).
    force_n: f64,
}

impl InterleafFriction {
    /// Friction `friction_n` (N) approached over `decay_m` (m), at rest at stroke 0 with no
    /// friction force (so the static sag is the rate line's).
    pub fn new(friction_n: f64, decay_m: f64) -> Self {
        Self { friction_n, decay_m, stroke_m: 0.0, force_n: 0.0 }
    }

    /// Start at stroke `stroke_m` (m) with no friction force.
    pub fn reset(&mut self, stroke_m: f64) {
        self.stroke_m = stroke_m;
        self.force_n = 0.0;
    }

    /// The friction force at the new stroke `stroke_m` (m, extension positive), N (positive
    /// resisting extension); a stroke that is not finite leaves the state as it was.
    pub fn step(&mut self, stroke_m: f64) -> f64 {
        let ds = stroke_m - self.stroke_m;
        if !ds.is_finite() || ds == 0.0 {
            return self.force_n;
        }
        let envelope = self.friction_n.copysign(ds);
        let decay = (-ds.abs() / self.decay_m).exp();
        self.force_n = envelope + (self.force_n - envelope) * decay;
        self.stroke_m = stroke_m;
        self.force_n
    }

    /// The friction force now, N.
    pub fn force_n(&self) -> f64 {
        self.force_n
    }

    /// The energy a settled sinusoidal stroke of amplitude `amplitude_m` (m) loses per cycle, J:
    /// the loop's area in closed form.
    pub fn energy_per_cycle_j(&self, amplitude_m: f64) -> f64 {
        let (fc, beta, x) = (self.friction_n, self.decay_m, amplitude_m);
        let e = (-2.0 * x / beta).exp();
        let d = 2.0 * fc / (1.0 + e);
        4.0 * fc * x - 2.0 * d * beta * (1.0 - e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// The loop of a slow sinusoidal stroke, stepped finely: its area (the work the friction
    /// takes, the integral of f ds) against the closed form, the force inside the envelopes, and
    /// the approach to them.
    #[test]
    fn a_strokes_loop_is_the_closed_form() {
        for (fc, beta, x) in [(300.0, 0.005, 0.02), (300.0, 0.005, 0.002), (800.0, 0.01, 0.05)] {
            let mut f = InterleafFriction::new(fc, beta);
            let n = 20_000;
            let (mut work, mut last_s) = (0.0, 0.0);
            let mut last_f = f.force_n();
            for k in 1..=5 * n {
                let s = x * (2.0 * PI * k as f64 / n as f64).sin();
                let force = f.step(s);
                assert!(force.abs() <= fc * (1.0 + 1e-12), "{force} N outside +-{fc}");
                // the last cycle, settled: the trapezoid rule on f ds
                if k > 4 * n {
                    work += 0.5 * (force + last_f) * (s - last_s);
                }
                (last_s, last_f) = (s, force);
            }
            let want = f.energy_per_cycle_j(x);
            let err = (work - want).abs() / want;
            assert!(
                err < 0.01,
                "F_c {fc}, beta {beta}, X {x}: loop {work} J, closed form {want} J"
            );
            assert!(work > 0.0, "the friction gave energy back over a cycle: {work} J");
        }
    }

    /// At rest it holds its force; a long stroke either way ends on that way's envelope.
    #[test]
    fn it_reaches_the_envelopes_and_holds_at_rest() {
        let mut f = InterleafFriction::new(300.0, 0.005);
        assert_eq!(f.step(0.0), 0.0, "no motion, no friction force");
        let up = f.step(0.1);
        assert!((up - 300.0).abs() < 1e-6, "extended 0.1 m: {up} N");
        assert_eq!(f.step(0.1), up, "held at rest");
        let down = f.step(-0.1);
        assert!((down + 300.0).abs() < 1e-6, "compressed 0.2 m: {down} N");
        assert_eq!(f.step(f64::NAN), down, "a stroke that is not a number changes nothing");
    }
}
