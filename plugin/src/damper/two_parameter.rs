use super::{DamperLaw, HOLD_VELOCITY_MPS};
use crate::select::{larger, smaller, within};

/// Most tabulated currents a [`CurrentTable`] holds (fixed so that a law never allocates).
pub const MAX_TABLE_POINTS: usize = 16;

/// The paper's two-parameter parameters tabulated against coil current, interpolated linearly
/// between the tabulated currents (monotone data stays monotone).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurrentTable {
    /// Number of tabulated currents in use.
    pub len: usize,
    /// Tabulated coil currents, A, strictly increasing in [0, 2].
    pub current_a: [f64; MAX_TABLE_POINTS],
    /// Rebound (extension) friction force T0+, N (>= 0).
    pub t0_rebound_n: [f64; MAX_TABLE_POINTS],
    /// Rebound (extension) viscous coefficient C+, N s/m.
    pub c_rebound_nspm: [f64; MAX_TABLE_POINTS],
    /// Compression friction force T0-, N (<= 0).
    pub t0_compression_n: [f64; MAX_TABLE_POINTS],
    /// Compression viscous coefficient C-, N s/m.
    pub c_compression_nspm: [f64; MAX_TABLE_POINTS],
    /// `1 / (I_{k+1} - I_k)` per segment, 1/A: derived from `current_a` by
    /// [`from_columns`](Self::from_columns), so that a lookup multiplies instead of dividing.
    inv_span_pa: [f64; MAX_TABLE_POINTS],
    /// `1 / (I_1 - I_0)` when the currents are evenly spaced (every step within 1e-9 of the
    /// first), 1/A, else 0: the segment is then found by one multiplication, without a search.
    inv_step_pa: f64,
}

impl CurrentTable {
    /// Build a table from equal-length columns (currents A, forces N, coefficients N s/m).
    /// Lengths are not checked here beyond truncation to [`MAX_TABLE_POINTS`]; files are checked
    /// by [`DamperFile`](super::DamperFile).
    pub fn from_columns(
        current_a: &[f64],
        t0_rebound_n: &[f64],
        c_rebound_nspm: &[f64],
        t0_compression_n: &[f64],
        c_compression_nspm: &[f64],
    ) -> Self {
        let len = current_a.len().min(MAX_TABLE_POINTS);
        let mut t = CurrentTable {
            len,
            current_a: [0.0; MAX_TABLE_POINTS],
            t0_rebound_n: [0.0; MAX_TABLE_POINTS],
            c_rebound_nspm: [0.0; MAX_TABLE_POINTS],
            t0_compression_n: [0.0; MAX_TABLE_POINTS],
            c_compression_nspm: [0.0; MAX_TABLE_POINTS],
            inv_span_pa: [0.0; MAX_TABLE_POINTS],
            inv_step_pa: 0.0,
        };
        t.current_a[..len].copy_from_slice(&current_a[..len]);
        t.t0_rebound_n[..len].copy_from_slice(&t0_rebound_n[..len]);
        t.c_rebound_nspm[..len].copy_from_slice(&c_rebound_nspm[..len]);
        t.t0_compression_n[..len].copy_from_slice(&t0_compression_n[..len]);
        t.c_compression_nspm[..len].copy_from_slice(&c_compression_nspm[..len]);
        for k in 0..len.saturating_sub(1) {
            t.inv_span_pa[k] = 1.0 / (t.current_a[k + 1] - t.current_a[k]);
        }
        if len >= 2 {
            let step = t.current_a[1] - t.current_a[0];
            let even = (1..len - 1)
                .all(|k| ((t.current_a[k + 1] - t.current_a[k]) - step).abs() <= 1e-9 * step.abs());
            if even && step > 0.0 {
                t.inv_step_pa = 1.0 / step;
            }
        }
        t
    }

    /// Segment index `k` and fraction `s` (in [0, 1] up to rounding) with
    /// `I = I_k + s (I_{k+1} - I_k)`, for a current strictly inside the table (the caller takes
    /// the end rows as they are). Evenly spaced currents give the segment by one multiplication;
    /// others by a linear search (a branch-free count of the inner currents below `I` measured
    /// no faster: 3 % more instructions, the same wall time).
    #[inline(always)]
    fn locate(&self, current_a: f64) -> (usize, f64) {
        // (`min`: the compiler then knows every index below is inside the arrays.)
        let n = self.len.min(MAX_TABLE_POINTS);
        let k = if self.inv_step_pa > 0.0 {
            // In range: the caller has taken the ends, so the product lies in (0, n - 1).
            (((current_a - self.current_a[0]) * self.inv_step_pa) as i64 as usize).min(n - 2)
        } else {
            let mut k = 0;
            while k + 2 < n && current_a > self.current_a[k + 1] {
                k += 1;
            }
            k
        };
        let s = (current_a - self.current_a[k]) * self.inv_span_pa[k];
        (k, s)
    }

    /// The (T0, C) columns of the branch for the sign of `v_mps`: rebound at and above zero.
    #[inline(always)]
    fn columns(&self, v_mps: f64) -> (&[f64; MAX_TABLE_POINTS], &[f64; MAX_TABLE_POINTS]) {
        if v_mps >= 0.0 {
            (&self.t0_rebound_n, &self.c_rebound_nspm)
        } else {
            (&self.t0_compression_n, &self.c_compression_nspm)
        }
    }

    /// The slopes `(dT0/dI, dC/dI)` (N/A, N s/m/A) of the branch for the sign of `v_mps` at
    /// `current_a` (A): those of its segment inside the table, zero at and beyond its ends.
    fn branch_slope(&self, v_mps: f64, current_a: f64) -> (f64, f64) {
        let (t0, c) = self.columns(v_mps);
        let n = self.len.min(MAX_TABLE_POINTS);
        if n < 2 || current_a <= self.current_a[0] || current_a >= self.current_a[n - 1] {
            return (0.0, 0.0);
        }
        let (k, _) = self.locate(current_a);
        let per = self.inv_span_pa[k];
        ((t0[k + 1] - t0[k]) * per, (c[k + 1] - c[k]) * per)
    }

    /// (T0, C) of the branch for the sign of `v_mps` at `current_a` (A): N and N s/m; at and
    /// beyond the table's ends, its first or last row.
    #[inline(always)]
    fn branch(&self, v_mps: f64, current_a: f64) -> (f64, f64) {
        let (t0, c) = self.columns(v_mps);
        let n = self.len.min(MAX_TABLE_POINTS);
        if n < 2 || current_a <= self.current_a[0] {
            return (t0[0], c[0]);
        }
        if current_a >= self.current_a[n - 1] {
            return (t0[n - 1], c[n - 1]);
        }
        let (k, s) = self.locate(current_a);
        (t0[k] + s * (t0[k + 1] - t0[k]), c[k] + s * (c[k + 1] - c[k]))
    }
}

/// The paper's two-parameter MR damper law (docs/MODEL.md §2):
///
/// ```text
/// F = T0+(I) + C+(I) v   for v >  Vgr+ (rebound)
/// F = C0 v               for Vgr- <= v <= Vgr+
/// F = T0-(I) + C-(I) v   for v <  Vgr- (compression, T0- <= 0)
/// Vgr± = T0± / (C0 - C±)   (continuity)
/// ```
///
/// Because the branches meet continuously, `F = min(C0 v, T0+ + C+ v)` for `v >= 0` and
/// `F = max(C0 v, T0- + C- v)` for `v < 0`, which is how it is evaluated.
///
/// ```
/// use mrd::damper::{DamperLaw, DamperFile};
/// let law = DamperFile::load("../assets/dampers/hardware-like.toml").unwrap().law;
/// let omega = law.allowed(0.3);
/// assert!(omega.min_n > 0.0 && omega.max_n > omega.min_n);
/// let i = law.current_for(0.3, 0.5 * (omega.min_n + omega.max_n), 0.0);
/// assert!(i > 0.0 && i < 2.0);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct TwoParameterLaw {
    /// Coefficients against current.
    pub table: CurrentTable,
    /// Steep-branch coefficient C0 around zero velocity, N s/m (above every C).
    pub c0_nspm: f64,
    /// Current the damper sits at on power loss, A.
    pub fail_safe_current_a: f64,
}

impl TwoParameterLaw {
    /// Boundary velocity Vgr (m/s) of the branch for the sign of `v_mps` at `current_a` (A).
    pub fn boundary_velocity(&self, v_mps: f64, current_a: f64) -> f64 {
        let (t0, c) = self.table.branch(v_mps, current_a);
        t0 / (self.c0_nspm - c)
    }
}

impl DamperLaw for TwoParameterLaw {
    #[inline(always)]
    fn force(&self, v_mps: f64, current_a: f64) -> f64 {
        let (t0, c) = self.table.branch(v_mps, current_a);
        let steep = self.c0_nspm * v_mps;
        let outer = t0 + c * v_mps;
        if v_mps >= 0.0 {
            smaller(steep, outer)
        } else {
            larger(steep, outer)
        }
    }

    fn current_range(&self) -> [f64; 2] {
        let t = &self.table;
        [t.current_a[0], t.current_a[t.len.max(1) - 1]]
    }

    fn fail_safe_current(&self) -> f64 {
        self.fail_safe_current_a
    }

    /// Exact: the branch in force is linear in velocity, and linear in current on a segment.
    fn force_partials(&self, v_mps: f64, current_a: f64) -> (f64, f64) {
        let (t0, c) = self.table.branch(v_mps, current_a);
        let steep = self.c0_nspm * v_mps;
        let outer = t0 + c * v_mps;
        let on_steep = if v_mps >= 0.0 { steep < outer } else { steep > outer };
        if on_steep {
            (self.c0_nspm, 0.0)
        } else {
            let (dt0, dc) = self.table.branch_slope(v_mps, current_a);
            (c, dt0 + dc * v_mps)
        }
    }

    /// Exact inverse: within a current segment the outer branch is linear in current, so the
    /// current is found by one division once the segment is located.
    #[inline]
    fn current_for(&self, v_mps: f64, wanted_n: f64, hold_a: f64) -> f64 {
        self.inverse(v_mps, wanted_n, hold_a).0
    }

    #[inline(always)]
    fn current_and_force_for(&self, v_mps: f64, wanted_n: f64, hold_a: f64) -> (f64, f64) {
        self.inverse(v_mps, wanted_n, hold_a)
    }
}

impl TwoParameterLaw {
    /// The inverse characteristic and the force it gives: `(current A, force N)` for `wanted_n`
    /// (N) at `v_mps` (m/s), holding `hold_a` (A) where the velocity is too small to tell. The
    /// force is the wanted one inside Omega(v) and the nearer bound outside it.
    #[inline(always)]
    fn inverse(&self, v_mps: f64, wanted_n: f64, hold_a: f64) -> (f64, f64) {
        let t = &self.table;
        let n = t.len.min(MAX_TABLE_POINTS);
        let (lo, hi) = (t.current_a[0], t.current_a[n.max(1) - 1]);
        let hold = within(hold_a, lo, hi);
        if v_mps.abs() < HOLD_VELOCITY_MPS || !wanted_n.is_finite() || n < 2 {
            return (hold, self.force(v_mps, hold));
        }
        // Work with magnitudes: |F| = min(C0 |v|, g(I)), g = s (T0 + C v), increasing in current.
        // (|v| >= HOLD_VELOCITY_MPS here: the sign by one compare, not `signum`'s NaN handling)
        let s = if v_mps >= 0.0 { 1.0 } else { -1.0 };
        let target = s * wanted_n;
        let steep = self.c0_nspm * v_mps.abs();
        let (t0, c) = if v_mps >= 0.0 {
            (&t.t0_rebound_n, &t.c_rebound_nspm)
        } else {
            (&t.t0_compression_n, &t.c_compression_nspm)
        };
        let g = |k: usize| s * (t0[k] + c[k] * v_mps);
        let mut g0 = g(0);
        let f_lo = smaller(steep, g0);
        let f_hi = smaller(steep, g(n - 1));
        if f_hi - f_lo < 1e-9 {
            return (hold, self.force(v_mps, hold));
        }
        if target <= f_lo {
            return (lo, s * f_lo);
        }
        if target >= f_hi {
            return (hi, s * f_hi);
        }
        // f_lo < target < f_hi <= C0 |v|: the target lies on the outer branch, in the first
        // segment whose upper end reaches it; solve g(I) = target there.
        for k in 0..n - 1 {
            let g1 = g(k + 1);
            if target <= g1 {
                let (i0, i1) = (t.current_a[k], t.current_a[k + 1]);
                if g1 - g0 <= 1e-12 {
                    return (i0, s * g0);
                }
                let frac = within((target - g0) / (g1 - g0), 0.0, 1.0);
                return (i0 + frac * (i1 - i0), wanted_n);
            }
            g0 = g1;
        }
        (hi, s * f_hi)
    }
}

#[cfg(test)]
mod tests {
    use super::CurrentTable;

    /// Three tabulated currents, values chosen so that each interpolation is exact in binary.
    fn table() -> CurrentTable {
        CurrentTable::from_columns(
            &[0.0, 0.5, 2.0],
            &[100.0, 300.0, 900.0],
            &[1000.0, 2000.0, 5000.0],
            &[-50.0, -150.0, -450.0],
            &[500.0, 1000.0, 2500.0],
        )
    }

    #[test]
    fn the_lookup_interpolates_linearly_between_tabulated_currents() {
        let t = table();
        // rebound at 0.25 A: halfway between the first two rows
        assert_eq!(t.branch(0.1, 0.25), (200.0, 1500.0));
        // compression at 1.25 A: halfway between the last two rows
        assert_eq!(t.branch(-0.1, 1.25), (-300.0, 1750.0));
        // at a tabulated current, the row itself
        assert_eq!(t.branch(0.1, 0.5), (300.0, 2000.0));
        assert_eq!(t.locate(0.5), (0, 1.0));
        assert_eq!(t.locate(0.75), (1, 1.0 / 6.0));
    }

    /// The force the inverse reports with its current is the projection of the wanted force
    /// onto Omega(v) (read off the law at the two end currents) and the force the law gives at
    /// that current, over rebound, compression, the steep branch and both sides of Omega.
    #[test]
    fn the_inverse_gives_the_projection_and_the_force_of_its_current() {
        use crate::damper::DamperLaw;
        let law =
            super::TwoParameterLaw { table: table(), c0_nspm: 20_000.0, fail_safe_current_a: 0.0 };
        for v in [-0.8, -0.2, -0.004, 0.003, 0.05, 0.4, 1.2] {
            let omega = law.allowed(v);
            let span = omega.max_n - omega.min_n;
            for k in 0..=40 {
                let wanted = omega.min_n - 0.5 * span + 2.0 * span * k as f64 / 40.0;
                let (i, f) = law.current_and_force_for(v, wanted, 0.7);
                let projected = omega.project(wanted);
                // rounding of a few operations on forces of this size
                let tol = 1e-9 * (1.0 + omega.max_n.abs() + omega.min_n.abs());
                assert!(
                    (f - projected).abs() <= tol,
                    "v {v} m/s, wanted {wanted} N: force {f} N, projection {projected} N"
                );
                assert!(
                    (f - law.force(v, i)).abs() <= tol,
                    "v {v} m/s, wanted {wanted} N: force {f} N, the law at {i} A gives {} N",
                    law.force(v, i)
                );
                assert_eq!(i, law.current_for(v, wanted, 0.7));
            }
        }
    }

    /// Evenly spaced currents find their segment by a multiplication: the same rows, and the
    /// interpolation written out by hand, at and between the tabulated currents.
    #[test]
    fn an_evenly_spaced_table_interpolates_as_a_search_would() {
        let currents = [0.0, 0.5, 1.0, 1.5, 2.0];
        let t0 = [0.0, 120.0, 300.0, 330.0, 500.0];
        let c = [1000.0, 2000.0, 2500.0, 4000.0, 8000.0];
        let t = CurrentTable::from_columns(&currents, &t0, &c, &[0.0; 5], &[500.0; 5]);
        for k in 0..=80 {
            let i = 2.0 * k as f64 / 80.0;
            // the segment by search: the last tabulated current at or below i (the top row's
            // segment for i = 2)
            let seg = currents[..4].iter().rposition(|&x| x <= i).unwrap();
            let s = (i - currents[seg]) / 0.5;
            let want = (t0[seg] + s * (t0[seg + 1] - t0[seg]), c[seg] + s * (c[seg + 1] - c[seg]));
            let got = t.branch(0.1, i);
            assert!(
                (got.0 - want.0).abs() <= 1e-12 * 500.0 && (got.1 - want.1).abs() <= 1e-12 * 8000.0,
                "at {i} A: {got:?}, by hand {want:?}"
            );
        }
    }

    #[test]
    fn currents_outside_the_table_are_clipped_to_its_ends() {
        let t = table();
        assert_eq!(t.branch(0.1, -1.0), (100.0, 1000.0));
        assert_eq!(t.branch(0.1, 3.0), (900.0, 5000.0));
        assert_eq!(t.branch(-0.1, 3.0), (-450.0, 2500.0));
    }
}
