//! Damper characteristics: the force a (magnetorheological) damper gives at a velocity and a coil
//! current, the allowed set of forces at a velocity, and the inverse characteristic.
//!
//! Sign convention: damper velocity `v` is positive in **extension** (rebound), and the damper force
//! is positive when it resists extension (tension in the damper). A semi-active damper only
//! dissipates: `F(v, I) * v >= 0` for the laws without an accumulator.
//!
//! Laws shipped:
//! - [`TwoParameterLaw`]: the paper's friction + viscous law (Makowski & Knap 2018), tabulated against
//!   current, with a steep branch `C0` around zero velocity;
//! - [`Bingham`]: Coulomb friction plus viscous, both linear in current;
//! - [`BoucWen`]: the modified Bouc-Wen model of Spencer et al. (1997), with internal state;
//! - [`LinearDamper`]: a passive (stock hydraulic) damper, current ignored;
//! - [`ForceMap`]: a measured force map over velocity and current (a datasheet's curves).
//!
//! [`AnyDamper`] holds any of them and is what data files load into ([`DamperFile`]).
//! [`FieldLag`] models the coil's magnetic field build-up as a first-order lag on the current.

mod bingham;
mod bouc_wen;
mod file;
mod lag;
mod linear;
mod map;
mod two_parameter;

pub use bingham::Bingham;
pub use bouc_wen::{BoucWen, BoucWenParams};
pub use file::{map_from_csv, DamperFile, DamperFileError, DAMPER_TYPES, MAP_HEADER, SHIPPED};
pub use lag::FieldLag;
pub use linear::LinearDamper;
pub use map::{ForceMap, MapError, MAX_MAP_CURRENTS, MAX_MAP_VELOCITIES};
pub use two_parameter::{CurrentTable, TwoParameterLaw, MAX_TABLE_POINTS};

/// Velocities below this magnitude (m/s) are "too small to tell": the inverse characteristic holds
/// the last current there, because every current gives (nearly) the same force.
pub const HOLD_VELOCITY_MPS: f64 = 1e-4;

/// The allowed set Omega(v): the interval of forces a semi-active damper can give at a velocity,
/// over its whole current range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AllowedSet {
    /// Smallest force reachable at this velocity, N (tension positive).
    pub min_n: f64,
    /// Largest force reachable at this velocity, N (tension positive).
    pub max_n: f64,
}

impl AllowedSet {
    /// The force in the set nearest to `wanted_n` (N): the projection onto Omega.
    #[inline]
    pub fn project(&self, wanted_n: f64) -> f64 {
        wanted_n.clamp(self.min_n, self.max_n)
    }

    /// Whether `force_n` (N) lies in the set (bounds included).
    #[inline]
    pub fn contains(&self, force_n: f64) -> bool {
        force_n >= self.min_n && force_n <= self.max_n
    }
}

/// A damper characteristic: force against damper velocity and coil current.
///
/// Implementors give [`force`](DamperLaw::force) and their current range; the allowed set and the
/// inverse have generic default implementations that laws override when they can do better.
pub trait DamperLaw: Send + Sync {
    /// Damper force, N (tension positive), at damper velocity `v_mps` (m/s, extension positive) and
    /// coil current `current_a` (A).
    fn force(&self, v_mps: f64, current_a: f64) -> f64;

    /// The coil current range `[min, max]`, A.
    fn current_range(&self) -> [f64; 2] {
        [0.0, 2.0]
    }

    /// The current the damper sits at when the power or a sensor fails, A.
    fn fail_safe_current(&self) -> f64 {
        self.current_range()[0]
    }

    /// Omega(v): forces reachable at `v_mps` (m/s) over the current range.
    fn allowed(&self, v_mps: f64) -> AllowedSet {
        let [lo, hi] = self.current_range();
        let a = self.force(v_mps, lo);
        let b = self.force(v_mps, hi);
        AllowedSet { min_n: a.min(b), max_n: a.max(b) }
    }

    /// The current (A) that gives `wanted_n` (N) at `v_mps` (m/s): the inverse characteristic,
    /// clipped to the current range (a force outside Omega gets the current of the nearer bound).
    /// Where `|v| < HOLD_VELOCITY_MPS`, or where every current gives the same force, `hold_a` (the
    /// last current, A) is returned, clipped to the range.
    ///
    /// The default implementation bisects on the current (the law must be monotone in current).
    fn current_for(&self, v_mps: f64, wanted_n: f64, hold_a: f64) -> f64 {
        let s = match inverse_inside(self, v_mps, wanted_n, hold_a) {
            Ok(s) => s,
            Err(current) => return current,
        };
        let target = s * wanted_n;
        let [lo, hi] = self.current_range();
        let (mut a, mut b) = (lo, hi);
        for _ in 0..48 {
            let m = 0.5 * (a + b);
            if s * self.force(v_mps, m) < target {
                a = m;
            } else {
                b = m;
            }
        }
        0.5 * (a + b)
    }

    /// The inverse characteristic with the force it gives: `(current A, force N)`, the current
    /// of [`current_for`](DamperLaw::current_for) and the damper's force at `v_mps` (m/s) with
    /// it, which is the projection of `wanted_n` (N) onto Omega(v). The default evaluates the
    /// law once more; laws whose inverse knows the force override it.
    #[inline]
    fn current_and_force_for(&self, v_mps: f64, wanted_n: f64, hold_a: f64) -> (f64, f64) {
        let current = self.current_for(v_mps, wanted_n, hold_a);
        (current, self.force(v_mps, current))
    }

    /// The force's partial derivatives `(dF/dv, dF/dI)` at `v_mps` (m/s) and `current_a` (A):
    /// N s/m and N/A. Gradient-based optimisation of a command series (`honker bound`) uses them.
    /// The default takes central differences of [`force`](DamperLaw::force) (one-sided at the
    /// ends of the current range); laws that are piecewise linear give them exactly.
    fn force_partials(&self, v_mps: f64, current_a: f64) -> (f64, f64) {
        let hv = 1e-7 * v_mps.abs().max(1e-3);
        let dv =
            (self.force(v_mps + hv, current_a) - self.force(v_mps - hv, current_a)) / (2.0 * hv);
        let [lo, hi] = self.current_range();
        let hi_ = 1e-7 * (hi - lo).max(1e-9);
        let (a, b) = ((current_a - hi_).max(lo), (current_a + hi_).min(hi));
        let di = if b > a { (self.force(v_mps, b) - self.force(v_mps, a)) / (b - a) } else { 0.0 };
        (dv, di)
    }

    /// Advance any internal state (hysteresis, accumulator stroke) by `dt_s` (s) at damper velocity
    /// `v_mps` (m/s) and current `current_a` (A). Memoryless laws do nothing.
    fn advance(&mut self, _dt_s: f64, _v_mps: f64, _current_a: f64) {}

    /// Whether the law ignores the current (a passive damper).
    fn is_passive(&self) -> bool {
        false
    }
}

/// Where the inverse characteristic needs no search: `Err(current)` with the held current
/// (`hold_a` clipped to the range, A) where `|v_mps| < HOLD_VELOCITY_MPS`, the wanted force is not
/// a number or no current changes the force, and the range's nearer end where `wanted_n` (N) lies
/// outside Omega(v); else `Ok(s)`, the sign that makes `s F` grow with current.
pub(crate) fn inverse_inside<L: DamperLaw + ?Sized>(
    law: &L,
    v_mps: f64,
    wanted_n: f64,
    hold_a: f64,
) -> Result<f64, f64> {
    let [lo, hi] = law.current_range();
    let hold = hold_a.clamp(lo, hi);
    if v_mps.abs() < HOLD_VELOCITY_MPS || !wanted_n.is_finite() {
        return Err(hold);
    }
    let (f_lo, f_hi) = (law.force(v_mps, lo), law.force(v_mps, hi));
    if (f_hi - f_lo).abs() < 1e-9 {
        return Err(hold);
    }
    let s = (f_hi - f_lo).signum();
    if s * wanted_n <= s * f_lo {
        return Err(lo);
    }
    if s * wanted_n >= s * f_hi {
        return Err(hi);
    }
    Ok(s)
}

/// Any of the shipped damper laws, as loaded from a damper data file.
// The table law is stored inline (fixed arrays) so that no law allocates.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum AnyDamper {
    /// The paper's friction + viscous law.
    TwoParameter(TwoParameterLaw),
    /// Bingham plastic.
    Bingham(Bingham),
    /// Modified Bouc-Wen (Spencer et al. 1997).
    BoucWen(BoucWen),
    /// Stock passive damper.
    Linear(LinearDamper),
    /// A measured force map.
    Map(ForceMap),
}

macro_rules! dispatch {
    ($self:ident, $d:ident => $e:expr) => {
        match $self {
            AnyDamper::TwoParameter($d) => $e,
            AnyDamper::Bingham($d) => $e,
            AnyDamper::BoucWen($d) => $e,
            AnyDamper::Linear($d) => $e,
            AnyDamper::Map($d) => $e,
        }
    };
}

impl DamperLaw for AnyDamper {
    #[inline(always)]
    fn force(&self, v_mps: f64, current_a: f64) -> f64 {
        dispatch!(self, d => d.force(v_mps, current_a))
    }
    #[inline(always)]
    fn current_range(&self) -> [f64; 2] {
        dispatch!(self, d => d.current_range())
    }
    #[inline(always)]
    fn fail_safe_current(&self) -> f64 {
        dispatch!(self, d => d.fail_safe_current())
    }
    #[inline(always)]
    fn allowed(&self, v_mps: f64) -> AllowedSet {
        dispatch!(self, d => d.allowed(v_mps))
    }
    #[inline(always)]
    fn current_for(&self, v_mps: f64, wanted_n: f64, hold_a: f64) -> f64 {
        dispatch!(self, d => d.current_for(v_mps, wanted_n, hold_a))
    }
    #[inline(always)]
    fn current_and_force_for(&self, v_mps: f64, wanted_n: f64, hold_a: f64) -> (f64, f64) {
        dispatch!(self, d => d.current_and_force_for(v_mps, wanted_n, hold_a))
    }
    #[inline(always)]
    fn advance(&mut self, dt_s: f64, v_mps: f64, current_a: f64) {
        dispatch!(self, d => d.advance(dt_s, v_mps, current_a))
    }
    fn force_partials(&self, v_mps: f64, current_a: f64) -> (f64, f64) {
        dispatch!(self, d => d.force_partials(v_mps, current_a))
    }
    #[inline(always)]
    fn is_passive(&self) -> bool {
        dispatch!(self, d => d.is_passive())
    }
}

impl AnyDamper {
    /// Whether the law has internal state (hysteresis): its force then depends on the path, not
    /// on the velocity and current alone.
    pub fn has_memory(&self) -> bool {
        matches!(self, AnyDamper::BoucWen(_))
    }

    /// The stock passive damper of the Honker 2000: 6645 N s/m (damping ratio 0.3), docs/MODEL.md §1.
    pub fn stock() -> Self {
        AnyDamper::Linear(LinearDamper::new(6645.0))
    }
}
