//! Two-track road profiles sampled on a regular grid.

/// Heights of the left and right wheel tracks, every `dx_m` from `x0_m`.
#[derive(Clone, Debug, PartialEq)]
pub struct Profile {
    /// Spacing of samples, m.
    pub dx_m: f64,
    /// Distance of the first sample, m.
    pub x0_m: f64,
    /// Lateral distance between the two tracks, m.
    pub track_width_m: f64,
    /// Left track heights, m.
    pub left_m: Vec<f64>,
    /// Right track heights, m.
    pub right_m: Vec<f64>,
}

impl Profile {
    /// A flat profile of `n` samples.
    pub fn flat(n: usize, dx_m: f64, track_width_m: f64) -> Self {
        Self { dx_m, x0_m: 0.0, track_width_m, left_m: vec![0.0; n], right_m: vec![0.0; n] }
    }

    /// Number of samples per track.
    pub fn len(&self) -> usize {
        self.left_m.len()
    }

    /// True when the profile has no samples.
    pub fn is_empty(&self) -> bool {
        self.left_m.is_empty()
    }

    /// Length covered, m.
    pub fn length_m(&self) -> f64 {
        (self.len().max(1) - 1) as f64 * self.dx_m
    }

    /// The track's samples (0 left, 1 right).
    pub fn track(&self, track: usize) -> &[f64] {
        if track == 0 {
            &self.left_m
        } else {
            &self.right_m
        }
    }

    /// Height (m) and slope (m/m) of a track at `x_m`, linearly interpolated; flat beyond the ends
    /// at the end heights.
    #[inline]
    pub fn sample(&self, track: usize, x_m: f64) -> (f64, f64) {
        let h = self.track(track);
        let n = h.len();
        if n == 0 {
            return (0.0, 0.0);
        }
        let s = (x_m - self.x0_m) / self.dx_m;
        if !(s > 0.0) {
            return (h[0], 0.0);
        }
        let k = s.floor() as usize;
        if k + 1 >= n {
            return (h[n - 1], 0.0);
        }
        let f = s - k as f64;
        let slope = (h[k + 1] - h[k]) / self.dx_m;
        (h[k] + f * (h[k + 1] - h[k]), slope)
    }

    /// Add another profile's heights sample by sample (same grid), m.
    pub fn add(&mut self, other: &Profile) {
        for (a, b) in self.left_m.iter_mut().zip(&other.left_m) {
            *a += b;
        }
        for (a, b) in self.right_m.iter_mut().zip(&other.right_m) {
            *a += b;
        }
    }
}
