//! The FMI 2.0 co-simulation C API, loaded from the FMU's shared library (status check, logging and loading
//! shared with FMI 3.0 in api.rs).
//!
//! Only the functions a master needs for a controller are bound: instantiate, setup, initialise, get/set
//! Real/Integer/Boolean, doStep, reset, terminate, free.

use std::ffi::{c_char, c_double, c_int, c_uint, c_void};
use std::path::Path;

use super::api::{self, c_string, c_text, fmi_library, Fmi, SharedLibrary, Status};
use super::model::FmiVersion;
use super::FmuError;

type Component = *mut c_void;
const CO_SIMULATION: c_int = 1;
const TRUE: c_int = 1;
const FALSE: c_int = 0;
const V: FmiVersion = FmiVersion::V2;

/// `fmi2CallbackLogger` is variadic in C. Rust cannot define a C-variadic function on stable, so the logger
/// takes the five fixed arguments only (on the C ABIs we build for, extra variadic arguments are ignored by a
/// callee that does not read them); the message is logged as the FMU wrote it, `%` directives unexpanded.
type Logger = unsafe extern "C" fn(*mut c_void, *const c_char, Status, *const c_char, *const c_char);
type Allocate = unsafe extern "C" fn(usize, usize) -> *mut c_void;
type Free = unsafe extern "C" fn(*mut c_void);
type StepFinished = Option<unsafe extern "C" fn(*mut c_void, Status)>;

#[repr(C)]
struct CallbackFunctions {
    logger: Logger,
    allocate_memory: Allocate,
    free_memory: Free,
    step_finished: StepFinished,
    component_environment: *mut c_void,
}

unsafe extern "C" fn logger(
    _env: *mut c_void,
    instance: *const c_char,
    status: Status,
    category: *const c_char,
    message: *const c_char,
) {
    api::log_message(V, &c_text(instance), status, &c_text(category), &c_text(message));
}

unsafe extern "C" fn allocate(n: usize, size: usize) -> *mut c_void {
    libc::calloc(n, size)
}

unsafe extern "C" fn free(p: *mut c_void) {
    libc::free(p)
}

fmi_library!(V, "FMI 2.0", {
    FInstantiate = fn(
        *const c_char,
        c_int,
        *const c_char,
        *const c_char,
        *const CallbackFunctions,
        c_int,
        c_int,
    ) -> Component: instantiate = "fmi2Instantiate";
    FFree = fn(Component): free_instance = "fmi2FreeInstance";
    FSetup = fn(Component, c_int, c_double, c_double, c_int, c_double) -> Status:
        setup_experiment = "fmi2SetupExperiment";
    FComp = fn(Component) -> Status:
        enter_initialization_mode = "fmi2EnterInitializationMode",
        exit_initialization_mode = "fmi2ExitInitializationMode", terminate = "fmi2Terminate", reset = "fmi2Reset";
    FGetReal = fn(Component, *const c_uint, usize, *mut c_double) -> Status: get_real = "fmi2GetReal";
    FSetReal = fn(Component, *const c_uint, usize, *const c_double) -> Status: set_real = "fmi2SetReal";
    FSetInt = fn(Component, *const c_uint, usize, *const c_int) -> Status:
        set_integer = "fmi2SetInteger", set_boolean = "fmi2SetBoolean";
    FDoStep = fn(Component, c_double, c_double, c_int) -> Status: do_step = "fmi2DoStep";
});

/// One instance of an FMI 2.0 co-simulation FMU. Dropping it terminates (when initialised) and frees it.
pub struct Instance {
    lib: Library,
    comp: Component,
    _callbacks: Box<CallbackFunctions>,
    initialised: bool,
}

impl Instance {
    /// `fmi2Instantiate(name, fmi2CoSimulation, guid, resource_uri, …, visible = false, loggingOn = false)`;
    /// `resource_uri` is the `file://` URI of the unpacked `resources/` directory.
    pub fn new(lib: Library, name: &str, guid: &str, resource_uri: &str) -> Result<Self, FmuError> {
        let (name_c, guid_c, uri_c) = (c_string(name)?, c_string(guid)?, c_string(resource_uri)?);
        let callbacks = Box::new(CallbackFunctions {
            logger,
            allocate_memory: allocate,
            free_memory: free,
            step_finished: None,
            component_environment: std::ptr::null_mut(),
        });
        // SAFETY: valid NUL-terminated strings; the callbacks outlive the instance (kept in the struct).
        let comp = unsafe {
            (lib.instantiate)(
                name_c.as_ptr(),
                CO_SIMULATION,
                guid_c.as_ptr(),
                uri_c.as_ptr(),
                &*callbacks,
                FALSE,
                FALSE,
            )
        };
        if comp.is_null() {
            return Err(FmuError::Call("fmi2Instantiate returned NULL (see the FMU's log messages above)".into()));
        }
        Ok(Self { lib, comp, _callbacks: callbacks, initialised: false })
    }
}

impl Fmi for Instance {
    fn enter_initialization(&mut self, start: f64) -> Result<(), FmuError> {
        // SAFETY: comp is a live instance of this library (here and below).
        let s = unsafe { (self.lib.setup_experiment)(self.comp, FALSE, 0.0, start, FALSE, 0.0) };
        api::check(V, "fmi2SetupExperiment", s)?;
        let s = unsafe { (self.lib.enter_initialization_mode)(self.comp) };
        api::check(V, "fmi2EnterInitializationMode", s)
    }

    fn exit_initialization(&mut self) -> Result<(), FmuError> {
        let s = unsafe { (self.lib.exit_initialization_mode)(self.comp) };
        api::check(V, "fmi2ExitInitializationMode", s)?;
        self.initialised = true;
        Ok(())
    }

    fn reset(&mut self) -> Result<(), FmuError> {
        let s = unsafe { (self.lib.reset)(self.comp) };
        self.initialised = false;
        api::check(V, "fmi2Reset", s)
    }

    fn set_real(&mut self, vr: &[u32], v: &[f64]) -> Result<(), FmuError> {
        debug_assert_eq!(vr.len(), v.len());
        // SAFETY: both slices have vr.len() elements.
        let s = unsafe { (self.lib.set_real)(self.comp, vr.as_ptr(), vr.len(), v.as_ptr()) };
        api::check(V, "fmi2SetReal", s)
    }

    fn get_real(&mut self, vr: &[u32], v: &mut [f64]) -> Result<(), FmuError> {
        debug_assert_eq!(vr.len(), v.len());
        // SAFETY: both slices have vr.len() elements.
        let s = unsafe { (self.lib.get_real)(self.comp, vr.as_ptr(), vr.len(), v.as_mut_ptr()) };
        api::check(V, "fmi2GetReal", s)
    }

    fn set_integer(&mut self, vr: u32, v: i32) -> Result<(), FmuError> {
        // SAFETY: one element each.
        let s = unsafe { (self.lib.set_integer)(self.comp, &vr, 1, &v) };
        api::check(V, "fmi2SetInteger", s)
    }

    fn set_boolean(&mut self, vr: u32, v: bool) -> Result<(), FmuError> {
        let b = if v { TRUE } else { FALSE };
        // SAFETY: one element each.
        let s = unsafe { (self.lib.set_boolean)(self.comp, &vr, 1, &b) };
        api::check(V, "fmi2SetBoolean", s)
    }

    /// `fmi2DoStep(t, h, noSetFMUStatePriorToCurrentPoint = true)`.
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), FmuError> {
        let s = unsafe { (self.lib.do_step)(self.comp, t, h, TRUE) };
        api::check(V, &format!("fmi2DoStep(t = {t} s, h = {h} s)"), s)
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: comp is live until fmi2FreeInstance, which is the last call.
        unsafe {
            if self.initialised {
                let _ = (self.lib.terminate)(self.comp);
            }
            (self.lib.free_instance)(self.comp);
        }
    }
}
