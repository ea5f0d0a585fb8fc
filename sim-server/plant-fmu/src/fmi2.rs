//! The FMI 2.0 C API of the plant FMU, for importers without FMI 3.0 (libcosim, older tools):
//! `hmc export-fmu --fmi-version 2` packs the same library with an FMI 2.0 `modelDescription.xml`.
//!
//! The same instance ([`PlantInstance`]) and the same variables (value references, units) as the FMI 3.0
//! API in [`crate::fmi3`]; `fmi2Real` is the FMI 3.0 `Float64`. Co-simulation only: `fmi2Instantiate` with
//! `fmi2ModelExchange` returns NULL, the model-exchange functions return `fmi2Error`. The FMU state
//! functions work; serialisation, directional derivatives, input/output derivatives, asynchronous steps
//! (`fmi2CancelStep`, pending status) do not. After an `fmi2Error`, as in FMI 3.0, the instance accepts
//! `fmi2SetFMUstate`, `fmi2Reset`, `fmi2Terminate`, getters and `fmi2FreeInstance` only.

#![allow(clippy::missing_safety_doc)] // the safety contract is the FMI 2.0 standard's, for every function

use std::ffi::{c_char, c_void, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

pub use crate::component::Status;
use crate::component::{self, text, unsupported, Component, Mode, Vr};
use crate::component::{ERROR, FATAL, OK};
use crate::instance::PlantInstance;

/// `fmi2CoSimulation` (`fmi2Type`).
const CO_SIMULATION: i32 = 1;

type Fmi2Component = *mut c_void;
/// `fmi2CallbackLogger` (variadic: the message is a printf format).
type LoggerFn = Option<unsafe extern "C" fn(*mut c_void, *const c_char, Status, *const c_char, *const c_char, ...)>;

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct CallbackFunctions {
    logger: LoggerFn,
    allocate_memory: *const c_void,
    free_memory: *const c_void,
    step_finished: *const c_void,
    component_environment: *mut c_void,
}

/// The FMI 2.0 logger: the instance name goes as its own argument, the message through "%s".
struct Logger {
    name: CString,
    env: *mut c_void,
    log: LoggerFn,
}

impl component::Log for Logger {
    const STATE_MACHINE: &'static str = "FMI 2.0 section 4.2.4";
    const REAL_TYPE: &'static str = "Real";

    fn emit(&self, status: Status, category: &str, message: &str) {
        if let Some(f) = self.log {
            let c = CString::new(category).unwrap_or_default();
            let m = CString::new(message.replace('\0', " ")).unwrap_or_default();
            // SAFETY: the importer's logger; the message goes through "%s", never as a format.
            unsafe { f(self.env, self.name.as_ptr(), status, c.as_ptr(), c"%s".as_ptr(), m.as_ptr()) };
        }
    }
}

/// Run `f` on the instance behind `c`, catching panics ([`component::with`]).
unsafe fn with(c: Fmi2Component, call: &str, f: impl FnOnce(&mut Component<Logger>) -> Status) -> Status {
    component::with(c, call, f)
}

/// A `file:` URI (FMI 2.0's `fmuResourceLocation`) as a path, percent-escapes decoded.
fn path_of_uri(uri: &str) -> Option<PathBuf> {
    let rest = uri.strip_prefix("file://").or_else(|| uri.strip_prefix("file:"))?;
    // file:///p, file://localhost/p, file:/p
    let rest = rest.strip_prefix("localhost").unwrap_or(rest);
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            let hex = std::str::from_utf8(&bytes[i + 1..i + 3]).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    Some(PathBuf::from(String::from_utf8(out).ok()?))
}

/// `fmi2GetTypesPlatform`: "default".
#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

/// `fmi2GetVersion`: "2.0".
#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// `fmi2SetDebugLogging`.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: Fmi2Component,
    on: i32,
    n: usize,
    categories: *const *const c_char,
) -> Status {
    with(c, "fmi2SetDebugLogging", |p| p.set_debug_logging("fmi2SetDebugLogging", on != 0, categories, n))
}

/// `fmi2Instantiate`: co-simulation only; the scenario from `fmuResourceLocation`/scenario.toml.
#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: i32,
    guid: *const c_char,
    resource_location: *const c_char,
    functions: *const CallbackFunctions,
    _visible: i32,
    logging_on: i32,
) -> Fmi2Component {
    let name = CString::new(text(instance_name).unwrap_or_else(|| crate::MODEL_NAME.into())).unwrap_or_default();
    let (log, env) = if functions.is_null() {
        (None, std::ptr::null_mut())
    } else {
        ((*functions).logger, (*functions).component_environment)
    };
    let r = catch_unwind(AssertUnwindSafe(|| {
        if fmu_type != CO_SIMULATION {
            return Err("the plant FMU is co-simulation only (fmi2ModelExchange requested)".to_string());
        }
        let token = text(guid).unwrap_or_default();
        if token != crate::instantiation_token() {
            return Err(format!(
                "GUID \"{token}\" is not this binary's \"{}\": modelDescription.xml and binaries/ come from \
                 different builds; export the FMU again with `hmc export-fmu`",
                crate::instantiation_token()
            ));
        }
        let loc = text(resource_location)
            .ok_or("fmuResourceLocation is NULL: the FMU needs its resources/ folder (the packed scenario)")?;
        let dir = path_of_uri(&loc).unwrap_or_else(|| PathBuf::from(&loc));
        PlantInstance::from_resources(&dir).map_err(|e| e.to_string())
    }));
    let log = Logger { name, env, log };
    let plant = match r {
        Ok(Ok(p)) => p,
        Ok(Err(why)) => {
            component::Log::emit(&log, ERROR, "logStatusError", &format!("fmi2Instantiate: {why}"));
            return std::ptr::null_mut();
        }
        Err(_) => {
            component::Log::emit(&log, FATAL, "logStatusError", "fmi2Instantiate: internal error (panic)");
            return std::ptr::null_mut();
        }
    };
    component::into_raw(Component::new(log, logging_on != 0, plant))
}

/// `fmi2FreeInstance`.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: Fmi2Component) {
    component::free::<Logger>(c)
}

/// `fmi2SetupExperiment`: the start time is the time of exchange 0.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: Fmi2Component,
    _tolerance_defined: i32,
    _tolerance: f64,
    start_time: f64,
    _stop_time_defined: i32,
    _stop_time: f64,
) -> Status {
    const CALL: &str = "fmi2SetupExperiment";
    with(c, CALL, |p| {
        if let Err(s) = p.require(CALL, &[Mode::Instantiated]) {
            return s;
        }
        match p.plant.set_start_time(start_time) {
            Ok(()) => OK,
            Err(e) => p.fail(CALL, e),
        }
    })
}

/// `fmi2EnterInitializationMode`.
#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: Fmi2Component) -> Status {
    const CALL: &str = "fmi2EnterInitializationMode";
    with(c, CALL, |p| p.enter(CALL, &[Mode::Instantiated], Mode::Initialization))
}

/// `fmi2ExitInitializationMode`: step mode.
#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: Fmi2Component) -> Status {
    const CALL: &str = "fmi2ExitInitializationMode";
    with(c, CALL, |p| p.enter(CALL, &[Mode::Initialization], Mode::Step))
}

/// `fmi2Terminate`.
#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: Fmi2Component) -> Status {
    const CALL: &str = "fmi2Terminate";
    with(c, CALL, |p| p.terminate(CALL, &[Mode::Step, Mode::Failed]))
}

/// `fmi2Reset`: back to the equilibrium, inputs 0.
#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: Fmi2Component) -> Status {
    with(c, "fmi2Reset", |p| p.reset())
}

/// `fmi2GetReal`.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(c: Fmi2Component, vr: *const Vr, n: usize, values: *mut f64) -> Status {
    with(c, "fmi2GetReal", |p| p.get_reals("fmi2GetReal", vr, n, values))
}

/// `fmi2SetReal`: inputs.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(c: Fmi2Component, vr: *const Vr, n: usize, values: *const f64) -> Status {
    with(c, "fmi2SetReal", |p| p.set_reals("fmi2SetReal", vr, n, values))
}

macro_rules! no_variables_of_type {
    ($get:ident, $set:ident, $t:ty, $type_name:literal) => {
        #[doc = concat!("`", stringify!($get), "`: the plant FMU has no ", $type_name, " variables.")]
        #[no_mangle]
        pub unsafe extern "C" fn $get(c: Fmi2Component, _vr: *const Vr, n: usize, _value: *mut $t) -> Status {
            no_such_type(c, stringify!($get), $type_name, n)
        }
        #[doc = concat!("`", stringify!($set), "`: the plant FMU has no ", $type_name, " variables.")]
        #[no_mangle]
        pub unsafe extern "C" fn $set(c: Fmi2Component, _vr: *const Vr, n: usize, _value: *const $t) -> Status {
            no_such_type(c, stringify!($set), $type_name, n)
        }
    };
}

unsafe fn no_such_type(c: Fmi2Component, call: &str, type_name: &str, n: usize) -> Status {
    with(c, call, |p| p.no_such_type(call, type_name, n))
}

no_variables_of_type!(fmi2GetInteger, fmi2SetInteger, i32, "Integer");
no_variables_of_type!(fmi2GetBoolean, fmi2SetBoolean, i32, "Boolean");
no_variables_of_type!(fmi2GetString, fmi2SetString, *const c_char, "String");

/// `fmi2GetFMUstate`.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: Fmi2Component, state: *mut *mut c_void) -> Status {
    with(c, "fmi2GetFMUstate", |p| p.get_state("fmi2GetFMUstate", state))
}

/// `fmi2SetFMUstate`.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: Fmi2Component, state: *mut c_void) -> Status {
    with(c, "fmi2SetFMUstate", |p| p.set_state("fmi2SetFMUstate", state))
}

/// `fmi2FreeFMUstate`.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: Fmi2Component, state: *mut *mut c_void) -> Status {
    with(c, "fmi2FreeFMUstate", |_| component::free_state(state))
}

unsupported!(
    /// `fmi2SerializedFMUstateSize`: not supported.
    fmi2SerializedFMUstateSize(_s: *mut c_void, _size: *mut usize)
    "serialised FMU states are not supported (canSerializeFMUstate=\"false\"); use fmi2GetFMUstate"
);
unsupported!(
    /// `fmi2SerializeFMUstate`: not supported.
    fmi2SerializeFMUstate(_s: *mut c_void, _bytes: *mut c_char, _size: usize)
    "serialised FMU states are not supported (canSerializeFMUstate=\"false\")"
);
unsupported!(
    /// `fmi2DeSerializeFMUstate`: not supported.
    fmi2DeSerializeFMUstate(_bytes: *const c_char, _size: usize, _s: *mut *mut c_void)
    "serialised FMU states are not supported (canSerializeFMUstate=\"false\")"
);
unsupported!(
    /// `fmi2GetDirectionalDerivative`: not supported.
    fmi2GetDirectionalDerivative(_u: *const Vr, _nu: usize, _k: *const Vr, _nk: usize, _dk: *const f64, _du: *mut f64)
    "directional derivatives are not provided"
);
unsupported!(
    /// `fmi2SetRealInputDerivatives`: not supported (canInterpolateInputs="false").
    fmi2SetRealInputDerivatives(_vr: *const Vr, _n: usize, _order: *const i32, _value: *const f64)
    "input derivatives are not supported (canInterpolateInputs=\"false\"): inputs are held over each step"
);
unsupported!(
    /// `fmi2GetRealOutputDerivatives`: not supported (maxOutputDerivativeOrder="0").
    fmi2GetRealOutputDerivatives(_vr: *const Vr, _n: usize, _order: *const i32, _value: *mut f64)
    "output derivatives are not provided (maxOutputDerivativeOrder=\"0\")"
);
unsupported!(
    /// `fmi2CancelStep`: steps are synchronous.
    fmi2CancelStep()
    "steps are synchronous (canRunAsynchronuously=\"false\"): nothing to cancel"
);
unsupported!(
    /// `fmi2GetStatus`: no asynchronous steps.
    fmi2GetStatus(_kind: i32, _value: *mut i32)
    "steps are synchronous: no pending status"
);
unsupported!(
    /// `fmi2GetIntegerStatus`: no asynchronous steps.
    fmi2GetIntegerStatus(_kind: i32, _value: *mut i32)
    "steps are synchronous: no status"
);
unsupported!(
    /// `fmi2GetStringStatus`: no asynchronous steps.
    fmi2GetStringStatus(_kind: i32, _value: *mut *const c_char)
    "steps are synchronous: no pending status"
);
unsupported!(
    "the plant FMU is co-simulation only",
    "model exchange only":
    fmi2EnterEventMode(),
    fmi2NewDiscreteStates(_info: *mut c_void),
    fmi2EnterContinuousTimeMode(),
    fmi2CompletedIntegratorStep(_no_set: i32, _enter: *mut i32, _terminate: *mut i32),
    fmi2SetTime(_t: f64),
    fmi2SetContinuousStates(_x: *const f64, _n: usize),
    fmi2GetDerivatives(_dx: *mut f64, _n: usize),
    fmi2GetEventIndicators(_z: *mut f64, _n: usize),
    fmi2GetContinuousStates(_x: *mut f64, _n: usize),
    fmi2GetNominalsOfContinuousStates(_x: *mut f64, _n: usize)
);

/// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime` is the current time.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(c: Fmi2Component, kind: i32, value: *mut f64) -> Status {
    const CALL: &str = "fmi2GetRealStatus";
    const LAST_SUCCESSFUL_TIME: i32 = 2;
    with(c, CALL, |p| {
        if kind != LAST_SUCCESSFUL_TIME || value.is_null() {
            return p.fail(CALL, format!("status kind {kind}: only fmi2LastSuccessfulTime is defined"));
        }
        *value = p.plant.time();
        OK
    })
}

/// `fmi2GetBooleanStatus`: `fmi2Terminated` is false (the plant never ends a simulation itself).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(c: Fmi2Component, kind: i32, value: *mut i32) -> Status {
    const CALL: &str = "fmi2GetBooleanStatus";
    const TERMINATED: i32 = 3;
    with(c, CALL, |p| {
        if kind != TERMINATED || value.is_null() {
            return p.fail(CALL, format!("status kind {kind}: only fmi2Terminated is defined"));
        }
        *value = 0;
        OK
    })
}

/// `fmi2DoStep`: whole exchange intervals, inputs held.
#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(c: Fmi2Component, t: f64, dt: f64, _no_set_prior: i32) -> Status {
    const CALL: &str = "fmi2DoStep";
    with(c, CALL, |p| p.do_step(CALL, t, dt))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resource_uris_become_paths() {
        assert_eq!(path_of_uri("file:///tmp/a%20b/resources/"), Some(PathBuf::from("/tmp/a b/resources/")));
        assert_eq!(path_of_uri("file:/tmp/x"), Some(PathBuf::from("/tmp/x")));
        assert_eq!(path_of_uri("file://localhost/tmp/x"), Some(PathBuf::from("/tmp/x")));
        assert_eq!(path_of_uri("/tmp/x"), None);
    }
}
