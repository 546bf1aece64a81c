//! `honker fmu controller`: a scenario's MR damper controller as an FMI 3.0 co-simulation FMU,
//! for Simulink, Dymola, CarMaker or any FMI 3.0 importer. The FMU holds the shared library of
//! the `honker-fmu` crate (`binaries/x86_64-linux/honker_mrd.so`), its `modelDescription.xml`,
//! and in `resources/` the scenario and `honker.toml` naming the controller. Its communication
//! step is the controller's step (the scenario's `dt_s`); inputs are the sensors the
//! controllers read, outputs the coil currents and the forces to apply.

use std::io::Write;
use std::ops::Range;
use std::path::{Path, PathBuf};

use crate::input::scenario::Scenario;
use crate::Error;

/// The sensor fields, in the order of the FMU's inputs and of the Python package's
/// `Controller` (each FL FR RL RR): the fields of `mrd::control::CornerSensors`, units in the
/// names.
pub const SENSOR_FIELDS: [&str; 6] = [
    "damper_velocity_mps",
    "spring_deflection_m",
    "spring_force_n",
    "seat_accel_mps2",
    "body_velocity_mps",
    "axle_velocity_mps",
];
/// The six sensor rows (in [`SENSOR_FIELDS`] order, each FL FR RL RR) as the corners' sensors.
pub fn corner_sensors(rows: &[[f64; 4]; 6]) -> [mrd::control::CornerSensors; 4] {
    std::array::from_fn(|i| mrd::control::CornerSensors {
        damper_velocity_mps: rows[0][i],
        spring_deflection_m: rows[1][i],
        spring_force_n: rows[2][i],
        seat_accel_mps2: rows[3][i],
        body_velocity_mps: rows[4][i],
        axle_velocity_mps: rows[5][i],
    })
}

/// The value reference of time.
pub const VR_TIME: usize = 0;
/// The sensors' value references (field by field, four corners each).
pub const VR_SENSORS: Range<usize> = 1..25;
/// The coil currents' value references (A).
pub const VR_CURRENTS: Range<usize> = 25..29;
/// The forces' value references (N, tension positive).
pub const VR_FORCES: Range<usize> = 29..33;
/// The model identifier: the shared library's name in the FMU.
pub const MODEL_IDENTIFIER: &str = "honker_mrd";

const CORNERS: [&str; 4] = ["fl", "fr", "rl", "rr"];

/// A sensor input's name: the field with the corner before its unit (`damper_velocity_fl_mps`).
pub fn input_name(field: &str, corner: usize) -> String {
    let (stem, unit) = field.rsplit_once('_').unwrap_or((field, ""));
    format!("{stem}_{}_{unit}", CORNERS[corner])
}

/// The FMU's `modelDescription.xml` for `controller` stepping every `dt_s` (s).
pub fn model_description(controller: &str, scenario: &str, dt_s: f64, stop_s: f64) -> String {
    let mut vars = String::from(
        "    <Float64 name=\"time\" valueReference=\"0\" causality=\"independent\" variability=\"continuous\" description=\"time, s\"/>\n",
    );
    for (f, field) in SENSOR_FIELDS.iter().enumerate() {
        for c in 0..4 {
            let vr = VR_SENSORS.start + 4 * f + c;
            vars += &format!(
                "    <Float64 name=\"{}\" valueReference=\"{vr}\" causality=\"input\" variability=\"continuous\" start=\"0\"/>\n",
                input_name(field, c)
            );
        }
    }
    let mut outputs = String::new();
    for (what, range, unit) in [("current", VR_CURRENTS, "a"), ("force", VR_FORCES, "n")] {
        for (c, vr) in range.enumerate() {
            vars += &format!(
                "    <Float64 name=\"{what}_{}_{unit}\" valueReference=\"{vr}\" causality=\"output\" variability=\"discrete\" initial=\"exact\" start=\"0\"/>\n",
                CORNERS[c]
            );
            outputs += &format!("    <Output valueReference=\"{vr}\"/>\n");
        }
    }
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="honker {controller}" instantiationToken="honker-mrd-{controller}" description="MR damper controller `{controller}` of {scenario}: sensors in, coil currents (A) and damper forces (N, tension positive) out, FL FR RL RR" generationTool="honker {version}" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="{MODEL_IDENTIFIER}" canHandleVariableCommunicationStepSize="false" fixedInternalStepSize="{dt_s}" canGetAndSetFMUState="false" canSerializeFMUState="false" providesIntermediateUpdate="false" hasEventMode="false"/>
  <DefaultExperiment startTime="0" stopTime="{stop_s}" stepSize="{dt_s}"/>
  <ModelVariables>
{vars}  </ModelVariables>
  <ModelStructure>
{outputs}  </ModelStructure>
</fmiModelDescription>
"#,
        version = env!("CARGO_PKG_VERSION"),
    )
}

/// The shared library `honker-fmu` builds, beside this program (the same target folder).
fn library() -> Result<PathBuf, Error> {
    let exe = std::env::current_exe()?;
    let dir = exe.parent().unwrap_or(Path::new("."));
    let lib = dir.join(format!("lib{MODEL_IDENTIFIER}.so"));
    if lib.is_file() {
        Ok(lib)
    } else {
        Err(Error::Usage(format!(
            "{}: the FMU's library is not built: run `cargo build --release -p honker-fmu` first",
            lib.display()
        )))
    }
}

/// Write the controller FMU of `scenario_path` with `controller` to `out` (a `.fmu` file).
pub fn controller_fmu(scenario_path: &Path, controller: &str, out: &Path) -> Result<(), Error> {
    let s = Scenario::load(scenario_path)?;
    let p = crate::app::jobs::vehicle_params(&s)?;
    crate::app::jobs::make_controller(controller, &s, &p)
        .map_err(|e| Error::Usage(format!("--controller: {e}")))?;
    if out.extension().and_then(|e| e.to_str()) != Some("fmu") {
        return Err(Error::Usage(format!("--out {}: an FMU's file ends in .fmu", out.display())));
    }
    let lib = std::fs::read(library()?)?;
    let scenario_text = std::fs::read_to_string(scenario_path)?;
    let desc = model_description(controller, &s.name, s.dt_s, s.duration_s);
    let cfg = format!("scenario = \"scenario.toml\"\ncontroller = \"{controller}\"\n");
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let file = std::fs::File::create(out)?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default();
    let err = |e: zip::result::ZipError| Error::Output(format!("{}: {e}", out.display()));
    for (name, bytes) in [
        ("modelDescription.xml", desc.as_bytes()),
        (&format!("binaries/x86_64-linux/{MODEL_IDENTIFIER}.so") as &str, &lib[..]),
        ("resources/scenario.toml", scenario_text.as_bytes()),
        ("resources/honker.toml", cfg.as_bytes()),
    ] {
        zip.start_file(name, opts).map_err(err)?;
        zip.write_all(bytes)?;
    }
    zip.finish().map_err(err)?;
    println!("wrote {} ({controller}, step {} s)", out.display(), s.dt_s);
    Ok(())
}
