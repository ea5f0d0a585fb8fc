//! The FMI 3.0 C API of the plant FMU (fmi3Functions.h, FMI 3.0 standard section 2.3 and 4).
//!
//! Co-simulation without event mode: `fmi3InstantiateCoSimulation` reads the scenario from the resources
//! folder and builds the plant and the wind field; `fmi3EnterInitializationMode` takes the start time;
//! `fmi3ExitInitializationMode` enters step mode; `fmi3SetFloat64` sets inputs (actuator references),
//! `fmi3DoStep` advances whole exchange intervals, `fmi3GetFloat64` reads outputs; `fmi3GetFMUState` /
//! `fmi3SetFMUState` save and restore everything that changes; `fmi3Reset` goes back to the equilibrium.
//!
//! Every other function of the standard is exported too and returns `fmi3Error` with a log message naming
//! what is not supported (model exchange, scheduled execution, event mode, clocks, variables of other types
//! than Float64, serialised FMU states, directional and adjoint derivatives, output derivatives). After an
//! `fmi3Error` the instance accepts `fmi3SetFMUState`, `fmi3Reset`, `fmi3Terminate`, getters and
//! `fmi3FreeInstance` only (FMI 3.0 section 2.2.3). A Rust panic never crosses the C boundary: it is caught,
//! logged and returned as `fmi3Fatal`.

#![allow(clippy::missing_safety_doc)] // the safety contract is the FMI 3.0 standard's, for every function

use std::ffi::{c_char, c_void, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

use hmc_messages::scenario::wind::WindModel;

use crate::component::{self, text, unsupported, Component, Mode, Vr};
pub use crate::component::{Status, ERROR, FATAL, OK, WARNING};
use crate::instance::PlantInstance;
use crate::variables::{by_vr, Role};

type Instance = *mut c_void;
/// `fmi3LogMessageCallback`.
pub type LogMessage = Option<unsafe extern "C" fn(*mut c_void, Status, *const c_char, *const c_char)>;

/// The FMI 3.0 logger: the instance environment and `logMessage` of `fmi3InstantiateCoSimulation`; every
/// message starts with `[instanceName]`.
struct Logger {
    name: String,
    env: *mut c_void,
    log: LogMessage,
}

impl component::Log for Logger {
    const STATE_MACHINE: &'static str = "FMI 3.0 section 4.2";
    const REAL_TYPE: &'static str = "Float64";

    fn emit(&self, status: Status, category: &str, message: &str) {
        emit(self.log, self.env, status, category, &format!("[{}] {message}", self.name));
    }
}

fn emit(log: LogMessage, env: *mut c_void, status: Status, category: &str, message: &str) {
    if let Some(f) = log {
        let c = CString::new(category).unwrap_or_default();
        let m = CString::new(message.replace('\0', " ")).unwrap_or_default();
        // SAFETY: the callback and its environment are the importer's, as given to fmi3Instantiate*.
        unsafe { f(env, status, c.as_ptr(), m.as_ptr()) };
    }
}

/// Run `f` on the instance behind `instance`, catching panics ([`component::with`]).
unsafe fn with(instance: Instance, call: &str, f: impl FnOnce(&mut Component<Logger>) -> Status) -> Status {
    component::with(instance, call, f)
}

// ------------------------------------------------------------------------------------------------
// Inquire version, logging
// ------------------------------------------------------------------------------------------------

/// `fmi3GetVersion`: "3.0".
#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

/// `fmi3SetDebugLogging`: switch the `logEvents` messages on or off (errors and warnings are always logged).
#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    instance: Instance,
    logging_on: bool,
    n_categories: usize,
    categories: *const *const c_char,
) -> Status {
    with(instance, "fmi3SetDebugLogging", |p| {
        p.set_debug_logging("fmi3SetDebugLogging", logging_on, categories, n_categories)
    })
}

// ------------------------------------------------------------------------------------------------
// Instantiation
// ------------------------------------------------------------------------------------------------

/// `fmi3InstantiateCoSimulation`: the plant of `resourcePath/scenario.toml`; NULL (with a log message) when
/// the token does not match, the resources are missing, the scenario is invalid or event mode is requested.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instance_name: *const c_char,
    instantiation_token: *const c_char,
    resource_path: *const c_char,
    _visible: bool,
    logging_on: bool,
    event_mode_used: bool,
    _early_return_allowed: bool,
    _required_intermediate_variables: *const Vr,
    _n_required_intermediate_variables: usize,
    instance_environment: *mut c_void,
    log_message: LogMessage,
    _intermediate_update: *const c_void,
) -> Instance {
    let name = text(instance_name).unwrap_or_else(|| crate::MODEL_NAME.to_string());
    let env = instance_environment;
    let refuse = |why: String| {
        emit(log_message, env, ERROR, "logStatusError", &format!("[{name}] fmi3InstantiateCoSimulation: {why}"));
        std::ptr::null_mut()
    };
    let r = catch_unwind(AssertUnwindSafe(|| {
        let token = text(instantiation_token).unwrap_or_default();
        if token != crate::instantiation_token() {
            return Err(format!(
                "instantiation token \"{token}\" is not this binary's \"{}\": modelDescription.xml and \
                 binaries/ come from different builds; export the FMU again with `hmc export-fmu`",
                crate::instantiation_token()
            ));
        }
        if event_mode_used {
            return Err("event mode requested, but the FMU has no event mode (hasEventMode=\"false\")".into());
        }
        let Some(dir) = text(resource_path) else {
            return Err("resourcePath is NULL: the FMU needs its resources/ folder (the packed scenario)".into());
        };
        // FMI 3.0 gives a path (FMI 2.0 gave a file: URI); accept a URI from a 2.0-style importer too.
        let dir = PathBuf::from(dir.strip_prefix("file://").unwrap_or(&dir));
        PlantInstance::from_resources(&dir).map_err(|e| e.to_string())
    }));
    let plant = match r {
        Ok(Ok(p)) => p,
        Ok(Err(why)) => return refuse(why),
        Err(_) => return refuse("internal error (panic) while building the plant".into()),
    };
    component::into_raw(Component::new(Logger { name, env, log: log_message }, logging_on, plant))
}

/// The instantiation functions of the interface types the FMU does not offer: each logs why through the
/// caller's callback and returns NULL. Every one starts with `(instanceName, instantiationToken, resourcePath,
/// visible, loggingOn, instanceEnvironment, logMessage`; the rest of its arguments are written out.
macro_rules! not_co_simulation {
    ($($call:ident($($arg:ident: $t:ty),*);)+) => {
        $(
            #[doc = concat!("`", stringify!($call), "`: not supported (NULL).")]
            #[no_mangle]
            pub unsafe extern "C" fn $call(
                instance_name: *const c_char,
                _instantiation_token: *const c_char,
                _resource_path: *const c_char,
                _visible: bool,
                _logging_on: bool,
                instance_environment: *mut c_void,
                log_message: LogMessage,
                $($arg: $t),*
            ) -> Instance {
                let name = text(instance_name).unwrap_or_default();
                let why = format!("[{name}] {}: the plant FMU is co-simulation only", stringify!($call));
                emit(log_message, instance_environment, ERROR, "logStatusError", &why);
                std::ptr::null_mut()
            }
        )+
    };
}

not_co_simulation! {
    fmi3InstantiateModelExchange();
    fmi3InstantiateScheduledExecution(
        _clock_update: *const c_void,
        _lock_preemption: *const c_void,
        _unlock_preemption: *const c_void
    );
}

/// `fmi3FreeInstance`.
#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(instance: Instance) {
    component::free::<Logger>(instance)
}

// ------------------------------------------------------------------------------------------------
// Initialisation, termination, reset
// ------------------------------------------------------------------------------------------------

/// `fmi3EnterInitializationMode`: the start time becomes the time of exchange 0 (tolerance ignored: the
/// plant's integrator is fixed-step).
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    instance: Instance,
    _tolerance_defined: bool,
    _tolerance: f64,
    start_time: f64,
    stop_time_defined: bool,
    stop_time: f64,
) -> Status {
    const CALL: &str = "fmi3EnterInitializationMode";
    with(instance, CALL, |p| {
        if let Err(s) = p.require(CALL, &[Mode::Instantiated]) {
            return s;
        }
        if let Err(e) = p.plant.set_start_time(start_time) {
            return p.fail(CALL, e);
        }
        let s = p.plant.scenario();
        if stop_time_defined && s.wind.model == WindModel::Kaimal {
            let boxed = s.wind.box_length(s.run.duration);
            if stop_time - start_time > boxed + p.plant.exchange_interval() {
                let m = format!(
                    "stop time {stop_time} s: the turbulence box is {boxed} s long and periodic, so the wind repeats \
                     after {boxed} s; export with --set run.duration={} for a box as long as the run",
                    stop_time - start_time
                );
                p.warn(&m);
            }
        }
        p.mode = Mode::Initialization;
        OK
    })
}

/// `fmi3ExitInitializationMode`: enter step mode.
#[no_mangle]
pub unsafe extern "C" fn fmi3ExitInitializationMode(instance: Instance) -> Status {
    const CALL: &str = "fmi3ExitInitializationMode";
    with(instance, CALL, |p| {
        let s = p.enter(CALL, &[Mode::Initialization], Mode::Step);
        if s == OK {
            p.info(&format!("step mode at t = {} s", p.plant.time()));
        }
        s
    })
}

/// `fmi3Terminate`.
#[no_mangle]
pub unsafe extern "C" fn fmi3Terminate(instance: Instance) -> Status {
    const CALL: &str = "fmi3Terminate";
    with(instance, CALL, |p| p.terminate(CALL, &[Mode::Initialization, Mode::Step, Mode::Failed]))
}

/// `fmi3Reset`: back to the equilibrium, inputs 0, state Instantiated.
#[no_mangle]
pub unsafe extern "C" fn fmi3Reset(instance: Instance) -> Status {
    with(instance, "fmi3Reset", |p| p.reset())
}

// ------------------------------------------------------------------------------------------------
// Float64 getters and setters
// ------------------------------------------------------------------------------------------------

/// Runs `call` on the instance once the Float64 call's counts agree: FMI 3 passes nValues beside
/// nValueReferences, and every variable of this FMU is a scalar.
unsafe fn with_scalars(
    instance: Instance,
    call: &'static str,
    n_value_references: usize,
    n_values: usize,
    f: impl FnOnce(&mut Component<Logger>, &str) -> Status,
) -> Status {
    with(instance, call, |p| {
        if n_values == n_value_references {
            f(p, call)
        } else {
            p.fail(
                call,
                format!("nValues = {n_values} ≠ nValueReferences = {n_value_references} (all variables are scalars)"),
            )
        }
    })
}

/// `fmi3GetFloat64`: time, inputs as set, outputs of the current state (every variable is a scalar).
#[no_mangle]
pub unsafe extern "C" fn fmi3GetFloat64(
    instance: Instance,
    vrs: *const Vr,
    n_vrs: usize,
    values: *mut f64,
    nv: usize,
) -> Status {
    with_scalars(instance, "fmi3GetFloat64", n_vrs, nv, |p, call| p.get_reals(call, vrs, nv, values))
}

/// `fmi3SetFloat64`: set inputs (before the initialisation, during it and in step mode).
#[no_mangle]
pub unsafe extern "C" fn fmi3SetFloat64(
    instance: Instance,
    vrs: *const Vr,
    n_vrs: usize,
    values: *const f64,
    nv: usize,
) -> Status {
    with_scalars(instance, "fmi3SetFloat64", n_vrs, nv, |p, call| p.set_reals(call, vrs, nv, values))
}

/// Getters and setters of the types the FMU has no variables of: fine for zero value references, an error
/// otherwise. Every one takes `(instance, valueReferences, nValueReferences, …)`; the scalar types' `…` is
/// `(values, nValues)`, Binary's and Clock's are written out.
macro_rules! no_variables_of_type {
    ($get:ident, $set:ident, $t:ty, $type_name:literal) => {
        no_variables_of_type!($type_name: $get(_values: *mut $t, _nv: usize); $set(_values: *const $t, _nv: usize););
    };
    ($type_name:literal: $($call:ident($($arg:ident: $t:ty),*);)+) => {
        $(
            #[doc = concat!("`", stringify!($call), "`: the plant FMU has no ", $type_name, " variables.")]
            #[no_mangle]
            pub unsafe extern "C" fn $call(instance: Instance, _vrs: *const Vr, n: usize, $($arg: $t),*) -> Status {
                no_such_type(instance, stringify!($call), $type_name, n)
            }
        )+
    };
}

unsafe fn no_such_type(instance: Instance, call: &str, type_name: &str, n: usize) -> Status {
    with(instance, call, |p| p.no_such_type(call, type_name, n))
}

no_variables_of_type!(fmi3GetFloat32, fmi3SetFloat32, f32, "Float32");
no_variables_of_type!(fmi3GetInt8, fmi3SetInt8, i8, "Int8");
no_variables_of_type!(fmi3GetUInt8, fmi3SetUInt8, u8, "UInt8");
no_variables_of_type!(fmi3GetInt16, fmi3SetInt16, i16, "Int16");
no_variables_of_type!(fmi3GetUInt16, fmi3SetUInt16, u16, "UInt16");
no_variables_of_type!(fmi3GetInt32, fmi3SetInt32, i32, "Int32");
no_variables_of_type!(fmi3GetUInt32, fmi3SetUInt32, u32, "UInt32");
no_variables_of_type!(fmi3GetInt64, fmi3SetInt64, i64, "Int64");
no_variables_of_type!(fmi3GetUInt64, fmi3SetUInt64, u64, "UInt64");
no_variables_of_type!(fmi3GetBoolean, fmi3SetBoolean, bool, "Boolean");
no_variables_of_type!(fmi3GetString, fmi3SetString, *const c_char, "String");
no_variables_of_type!("Binary":
    fmi3GetBinary(_sizes: *mut usize, _values: *mut *const u8, _nv: usize);
    fmi3SetBinary(_sizes: *const usize, _values: *const *const u8, _nv: usize););
no_variables_of_type!("Clock":
    fmi3GetClock(_values: *mut bool);
    fmi3SetClock(_values: *const bool););

// ------------------------------------------------------------------------------------------------
// Variable dependencies
// ------------------------------------------------------------------------------------------------

/// `fmi3GetNumberOfVariableDependencies`: 0 for every output (no direct feed-through, as in
/// `<ModelStructure>`).
#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(instance: Instance, vr: Vr, n: *mut usize) -> Status {
    const CALL: &str = "fmi3GetNumberOfVariableDependencies";
    with(instance, CALL, |p| match by_vr(vr).map(|v| v.role) {
        Some(Role::Output(_)) if !n.is_null() => {
            *n = 0;
            OK
        }
        Some(Role::Output(_)) => p.fail(CALL, "nDependencies is NULL"),
        _ => p.fail(CALL, format!("value reference {vr} is not an output (dependencies are defined for outputs)")),
    })
}

/// `fmi3GetVariableDependencies`: outputs have none, so only `nDependencies = 0` is valid.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetVariableDependencies(
    instance: Instance,
    dependent: Vr,
    _element_indices_of_dependent: *mut usize,
    _independents: *mut Vr,
    _element_indices_of_independents: *mut usize,
    _dependency_kinds: *mut i32,
    n_dependencies: usize,
) -> Status {
    const CALL: &str = "fmi3GetVariableDependencies";
    with(instance, CALL, |p| match by_vr(dependent).map(|v| v.role) {
        Some(Role::Output(_)) if n_dependencies == 0 => OK,
        Some(Role::Output(_)) => p.fail(CALL, format!("output {dependent} has 0 dependencies, not {n_dependencies}")),
        _ => p.fail(CALL, format!("value reference {dependent} is not an output")),
    })
}

// ------------------------------------------------------------------------------------------------
// FMU state
// ------------------------------------------------------------------------------------------------

/// `fmi3GetFMUState`: a copy of everything that changes (reuses `*state` when it is one of ours).
#[no_mangle]
pub unsafe extern "C" fn fmi3GetFMUState(instance: Instance, state: *mut *mut c_void) -> Status {
    with(instance, "fmi3GetFMUState", |p| p.get_state("fmi3GetFMUState", state))
}

/// `fmi3SetFMUState`: restore a state saved with `fmi3GetFMUState` (also after an fmi3Error).
#[no_mangle]
pub unsafe extern "C" fn fmi3SetFMUState(instance: Instance, state: *mut c_void) -> Status {
    with(instance, "fmi3SetFMUState", |p| p.set_state("fmi3SetFMUState", state))
}

/// `fmi3FreeFMUState`.
#[no_mangle]
pub unsafe extern "C" fn fmi3FreeFMUState(instance: Instance, state: *mut *mut c_void) -> Status {
    with(instance, "fmi3FreeFMUState", |_| component::free_state(state))
}

unsupported!(
    /// `fmi3SerializedFMUStateSize`: not supported (canSerializeFMUState="false").
    fmi3SerializedFMUStateSize(_state: *mut c_void, _size: *mut usize)
    "serialised FMU states are not supported (canSerializeFMUState=\"false\"); use fmi3GetFMUState"
);
unsupported!(
    /// `fmi3SerializeFMUState`: not supported.
    fmi3SerializeFMUState(_state: *mut c_void, _bytes: *mut u8, _size: usize)
    "serialised FMU states are not supported (canSerializeFMUState=\"false\"); use fmi3GetFMUState"
);
unsupported!(
    /// `fmi3DeserializeFMUState`: not supported.
    fmi3DeserializeFMUState(_bytes: *const u8, _size: usize, _state: *mut *mut c_void)
    "serialised FMU states are not supported (canSerializeFMUState=\"false\")"
);
unsupported!(
    /// `fmi3GetDirectionalDerivative`: not supported.
    fmi3GetDirectionalDerivative(_unknowns: *const Vr, _nu: usize, _knowns: *const Vr, _nk: usize, _seed: *const f64, _ns: usize, _sens: *mut f64, _nsens: usize)
    "directional derivatives are not provided (providesDirectionalDerivatives=\"false\")"
);
unsupported!(
    /// `fmi3GetAdjointDerivative`: not supported.
    fmi3GetAdjointDerivative(_unknowns: *const Vr, _nu: usize, _knowns: *const Vr, _nk: usize, _seed: *const f64, _ns: usize, _sens: *mut f64, _nsens: usize)
    "adjoint derivatives are not provided (providesAdjointDerivatives=\"false\")"
);
unsupported!(
    /// `fmi3EnterConfigurationMode`: not supported (no structural parameters).
    fmi3EnterConfigurationMode()
    "the FMU has no structural parameters (no configuration mode); the scenario is fixed at export"
);
unsupported!(
    /// `fmi3ExitConfigurationMode`: not supported.
    fmi3ExitConfigurationMode()
    "the FMU has no structural parameters (no configuration mode)"
);
unsupported!(
    "the FMU has no clocks",
    "no clocks":
    fmi3GetIntervalDecimal(_vrs: *const Vr, _n: usize, _intervals: *mut f64, _qualifiers: *mut i32),
    fmi3GetIntervalFraction(_vrs: *const Vr, _n: usize, _counters: *mut u64, _resolutions: *mut u64, _qualifiers: *mut i32),
    fmi3GetShiftDecimal(_vrs: *const Vr, _n: usize, _shifts: *mut f64),
    fmi3GetShiftFraction(_vrs: *const Vr, _n: usize, _counters: *mut u64, _resolutions: *mut u64),
    fmi3SetIntervalDecimal(_vrs: *const Vr, _n: usize, _intervals: *const f64),
    fmi3SetIntervalFraction(_vrs: *const Vr, _n: usize, _counters: *const u64, _resolutions: *const u64),
    fmi3SetShiftDecimal(_vrs: *const Vr, _n: usize, _shifts: *const f64),
    fmi3SetShiftFraction(_vrs: *const Vr, _n: usize, _counters: *const u64, _resolutions: *const u64)
);
unsupported!(
    "the FMU has no event mode (hasEventMode=\"false\")",
    "no event mode":
    fmi3EvaluateDiscreteStates(),
    fmi3UpdateDiscreteStates(_need_update: *mut bool, _terminate: *mut bool, _nominals_changed: *mut bool, _values_changed: *mut bool, _next_defined: *mut bool, _next_time: *mut f64),
    fmi3EnterEventMode()
);
unsupported!(
    /// `fmi3EnterStepMode`: only after event mode, which the FMU does not have.
    fmi3EnterStepMode()
    "the FMU has no event mode (hasEventMode=\"false\"): fmi3ExitInitializationMode enters step mode"
);
unsupported!(
    /// `fmi3GetOutputDerivatives`: not provided (maxOutputDerivativeOrder 0).
    fmi3GetOutputDerivatives(_vrs: *const Vr, _n: usize, _orders: *const i32, _values: *mut f64, _nv: usize)
    "output derivatives are not provided"
);
unsupported!(
    /// `fmi3ActivateModelPartition`: scheduled execution only.
    fmi3ActivateModelPartition(_clock: Vr, _time: f64)
    "the plant FMU is co-simulation only (no scheduled execution)"
);
// Model exchange.
unsupported!(
    "the plant FMU is co-simulation only",
    "model exchange only":
    fmi3EnterContinuousTimeMode(),
    fmi3CompletedIntegratorStep(_no_set_prior: bool, _enter_event_mode: *mut bool, _terminate: *mut bool),
    fmi3SetTime(_time: f64),
    fmi3SetContinuousStates(_x: *const f64, _n: usize),
    fmi3GetContinuousStateDerivatives(_dx: *mut f64, _n: usize),
    fmi3GetEventIndicators(_z: *mut f64, _n: usize),
    fmi3GetContinuousStates(_x: *mut f64, _n: usize),
    fmi3GetNominalsOfContinuousStates(_x: *mut f64, _n: usize),
    fmi3GetNumberOfEventIndicators(_n: *mut usize),
    fmi3GetNumberOfContinuousStates(_n: *mut usize)
);

// ------------------------------------------------------------------------------------------------
// Co-simulation step
// ------------------------------------------------------------------------------------------------

/// `fmi3DoStep`: advance whole exchange intervals with the inputs held; no events, no early return.
#[no_mangle]
pub unsafe extern "C" fn fmi3DoStep(
    instance: Instance,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior_to_current_point: bool,
    event_handling_needed: *mut bool,
    terminate_simulation: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> Status {
    const CALL: &str = "fmi3DoStep";
    with(instance, CALL, |p| {
        for b in [event_handling_needed, terminate_simulation, early_return] {
            if !b.is_null() {
                *b = false;
            }
        }
        let s = p.do_step(CALL, current_communication_point, communication_step_size);
        if !last_successful_time.is_null() {
            *last_successful_time = p.plant.time();
        }
        s
    })
}
