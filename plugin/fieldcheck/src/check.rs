//! The range checks every input format uses, each with one wording. They return the value when
//! it passes and the message (without the key) when it does not; [`crate::Fields`] adds the key.

use std::fmt;

/// A number as a message shows it: as written (`0.0005`, `420`) between 1e-5 and 1e16 in
/// magnitude, in exponent form (`1e300`, `2.5e-301`) outside, so that an extreme value keeps
/// its error on one readable line (`{}` of `1e300` alone is 301 digits).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Num(pub f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let a = self.0.abs();
        if a == 0.0 || !a.is_finite() || (1e-5..1e16).contains(&a) {
            write!(f, "{}", self.0)
        } else {
            write!(f, "{:e}", self.0)
        }
    }
}

/// [`Num`] of `v`.
pub fn num(v: f64) -> Num {
    Num(v)
}

/// A finite number.
pub fn finite(v: f64) -> Result<f64, String> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("must be a finite number, found {}", num(v)))
    }
}

/// A finite number above zero.
pub fn positive(v: f64) -> Result<f64, String> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(format!("must be a positive number, found {}", num(v)))
    }
}

/// A finite number at or above zero.
pub fn non_negative(v: f64) -> Result<f64, String> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(format!("must be a number >= 0, found {}", num(v)))
    }
}

/// A number inside `[lo, hi]`, `unit` naming what it is measured in.
pub fn within(v: f64, lo: f64, hi: f64, unit: &str) -> Result<f64, String> {
    if lo <= v && v <= hi {
        Ok(v)
    } else {
        let unit = if unit.is_empty() { String::new() } else { format!(" {unit}") };
        Err(format!("must be inside [{}, {}]{unit}, found {}", num(lo), num(hi), num(v)))
    }
}

/// A number at most `max`; `why` says what bounds it (the physical range).
pub fn at_most(v: f64, max: f64, why: &str) -> Result<f64, String> {
    if v <= max {
        Ok(v)
    } else {
        Err(format!("{} is above {} ({why})", num(v), num(max)))
    }
}

/// Strictly increasing values: the index of the first that is not, and why.
pub fn increasing(values: &[f64]) -> Result<(), (usize, String)> {
    for (i, w) in values.windows(2).enumerate() {
        if !(w[1] > w[0]) {
            return Err((
                i + 1,
                format!("values must be strictly increasing ({} after {})", num(w[1]), num(w[0])),
            ));
        }
    }
    Ok(())
}

/// The index of `name` in `known`, or an error listing them; `what` says what is named.
pub fn one_of(what: &str, name: &str, known: &[&str]) -> Result<usize, String> {
    known
        .iter()
        .position(|k| *k == name)
        .ok_or_else(|| format!("unknown {what} `{name}` (known: {})", known.join(", ")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nan_and_infinity_fail_every_range_check() {
        for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert!(finite(v).is_err(), "finite({v})");
            assert!(positive(v).is_err(), "positive({v})");
            assert!(non_negative(v).is_err(), "non_negative({v})");
        }
        assert!(within(f64::NAN, 0.0, 1.0, "A").is_err());
        assert!(at_most(f64::NAN, 1.0, "").is_err());
        assert_eq!(increasing(&[0.0, f64::NAN]).unwrap_err().0, 1);
    }

    /// Extreme values print in exponent form, ordinary ones as written.
    #[test]
    fn numbers_in_messages_stay_short() {
        assert_eq!(num(1e300).to_string(), "1e300");
        assert_eq!(num(-1e300).to_string(), "-1e300");
        assert_eq!(num(2.5e-301).to_string(), "2.5e-301");
        assert_eq!(num(0.0005).to_string(), "0.0005");
        assert_eq!(num(420.0).to_string(), "420");
        assert_eq!(num(f64::NAN).to_string(), "NaN");
        assert_eq!(num(f64::NEG_INFINITY).to_string(), "-inf");
        let m = positive(-1e300).unwrap_err();
        assert!(m.len() < 60, "{m}");
    }

    #[test]
    fn the_bounds_themselves_pass() {
        assert_eq!(within(2.0, 0.0, 2.0, "A"), Ok(2.0));
        assert_eq!(non_negative(0.0), Ok(0.0));
        assert!(positive(0.0).is_err());
        assert_eq!(increasing(&[0.0, 1.0, 1.0]).unwrap_err().0, 2);
        assert_eq!(one_of("kind", "road", &["sine", "road"]), Ok(1));
    }
}
