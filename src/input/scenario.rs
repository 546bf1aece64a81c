//! Scenario files: what a run simulates (TOML, units in every key, unknown keys rejected).
//!
//! ```toml
//! duration_s = 12.0      # simulated time
//! settle_s = 4.0         # metrics start here
//! dt_s = 0.0005          # integration / physics step
//! [excitation]
//! kind = "sine"          # four-poster rig: road height under each wheel
//! amplitude_m = 0.05
//! frequency_hz = 2.25
//! phase_rad = [0.0, 3.14159265, -1.5707963, 1.5707963]   # FL, FR, RL, RR
//! ramp_s = 1.0           # amplitude fades in over this time (raised cosine); 0 = step start
//! [dampers]
//! front = "paper-sim"    # a shipped damper by name, or a file relative to the scenario
//! rear = "paper-sim"     # "stock" puts the passive stock damper on that axle
//! lag = true             # coil field lag on or off
//! lag_tau_s = 0.0075     # its time constant (default: the damper file's)
//! [controller]           # options of the controllers (all optional)
//! seat_mass = "diagonal" # or "exact": M_s of the wheel-load estimate
//! accel_filter_hz = 0.0  # low-pass on seat accelerations, 0 = off
//! [sensors]              # measurement noise and fault injection (all optional)
//! noise_accel_mps2 = 0.0
//! seed = 1
//! [metrics]
//! seat_x_m = 0.3         # seat point for a_w, ahead of the body's centre of mass
//! seat_y_m = 0.35        # and to the left
//! ```
//!
//! A road run has `kind = "road"`, `speed_mps` and an `[excitation.terrain]` table (see
//! [`terrain::TerrainSpec`]).

use std::path::{Path, PathBuf};

use mrd::control::{ControllerConfig, SeatMass, SkyhookMode};
use mrd::damper::{AnyDamper, DamperFile};
use serde::Deserialize;

/// A scenario that could not be read or did not pass its checks: one line naming file and key.
#[derive(Debug, thiserror::Error)]
#[error("{file}: {key}{message}")]
pub struct ScenarioError {
    /// The file.
    pub file: String,
    /// The key, formatted as "`key`: " (empty when the message names it).
    pub key: String,
    /// What is wrong.
    pub message: String,
}

impl ScenarioError {
    fn new(file: &str, key: &str, message: impl Into<String>) -> Self {
        Self {
            file: file.to_string(),
            key: if key.is_empty() {
                String::new()
            } else {
                format!("`{key}`: ")
            },
            message: message.into(),
        }
    }
}

#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
struct ScenarioToml {
    name: Option<String>,
    description: Option<String>,
    duration_s: f64,
    settle_s: f64,
    dt_s: f64,
    excitation: ExcitationToml,
    #[serde(default)]
    vehicle: VehicleToml,
    #[serde(default)]
    dampers: DampersToml,
    #[serde(default)]
    controller: ControllerToml,
    #[serde(default)]
    sensors: SensorsToml,
    #[serde(default)]
    metrics: MetricsToml,
    #[serde(default)]
    rapier: RapierToml,
    #[serde(default)]
    reference: ReferenceToml,
}

#[derive(Deserialize, Debug, Clone, Default)]
#[serde(deny_unknown_fields)]
struct ReferenceToml {
    integrator: Option<String>,
}

#[derive(Deserialize, Debug, Clone, Default)]
#[serde(deny_unknown_fields)]
struct RapierToml {
    solver_iterations: Option<usize>,
}

#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
struct ExcitationToml {
    kind: String,
    amplitude_m: Option<f64>,
    frequency_hz: Option<f64>,
    phase_rad: Option<Vec<f64>>,
    ramp_s: Option<f64>,
    speed_mps: Option<f64>,
    terrain: Option<toml::Table>,
}

#[derive(Deserialize, Debug, Clone, Default)]
#[serde(deny_unknown_fields)]
struct VehicleToml {
    urdf: Option<String>,
}

#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
struct DampersToml {
    #[serde(default = "paper_sim")]
    front: String,
    #[serde(default = "paper_sim")]
    rear: String,
    #[serde(default = "yes")]
    lag: bool,
    lag_tau_s: Option<f64>,
}

fn paper_sim() -> String {
    "paper-sim".into()
}
fn yes() -> bool {
    true
}

impl Default for DampersToml {
    fn default() -> Self {
        Self {
            front: paper_sim(),
            rear: paper_sim(),
            lag: true,
            lag_tau_s: None,
        }
    }
}

#[derive(Deserialize, Debug, Clone, Default)]
#[serde(deny_unknown_fields)]
struct ControllerToml {
    seat_mass: Option<String>,
    accel_filter_hz: Option<f64>,
    passive_c_nspm: Option<f64>,
    skyhook_c_nspm: Option<f64>,
    skyhook_mode: Option<String>,
    groundhook_c_nspm: Option<f64>,
    hybrid_c_nspm: Option<f64>,
    hybrid_alpha: Option<f64>,
    lq_force_weight: Option<f64>,
    lq_comfort_weight: Option<f64>,
    lq_rear_preview: Option<bool>,
    lq_preview_s: Option<f64>,
    lq_road_gd_n0_m3: Option<f64>,
    lq_road_cutoff_cpm: Option<f64>,
    mpc_block_steps: Option<usize>,
    mpc_horizon: Option<usize>,
    mpc_constrained_blocks: Option<usize>,
}

#[derive(Deserialize, Debug, Clone, Default)]
#[serde(deny_unknown_fields)]
struct SensorsToml {
    noise_velocity_mps: Option<f64>,
    noise_accel_mps2: Option<f64>,
    noise_force_n: Option<f64>,
    noise_deflection_m: Option<f64>,
    look_ahead_m: Option<f64>,
    look_ahead_noise_m: Option<f64>,
    seed: Option<u64>,
    fault_corner: Option<String>,
    fault_from_s: Option<f64>,
}

#[derive(Deserialize, Debug, Clone, Default)]
#[serde(deny_unknown_fields)]
struct MetricsToml {
    seat_x_m: Option<f64>,
    seat_y_m: Option<f64>,
}

/// How the road moves under the wheels.
#[derive(Clone, Debug)]
pub enum Excitation {
    /// Four-poster rig: `zeta_i = A sin(2 pi f t + phase_i)`, faded in over `ramp_s`.
    Sine {
        /// Amplitude, m.
        amplitude_m: f64,
        /// Frequency, Hz.
        frequency_hz: f64,
        /// Phase per wheel FL FR RL RR, rad.
        phase_rad: [f64; 4],
        /// Fade-in time, s.
        ramp_s: f64,
    },
    /// A road profile driven at a constant speed.
    Road {
        /// Forward speed, m/s.
        speed_mps: f64,
        /// The terrain's description.
        terrain: terrain::TerrainSpec,
    },
}

/// The most physics steps a scenario may ask for (`duration_s / dt_s`).
pub const MAX_STEPS: f64 = 1e10;
/// The finest step a scenario may ask for, s.
pub const MIN_DT_S: f64 = 1e-6;

pub use mrd::suspension::SensorNoise;

/// A checked scenario.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// Where it came from (for messages and the summary).
    pub source: String,
    /// Name.
    pub name: String,
    /// Description.
    pub description: String,
    /// Simulated time, s.
    pub duration_s: f64,
    /// Metrics start here, s.
    pub settle_s: f64,
    /// Integration / physics step, s.
    pub dt_s: f64,
    /// The road.
    pub excitation: Excitation,
    /// URDF of the vehicle, if the scenario names one (else the built-in `assets/honker.urdf`).
    pub urdf: Option<PathBuf>,
    /// Front and rear damper laws (MR or stock).
    pub dampers: [AnyDamper; 2],
    /// Names of the front and rear dampers.
    pub damper_names: [String; 2],
    /// Coil lag on.
    pub lag: bool,
    /// Coil lag time constant, s.
    pub lag_tau_s: f64,
    /// Controller options.
    pub controller: ControllerConfig,
    /// Sensor noise and faults.
    pub noise: SensorNoise,
    /// Seat point for a_w: ahead of the centre of mass, m.
    pub seat_x_m: f64,
    /// Seat point: left of the centre plane, m.
    pub seat_y_m: f64,
    /// rapier solver iterations per step (`[rapier] solver_iterations`, default 1).
    pub rapier_solver_iterations: usize,
    /// How the reference model steps (`[reference] integrator`, `"exact"` or `"rk4"`, default
    /// exact).
    pub reference_integrator: crate::reference::Integrator,
}

/// The paper's case, embedded so that the main job needs no file.
pub const PAPER_SCENARIO: &str = include_str!("../../assets/scenarios/paper.toml");

/// Load a damper by shipped name or by path (relative to `base`).
pub fn load_damper(spec: &str, base: &Path) -> Result<DamperFile, String> {
    // The shipped names are the core's list (`mrd::damper::SHIPPED`); anything else is a file.
    if mrd::damper::SHIPPED.iter().any(|(n, _)| *n == spec) {
        return DamperFile::named_or_file(spec).map_err(|e| e.to_string());
    }
    DamperFile::load(base.join(spec)).map_err(|e| e.to_string())
}

/// `[controller] include = "FILE"`: the keys of FILE's `[controller]` table (a `honker tune`
/// result, relative to the scenario), under the scenario's own keys. The scenario's text with them
/// merged in, or `None` when it includes nothing.
fn include_controller(
    file: &str,
    text: &str,
    base: &Path,
) -> Result<Option<String>, ScenarioError> {
    let Ok(mut table) = toml::from_str::<toml::Table>(text) else {
        return Ok(None); // the typed parse reports the error with its line
    };
    let Some(toml::Value::Table(ctrl)) = table.get_mut("controller") else {
        return Ok(None);
    };
    let Some(inc) = ctrl.remove("include") else {
        return Ok(None);
    };
    let key = "controller.include";
    let name = inc
        .as_str()
        .ok_or_else(|| ScenarioError::new(file, key, "expected a file name".to_string()))?;
    let path = base.join(name);
    let inc_text = std::fs::read_to_string(&path)
        .map_err(|e| ScenarioError::new(file, key, format!("{}: {e}", path.display())))?;
    let inc_table: toml::Table = toml::from_str(&inc_text).map_err(|e| {
        ScenarioError::new(file, key, format!("{}: {}", path.display(), e.message()))
    })?;
    let Some(toml::Value::Table(extra)) = inc_table.get("controller") else {
        return Err(ScenarioError::new(
            file,
            key,
            format!("{}: no [controller] table", path.display()),
        ));
    };
    for (k, v) in extra {
        if k == "include" {
            return Err(ScenarioError::new(
                file,
                key,
                format!("{}: includes do not nest", path.display()),
            ));
        }
        ctrl.entry(k.clone()).or_insert_with(|| v.clone());
    }
    toml::to_string(&table)
        .map(Some)
        .map_err(|e| ScenarioError::new(file, key, e.to_string()))
}

/// Set a dotted key (`dampers.lag`) in a TOML table, making the tables on the way.
pub fn set_path(t: &mut toml::Table, path: &str, v: toml::Value) -> Result<(), String> {
    let parts: Vec<&str> = path.split('.').collect();
    let mut cur = t;
    for p in &parts[..parts.len() - 1] {
        cur = cur
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .ok_or_else(|| format!("`{p}` is not a table"))?;
    }
    cur.insert(parts[parts.len() - 1].to_string(), v);
    Ok(())
}

/// A command line's `--set KEY=VALUE`: the key dotted, the value a TOML value (a bare word is
/// taken as a string).
pub fn parse_set(s: &str) -> Result<(String, toml::Value), String> {
    let (k, v) = s
        .split_once('=')
        .ok_or_else(|| format!("--set `{s}`: expected KEY=VALUE"))?;
    let (k, v) = (k.trim(), v.trim());
    if k.is_empty() || k.split('.').any(|p| p.is_empty()) {
        return Err(format!("--set `{s}`: empty key"));
    }
    let value = toml::from_str::<toml::Table>(&format!("v = {v}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(v.to_string()));
    Ok((k.to_string(), value))
}

impl Scenario {
    /// Read a scenario file, set the given keys (as `--set` does), and check it.
    pub fn load_with(
        path: impl AsRef<Path>,
        sets: &[(String, toml::Value)],
    ) -> Result<Self, ScenarioError> {
        if sets.is_empty() {
            return Self::load(path);
        }
        let path = path.as_ref();
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| ScenarioError::new(&shown, "", format!("cannot read: {e}")))?;
        let mut table: toml::Table = toml::from_str(&text)
            .map_err(|e| ScenarioError::new(&shown, "", mrd::damper::toml_message(&text, &e)))?;
        for (k, v) in sets {
            set_path(&mut table, k, v.clone()).map_err(|e| ScenarioError::new(&shown, k, e))?;
        }
        let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        let text =
            toml::to_string(&table).map_err(|e| ScenarioError::new(&shown, "", e.to_string()))?;
        Self::parse(&shown, &text, &base)
    }

    /// Read and check a scenario file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ScenarioError> {
        let path = path.as_ref();
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| ScenarioError::new(&shown, "", format!("cannot read: {e}")))?;
        let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        Self::parse(&shown, &text, &base)
    }

    /// The paper's case (embedded `assets/scenarios/paper.toml`).
    pub fn paper() -> Self {
        let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios");
        Self::parse("assets/scenarios/paper.toml", PAPER_SCENARIO, &base)
            .expect("the embedded paper scenario is valid")
    }

    /// Check a scenario's text; `file` names it in errors, `base` resolves relative paths.
    pub fn parse(file: &str, text: &str, base: &Path) -> Result<Self, ScenarioError> {
        let err = |key: &str, msg: String| ScenarioError::new(file, key, msg);
        let included = include_controller(file, text, base)?;
        let text = included.as_deref().unwrap_or(text);
        let raw: ScenarioToml = toml::from_str(text)
            .map_err(|e| ScenarioError::new(file, "", mrd::damper::toml_message(text, &e)))?;
        let positive = |key: &str, v: f64| -> Result<f64, ScenarioError> {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(err(key, format!("must be a positive number, found {v}")))
            }
        };
        let non_negative = |key: &str, v: f64| -> Result<f64, ScenarioError> {
            if v.is_finite() && v >= 0.0 {
                Ok(v)
            } else {
                Err(err(key, format!("must be a number >= 0, found {v}")))
            }
        };
        // A number above its physical range, checked with the others before any work.
        let at_most = |key: &str, v: f64, max: f64, why: &str| -> Result<f64, ScenarioError> {
            if v <= max {
                Ok(v)
            } else {
                Err(err(key, format!("{v:?} is above {max:?} ({why})")))
            }
        };
        let duration_s = positive("duration_s", raw.duration_s)?;
        let dt_s = positive("dt_s", raw.dt_s)?;
        if dt_s < MIN_DT_S {
            return Err(err(
                "dt_s",
                format!(
                    "{dt_s:?} s is below {MIN_DT_S:?} s (1 MHz; no mode of the vehicle needs it)"
                ),
            ));
        }
        let steps = duration_s / dt_s;
        if steps > MAX_STEPS {
            return Err(err(
                "duration_s",
                format!(
                    "{duration_s:?} s at dt_s = {dt_s:?} s is {steps:.3e} steps, above the limit of \
                     {MAX_STEPS:.0e} (some forty minutes of the whole loop); shorten duration_s or \
                     lengthen dt_s"
                ),
            ));
        }
        if dt_s > 0.01 {
            return Err(err(
                "dt_s",
                format!("{dt_s} s is too coarse for the tyre mode (at most 0.01 s)"),
            ));
        }
        if dt_s >= duration_s {
            return Err(err(
                "dt_s",
                format!("{dt_s} s is not below duration_s = {duration_s} s"),
            ));
        }
        let settle_s = non_negative("settle_s", raw.settle_s)?;
        if settle_s >= duration_s {
            return Err(err(
                "settle_s",
                format!("{settle_s} s is not before duration_s = {duration_s} s"),
            ));
        }
        let ex = &raw.excitation;
        let excitation = match ex.kind.as_str() {
            "sine" => {
                if ex.speed_mps.is_some() || ex.terrain.is_some() {
                    let key = if ex.speed_mps.is_some() {
                        "excitation.speed_mps"
                    } else {
                        "excitation.terrain"
                    };
                    return Err(err(key, "belongs to kind = \"road\", not \"sine\"".into()));
                }
                let amplitude_m = at_most(
                    "excitation.amplitude_m",
                    non_negative(
                        "excitation.amplitude_m",
                        ex.amplitude_m
                            .ok_or_else(|| err("excitation.amplitude_m", "missing".into()))?,
                    )?,
                    1.0,
                    "a rig's stroke, m",
                )?;
                let frequency_hz = positive(
                    "excitation.frequency_hz",
                    ex.frequency_hz
                        .ok_or_else(|| err("excitation.frequency_hz", "missing".into()))?,
                )?;
                if frequency_hz > 0.25 / dt_s {
                    return Err(err(
                        "excitation.frequency_hz",
                        format!(
                            "{frequency_hz} Hz needs a step below {} s",
                            0.25 / frequency_hz
                        ),
                    ));
                }
                let phase = ex.phase_rad.clone().unwrap_or(vec![0.0; 4]);
                if phase.len() != 4 {
                    return Err(err(
                        "excitation.phase_rad",
                        format!("needs 4 phases (FL, FR, RL, RR), found {}", phase.len()),
                    ));
                }
                if let Some(p) = phase.iter().find(|p| !p.is_finite()) {
                    return Err(err(
                        "excitation.phase_rad",
                        format!("not a finite phase: {p}"),
                    ));
                }
                let ramp_s = non_negative("excitation.ramp_s", ex.ramp_s.unwrap_or(1.0))?;
                Excitation::Sine {
                    amplitude_m,
                    frequency_hz,
                    phase_rad: [phase[0], phase[1], phase[2], phase[3]],
                    ramp_s,
                }
            }
            "road" => {
                for (key, present) in [
                    ("excitation.amplitude_m", ex.amplitude_m.is_some()),
                    ("excitation.frequency_hz", ex.frequency_hz.is_some()),
                    ("excitation.phase_rad", ex.phase_rad.is_some()),
                ] {
                    if present {
                        return Err(err(key, "belongs to kind = \"sine\", not \"road\"".into()));
                    }
                }
                let speed_mps = positive(
                    "excitation.speed_mps",
                    ex.speed_mps
                        .ok_or_else(|| err("excitation.speed_mps", "missing".into()))?,
                )?;
                let table = ex.terrain.clone().ok_or_else(|| {
                    err(
                        "excitation.terrain",
                        "missing (a [excitation.terrain] table)".into(),
                    )
                })?;
                let terrain = terrain::TerrainSpec::from_table(&table, base)
                    .map_err(|(key, msg)| err(&format!("excitation.terrain.{key}"), msg))?;
                Excitation::Road { speed_mps, terrain }
            }
            other => {
                return Err(err(
                    "excitation.kind",
                    format!("unknown kind `{other}` (known: sine, road)"),
                ))
            }
        };
        let d = &raw.dampers;
        let front = load_damper(&d.front, base).map_err(|e| err("dampers.front", e))?;
        let rear = load_damper(&d.rear, base).map_err(|e| err("dampers.rear", e))?;
        let lag_tau_s = match d.lag_tau_s {
            Some(t) => non_negative("dampers.lag_tau_s", t)?,
            None => front.lag_tau_s,
        };
        let c = &raw.controller;
        let mut controller = ControllerConfig::default();
        if let Some(m) = &c.seat_mass {
            controller.wheel_load.seat_mass = match m.as_str() {
                "diagonal" => SeatMass::Diagonal,
                "exact" => SeatMass::Exact,
                other => {
                    return Err(err(
                        "controller.seat_mass",
                        format!("unknown `{other}` (known: diagonal, exact)"),
                    ))
                }
            };
        }
        if let Some(v) = c.accel_filter_hz {
            controller.wheel_load.accel_filter_hz = non_negative("controller.accel_filter_hz", v)?;
        }
        for (key, val, slot) in [
            (
                "controller.passive_c_nspm",
                c.passive_c_nspm,
                &mut controller.passive_c_nspm,
            ),
            (
                "controller.skyhook_c_nspm",
                c.skyhook_c_nspm,
                &mut controller.skyhook_c_nspm,
            ),
            (
                "controller.groundhook_c_nspm",
                c.groundhook_c_nspm,
                &mut controller.groundhook_c_nspm,
            ),
            (
                "controller.hybrid_c_nspm",
                c.hybrid_c_nspm,
                &mut controller.hybrid_c_nspm,
            ),
        ] {
            if let Some(v) = val {
                *slot = at_most(
                    key,
                    non_negative(key, v)?,
                    1e6,
                    "a damping coefficient, N s/m",
                )?;
            }
        }
        if let Some(a) = c.hybrid_alpha {
            if !(0.0..=1.0).contains(&a) {
                return Err(err(
                    "controller.hybrid_alpha",
                    format!("must be inside [0, 1], found {a}"),
                ));
            }
            controller.hybrid_alpha = a;
        }
        if let Some(m) = &c.skyhook_mode {
            controller.skyhook_mode = match m.as_str() {
                "on-off" => SkyhookMode::OnOff,
                "continuous" => SkyhookMode::Continuous,
                other => {
                    return Err(err(
                        "controller.skyhook_mode",
                        format!("unknown `{other}` (known: on-off, continuous)"),
                    ))
                }
            };
        }
        let s = &raw.sensors;
        let nn = |key: &str, v: Option<f64>| non_negative(key, v.unwrap_or(0.0));
        let fault_corner = match &s.fault_corner {
            None => None,
            Some(n) => Some(
                mrd::control::CORNER_NAMES
                    .iter()
                    .position(|c| c == n)
                    .ok_or_else(|| {
                        err(
                            "sensors.fault_corner",
                            format!("unknown corner `{n}` (FL, FR, RL, RR)"),
                        )
                    })?,
            ),
        };
        let bounded = |key: &str, v: Option<f64>, max: f64, why: &str| {
            nn(key, v).and_then(|x| at_most(key, x, max, why))
        };
        let noise = SensorNoise {
            velocity_mps: bounded(
                "sensors.noise_velocity_mps",
                s.noise_velocity_mps,
                10.0,
                "a velocity noise, m/s",
            )?,
            accel_mps2: bounded(
                "sensors.noise_accel_mps2",
                s.noise_accel_mps2,
                1000.0,
                "an accelerometer noise, m/s^2",
            )?,
            force_n: bounded(
                "sensors.noise_force_n",
                s.noise_force_n,
                1e5,
                "a force noise, N",
            )?,
            deflection_m: bounded(
                "sensors.noise_deflection_m",
                s.noise_deflection_m,
                1.0,
                "a deflection noise, m",
            )?,
            seed: s.seed.unwrap_or(1),
            fault_corner,
            fault_from_s: nn("sensors.fault_from_s", s.fault_from_s)?,
            look_ahead_m: nn("sensors.look_ahead_m", s.look_ahead_m)?,
            look_ahead_noise_m: bounded(
                "sensors.look_ahead_noise_m",
                s.look_ahead_noise_m,
                1.0,
                "a road sensor's noise, m",
            )?,
        };
        if noise.look_ahead_m > 0.0 && !matches!(excitation, Excitation::Road { .. }) {
            return Err(err(
                "sensors.look_ahead_m",
                "a look-ahead road sensor needs a road (`excitation.kind = \"road\"`)".into(),
            ));
        }
        if noise.look_ahead_m > 100.0 {
            return Err(err(
                "sensors.look_ahead_m",
                format!("must be at most 100 m, found {}", noise.look_ahead_m),
            ));
        }
        // clipped-lq: designed for this scenario's step, lag and speed (the vehicle is filled in
        // when the controller is built, from the URDF).
        let lq = &mut controller.lq;
        lq.dt_s = dt_s;
        lq.lag_tau_s = if d.lag { lag_tau_s } else { 0.0 };
        if let Excitation::Road { speed_mps, .. } = &excitation {
            lq.speed_mps = *speed_mps;
            lq.rear_preview = true;
        }
        if let Some(v) = c.lq_rear_preview {
            lq.rear_preview = v;
        }
        for (key, val, slot) in [
            (
                "controller.lq_force_weight",
                c.lq_force_weight,
                &mut lq.force_weight,
            ),
            (
                "controller.lq_road_gd_n0_m3",
                c.lq_road_gd_n0_m3,
                &mut lq.noise.road_gd_n0_m3,
            ),
            (
                "controller.lq_road_cutoff_cpm",
                c.lq_road_cutoff_cpm,
                &mut lq.road_cutoff_cpm,
            ),
        ] {
            if let Some(v) = val {
                *slot = positive(key, v)?;
            }
        }
        if let Some(v) = c.lq_comfort_weight {
            lq.comfort_weight = non_negative("controller.lq_comfort_weight", v)?;
        }
        if let Some(v) = c.lq_preview_s {
            lq.preview_s = non_negative("controller.lq_preview_s", v)?;
        }
        for (key, val, slot) in [
            (
                "controller.mpc_block_steps",
                c.mpc_block_steps,
                &mut controller.mpc_block_steps,
            ),
            (
                "controller.mpc_horizon",
                c.mpc_horizon,
                &mut controller.mpc_horizon,
            ),
            (
                "controller.mpc_constrained_blocks",
                c.mpc_constrained_blocks,
                &mut controller.mpc_constrained_blocks,
            ),
        ] {
            if let Some(v) = val {
                if !(1..=1000).contains(&v) {
                    return Err(err(key, format!("must be between 1 and 1000, found {v}")));
                }
                *slot = v;
            }
        }
        let lq = &mut controller.lq;
        lq.look_ahead_m = noise.look_ahead_m;
        // The estimator expects at least the sensors' own noise.
        lq.noise.deflection_m = lq.noise.deflection_m.max(noise.deflection_m);
        lq.noise.velocity_mps = lq.noise.velocity_mps.max(noise.velocity_mps);
        lq.noise.accel_mps2 = lq.noise.accel_mps2.max(noise.accel_mps2);
        let seat_x_m = raw.metrics.seat_x_m.unwrap_or(0.3);
        let seat_y_m = raw.metrics.seat_y_m.unwrap_or(0.35);
        for (key, v) in [
            ("metrics.seat_x_m", seat_x_m),
            ("metrics.seat_y_m", seat_y_m),
        ] {
            if !v.is_finite() || v.abs() > 10.0 {
                return Err(err(
                    key,
                    format!("must be a finite number within 10 m, found {v}"),
                ));
            }
        }
        controller.lq.seat_m = [seat_x_m, seat_y_m];
        Ok(Scenario {
            source: file.to_string(),
            name: raw.name.unwrap_or_else(|| {
                Path::new(file)
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default()
            }),
            description: raw.description.unwrap_or_default(),
            duration_s,
            settle_s,
            dt_s,
            excitation,
            urdf: raw.vehicle.urdf.map(|u| base.join(u)),
            damper_names: [front.name.clone(), rear.name.clone()],
            dampers: [front.law, rear.law],
            lag: d.lag,
            lag_tau_s,
            controller,
            noise,
            seat_x_m,
            seat_y_m,
            rapier_solver_iterations: match raw.rapier.solver_iterations {
                Some(0) => {
                    return Err(err("rapier.solver_iterations", "must be at least 1".into()))
                }
                Some(n) => n,
                None => 1,
            },
            reference_integrator: match raw.reference.integrator.as_deref() {
                None => crate::reference::Integrator::default(),
                Some(name) => crate::reference::Integrator::from_name(name).ok_or_else(|| {
                    err(
                        "reference.integrator",
                        format!(
                            "unknown integrator `{name}` (known: {})",
                            crate::reference::Integrator::NAMES.join(", ")
                        ),
                    )
                })?,
            },
        })
    }
}
