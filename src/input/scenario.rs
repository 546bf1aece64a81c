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
//! [plant]                # the vehicle simulated, off the one the controllers are designed for
//! command_delay_s = 0.0  # sensing to command: the coils get each command this much later
//! body_mass_scale = 1.0  # body mass and inertias (reference model only)
//! tyre_rate_scale = 1.0  # tyre vertical rate (reference model only)
//! damper_force_scale = 1.0  # every damper's force against its law
//! [damper_faults]        # damper-failure detection (mrd::monitor; all optional)
//! monitor = true         # watch the body's momentum balance for a failed damper
//! inject_corner = "FL"   # and make one fail: "coil" (no field) or "oil" (no force)
//! inject_kind = "coil"
//! inject_from_s = 20.0
//! [vehicle]
//! urdf = "my.urdf"       # the vehicle (default: the shipped Honker)
//! leaf_friction_n = 400.0      # interleaf friction of all four leaf springs (default: the
//! leaf_friction_decay_m = 0.005 # URDF's, none in the shipped one; mrd::leaf_spring)
//! [drive]                # a manoeuvre on a road, steered (bevy model only; see
//! manoeuvre = "slalom"   # honker::model::manoeuvre for its keys)
//! ```
//!
//! A road run has `kind = "road"`, `speed_mps` and an `[excitation.terrain]` table (see
//! [`terrain::TerrainSpec`]).

use std::path::{Path, PathBuf};

use fieldcheck::check::num;
use fieldcheck::{FieldError, Fields};
use mrd::control::{ControllerConfig, SeatMass, SkyhookMode};
use mrd::damper::{AnyDamper, DamperFile};
use serde::Deserialize;
use terrain::spec::TerrainToml;

/// A scenario that could not be read or did not pass its checks: one line naming file and key.
pub type ScenarioError = FieldError;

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
    #[serde(default)]
    damper_faults: DamperFaultsToml,
    #[serde(default)]
    plant: PlantToml,
    drive: Option<DriveToml>,
}

#[derive(Deserialize, Debug, Clone, Default)]
#[serde(deny_unknown_fields)]
struct DriveToml {
    manoeuvre: String,
    speed_mps: Option<f64>,
    start_m: Option<f64>,
    amplitude_m: Option<f64>,
    spacing_m: Option<f64>,
    length_m: Option<f64>,
    radius_m: Option<f64>,
}

impl DriveToml {
    /// A manoeuvre on a road, inside the road's heightfield (the path and the half track with
    /// half a metre to spare), at 0.5 to 40 m/s.
    fn validate(
        &self,
        f: &Fields,
        excitation: &Excitation,
        duration_s: f64,
    ) -> Result<crate::model::manoeuvre::Drive, ScenarioError> {
        use crate::model::manoeuvre::{Drive, Manoeuvre};
        let Excitation::Road { speed_mps, terrain } = excitation else {
            return Err(f.err("", "a manoeuvre needs a road (`excitation.kind = \"road\"`)"));
        };
        let speed_mps =
            f.within("speed_mps", self.speed_mps.unwrap_or(*speed_mps), 0.5, 40.0, "m/s")?;
        let start_m = f.within("start_m", self.start_m.unwrap_or(20.0), 0.0, 1e6, "m")?;
        let length = |key: &str, v: Option<f64>, default: f64| {
            f.within(key, v.unwrap_or(default), 1.0, 1e4, "m")
        };
        let amplitude =
            || f.within("amplitude_m", self.amplitude_m.unwrap_or(1.0), -50.0, 50.0, "m");
        let i = f.one_of("manoeuvre", "manoeuvre", &self.manoeuvre, &Manoeuvre::NAMES)?;
        let manoeuvre = match Manoeuvre::NAMES[i] {
            "straight" => Manoeuvre::Straight,
            "slalom" => Manoeuvre::Slalom {
                start_m,
                amplitude_m: amplitude()?,
                spacing_m: length("spacing_m", self.spacing_m, 18.0)?,
            },
            "lane-change" => Manoeuvre::LaneChange {
                start_m,
                amplitude_m: amplitude()?,
                length_m: length("length_m", self.length_m, 25.0)?,
            },
            _ => Manoeuvre::Circle { start_m, radius_m: length("radius_m", self.radius_m, 30.0)? },
        };
        let (lateral, _) = manoeuvre.extent_m(speed_mps * duration_s);
        // Half a track and half a metre beside the path (the Honker's track is 1.63 m).
        let need = 2.0 * (lateral + 0.815 + 0.5);
        if terrain.width_m < need {
            let key = if matches!(manoeuvre, Manoeuvre::Circle { .. }) {
                "radius_m"
            } else {
                "amplitude_m"
            };
            return Err(f.err(
                key,
                format!(
                    "the path needs a heightfield {} m wide, but `excitation.terrain.width_m` is {} m",
                    num((need * 10.0).ceil() / 10.0),
                    num(terrain.width_m)
                ),
            ));
        }
        Ok(Drive { manoeuvre, speed_mps })
    }
}

#[derive(Deserialize, Debug, Clone, Default)]
#[serde(deny_unknown_fields)]
struct PlantToml {
    command_delay_s: Option<f64>,
    body_mass_scale: Option<f64>,
    tyre_rate_scale: Option<f64>,
    damper_force_scale: Option<f64>,
}

/// How the vehicle simulated departs from the one its controllers are designed for (scenario
/// table `[plant]`): the robustness studies' knobs. The controllers are always designed on the
/// nominal vehicle and dampers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantDeparture {
    /// Pure delay from sensing to command, s: each step's commanded currents reach the coils
    /// this much later (whole steps).
    pub command_delay_s: f64,
    /// Body mass and roll and pitch inertias against nominal (dimensionless; a payload spread
    /// like the body's own mass).
    pub body_mass_scale: f64,
    /// Tyre vertical rate against nominal (dimensionless).
    pub tyre_rate_scale: f64,
    /// Every damper's force against what its law (the controllers' model of it) gives
    /// (dimensionless).
    pub damper_force_scale: f64,
}

impl Default for PlantDeparture {
    fn default() -> Self {
        Self {
            command_delay_s: 0.0,
            body_mass_scale: 1.0,
            tyre_rate_scale: 1.0,
            damper_force_scale: 1.0,
        }
    }
}

impl PlantDeparture {
    /// The vehicle simulated, from the nominal one `p`.
    pub fn vehicle(
        &self,
        p: &crate::model::params::VehicleParams,
    ) -> crate::model::params::VehicleParams {
        let mut v = *p;
        v.body_mass_kg *= self.body_mass_scale;
        v.body_roll_inertia_kgm2 *= self.body_mass_scale;
        v.body_pitch_inertia_kgm2 *= self.body_mass_scale;
        for k in v.tyre_rate_npm.iter_mut() {
            *k *= self.tyre_rate_scale;
        }
        v
    }

    /// Whether the vehicle's own parameters differ from nominal (which only the reference model
    /// simulates).
    pub fn changes_the_vehicle(&self) -> bool {
        self.body_mass_scale != 1.0 || self.tyre_rate_scale != 1.0
    }

    /// The command delay in whole steps of `dt_s` (s).
    pub fn delay_steps(&self, dt_s: f64) -> usize {
        (self.command_delay_s / dt_s).round() as usize
    }
}

impl PlantToml {
    fn validate(&self, f: &Fields) -> Result<PlantDeparture, ScenarioError> {
        let d = PlantDeparture::default();
        let scale = |key: &str, v: Option<f64>, nominal: f64| match v {
            Some(x) => f.within(key, x, 0.5, 2.0, ""),
            None => Ok(nominal),
        };
        Ok(PlantDeparture {
            command_delay_s: match self.command_delay_s {
                Some(x) => f.within("command_delay_s", x, 0.0, 0.5, "s")?,
                None => d.command_delay_s,
            },
            body_mass_scale: scale("body_mass_scale", self.body_mass_scale, 1.0)?,
            tyre_rate_scale: scale("tyre_rate_scale", self.tyre_rate_scale, 1.0)?,
            damper_force_scale: scale("damper_force_scale", self.damper_force_scale, 1.0)?,
        })
    }
}

#[derive(Deserialize, Debug, Clone, Default)]
#[serde(deny_unknown_fields)]
struct DamperFaultsToml {
    monitor: Option<bool>,
    inject_corner: Option<String>,
    inject_kind: Option<String>,
    inject_from_s: Option<f64>,
}

impl DamperFaultsToml {
    /// The monitor switch and an injected failure: a corner, a kind and a time inside the run,
    /// all three or none.
    fn validate(
        &self,
        f: &Fields,
        duration_s: f64,
    ) -> Result<(bool, Option<mrd::monitor::InjectedFailure>), ScenarioError> {
        let injected = match (&self.inject_corner, &self.inject_kind, self.inject_from_s) {
            (None, None, None) => None,
            (Some(c), Some(k), Some(t)) => {
                let corner = f.one_of("inject_corner", "corner", c, &mrd::control::CORNER_NAMES)?;
                let kind = match f.one_of(
                    "inject_kind",
                    "failure",
                    k,
                    &mrd::monitor::DamperFailure::NAMES,
                )? {
                    0 => mrd::monitor::DamperFailure::Coil,
                    _ => mrd::monitor::DamperFailure::Oil,
                };
                let from_s = f.within("inject_from_s", t, 0.0, duration_s, "s")?;
                Some(mrd::monitor::InjectedFailure { corner, kind, from_s })
            }
            _ => {
                return Err(f.err(
                    "inject_corner",
                    "an injected failure needs inject_corner, inject_kind and inject_from_s",
                ))
            }
        };
        Ok((self.monitor.unwrap_or(false), injected))
    }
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
    terrain: Option<TerrainToml>,
}

#[derive(Deserialize, Debug, Clone, Default)]
#[serde(deny_unknown_fields)]
struct VehicleToml {
    urdf: Option<String>,
    leaf_friction_n: Option<f64>,
    leaf_friction_decay_m: Option<f64>,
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
        Self { front: paper_sim(), rear: paper_sim(), lag: true, lag_tau_s: None }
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
    nmpc_step_steps: Option<usize>,
    nmpc_horizon_s: Option<f64>,
    nmpc_iterations: Option<usize>,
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
/// The most rapier solver iterations a scenario may ask for.
pub const MAX_SOLVER_ITERATIONS: usize = 100;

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
    pub reference_integrator: crate::model::reference::Integrator,
    /// The damper-failure monitor on (`[damper_faults] monitor`, default off).
    pub damper_monitor: bool,
    /// A damper failure injected into the run (`[damper_faults] inject_corner`, `inject_kind` =
    /// `"coil"` or `"oil"`, `inject_from_s`).
    pub injected_failure: Option<mrd::monitor::InjectedFailure>,
    /// How the vehicle simulated departs from the one the controllers are designed for.
    pub plant: PlantDeparture,
    /// The command series `--controller replay` plays (`--commands FILE`); none from a
    /// scenario file.
    pub commands: Option<std::sync::Arc<mrd::control::CommandSeries>>,
    /// Interleaf friction in all four leaf springs, `[friction N, decay length m]`
    /// (`[vehicle] leaf_friction_n`, `leaf_friction_decay_m`; `None`: the URDF's).
    pub leaf_friction: Option<(f64, f64)>,
    /// A manoeuvre driven with steering and a held speed (`[drive]`; the bevy model only).
    pub drive: Option<crate::model::manoeuvre::Drive>,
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
        .ok_or_else(|| FieldError::new(file, key, "expected a file name".to_string()))?;
    let path = base.join(name);
    let inc_text = std::fs::read_to_string(&path)
        .map_err(|e| FieldError::new(file, key, format!("{}: {e}", path.display())))?;
    let inc_table: toml::Table = toml::from_str(&inc_text)
        .map_err(|e| FieldError::new(file, key, format!("{}: {}", path.display(), e.message())))?;
    let Some(toml::Value::Table(extra)) = inc_table.get("controller") else {
        return Err(FieldError::new(
            file,
            key,
            format!("{}: no [controller] table", path.display()),
        ));
    };
    for (k, v) in extra {
        if k == "include" {
            return Err(FieldError::new(
                file,
                key,
                format!("{}: includes do not nest", path.display()),
            ));
        }
        ctrl.entry(k.clone()).or_insert_with(|| v.clone());
    }
    toml::to_string(&table).map(Some).map_err(|e| FieldError::new(file, key, e.to_string()))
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
    let (k, v) = s.split_once('=').ok_or_else(|| format!("--set `{s}`: expected KEY=VALUE"))?;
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
        let text = fieldcheck::read_text(path)?;
        let mut table: toml::Table = fieldcheck::from_toml(&shown, &text)?;
        for (k, v) in sets {
            set_path(&mut table, k, v.clone()).map_err(|e| FieldError::new(&shown, k, e))?;
        }
        let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        Self::parse_edited(&shown, &table, &base)
    }

    /// Check a scenario's table as edited (by `--set` or a sweep's varied keys) from the file
    /// `file`: its errors name no line, as the edited text's lines are not the file's.
    pub fn parse_edited(
        file: &str,
        table: &toml::Table,
        base: &Path,
    ) -> Result<Self, ScenarioError> {
        let text = toml::to_string(table).map_err(|e| FieldError::whole(file, e.to_string()))?;
        Self::parse(file, &text, base).map_err(fieldcheck::without_line)
    }

    /// Read and check a scenario file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ScenarioError> {
        let path = path.as_ref();
        let text = fieldcheck::read_text(path)?;
        let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        Self::parse(&path.display().to_string(), &text, &base)
    }

    /// The physics steps a run of this scenario takes: `duration_s / dt_s`, rounded.
    pub fn steps(&self) -> u64 {
        (self.duration_s / self.dt_s).round() as u64
    }

    /// The paper's case (embedded `assets/scenarios/paper.toml`).
    pub fn paper() -> Self {
        let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios");
        Self::parse("assets/scenarios/paper.toml", PAPER_SCENARIO, &base)
            .expect("the embedded paper scenario is valid")
    }

    /// Check a scenario's text; `file` names it in errors, `base` resolves relative paths.
    pub fn parse(file: &str, text: &str, base: &Path) -> Result<Self, ScenarioError> {
        let included = include_controller(file, text, base)?;
        let text = included.as_deref().unwrap_or(text);
        let raw: ScenarioToml = fieldcheck::from_toml(file, text)?;
        raw.validate(&Fields::new(file), base)
    }
}

/// The step, duration and settling time of a scenario, s.
struct Timing {
    duration_s: f64,
    settle_s: f64,
    dt_s: f64,
}

impl ScenarioToml {
    fn validate(self, f: &Fields, base: &Path) -> Result<Scenario, ScenarioError> {
        let Timing { duration_s, settle_s, dt_s } = self.timing(f)?;
        let excitation = self.excitation.validate(&f.table("excitation"), dt_s, base)?;
        let d = &self.dampers;
        let front = load_damper(&d.front, base).map_err(|e| f.err("dampers.front", e))?;
        let rear = load_damper(&d.rear, base).map_err(|e| f.err("dampers.rear", e))?;
        let lag_tau_s = match d.lag_tau_s {
            Some(t) => f.non_negative("dampers.lag_tau_s", t)?,
            None => front.lag_tau_s,
        };
        let noise = self.sensors.validate(&f.table("sensors"), &excitation)?;
        let (seat_x_m, seat_y_m) = self.metrics.validate(&f.table("metrics"))?;
        let (damper_monitor, injected_failure) =
            self.damper_faults.validate(&f.table("damper_faults"), duration_s)?;
        let mut controller = self.controller.validate(&f.table("controller"))?;
        // clipped-lq: designed for this scenario's step, lag, speed, seat and sensors (the
        // vehicle is filled in when the controller is built, from the URDF).
        let lq = &mut controller.lq;
        lq.dt_s = dt_s;
        lq.lag_tau_s = if d.lag { lag_tau_s } else { 0.0 };
        if let Excitation::Road { speed_mps, .. } = &excitation {
            lq.speed_mps = *speed_mps;
            lq.rear_preview = self.controller.lq_rear_preview.unwrap_or(true);
        }
        lq.look_ahead_m = noise.look_ahead_m;
        // The estimator expects at least the sensors' own noise.
        lq.noise.deflection_m = lq.noise.deflection_m.max(noise.deflection_m);
        lq.noise.velocity_mps = lq.noise.velocity_mps.max(noise.velocity_mps);
        lq.noise.accel_mps2 = lq.noise.accel_mps2.max(noise.accel_mps2);
        lq.seat_m = [seat_x_m, seat_y_m];
        let drive = match &self.drive {
            Some(d) => Some(d.validate(&f.table("drive"), &excitation, duration_s)?),
            None => None,
        };
        let v = f.table("vehicle");
        let leaf_friction = match (self.vehicle.leaf_friction_n, self.vehicle.leaf_friction_decay_m)
        {
            (None, None) => None,
            (Some(fc), Some(beta)) => Some((
                v.within("leaf_friction_n", fc, 0.0, 1e5, "N")?,
                v.within("leaf_friction_decay_m", beta, 1e-6, 0.5, "m")?,
            )),
            (Some(_), None) => {
                return Err(v.err("leaf_friction_decay_m", "missing (give it with leaf_friction_n)"))
            }
            (None, Some(_)) => {
                return Err(v.err("leaf_friction_n", "missing (give it with leaf_friction_decay_m)"))
            }
        };
        Ok(Scenario {
            leaf_friction,
            source: f.file().to_string(),
            name: self.name.unwrap_or_else(|| {
                Path::new(f.file())
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default()
            }),
            description: self.description.unwrap_or_default(),
            duration_s,
            settle_s,
            dt_s,
            excitation,
            urdf: self.vehicle.urdf.map(|u| base.join(u)),
            damper_names: [front.name.clone(), rear.name.clone()],
            dampers: [front.law, rear.law],
            lag: d.lag,
            lag_tau_s,
            controller,
            noise,
            seat_x_m,
            seat_y_m,
            damper_monitor,
            injected_failure,
            commands: None,
            drive,
            plant: self.plant.validate(&f.table("plant"))?,
            // One iteration matches the reference model as well as more (tests/rapier_model.rs);
            // a hundred already makes the rapier step a hundred times dearer.
            rapier_solver_iterations: match self.rapier.solver_iterations {
                Some(n @ 1..=MAX_SOLVER_ITERATIONS) => n,
                Some(n) => {
                    return Err(f.err(
                        "rapier.solver_iterations",
                        format!("must be from 1 to {MAX_SOLVER_ITERATIONS}, found {n}"),
                    ))
                }
                None => 1,
            },
            reference_integrator: match self.reference.integrator.as_deref() {
                None => crate::model::reference::Integrator::default(),
                Some(name) => {
                    let known = crate::model::reference::Integrator::NAMES;
                    let i = f.one_of("reference.integrator", "integrator", name, &known)?;
                    crate::model::reference::Integrator::from_name(known[i])
                        .expect("a listed integrator name")
                }
            },
        })
    }

    /// Step, duration and settling: a step from 1 us to 10 ms below the duration, at most
    /// [`MAX_STEPS`] steps, settling before the end.
    fn timing(&self, f: &Fields) -> Result<Timing, ScenarioError> {
        let duration_s = f.positive("duration_s", self.duration_s)?;
        let dt_s = f.positive("dt_s", self.dt_s)?;
        if dt_s < MIN_DT_S {
            return Err(f.err(
                "dt_s",
                format!(
                    "{dt_s:?} s is below {MIN_DT_S:?} s (1 MHz; no mode of the vehicle needs it)"
                ),
            ));
        }
        let steps = duration_s / dt_s;
        if steps > MAX_STEPS {
            return Err(f.err(
                "duration_s",
                format!(
                    "{duration_s:?} s at dt_s = {dt_s:?} s is {steps:.3e} steps, above the limit of \
                     {MAX_STEPS:.0e} (some forty minutes of the whole loop); shorten duration_s or \
                     lengthen dt_s"
                ),
            ));
        }
        if dt_s > 0.01 {
            return Err(f.err(
                "dt_s",
                format!("{} s is too coarse for the tyre mode (at most 0.01 s)", num(dt_s)),
            ));
        }
        if dt_s >= duration_s {
            return Err(f.err(
                "dt_s",
                format!("{} s is not below duration_s = {} s", num(dt_s), num(duration_s)),
            ));
        }
        let settle_s = f.non_negative("settle_s", self.settle_s)?;
        if settle_s >= duration_s {
            return Err(f.err(
                "settle_s",
                format!("{} s is not before duration_s = {} s", num(settle_s), num(duration_s)),
            ));
        }
        Ok(Timing { duration_s, settle_s, dt_s })
    }
}

/// The excitation kinds.
const KINDS: [&str; 2] = ["sine", "road"];

impl ExcitationToml {
    fn validate(&self, f: &Fields, dt_s: f64, base: &Path) -> Result<Excitation, ScenarioError> {
        let road_only =
            [("speed_mps", self.speed_mps.is_some()), ("terrain", self.terrain.is_some())];
        let sine_only = [
            ("amplitude_m", self.amplitude_m.is_some()),
            ("frequency_hz", self.frequency_hz.is_some()),
            ("phase_rad", self.phase_rad.is_some()),
        ];
        let kind = f.one_of("kind", "kind", &self.kind, &KINDS)?;
        let (other, foreign) =
            if kind == 0 { ("road", &road_only[..]) } else { ("sine", &sine_only[..]) };
        if let Some((key, _)) = foreign.iter().find(|(_, present)| *present) {
            return Err(f.err(key, format!("belongs to kind = \"{other}\", not \"{}\"", self.kind)));
        }
        if kind == 1 {
            let speed_mps = f.positive("speed_mps", f.required("speed_mps", self.speed_mps)?)?;
            let speed_mps = f.at_most("speed_mps", speed_mps, 100.0, "m/s: 360 km/h")?;
            let table = self
                .terrain
                .as_ref()
                .ok_or_else(|| f.err("terrain", "missing (a [excitation.terrain] table)"))?;
            let terrain = terrain::TerrainSpec::validate(table, &f.table("terrain"), base)?;
            return Ok(Excitation::Road { speed_mps, terrain });
        }
        let amplitude_m =
            f.non_negative("amplitude_m", f.required("amplitude_m", self.amplitude_m)?)?;
        let amplitude_m = f.at_most("amplitude_m", amplitude_m, 1.0, "a rig's stroke, m")?;
        let frequency_hz =
            f.positive("frequency_hz", f.required("frequency_hz", self.frequency_hz)?)?;
        if frequency_hz > 0.25 / dt_s {
            return Err(f.err(
                "frequency_hz",
                format!(
                    "{} Hz needs a step below {} s",
                    num(frequency_hz),
                    num(0.25 / frequency_hz)
                ),
            ));
        }
        let phase = self.phase_rad.clone().unwrap_or(vec![0.0; 4]);
        let phase_rad: [f64; 4] = phase.as_slice().try_into().map_err(|_| {
            f.err("phase_rad", format!("needs 4 phases (FL, FR, RL, RR), found {}", phase.len()))
        })?;
        for p in phase_rad {
            f.finite("phase_rad", p)?;
        }
        Ok(Excitation::Sine {
            amplitude_m,
            frequency_hz,
            phase_rad,
            ramp_s: f.non_negative("ramp_s", self.ramp_s.unwrap_or(1.0))?,
        })
    }
}

impl ControllerToml {
    /// The controllers' options but those of `clipped-lq` that follow from the rest of the
    /// scenario.
    fn validate(&self, f: &Fields) -> Result<ControllerConfig, ScenarioError> {
        let mut c = ControllerConfig::default();
        if let Some(m) = &self.seat_mass {
            c.wheel_load.seat_mass = match f.one_of("seat_mass", "", m, &["diagonal", "exact"])? {
                0 => SeatMass::Diagonal,
                _ => SeatMass::Exact,
            };
        }
        if let Some(v) = self.accel_filter_hz {
            c.wheel_load.accel_filter_hz = f.non_negative("accel_filter_hz", v)?;
        }
        let coefficient = |key: &str, v: f64| {
            f.non_negative(key, v)
                .and_then(|v| f.at_most(key, v, 1e6, "a damping coefficient, N s/m"))
        };
        for (key, val, slot) in [
            ("passive_c_nspm", self.passive_c_nspm, &mut c.passive_c_nspm),
            ("skyhook_c_nspm", self.skyhook_c_nspm, &mut c.skyhook_c_nspm),
            ("groundhook_c_nspm", self.groundhook_c_nspm, &mut c.groundhook_c_nspm),
            ("hybrid_c_nspm", self.hybrid_c_nspm, &mut c.hybrid_c_nspm),
        ] {
            if let Some(v) = val {
                *slot = coefficient(key, v)?;
            }
        }
        if let Some(a) = self.hybrid_alpha {
            c.hybrid_alpha = f.within("hybrid_alpha", a, 0.0, 1.0, "")?;
        }
        if let Some(m) = &self.skyhook_mode {
            c.skyhook_mode = match f.one_of("skyhook_mode", "", m, &["on-off", "continuous"])? {
                0 => SkyhookMode::OnOff,
                _ => SkyhookMode::Continuous,
            };
        }
        self.validate_model_based(f, &mut c)?;
        Ok(c)
    }

    /// The keys of the model-based controllers (`clipped-lq`, `mpc`, `nmpc`) into `c`.
    fn validate_model_based(
        &self,
        f: &Fields,
        c: &mut ControllerConfig,
    ) -> Result<(), ScenarioError> {
        let lq = &mut c.lq;
        if let Some(v) = self.lq_rear_preview {
            lq.rear_preview = v;
        }
        for (key, val, slot) in [
            ("lq_force_weight", self.lq_force_weight, &mut lq.force_weight),
            ("lq_road_gd_n0_m3", self.lq_road_gd_n0_m3, &mut lq.noise.road_gd_n0_m3),
            ("lq_road_cutoff_cpm", self.lq_road_cutoff_cpm, &mut lq.road_cutoff_cpm),
        ] {
            if let Some(v) = val {
                *slot = f.positive(key, v)?;
            }
        }
        if let Some(v) = self.lq_comfort_weight {
            lq.comfort_weight = f.non_negative("lq_comfort_weight", v)?;
        }
        if let Some(v) = self.lq_preview_s {
            lq.preview_s = f.non_negative("lq_preview_s", v)?;
        }
        for (key, val, slot) in [
            ("mpc_block_steps", self.mpc_block_steps, &mut c.mpc_block_steps),
            ("mpc_horizon", self.mpc_horizon, &mut c.mpc_horizon),
            ("mpc_constrained_blocks", self.mpc_constrained_blocks, &mut c.mpc_constrained_blocks),
            ("nmpc_step_steps", self.nmpc_step_steps, &mut c.nmpc_step_steps),
            ("nmpc_iterations", self.nmpc_iterations, &mut c.nmpc_iterations),
        ] {
            if let Some(v) = val {
                if !(1..=1000).contains(&v) {
                    return Err(f.err(key, format!("must be between 1 and 1000, found {v}")));
                }
                *slot = v;
            }
        }
        if let Some(v) = self.nmpc_horizon_s {
            c.nmpc_horizon_s = f.within("nmpc_horizon_s", v, 0.005, 2.0, "s")?;
        }
        let most = mrd::control::mpc::MAX_CONSTRAINED_BLOCKS;
        if c.mpc_constrained_blocks > most {
            return Err(f.err(
                "mpc_constrained_blocks",
                format!(
                    "must be at most {most} (a plan's QP grows with the cube of its boxed \
                     blocks: {most} take 10 ms), found {}",
                    c.mpc_constrained_blocks
                ),
            ));
        }
        Ok(())
    }
}

impl SensorsToml {
    /// Noise levels non-negative and below a physical bound, the faulty corner one of the four,
    /// a look-ahead sensor only on a road and at most 100 m ahead.
    fn validate(&self, f: &Fields, excitation: &Excitation) -> Result<SensorNoise, ScenarioError> {
        let nn = |key: &str, v: Option<f64>| f.non_negative(key, v.unwrap_or(0.0));
        let bounded = |key: &str, v: Option<f64>, max: f64, why: &str| {
            nn(key, v).and_then(|x| f.at_most(key, x, max, why))
        };
        let fault_corner = match &self.fault_corner {
            None => None,
            Some(n) => Some(f.one_of("fault_corner", "corner", n, &mrd::control::CORNER_NAMES)?),
        };
        let look_ahead_m = nn("look_ahead_m", self.look_ahead_m)?;
        if look_ahead_m > 0.0 && !matches!(excitation, Excitation::Road { .. }) {
            return Err(f.err(
                "look_ahead_m",
                "a look-ahead road sensor needs a road (`excitation.kind = \"road\"`)",
            ));
        }
        if look_ahead_m > 100.0 {
            return Err(f.err(
                "look_ahead_m",
                format!("must be at most 100 m, found {}", num(look_ahead_m)),
            ));
        }
        Ok(SensorNoise {
            velocity_mps: bounded(
                "noise_velocity_mps",
                self.noise_velocity_mps,
                10.0,
                "a velocity noise, m/s",
            )?,
            accel_mps2: bounded(
                "noise_accel_mps2",
                self.noise_accel_mps2,
                1000.0,
                "an accelerometer noise, m/s^2",
            )?,
            force_n: bounded("noise_force_n", self.noise_force_n, 1e5, "a force noise, N")?,
            deflection_m: bounded(
                "noise_deflection_m",
                self.noise_deflection_m,
                1.0,
                "a deflection noise, m",
            )?,
            seed: self.seed.unwrap_or(1),
            fault_corner,
            fault_from_s: nn("fault_from_s", self.fault_from_s)?,
            look_ahead_m,
            look_ahead_noise_m: bounded(
                "look_ahead_noise_m",
                self.look_ahead_noise_m,
                1.0,
                "a road sensor's noise, m",
            )?,
        })
    }
}

impl MetricsToml {
    /// The seat point for a_w (ahead, left of the centre of mass), m, within 10 m.
    fn validate(&self, f: &Fields) -> Result<(f64, f64), ScenarioError> {
        let within = |key: &str, v: f64| f.within(key, v, -10.0, 10.0, "m");
        Ok((
            within("seat_x_m", self.seat_x_m.unwrap_or(0.3))?,
            within("seat_y_m", self.seat_y_m.unwrap_or(0.35))?,
        ))
    }
}
