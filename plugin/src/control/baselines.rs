//! The baselines every semi-active study compares against.

use super::{Controller, Dampers, Demand, Demands, Sensors, CORNERS};

/// The stock passive damper (6645 N s/m by default): no MR damper at all. The plant replaces the
/// MR dampers by linear ones of [`Controller::passive_coefficient_nspm`].
#[derive(Clone, Copy, Debug)]
pub struct Passive {
    /// Linear damping coefficient, N s/m.
    pub c_nspm: f64,
}

impl Passive {
    /// A passive damper of `c_nspm` (N s/m).
    pub fn new(c_nspm: f64) -> Self {
        Self { c_nspm }
    }
}

impl Controller for Passive {
    fn name(&self) -> &str {
        "passive"
    }
    fn demand(&mut self, s: &Sensors, _d: &Dampers, _h: &[bool; CORNERS], out: &mut Demands) {
        for i in 0..CORNERS {
            out[i] = Demand::Force(self.c_nspm * s.corners[i].damper_velocity_mps);
        }
    }
    fn passive_coefficient_nspm(&self) -> Option<f64> {
        Some(self.c_nspm)
    }
}

/// The MR damper held at one current: `soft` (0 A), `firm` (2 A).
#[derive(Clone, Copy, Debug)]
pub struct ConstantCurrent {
    /// Coil current, A.
    pub current_a: f64,
    name: &'static str,
}

impl ConstantCurrent {
    /// 0 A: the MR damper's fail-safe state.
    pub fn soft() -> Self {
        Self { current_a: 0.0, name: "soft" }
    }
    /// 2 A: the MR damper at its largest current.
    pub fn firm() -> Self {
        Self { current_a: 2.0, name: "firm" }
    }
    /// Any constant current, A.
    pub fn new(current_a: f64) -> Self {
        Self { current_a, name: "constant" }
    }
}

impl Controller for ConstantCurrent {
    fn name(&self) -> &str {
        self.name
    }
    fn demand(&mut self, _s: &Sensors, _d: &Dampers, _h: &[bool; CORNERS], out: &mut Demands) {
        *out = [Demand::Current(self.current_a); CORNERS];
    }
}

/// Skyhook law variant.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SkyhookMode {
    /// Karnopp on-off: largest current if `v_body (v_body - v_axle) > 0`, else smallest.
    OnOff,
    /// Continuous clipped: wanted force `c_sky v_body` where `v_body (v_body - v_axle) > 0`, else
    /// zero, projected onto Omega.
    Continuous,
}

/// Skyhook (Karnopp et al. 1974): damp the body against an inertial "sky".
#[derive(Clone, Copy, Debug)]
pub struct Skyhook {
    /// Skyhook gain, N s/m.
    pub c_sky_nspm: f64,
    /// On-off or continuous.
    pub mode: SkyhookMode,
}

impl Skyhook {
    /// A skyhook controller of gain `c_sky_nspm` (N s/m).
    pub fn new(c_sky_nspm: f64, mode: SkyhookMode) -> Self {
        Self { c_sky_nspm, mode }
    }
}

/// Skyhook part of a demand: `(on, wanted force N)` for one corner.
#[inline]
fn sky(c: &super::CornerSensors, gain: f64) -> (bool, f64) {
    let vb = c.body_velocity_mps;
    let on = vb * c.relative_velocity_mps() > 0.0;
    (on, if on { gain * vb } else { 0.0 })
}

/// Groundhook part of a demand: `(on, wanted force N)` for one corner.
#[inline]
fn ground(c: &super::CornerSensors, gain: f64) -> (bool, f64) {
    let va = c.axle_velocity_mps;
    let on = -va * c.relative_velocity_mps() > 0.0;
    (on, if on { -gain * va } else { 0.0 })
}

impl Controller for Skyhook {
    fn name(&self) -> &str {
        "skyhook"
    }
    fn demand(&mut self, s: &Sensors, _d: &Dampers, _h: &[bool; CORNERS], out: &mut Demands) {
        for i in 0..CORNERS {
            let (on, f) = sky(&s.corners[i], self.c_sky_nspm);
            out[i] = match self.mode {
                SkyhookMode::OnOff => {
                    if on {
                        Demand::Max
                    } else {
                        Demand::Min
                    }
                }
                SkyhookMode::Continuous => Demand::Force(f),
            };
        }
    }
}

/// Groundhook (Valasek et al. 1997): damp the axle against the ground, on-off.
#[derive(Clone, Copy, Debug)]
pub struct Groundhook {
    /// Groundhook gain, N s/m (used by the continuous part of [`Hybrid`]; on-off here).
    pub c_ground_nspm: f64,
}

impl Groundhook {
    /// A groundhook controller.
    pub fn new(c_ground_nspm: f64) -> Self {
        Self { c_ground_nspm }
    }
}

impl Controller for Groundhook {
    fn name(&self) -> &str {
        "groundhook"
    }
    fn demand(&mut self, s: &Sensors, _d: &Dampers, _h: &[bool; CORNERS], out: &mut Demands) {
        for i in 0..CORNERS {
            let (on, _) = ground(&s.corners[i], self.c_ground_nspm);
            out[i] = if on { Demand::Max } else { Demand::Min };
        }
    }
}

/// Hybrid skyhook-groundhook (Ahmadian): wanted force
/// `G (alpha sigma_sky + (1 - alpha) sigma_ground)`, projected onto Omega.
#[derive(Clone, Copy, Debug)]
pub struct Hybrid {
    /// Gain G, N s/m.
    pub gain_nspm: f64,
    /// Skyhook weight alpha, 0..1.
    pub alpha: f64,
}

impl Hybrid {
    /// A hybrid controller.
    pub fn new(gain_nspm: f64, alpha: f64) -> Self {
        Self { gain_nspm, alpha: alpha.clamp(0.0, 1.0) }
    }
}

impl Controller for Hybrid {
    fn name(&self) -> &str {
        "hybrid"
    }
    fn demand(&mut self, s: &Sensors, _d: &Dampers, _h: &[bool; CORNERS], out: &mut Demands) {
        for i in 0..CORNERS {
            let (_, fs) = sky(&s.corners[i], self.gain_nspm);
            let (_, fg) = ground(&s.corners[i], self.gain_nspm);
            out[i] = Demand::Force(self.alpha * fs + (1.0 - self.alpha) * fg);
        }
    }
}
