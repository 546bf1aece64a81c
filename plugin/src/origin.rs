//! Keeping a travelling vehicle near its physics world's origin (a floating origin), for the
//! engines that keep positions in f32 (rapier, bevy).
//!
//! 8 to 16 km from the origin an f32 position steps by about 1 mm, and a body's travel over a
//! physics step rounds to a whole number of such steps: at 15 km/h and 1 kHz a step's 4.2 mm
//! becomes 3.9 mm, the vehicle drives 6 % slower than its velocity says (4 to 8 km out, 5 %
//! faster), and the road passes under its tyres as much more slowly. Moving the world back
//! under the vehicle by whole [`ORIGIN_STEP_M`] keeps its positions within that of the origin,
//! where a step rounds by under 2 um. The rapier Honker and the plugin's `bevy::FloatingOrigin`
//! both move by [`origin_shift`].

/// How far a followed body may get from the origin along a horizontal axis before the world
/// moves back under it, m: a power of two, so that the move is exact in f32 for every body
/// within a factor of two of it from the origin.
pub const ORIGIN_STEP_M: f32 = 64.0;

/// How far to move the world back along an axis on which the followed body is at `x_m` (m):
/// whole `step_m` (m) towards the origin, 0 while the body is nearer than one step (or for a
/// step that is not a positive finite number).
#[inline]
pub fn origin_shift(x_m: f32, step_m: f32) -> f32 {
    if step_m > 0.0 && step_m.is_finite() && x_m.is_finite() {
        (x_m / step_m).trunc() * step_m
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Whole steps towards the origin, and the move exact: a body 9 km out, or just past one
    /// step, lands within one step of the origin with its position's bits kept (the result is
    /// what f64 arithmetic gives).
    #[test]
    fn the_shift_is_whole_steps_and_exact() {
        assert_eq!(origin_shift(63.9, ORIGIN_STEP_M), 0.0);
        assert_eq!(origin_shift(-63.9, ORIGIN_STEP_M), 0.0);
        assert_eq!(origin_shift(64.0, ORIGIN_STEP_M), 64.0);
        assert_eq!(origin_shift(-200.0, ORIGIN_STEP_M), -192.0);
        assert_eq!(origin_shift(f32::NAN, ORIGIN_STEP_M), 0.0);
        assert_eq!(origin_shift(100.0, 0.0), 0.0);
        for x in [64.0037f32, 9001.45, -12_345.5, 15_000.0, 127.99] {
            let moved = x - origin_shift(x, ORIGIN_STEP_M);
            assert!(moved.abs() < ORIGIN_STEP_M, "{x} m moved to {moved} m");
            assert_eq!(
                moved as f64,
                x as f64 - origin_shift(x, ORIGIN_STEP_M) as f64,
                "{x} m: the move rounded"
            );
        }
    }
}
