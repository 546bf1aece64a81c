//! The MR damper controller as an FMI 3.0 co-simulation FMU: the shared library `honker fmu
//! controller` packs with its `modelDescription.xml` (see `src/app/fmu.rs`).
//!
//! An instance reads `honker.toml` in the FMU's resources (the scenario file beside it and the
//! controller's name) and steps the run loop's own suspension step
//! (`honker::model::sim::suspension_for`) once per controller step: the inputs are the sensors
//! the controllers read, the outputs the effective coil currents and the forces to apply.
//! Value references: 0 time; 1..=24 the sensors (six fields of four corners, field by field, in
//! [`honker::app::fmu::SENSOR_FIELDS`] order, FL FR RL RR); 25..=28 the currents (A); 29..=32
//! the forces (N, tension positive). The functions of the standard this FMU does not support
//! (model exchange, scheduled execution, states, clocks, other types) answer `fmi3Error`.
// The functions are the FMI 3.0 standard's C API: their safety contract is the standard's.
#![allow(clippy::missing_safety_doc)]

use std::ffi::{c_char, c_void, CStr, CString};
use std::path::PathBuf;

use honker::app::fmu::{VR_CURRENTS, VR_FORCES, VR_SENSORS, VR_TIME};
use mrd::control::{Sensors, CORNERS};

type Status = i32;
const OK: Status = 0;
const ERROR: Status = 3;

type Logger = Option<unsafe extern "C" fn(*mut c_void, Status, *const c_char, *const c_char)>;

struct Instance {
    controller: Box<dyn mrd::control::Controller>,
    suspension: mrd::suspension::Suspension,
    dt_s: f64,
    t_s: f64,
    /// The sensor inputs, six rows of four corners ([`honker::app::fmu::SENSOR_FIELDS`]).
    sensors: [[f64; CORNERS]; 6],
    currents: [f64; CORNERS],
    forces: [f64; CORNERS],
    env: *mut c_void,
    logger: Logger,
}

impl Instance {
    fn log(&self, status: Status, message: &str) {
        if let Some(f) = self.logger {
            let cat = CString::new("logStatusError").unwrap_or_default();
            let msg = CString::new(message.replace('\0', " ")).unwrap_or_default();
            // SAFETY: the importer's callback, called with its own environment.
            unsafe { f(self.env, status, cat.as_ptr(), msg.as_ptr()) };
        }
    }

    fn step(&mut self) {
        let corners = honker::app::fmu::corner_sensors(&self.sensors);
        let sensors = Sensors { dt_s: self.dt_s, corners, road_ahead_m: None };
        let out = self.suspension.step(&mut *self.controller, self.t_s, &sensors);
        self.currents = out.current_a;
        self.forces = out.applied_n();
        self.t_s += self.dt_s;
    }
}

/// The instance from the resources: `honker.toml` (`scenario`, `controller`).
fn build(
    resources: &str,
) -> Result<(Box<dyn mrd::control::Controller>, mrd::suspension::Suspension, f64), String> {
    let dir = PathBuf::from(resources);
    let cfg_path = dir.join("honker.toml");
    let text =
        std::fs::read_to_string(&cfg_path).map_err(|e| format!("{}: {e}", cfg_path.display()))?;
    let cfg: toml::Table = text.parse().map_err(|e| format!("{}: {e}", cfg_path.display()))?;
    let get = |k: &str| {
        cfg.get(k)
            .and_then(|v| v.as_str())
            .map(str::to_string)
            .ok_or_else(|| format!("{}: `{k}` missing", cfg_path.display()))
    };
    let s = honker::input::scenario::Scenario::load(dir.join(get("scenario")?))
        .map_err(|e| e.to_string())?;
    let p = honker::app::jobs::vehicle_params(&s).map_err(|e| e.to_string())?;
    let controller = honker::app::jobs::make_controller(&get("controller")?, &s, &p)
        .map_err(|e| e.to_string())?;
    let suspension = honker::model::sim::suspension_for(&s, &p, &*controller);
    Ok((controller, suspension, s.dt_s))
}

unsafe fn instance<'a>(p: *mut c_void) -> Option<&'a mut Instance> {
    (p as *mut Instance).as_mut()
}

#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi3SetDebugLogging(
    _instance: *mut c_void,
    _logging_on: bool,
    _n: usize,
    _categories: *const *const c_char,
) -> Status {
    OK
}

#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    _name: *const c_char,
    _token: *const c_char,
    resources: *const c_char,
    _visible: bool,
    _logging_on: bool,
    _event_mode_used: bool,
    _early_return_allowed: bool,
    _required_intermediate: *const u32,
    _n_required: usize,
    env: *mut c_void,
    logger: Logger,
    _intermediate_update: *const c_void,
) -> *mut c_void {
    let path = if resources.is_null() {
        String::new()
    } else {
        CStr::from_ptr(resources).to_string_lossy().into_owned()
    };
    match build(&path) {
        Ok((controller, suspension, dt_s)) => Box::into_raw(Box::new(Instance {
            controller,
            suspension,
            dt_s,
            t_s: 0.0,
            sensors: [[0.0; CORNERS]; 6],
            currents: [0.0; CORNERS],
            forces: [0.0; CORNERS],
            env,
            logger,
        })) as *mut c_void,
        Err(e) => {
            if let Some(f) = logger {
                let cat = CString::new("logStatusError").unwrap_or_default();
                let msg = CString::new(e.replace('\0', " ")).unwrap_or_default();
                f(env, ERROR, cat.as_ptr(), msg.as_ptr());
            }
            std::ptr::null_mut()
        }
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(p: *mut c_void) {
    if !p.is_null() {
        drop(Box::from_raw(p as *mut Instance));
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    p: *mut c_void,
    _tolerance_defined: bool,
    _tolerance: f64,
    start_time: f64,
    _stop_time_defined: bool,
    _stop_time: f64,
) -> Status {
    match instance(p) {
        Some(i) => {
            i.t_s = start_time;
            OK
        }
        None => ERROR,
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3ExitInitializationMode(p: *mut c_void) -> Status {
    if instance(p).is_some() {
        OK
    } else {
        ERROR
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterStepMode(p: *mut c_void) -> Status {
    fmi3ExitInitializationMode(p)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Terminate(p: *mut c_void) -> Status {
    fmi3ExitInitializationMode(p)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Reset(p: *mut c_void) -> Status {
    let Some(i) = instance(p) else {
        return ERROR;
    };
    i.log(ERROR, "fmi3Reset: instantiate the FMU again to start over");
    ERROR
}

/// A get's or set's instance and value references: `None` for a null instance, lengths that
/// differ or null arrays.
unsafe fn call<'a>(
    p: *mut c_void,
    vrs: *const u32,
    n: usize,
    values_null: bool,
    n_values: usize,
) -> Option<(&'a mut Instance, &'a [u32])> {
    let i = instance(p)?;
    if n != n_values || (n > 0 && (vrs.is_null() || values_null)) {
        return None;
    }
    Some((i, if n == 0 { &[] } else { std::slice::from_raw_parts(vrs, n) }))
}

/// The sensor slot of an input's value reference.
fn sensor(i: &mut Instance, vr: usize) -> &mut f64 {
    let k = vr - VR_SENSORS.start;
    &mut i.sensors[k / CORNERS][k % CORNERS]
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetFloat64(
    p: *mut c_void,
    vrs: *const u32,
    n: usize,
    values: *mut f64,
    n_values: usize,
) -> Status {
    let Some((i, vrs)) = call(p, vrs, n, values.is_null(), n_values) else {
        return ERROR;
    };
    for (k, &vr) in vrs.iter().enumerate() {
        let vr = vr as usize;
        let v = match vr {
            VR_TIME => i.t_s,
            _ if VR_SENSORS.contains(&vr) => *sensor(i, vr),
            _ if VR_CURRENTS.contains(&vr) => i.currents[vr - VR_CURRENTS.start],
            _ if VR_FORCES.contains(&vr) => i.forces[vr - VR_FORCES.start],
            _ => {
                i.log(ERROR, &format!("fmi3GetFloat64: no variable of value reference {vr}"));
                return ERROR;
            }
        };
        *values.add(k) = v;
    }
    OK
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetFloat64(
    p: *mut c_void,
    vrs: *const u32,
    n: usize,
    values: *const f64,
    n_values: usize,
) -> Status {
    let Some((i, vrs)) = call(p, vrs, n, values.is_null(), n_values) else {
        return ERROR;
    };
    for (k, &vr) in vrs.iter().enumerate() {
        let vr = vr as usize;
        if !VR_SENSORS.contains(&vr) {
            i.log(ERROR, &format!("fmi3SetFloat64: value reference {vr} is not an input"));
            return ERROR;
        }
        *sensor(i, vr) = *values.add(k);
    }
    OK
}

#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn fmi3DoStep(
    p: *mut c_void,
    current: f64,
    step: f64,
    _no_set_state_prior: bool,
    event_handling_needed: *mut bool,
    terminate: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> Status {
    let Some(i) = instance(p) else {
        return ERROR;
    };
    // The controller steps at its own step: a communication step is a whole number of them.
    let n = (step / i.dt_s).round();
    if !(n >= 1.0 && (n * i.dt_s - step).abs() <= 1e-9 * step.max(i.dt_s)) {
        i.log(
            ERROR,
            &format!(
                "fmi3DoStep: the step {step} s is not a whole number of the controller's {} s",
                i.dt_s
            ),
        );
        return ERROR;
    }
    i.t_s = current;
    for _ in 0..n as usize {
        i.step();
    }
    for (flag, v) in [(event_handling_needed, false), (terminate, false), (early_return, false)] {
        if !flag.is_null() {
            *flag = v;
        }
    }
    if !last_successful_time.is_null() {
        *last_successful_time = current + step;
    }
    OK
}

#[no_mangle]
pub extern "C" fn fmi3InstantiateModelExchange() -> *mut c_void {
    std::ptr::null_mut()
}

#[no_mangle]
pub extern "C" fn fmi3InstantiateScheduledExecution() -> *mut c_void {
    std::ptr::null_mut()
}

/// The standard's functions this FMU does not support: each answers `fmi3Error`.
macro_rules! unsupported {
    ($($name:ident),* $(,)?) => {
        $(
            #[no_mangle]
            pub extern "C" fn $name() -> Status {
                ERROR
            }
        )*
    };
}

unsupported!(
    fmi3ActivateModelPartition,
    fmi3CompletedIntegratorStep,
    fmi3DeserializeFMUState,
    fmi3EnterConfigurationMode,
    fmi3EnterContinuousTimeMode,
    fmi3EnterEventMode,
    fmi3EvaluateDiscreteStates,
    fmi3ExitConfigurationMode,
    fmi3FreeFMUState,
    fmi3GetAdjointDerivative,
    fmi3GetBinary,
    fmi3GetBoolean,
    fmi3GetClock,
    fmi3GetContinuousStateDerivatives,
    fmi3GetContinuousStates,
    fmi3GetDirectionalDerivative,
    fmi3GetEventIndicators,
    fmi3GetFMUState,
    fmi3GetFloat32,
    fmi3GetInt16,
    fmi3GetInt32,
    fmi3GetInt64,
    fmi3GetInt8,
    fmi3GetIntervalDecimal,
    fmi3GetIntervalFraction,
    fmi3GetNominalsOfContinuousStates,
    fmi3GetNumberOfContinuousStates,
    fmi3GetNumberOfEventIndicators,
    fmi3GetNumberOfVariableDependencies,
    fmi3GetOutputDerivatives,
    fmi3GetShiftDecimal,
    fmi3GetShiftFraction,
    fmi3GetString,
    fmi3GetUInt16,
    fmi3GetUInt32,
    fmi3GetUInt64,
    fmi3GetUInt8,
    fmi3GetVariableDependencies,
    fmi3SerializeFMUState,
    fmi3SerializedFMUStateSize,
    fmi3SetBinary,
    fmi3SetBoolean,
    fmi3SetClock,
    fmi3SetContinuousStates,
    fmi3SetFMUState,
    fmi3SetFloat32,
    fmi3SetInt16,
    fmi3SetInt32,
    fmi3SetInt64,
    fmi3SetInt8,
    fmi3SetIntervalDecimal,
    fmi3SetIntervalFraction,
    fmi3SetShiftDecimal,
    fmi3SetShiftFraction,
    fmi3SetString,
    fmi3SetTime,
    fmi3SetUInt16,
    fmi3SetUInt32,
    fmi3SetUInt64,
    fmi3SetUInt8,
    fmi3UpdateDiscreteStates,
);
