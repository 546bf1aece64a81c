//! Welch estimates of one-sided PSD and coherence, for checking generated roads.

use rustfft::num_complex::Complex;
use rustfft::FftPlanner;

/// One-sided Welch spectra of two signals sampled every `dx` (m): Hann window, 50 % overlap,
/// segments of `seg` samples. Returns `(n cycle/m, Gxx m³, Gyy m³, |Gxy| m³)` for n > 0.
pub fn welch2(
    x: &[f64],
    y: &[f64],
    dx: f64,
    seg: usize,
) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<Complex<f64>>) {
    let n = x.len().min(y.len());
    let seg = seg.min(n).max(8);
    let step = seg / 2;
    let win: Vec<f64> = (0..seg)
        .map(|k| 0.5 * (1.0 - (2.0 * std::f64::consts::PI * k as f64 / seg as f64).cos()))
        .collect();
    let u: f64 = win.iter().map(|w| w * w).sum::<f64>();
    let mut planner = FftPlanner::new();
    let fft = planner.plan_fft_forward(seg);
    let half = seg / 2;
    let mut gxx = vec![0.0; half + 1];
    let mut gyy = vec![0.0; half + 1];
    let mut gxy = vec![Complex::new(0.0, 0.0); half + 1];
    let mut count = 0usize;
    let mut start = 0;
    while start + seg <= n {
        let mx = x[start..start + seg].iter().sum::<f64>() / seg as f64;
        let my = y[start..start + seg].iter().sum::<f64>() / seg as f64;
        let mut a: Vec<Complex<f64>> =
            (0..seg).map(|k| Complex::new((x[start + k] - mx) * win[k], 0.0)).collect();
        let mut b: Vec<Complex<f64>> =
            (0..seg).map(|k| Complex::new((y[start + k] - my) * win[k], 0.0)).collect();
        fft.process(&mut a);
        fft.process(&mut b);
        for k in 0..=half {
            gxx[k] += a[k].norm_sqr();
            gyy[k] += b[k].norm_sqr();
            gxy[k] += a[k].conj() * b[k];
        }
        count += 1;
        start += step;
    }
    // One-sided density: 2 |X|² dx / (sum w²), averaged over segments.
    let scale = 2.0 * dx / (u * count.max(1) as f64);
    let freqs: Vec<f64> = (1..=half).map(|k| k as f64 / (seg as f64 * dx)).collect();
    (
        freqs,
        gxx[1..].iter().map(|g| g * scale).collect(),
        gyy[1..].iter().map(|g| g * scale).collect(),
        gxy[1..].iter().map(|g| g * scale).collect(),
    )
}

/// One-sided Welch PSD of a signal sampled every `dx` (m): `(n cycle/m, G m³)`.
pub fn welch(x: &[f64], dx: f64, seg: usize) -> (Vec<f64>, Vec<f64>) {
    let (f, g, _, _) = welch2(x, x, dx, seg);
    (f, g)
}

/// Least-squares fit of `log10 G = log10 Gd(n0) - w log10(n / n0)` over `[lo, hi]` cycle/m,
/// in log-spaced bins so that high frequencies do not dominate. Returns `(Gd(n0) m³, slope)`.
pub fn fit_iso(freqs: &[f64], g: &[f64], lo: f64, hi: f64) -> (f64, f64) {
    let bins = 24;
    let (l0, l1) = (lo.log10(), hi.log10());
    let mut xs = Vec::new();
    let mut ys = Vec::new();
    for b in 0..bins {
        let a = l0 + (l1 - l0) * b as f64 / bins as f64;
        let c = l0 + (l1 - l0) * (b + 1) as f64 / bins as f64;
        let (mut sx, mut sy, mut m) = (0.0, 0.0, 0);
        for (f, v) in freqs.iter().zip(g) {
            let lf = f.log10();
            if lf >= a && lf < c && *v > 0.0 {
                sx += lf;
                sy += v.log10();
                m += 1;
            }
        }
        if m > 0 {
            xs.push(sx / m as f64 - crate::iso::N0_CPM.log10());
            ys.push(sy / m as f64);
        }
    }
    let k = xs.len() as f64;
    let mx = xs.iter().sum::<f64>() / k;
    let my = ys.iter().sum::<f64>() / k;
    let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    (10f64.powf(intercept), slope)
}
