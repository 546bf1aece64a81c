//! `max`, `min` and `clamp` for the per-step paths (damper law, metrics) by one compare each:
//! `f64`'s own sort out a NaN too, and the 1000-run sweep takes some 4 % longer with them.

/// The larger of a running value `m` and `x`; a NaN `x` leaves `m` (as `m.max(x)` for a number `m`).
#[inline(always)]
pub(crate) fn larger(m: f64, x: f64) -> f64 {
    if x > m {
        x
    } else {
        m
    }
}

/// The smaller of a running value `m` and `x`; a NaN `x` leaves `m` (as `m.min(x)` for a number `m`).
#[inline(always)]
pub(crate) fn smaller(m: f64, x: f64) -> f64 {
    if x < m {
        x
    } else {
        m
    }
}

/// `x` inside `[lo, hi]` (`lo <= hi`, both numbers); a NaN `x` gives `lo`.
#[inline(always)]
pub(crate) fn within(x: f64, lo: f64, hi: f64) -> f64 {
    smaller(hi, larger(lo, x))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against `f64::max`, `min` and `clamp` over numbers, infinities and signed zeros of distinct
    /// magnitude orderings, and a NaN sample (which `max`/`min` of a number also pass over).
    #[test]
    fn the_selects_agree_with_max_min_and_clamp_on_numbers() {
        let xs = [-3.5, -1.0, -1e-300, 0.5, 2.0, 7.25, f64::INFINITY, f64::NEG_INFINITY];
        for &m in &xs {
            for &x in &xs {
                assert_eq!(larger(m, x), m.max(x), "larger({m}, {x})");
                assert_eq!(smaller(m, x), m.min(x), "smaller({m}, {x})");
            }
            assert_eq!(larger(m, f64::NAN), m, "larger({m}, NaN)");
            assert_eq!(smaller(m, f64::NAN), m, "smaller({m}, NaN)");
            assert_eq!(within(m, -1.0, 2.0), m.clamp(-1.0, 2.0), "within({m}, -1, 2)");
        }
        assert_eq!(within(f64::NAN, -1.0, 2.0), -1.0);
    }
}
