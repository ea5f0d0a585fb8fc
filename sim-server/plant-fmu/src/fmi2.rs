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
use std::fmt::Display;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

use crate::fmi3::{slice, slice_mut, text};
use crate::instance::{PlantInstance, Snapshot};

/// `fmi2Status`.
pub type Status = i32;
const OK: Status = 0;
const ERROR: Status = 3;
const FATAL: Status = 4;
/// `fmi2CoSimulation` (`fmi2Type`).
const CO_SIMULATION: i32 = 1;

type Component = *mut c_void;
type Vr = u32;
/// `fmi2CallbackLogger` (variadic: the message is a printf format).
type Logger = Option<unsafe extern "C" fn(*mut c_void, *const c_char, Status, *const c_char, *const c_char, ...)>;

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct CallbackFunctions {
    logger: Logger,
    allocate_memory: *const c_void,
    free_memory: *const c_void,
    step_finished: *const c_void,
    component_environment: *mut c_void,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    Instantiated,
    Initialization,
    Step,
    Terminated,
    Failed,
}

struct Plant {
    name: CString,
    env: *mut c_void,
    log: Logger,
    logging_on: bool,
    mode: Mode,
    plant: PlantInstance,
}

fn emit(log: Logger, env: *mut c_void, name: &CString, status: Status, category: &str, message: &str) {
    if let Some(f) = log {
        let c = CString::new(category).unwrap_or_default();
        let m = CString::new(message.replace('\0', " ")).unwrap_or_default();
        // SAFETY: the importer's logger; the message goes through "%s", never as a format.
        unsafe { f(env, name.as_ptr(), status, c.as_ptr(), c"%s".as_ptr(), m.as_ptr()) };
    }
}

impl Plant {
    fn info(&self, message: &str) {
        if self.logging_on {
            emit(self.log, self.env, &self.name, OK, "logEvents", message);
        }
    }

    fn fail(&mut self, call: &str, e: impl Display) -> Status {
        emit(self.log, self.env, &self.name, ERROR, "logStatusError", &format!("{call}: {e}"));
        self.mode = Mode::Failed;
        ERROR
    }

    fn require(&mut self, call: &str, allowed: &[Mode]) -> Result<(), Status> {
        if allowed.contains(&self.mode) {
            Ok(())
        } else {
            let m = self.mode;
            Err(self.fail(call, format!("not allowed in state {m:?} (allowed in {allowed:?}; FMI 2.0 section 4.2.4)")))
        }
    }
}

fn with(c: Component, call: &str, f: impl FnOnce(&mut Plant) -> Status) -> Status {
    if c.is_null() {
        return ERROR;
    }
    let p = c as *mut Plant;
    // SAFETY: a non-null component is one fmi2Instantiate returned and fmi2FreeInstance has not freed.
    match catch_unwind(AssertUnwindSafe(|| f(unsafe { &mut *p }))) {
        Ok(s) => s,
        Err(_) => {
            // SAFETY: as above; the closure's borrow ended with the panic.
            let plant = unsafe { &mut *p };
            emit(
                plant.log,
                plant.env,
                &plant.name,
                FATAL,
                "logStatusError",
                &format!("{call}: internal error (panic)"),
            );
            plant.mode = Mode::Failed;
            FATAL
        }
    }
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
    c: Component,
    on: i32,
    n: usize,
    categories: *const *const c_char,
) -> Status {
    const CALL: &str = "fmi2SetDebugLogging";
    with(c, CALL, |p| {
        let Some(cats) = slice(categories, n) else { return p.fail(CALL, "categories is NULL") };
        for &cat in cats {
            let name = text(cat).unwrap_or_default();
            if !crate::LOG_CATEGORIES.iter().any(|(n, _)| *n == name) {
                return p.fail(CALL, format!("unknown log category \"{name}\""));
            }
        }
        p.logging_on = on != 0;
        OK
    })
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
) -> Component {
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
    let plant = match r {
        Ok(Ok(p)) => p,
        Ok(Err(why)) => {
            emit(log, env, &name, ERROR, "logStatusError", &format!("fmi2Instantiate: {why}"));
            return std::ptr::null_mut();
        }
        Err(_) => {
            emit(log, env, &name, FATAL, "logStatusError", "fmi2Instantiate: internal error (panic)");
            return std::ptr::null_mut();
        }
    };
    let p = Plant { name, env, log, logging_on: logging_on != 0, mode: Mode::Instantiated, plant };
    p.info(&format!(
        "plant of scenario '{}', exchange interval {} s",
        p.plant.scenario().run.name,
        p.plant.exchange_interval()
    ));
    Box::into_raw(Box::new(p)) as Component
}

/// `fmi2FreeInstance`.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: Component) {
    if !c.is_null() {
        // SAFETY: made by Box::into_raw in fmi2Instantiate, freed once.
        drop(Box::from_raw(c as *mut Plant));
    }
}

/// `fmi2SetupExperiment`: the start time is the time of exchange 0.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: Component,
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
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: Component) -> Status {
    const CALL: &str = "fmi2EnterInitializationMode";
    with(c, CALL, |p| {
        if let Err(s) = p.require(CALL, &[Mode::Instantiated]) {
            return s;
        }
        p.mode = Mode::Initialization;
        OK
    })
}

/// `fmi2ExitInitializationMode`: step mode.
#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: Component) -> Status {
    const CALL: &str = "fmi2ExitInitializationMode";
    with(c, CALL, |p| {
        if let Err(s) = p.require(CALL, &[Mode::Initialization]) {
            return s;
        }
        p.mode = Mode::Step;
        OK
    })
}

/// `fmi2Terminate`.
#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: Component) -> Status {
    const CALL: &str = "fmi2Terminate";
    with(c, CALL, |p| {
        if let Err(s) = p.require(CALL, &[Mode::Step, Mode::Failed]) {
            return s;
        }
        p.mode = Mode::Terminated;
        OK
    })
}

/// `fmi2Reset`: back to the equilibrium, inputs 0.
#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: Component) -> Status {
    with(c, "fmi2Reset", |p| {
        p.plant.reset();
        let _ = p.plant.set_start_time(0.0);
        p.mode = Mode::Instantiated;
        OK
    })
}

/// `fmi2GetReal`.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(c: Component, vr: *const Vr, n: usize, values: *mut f64) -> Status {
    const CALL: &str = "fmi2GetReal";
    with(c, CALL, |p| {
        let (Some(vrs), Some(out)) = (slice(vr, n), slice_mut(values, n)) else {
            return p.fail(CALL, "vr or value is NULL");
        };
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            match p.plant.get(*vr) {
                Ok(v) => *o = v,
                Err(e) => return p.fail(CALL, e),
            }
        }
        OK
    })
}

/// `fmi2SetReal`: inputs.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(c: Component, vr: *const Vr, n: usize, values: *const f64) -> Status {
    const CALL: &str = "fmi2SetReal";
    with(c, CALL, |p| {
        if let Err(s) = p.require(CALL, &[Mode::Instantiated, Mode::Initialization, Mode::Step]) {
            return s;
        }
        let (Some(vrs), Some(vals)) = (slice(vr, n), slice(values, n)) else {
            return p.fail(CALL, "vr or value is NULL");
        };
        for (vr, v) in vrs.iter().zip(vals) {
            if let Err(e) = p.plant.set(*vr, *v) {
                return p.fail(CALL, e);
            }
        }
        OK
    })
}

macro_rules! no_variables_of_type {
    ($get:ident, $set:ident, $t:ty, $type_name:literal) => {
        #[doc = concat!("`", stringify!($get), "`: the plant FMU has no ", $type_name, " variables.")]
        #[no_mangle]
        pub unsafe extern "C" fn $get(c: Component, _vr: *const Vr, n: usize, _value: *mut $t) -> Status {
            no_such_type(c, stringify!($get), $type_name, n)
        }
        #[doc = concat!("`", stringify!($set), "`: the plant FMU has no ", $type_name, " variables.")]
        #[no_mangle]
        pub unsafe extern "C" fn $set(c: Component, _vr: *const Vr, n: usize, _value: *const $t) -> Status {
            no_such_type(c, stringify!($set), $type_name, n)
        }
    };
}

fn no_such_type(c: Component, call: &str, type_name: &str, n: usize) -> Status {
    with(c, call, |p| {
        if n == 0 {
            OK
        } else {
            p.fail(call, format!("the plant FMU has no {type_name} variables (all its variables are Real)"))
        }
    })
}

no_variables_of_type!(fmi2GetInteger, fmi2SetInteger, i32, "Integer");
no_variables_of_type!(fmi2GetBoolean, fmi2SetBoolean, i32, "Boolean");
no_variables_of_type!(fmi2GetString, fmi2SetString, *const c_char, "String");

/// `fmi2GetFMUstate`.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: Component, state: *mut *mut c_void) -> Status {
    const CALL: &str = "fmi2GetFMUstate";
    with(c, CALL, |p| {
        if state.is_null() {
            return p.fail(CALL, "FMUstate is NULL");
        }
        let snap = p.plant.snapshot();
        if (*state).is_null() {
            *state = Box::into_raw(Box::new(snap)) as *mut c_void;
        } else {
            // SAFETY: a non-null *state is one this function made and fmi2FreeFMUstate has not freed.
            *(*state as *mut Snapshot) = snap;
        }
        OK
    })
}

/// `fmi2SetFMUstate`.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: Component, state: *mut c_void) -> Status {
    const CALL: &str = "fmi2SetFMUstate";
    with(c, CALL, |p| {
        if state.is_null() {
            return p.fail(CALL, "FMUstate is NULL");
        }
        // SAFETY: made by fmi2GetFMUstate.
        p.plant.restore(&*(state as *const Snapshot));
        if p.mode == Mode::Failed {
            p.mode = Mode::Step;
        }
        OK
    })
}

/// `fmi2FreeFMUstate`.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: Component, state: *mut *mut c_void) -> Status {
    with(c, "fmi2FreeFMUstate", |_| {
        if !state.is_null() && !(*state).is_null() {
            // SAFETY: made by fmi2GetFMUstate, freed once.
            drop(Box::from_raw(*state as *mut Snapshot));
            *state = std::ptr::null_mut();
        }
        OK
    })
}

macro_rules! unsupported {
    ($(#[doc = $doc:literal])* $name:ident ( $($arg:ident : $ty:ty),* ) $why:literal) => {
        $(#[doc = $doc])*
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: Component, $($arg: $ty),*) -> Status {
            $(let _ = $arg;)*
            with(c, stringify!($name), |p| p.fail(stringify!($name), $why))
        }
    };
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
    /// `fmi2EnterEventMode`: model exchange only.
    fmi2EnterEventMode()
    "the plant FMU is co-simulation only"
);
unsupported!(
    /// `fmi2NewDiscreteStates`: model exchange only.
    fmi2NewDiscreteStates(_info: *mut c_void)
    "the plant FMU is co-simulation only"
);
unsupported!(
    /// `fmi2EnterContinuousTimeMode`: model exchange only.
    fmi2EnterContinuousTimeMode()
    "the plant FMU is co-simulation only"
);
unsupported!(
    /// `fmi2CompletedIntegratorStep`: model exchange only.
    fmi2CompletedIntegratorStep(_no_set: i32, _enter: *mut i32, _terminate: *mut i32)
    "the plant FMU is co-simulation only"
);
unsupported!(
    /// `fmi2SetTime`: model exchange only.
    fmi2SetTime(_t: f64)
    "the plant FMU is co-simulation only"
);
unsupported!(
    /// `fmi2SetContinuousStates`: model exchange only.
    fmi2SetContinuousStates(_x: *const f64, _n: usize)
    "the plant FMU is co-simulation only"
);
unsupported!(
    /// `fmi2GetDerivatives`: model exchange only.
    fmi2GetDerivatives(_dx: *mut f64, _n: usize)
    "the plant FMU is co-simulation only"
);
unsupported!(
    /// `fmi2GetEventIndicators`: model exchange only.
    fmi2GetEventIndicators(_z: *mut f64, _n: usize)
    "the plant FMU is co-simulation only"
);
unsupported!(
    /// `fmi2GetContinuousStates`: model exchange only.
    fmi2GetContinuousStates(_x: *mut f64, _n: usize)
    "the plant FMU is co-simulation only"
);
unsupported!(
    /// `fmi2GetNominalsOfContinuousStates`: model exchange only.
    fmi2GetNominalsOfContinuousStates(_x: *mut f64, _n: usize)
    "the plant FMU is co-simulation only"
);

/// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime` is the current time.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(c: Component, kind: i32, value: *mut f64) -> Status {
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
pub unsafe extern "C" fn fmi2GetBooleanStatus(c: Component, kind: i32, value: *mut i32) -> Status {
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
pub unsafe extern "C" fn fmi2DoStep(c: Component, t: f64, dt: f64, _no_set_prior: i32) -> Status {
    const CALL: &str = "fmi2DoStep";
    with(c, CALL, |p| {
        if let Err(s) = p.require(CALL, &[Mode::Step]) {
            return s;
        }
        match p.plant.do_step(t, dt) {
            Ok(_) => OK,
            Err(e) => p.fail(CALL, e),
        }
    })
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
