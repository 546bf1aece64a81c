use std::sync::Arc;

use super::{AllowedSet, DamperLaw};

/// Most currents a [`ForceMap`] tabulates.
pub const MAX_MAP_CURRENTS: usize = 16;

/// Most velocities a [`ForceMap`] tabulates.
pub const MAX_MAP_VELOCITIES: usize = 4096;

/// A measured force map: the damper force tabulated on a regular grid of damper velocities and
/// coil currents (every velocity at every current), as a datasheet's force-velocity curves give
/// it. Linear in velocity between the tabulated velocities (and along the end segments beyond
/// them), linear in current between the tabulated currents: linear in both, so the force keeps the
/// table's monotonicity in current and its sign everywhere, which a smoother interpolant in
/// velocity would not. A map has no hysteresis: the force depends on velocity and current alone.
#[derive(Clone, Debug, PartialEq)]
pub struct ForceMap {
    grid: Arc<Grid>,
    /// The current the damper sits at when the power or a sensor fails, A.
    pub fail_safe_current_a: f64,
}

/// Why a table is not a force map, and at which point: `at` is `(current, velocity)`, indices
/// into the axes as given, when one point is at fault.
#[derive(Clone, Debug, PartialEq)]
pub struct MapError {
    /// The point at fault, `(current index, velocity index)`.
    pub at: Option<(usize, usize)>,
    /// What is wrong.
    pub message: String,
}

#[derive(Debug, PartialEq)]
struct Grid {
    /// Tabulated damper velocities, m/s, strictly increasing, 0 among them.
    velocity_mps: Vec<f64>,
    /// Tabulated coil currents, A, strictly increasing.
    current_a: Vec<f64>,
    /// Force at `current_a[k]` and `velocity_mps[j]`, N: `force_n[k][j]`.
    force_n: Vec<Vec<f64>>,
}

impl ForceMap {
    /// The map of `force_n[k][j]` (N) at `current_a[k]` (A) and `velocity_mps[j]` (m/s). A grid
    /// without velocity 0 gets it with no force at every current. Refused (with a line saying
    /// which point): fewer than two currents or no velocity of either sign, axes not strictly
    /// increasing, a force against its velocity (a damper cannot push), a nonzero force at rest,
    /// a force that falls in magnitude as the current rises, more than [`MAX_MAP_CURRENTS`]
    /// currents or [`MAX_MAP_VELOCITIES`] velocities.
    pub fn new(
        velocity_mps: Vec<f64>,
        current_a: Vec<f64>,
        force_n: Vec<Vec<f64>>,
        fail_safe_current_a: f64,
    ) -> Result<Self, MapError> {
        let whole = |m: String| MapError { at: None, message: m };
        let (mut v, i, mut f) = (velocity_mps, current_a, force_n);
        if i.len() < 2 || i.len() > MAX_MAP_CURRENTS {
            return Err(whole(format!(
                "needs 2 to {MAX_MAP_CURRENTS} currents, found {}",
                i.len()
            )));
        }
        if v.len() > MAX_MAP_VELOCITIES {
            return Err(whole(format!(
                "at most {MAX_MAP_VELOCITIES} velocities, found {}",
                v.len()
            )));
        }
        let increasing = |x: &[f64]| x.windows(2).all(|w| w[1] > w[0]);
        if !increasing(&v) || !increasing(&i) {
            return Err(whole("velocities and currents must each be strictly increasing".into()));
        }
        if !(v[0] < 0.0 && v[v.len() - 1] > 0.0) {
            return Err(whole("needs velocities of both signs (rebound and compression)".into()));
        }
        if f.len() != i.len() || f.iter().any(|row| row.len() != v.len()) {
            return Err(whole("needs a force at every velocity and every current".into()));
        }
        for (k, row) in f.iter().enumerate() {
            for (j, &x) in row.iter().enumerate() {
                let bad = |m: String| MapError { at: Some((k, j)), message: m };
                let at = format!("velocity_mps {} and current_a {}", v[j], i[k]);
                if !x.is_finite() {
                    return Err(bad(format!("force_n at {at} is not a number")));
                }
                if v[j] == 0.0 && x != 0.0 {
                    return Err(bad(format!(
                        "force_n {x} at {at}: a damper at rest gives no force"
                    )));
                }
                if x * v[j] < 0.0 {
                    return Err(bad(format!(
                        "force_n {x} at {at}: a damper cannot push (the force must have the sign \
                         of the velocity)"
                    )));
                }
                if k > 0 && x.abs() < f[k - 1][j].abs() {
                    return Err(bad(format!(
                        "force_n {x} at {at} is below {} at current_a {}: the force must not fall \
                         in magnitude as the current rises",
                        f[k - 1][j],
                        i[k - 1]
                    )));
                }
            }
        }
        let [lo, hi] = [i[0], i[i.len() - 1]];
        if !(lo..=hi).contains(&fail_safe_current_a) {
            return Err(whole(format!(
                "fail_safe_current_a {fail_safe_current_a} is outside the tabulated currents"
            )));
        }
        if let Err(at) = v.binary_search_by(|x| x.total_cmp(&0.0)) {
            v.insert(at, 0.0);
            f.iter_mut().for_each(|row| row.insert(at, 0.0));
        }
        let grid = Arc::new(Grid { velocity_mps: v, current_a: i, force_n: f });
        Ok(Self { grid, fail_safe_current_a })
    }

    /// Tabulated velocities (m/s, 0 among them), currents (A) and forces (N, one row per current).
    pub fn table(&self) -> (&[f64], &[f64], &[Vec<f64>]) {
        (&self.grid.velocity_mps, &self.grid.current_a, &self.grid.force_n)
    }

    /// The velocity segment `j` (between `velocity_mps[j]` and `[j + 1]`) that holds `v`, the
    /// end ones beyond the table, and `v`'s fraction along it.
    #[inline]
    fn segment(&self, v_mps: f64) -> (usize, f64) {
        let v = &self.grid.velocity_mps;
        let j = v.partition_point(|&x| x <= v_mps).clamp(1, v.len() - 1) - 1;
        (j, (v_mps - v[j]) / (v[j + 1] - v[j]))
    }

    /// The force at the `k`-th tabulated current, N, and its slope in velocity, N s/m, at
    /// segment `j`, fraction `s`.
    #[inline]
    fn row(&self, k: usize, (j, s): (usize, f64)) -> (f64, f64) {
        let (v, f) = (&self.grid.velocity_mps, &self.grid.force_n[k]);
        let slope = (f[j + 1] - f[j]) / (v[j + 1] - v[j]);
        (f[j] + s * (f[j + 1] - f[j]), slope)
    }

    /// The current segment `k` (between `current_a[k]` and `[k + 1]`) that holds `current_a`,
    /// clamped to the table, and its fraction along it.
    #[inline]
    fn current_segment(&self, current_a: f64) -> (usize, f64) {
        let i = &self.grid.current_a;
        let c = current_a.clamp(i[0], i[i.len() - 1]);
        let k = i.partition_point(|&x| x <= c).clamp(1, i.len() - 1) - 1;
        (k, (c - i[k]) / (i[k + 1] - i[k]))
    }
}

impl DamperLaw for ForceMap {
    fn force(&self, v_mps: f64, current_a: f64) -> f64 {
        let seg = self.segment(v_mps);
        let (k, t) = self.current_segment(current_a);
        let (a, b) = (self.row(k, seg).0, self.row(k + 1, seg).0);
        // (exactly the tabulated rows at the segment's ends: the allowed set's bounds are they)
        a * (1.0 - t) + b * t
    }

    fn current_range(&self) -> [f64; 2] {
        let i = &self.grid.current_a;
        [i[0], i[i.len() - 1]]
    }

    fn fail_safe_current(&self) -> f64 {
        self.fail_safe_current_a
    }

    fn allowed(&self, v_mps: f64) -> AllowedSet {
        let seg = self.segment(v_mps);
        let a = self.row(0, seg).0;
        let b = self.row(self.grid.current_a.len() - 1, seg).0;
        AllowedSet { min_n: a.min(b), max_n: a.max(b) }
    }

    /// Exact on the table: at `v_mps` the force is linear in current between tabulated currents,
    /// so the segment that brackets `wanted_n` is solved for its current directly.
    fn current_for(&self, v_mps: f64, wanted_n: f64, hold_a: f64) -> f64 {
        let s = match super::inverse_inside(self, v_mps, wanted_n, hold_a) {
            Ok(s) => s,
            Err(current) => return current,
        };
        let seg = self.segment(v_mps);
        let n = self.grid.current_a.len();
        let first = self.row(0, seg).0;
        let i = &self.grid.current_a;
        let mut below = first;
        for k in 0..n - 1 {
            let above = self.row(k + 1, seg).0;
            if s * wanted_n <= s * above {
                let t = if above != below { (wanted_n - below) / (above - below) } else { 0.0 };
                let t = t.clamp(0.0, 1.0);
                return i[k] * (1.0 - t) + i[k + 1] * t;
            }
            below = above;
        }
        i[n - 1]
    }

    fn force_partials(&self, v_mps: f64, current_a: f64) -> (f64, f64) {
        let seg = self.segment(v_mps);
        let (k, t) = self.current_segment(current_a);
        let ((a, da), (b, db)) = (self.row(k, seg), self.row(k + 1, seg));
        let i = &self.grid.current_a;
        (da + t * (db - da), (b - a) / (i[k + 1] - i[k]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::damper::HOLD_VELOCITY_MPS;

    fn map() -> ForceMap {
        let v = vec![-0.5, -0.1, 0.1, 0.5];
        let i = vec![0.0, 1.0, 2.0];
        let f = vec![
            vec![-100.0, -30.0, 50.0, 300.0],
            vec![-300.0, -150.0, 400.0, 900.0],
            vec![-500.0, -300.0, 800.0, 1500.0],
        ];
        ForceMap::new(v, i, f, 0.0).unwrap()
    }

    /// The table's own points come back exactly, and so does every current the inverse finds.
    #[test]
    fn the_map_gives_its_nodes_and_its_inverse_is_exact() {
        let m = map();
        let (v, i, f) = m.table();
        for (k, row) in f.iter().enumerate() {
            for (j, &x) in row.iter().enumerate() {
                assert_eq!(m.force(v[j], i[k]), x, "node v {} I {}", v[j], i[k]);
                if v[j].abs() >= HOLD_VELOCITY_MPS {
                    assert_eq!(m.current_for(v[j], x, 0.0), i[k], "inverse at the node");
                }
            }
        }
        for (vv, want) in [(0.3, 700.0), (-0.3, -200.0), (0.05, 100.0)] {
            let c = m.current_for(vv, want, 0.0);
            assert!((m.force(vv, c) - want).abs() < 1e-9, "{vv}: {} at {c} A", m.force(vv, c));
        }
    }

    #[test]
    fn bad_tables_are_refused_naming_the_point() {
        let v = vec![-0.1, 0.1];
        let i = vec![0.0, 2.0];
        let push =
            ForceMap::new(v.clone(), i.clone(), vec![vec![-1.0, -5.0], vec![-2.0, 9.0]], 0.0);
        assert!(push.unwrap_err().message.contains("cannot push"));
        let falls =
            ForceMap::new(v.clone(), i.clone(), vec![vec![-1.0, 5.0], vec![-2.0, 4.0]], 0.0);
        assert!(falls.unwrap_err().message.contains("must not fall"));
        let one_sign = ForceMap::new(vec![0.1, 0.2], i, vec![vec![1.0, 2.0], vec![2.0, 3.0]], 0.0);
        assert!(one_sign.unwrap_err().message.contains("both signs"));
    }
}
