//! The FMI 3.0 co-simulation C API, loaded from the FMU's shared library (status check, logging and loading
//! shared with FMI 2.0 in api.rs).
//!
//! Only the functions a master needs for a controller are bound: `fmi3InstantiateCoSimulation` (no event mode,
//! no early return, no intermediate update), `fmi3EnterInitializationMode`/`ExitInitializationMode`,
//! get/set `Float64`, set `Int32`/`Boolean`, `fmi3DoStep`, `fmi3Reset`, `fmi3Terminate`, `fmi3FreeInstance`.

use std::ffi::{c_char, c_double, c_uint, c_void, CString};
use std::path::Path;

use super::api::{self, c_string, c_text, fmi_library, Fmi, SharedLibrary, Status};
use super::model::FmiVersion;
use super::FmuError;

type Instance3 = *mut c_void;
const V: FmiVersion = FmiVersion::V3;

/// `fmi3LogMessageCallback(instanceEnvironment, status, category, message)`; the environment is the
/// instance name (a NUL-terminated string the [`Instance`] owns).
type LogMessage = unsafe extern "C" fn(*mut c_void, Status, *const c_char, *const c_char);
type IntermediateUpdate =
    Option<unsafe extern "C" fn(*mut c_void, c_double, bool, bool, bool, bool, *mut bool, *mut c_double)>;

unsafe extern "C" fn log_message(env: *mut c_void, status: Status, category: *const c_char, message: *const c_char) {
    api::log_message(V, &c_text(env as *const c_char), status, &c_text(category), &c_text(message));
}

fmi_library!(V, "FMI 3.0", {
    FInstantiate = fn(
        *const c_char, // instanceName
        *const c_char, // instantiationToken
        *const c_char, // resourcePath
        bool,          // visible
        bool,          // loggingOn
        bool,          // eventModeUsed
        bool,          // earlyReturnAllowed
        *const c_uint, // requiredIntermediateVariables
        usize,         // nRequiredIntermediateVariables
        *mut c_void,   // instanceEnvironment
        LogMessage,
        IntermediateUpdate,
    ) -> Instance3: instantiate = "fmi3InstantiateCoSimulation";
    FFree = fn(Instance3): free_instance = "fmi3FreeInstance";
    FEnterInit = fn(Instance3, bool, c_double, c_double, bool, c_double) -> Status:
        enter_initialization_mode = "fmi3EnterInitializationMode";
    FInst = fn(Instance3) -> Status:
        exit_initialization_mode = "fmi3ExitInitializationMode", terminate = "fmi3Terminate", reset = "fmi3Reset";
    FGetF64 = fn(Instance3, *const c_uint, usize, *mut c_double, usize) -> Status: get_float64 = "fmi3GetFloat64";
    FSetF64 = fn(Instance3, *const c_uint, usize, *const c_double, usize) -> Status: set_float64 = "fmi3SetFloat64";
    FSetI32 = fn(Instance3, *const c_uint, usize, *const i32, usize) -> Status: set_int32 = "fmi3SetInt32";
    FSetBool = fn(Instance3, *const c_uint, usize, *const bool, usize) -> Status: set_boolean = "fmi3SetBoolean";
    /// `fmi3DoStep(instance, currentCommunicationPoint, communicationStepSize, noSetFMUStatePriorToCurrentPoint,
    /// *eventHandlingNeeded, *terminateSimulation, *earlyReturn, *lastSuccessfulTime)`.
    FDoStep = fn(Instance3, c_double, c_double, bool, *mut bool, *mut bool, *mut bool, *mut c_double) -> Status:
        do_step = "fmi3DoStep";
});

/// One instance of an FMI 3.0 co-simulation FMU. Dropping it terminates it (when initialised and not failed)
/// and frees it.
pub struct Instance {
    lib: Library,
    inst: Instance3,
    /// The instance name, also the logger's instance environment (its heap buffer does not move).
    _name: CString,
    initialised: bool,
    /// A call returned `fmi3Error`/`fmi3Fatal`: no `fmi3Terminate` then.
    failed: bool,
}

impl Instance {
    /// `fmi3InstantiateCoSimulation(name, token, resource_path, visible = false, loggingOn = false,
    /// eventModeUsed = false, earlyReturnAllowed = false, no intermediate variables, …)`; `resource_path` is the
    /// absolute path of the unpacked `resources/` directory with a trailing `/`.
    pub fn new(lib: Library, name: &str, token: &str, resource_path: &str) -> Result<Self, FmuError> {
        let (name_c, token_c, path_c) = (c_string(name)?, c_string(token)?, c_string(resource_path)?);
        // SAFETY: valid NUL-terminated strings; the environment (the name) lives as long as the instance.
        let inst = unsafe {
            (lib.instantiate)(
                name_c.as_ptr(),
                token_c.as_ptr(),
                path_c.as_ptr(),
                false,
                false,
                false,
                false,
                std::ptr::null(),
                0,
                name_c.as_ptr() as *mut c_void,
                log_message,
                None,
            )
        };
        if inst.is_null() {
            return Err(FmuError::Call(
                "fmi3InstantiateCoSimulation returned NULL (see the FMU's log messages above)".into(),
            ));
        }
        Ok(Self { lib, inst, _name: name_c, initialised: false, failed: false })
    }

    fn check(&mut self, what: &str, s: Status) -> Result<(), FmuError> {
        let r = api::check(V, what, s);
        if matches!(r, Err(FmuError::Call(_))) {
            self.failed = true;
        }
        r
    }
}

impl Fmi for Instance {
    fn enter_initialization(&mut self, start: f64) -> Result<(), FmuError> {
        // SAFETY: inst is a live instance of this library (here and below).
        let s = unsafe { (self.lib.enter_initialization_mode)(self.inst, false, 0.0, start, false, 0.0) };
        self.check("fmi3EnterInitializationMode", s)
    }

    fn exit_initialization(&mut self) -> Result<(), FmuError> {
        let s = unsafe { (self.lib.exit_initialization_mode)(self.inst) };
        self.check("fmi3ExitInitializationMode", s)?;
        self.initialised = true;
        Ok(())
    }

    fn reset(&mut self) -> Result<(), FmuError> {
        let s = unsafe { (self.lib.reset)(self.inst) };
        self.initialised = false;
        self.failed = false;
        self.check("fmi3Reset", s)
    }

    fn set_real(&mut self, vr: &[u32], v: &[f64]) -> Result<(), FmuError> {
        debug_assert_eq!(vr.len(), v.len());
        // SAFETY: both slices have vr.len() elements (scalars: nValues = nValueReferences).
        let s = unsafe { (self.lib.set_float64)(self.inst, vr.as_ptr(), vr.len(), v.as_ptr(), v.len()) };
        self.check("fmi3SetFloat64", s)
    }

    fn get_real(&mut self, vr: &[u32], v: &mut [f64]) -> Result<(), FmuError> {
        debug_assert_eq!(vr.len(), v.len());
        // SAFETY: both slices have vr.len() elements.
        let s = unsafe { (self.lib.get_float64)(self.inst, vr.as_ptr(), vr.len(), v.as_mut_ptr(), v.len()) };
        self.check("fmi3GetFloat64", s)
    }

    fn set_integer(&mut self, vr: u32, v: i32) -> Result<(), FmuError> {
        // SAFETY: one element each.
        let s = unsafe { (self.lib.set_int32)(self.inst, &vr, 1, &v, 1) };
        self.check("fmi3SetInt32", s)
    }

    fn set_boolean(&mut self, vr: u32, v: bool) -> Result<(), FmuError> {
        // SAFETY: one element each.
        let s = unsafe { (self.lib.set_boolean)(self.inst, &vr, 1, &v, 1) };
        self.check("fmi3SetBoolean", s)
    }

    /// `fmi3DoStep(t, h, noSetFMUStatePriorToCurrentPoint = true, …)`. `terminateSimulation` set by the FMU
    /// ends the instance (as `fmi3Error` does); an early return (not allowed at instantiation) too; a
    /// `fmi3Discard` names `lastSuccessfulTime`. `eventHandlingNeeded` has no meaning without event mode.
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), FmuError> {
        let (mut event, mut terminate, mut early, mut last) = (false, false, false, f64::NAN);
        let s = unsafe { (self.lib.do_step)(self.inst, t, h, true, &mut event, &mut terminate, &mut early, &mut last) };
        let what = format!("fmi3DoStep(t = {t} s, h = {h} s)");
        if s >= api::ERROR {
            return self.check(&what, s);
        }
        if terminate {
            self.failed = true;
            return Err(FmuError::Call(format!(
                "{what} returned {} with terminateSimulation = true at lastSuccessfulTime = {last} s: the FMU \
                 ends the simulation (see its log messages)",
                api::status_name(V, s)
            )));
        }
        match self.check(&what, s) {
            Err(FmuError::Discard(m)) => return Err(FmuError::Discard(format!("{m} (lastSuccessfulTime = {last} s)"))),
            r => r?,
        }
        if early {
            self.failed = true;
            return Err(FmuError::Call(format!(
                "{what} returned early at lastSuccessfulTime = {last} s, although instantiated with \
                 earlyReturnAllowed = false"
            )));
        }
        Ok(())
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: inst is live until fmi3FreeInstance, which is the last call; `_name` outlives it.
        unsafe {
            if self.initialised && !self.failed {
                let _ = (self.lib.terminate)(self.inst);
            }
            (self.lib.free_instance)(self.inst);
        }
    }
}
