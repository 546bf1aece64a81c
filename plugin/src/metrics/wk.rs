use std::f64::consts::PI;

/// One s-domain section `(B0 + B1 s + B2 s²) / (A0 + A1 s + A2 s²)`.
#[derive(Clone, Copy, Debug)]
struct Analog {
    b: [f64; 3],
    a: [f64; 3],
    /// Frequency the bilinear transform is prewarped at, rad/s.
    w_warp: f64,
}

/// The four sections of ISO 2631-1 Wk (Annex A): high-pass band limit (f1 0.4 Hz), low-pass band
/// limit (f2 100 Hz), acceleration-velocity transition (f3 = f4 12.5 Hz, Q4 0.63) and upward step
/// (f5 2.37 Hz, Q5 0.91, f6 3.35 Hz, Q6 0.91). Q1 = Q2 = 1/sqrt 2.
fn wk_sections() -> [Analog; 4] {
    let w = |f: f64| 2.0 * PI * f;
    let (w1, w2, w3, w4, w5, w6) = (w(0.4), w(100.0), w(12.5), w(12.5), w(2.37), w(3.35));
    let q1 = std::f64::consts::FRAC_1_SQRT_2;
    let (q4, q5, q6) = (0.63, 0.91, 0.91);
    [
        // Hh = s² / (s² + w1 s / Q1 + w1²)
        Analog { b: [0.0, 0.0, 1.0], a: [w1 * w1, w1 / q1, 1.0], w_warp: w1 },
        // Hl = w2² / (s² + w2 s / Q1 + w2²)
        Analog { b: [w2 * w2, 0.0, 0.0], a: [w2 * w2, w2 / q1, 1.0], w_warp: w2 },
        // Ht = (1 + s / w3) / (1 + s / (Q4 w4) + s² / w4²)
        Analog { b: [1.0, 1.0 / w3, 0.0], a: [1.0, 1.0 / (q4 * w4), 1.0 / (w4 * w4)], w_warp: w4 },
        // Hs = (1 + s/(Q5 w5) + s²/w5²) / (1 + s/(Q6 w6) + s²/w6²) * (w5/w6)²
        Analog {
            b: [(w5 / w6).powi(2), (w5 / w6).powi(2) / (q5 * w5), (w5 / w6).powi(2) / (w5 * w5)],
            a: [1.0, 1.0 / (q6 * w6), 1.0 / (w6 * w6)],
            w_warp: w6,
        },
    ]
}

/// |Wk(f)| of the analogue ISO 2631-1 weighting at `f_hz` (Hz): 0.482 at 1 Hz, 1.05 at 6.3 Hz.
pub fn wk_magnitude(f_hz: f64) -> f64 {
    let wv = 2.0 * PI * f_hz;
    wk_sections()
        .iter()
        .map(|s| {
            // Evaluate at s = j w: real parts from even powers, imaginary from odd.
            let (nr, ni) = (s.b[0] - s.b[2] * wv * wv, s.b[1] * wv);
            let (dr, di) = (s.a[0] - s.a[2] * wv * wv, s.a[1] * wv);
            ((nr * nr + ni * ni) / (dr * dr + di * di)).sqrt()
        })
        .product()
}

/// One second-order section's coefficients: `y0 = b0 x0 + b1 x1 + b2 x2 - a1 y1 - a2 y2`
/// (stored as `b: [b0, b1, b2]`, `a: [a1, a2]`).
#[derive(Clone, Copy, Debug, Default)]
struct Section {
    b: [f64; 3],
    a: [f64; 2],
}

/// The ISO 2631-1 Wk weighting as a discrete filter: each analogue section through the bilinear
/// transform, prewarped at its own corner frequency. Feed it acceleration samples (m/s²) at a
/// fixed step; the output is the weighted acceleration (m/s²).
#[derive(Clone, Copy, Debug)]
pub struct WkFilter {
    sections: [Section; 4],
    /// The last two samples into each section and out of the last, newest first, m/s²: the
    /// output of section `k` is the input of section `k + 1`, so the chain keeps one history
    /// per link (`history[0]` the filter's input, `history[4]` its output).
    history: [[f64; 2]; 5],
}

impl WkFilter {
    /// A filter for samples every `dt_s` (s). Above a 2.5 kHz sample rate... any rate works, but
    /// the 100 Hz band limit needs `dt_s` well below 5 ms to mean anything.
    pub fn new(dt_s: f64) -> Self {
        let mut sections = [Section::default(); 4];
        for (st, s) in sections.iter_mut().zip(wk_sections().iter()) {
            let nyq = PI / dt_s;
            let w = s.w_warp.min(0.9 * nyq);
            let k = w / (w * dt_s / 2.0).tan();
            let (k2, b, a) = (k * k, s.b, s.a);
            let b0 = b[0] + b[1] * k + b[2] * k2;
            let b1 = 2.0 * b[0] - 2.0 * b[2] * k2;
            let b2 = b[0] - b[1] * k + b[2] * k2;
            let a0 = a[0] + a[1] * k + a[2] * k2;
            let a1 = 2.0 * a[0] - 2.0 * a[2] * k2;
            let a2 = a[0] - a[1] * k + a[2] * k2;
            *st = Section { b: [b0 / a0, b1 / a0, b2 / a0], a: [a1 / a0, a2 / a0] };
        }
        Self { sections, history: [[0.0; 2]; 5] }
    }

    /// Filter one sample (m/s²), returning the weighted sample (m/s²).
    #[inline]
    ///
    /// In each section the terms of past samples are summed first and the new input's added
    /// last, so that a sample waits for the previous section by one multiply and one add only
    /// (the four sections are a serial chain).
    pub fn run(&mut self, accel_mps2: f64) -> f64 {
        let mut x0 = accel_mps2;
        for k in 0..4 {
            let (s, [x1, x2], [y1, y2]) = (&self.sections[k], self.history[k], self.history[k + 1]);
            let past = s.b[1] * x1 + s.b[2] * x2 - s.a[0] * y1 - s.a[1] * y2;
            self.history[k] = [x0, x1];
            x0 = past + s.b[0] * x0;
        }
        self.history[4] = [x0, self.history[4][0]];
        x0
    }
}
