//! What the FMI 2.0 and FMI 3.0 C APIs share: one instance behind the importer's pointer, its state machine,
//! error logging, panic catching, the Float64 (`fmi2Real`) getters and setters, and the FMU-state functions.
//!
//! [`crate::fmi2`] and [`crate::fmi3`] are thin: each declares its C signatures, its logger callback (a
//! [`Log`]) and its instantiation, and calls into a [`Component`] for the rest, so both standards answer the
//! same call with the same checks and the same messages. Status codes are equal in both standards (`OK` 0,
//! `Warning` 1, `Error` 3, `Fatal` 4).

use std::ffi::{c_char, c_void, CStr};
use std::fmt::Display;
use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::instance::{PlantInstance, Snapshot};

/// `fmi2Status` / `fmi3Status`.
pub type Status = i32;
/// `fmi2OK` / `fmi3OK`.
pub const OK: Status = 0;
/// `fmi2Warning` / `fmi3Warning`.
pub const WARNING: Status = 1;
/// `fmi2Error` / `fmi3Error`.
pub const ERROR: Status = 3;
/// `fmi2Fatal` / `fmi3Fatal`.
pub const FATAL: Status = 4;

/// A value reference (`fmi2ValueReference` / `fmi3ValueReference`).
pub(crate) type Vr = u32;

/// The states an instance goes through (co-simulation, no event mode; FMI 2.0 section 4.2.4, FMI 3.0
/// section 4.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Mode {
    Instantiated,
    Initialization,
    Step,
    Terminated,
    /// A call returned an error: set FMU state, reset, terminate, getters and free instance only.
    Failed,
}

/// The importer's logger, as each standard passes it.
pub(crate) trait Log {
    /// "FMI 2.0 section 4.2.4": where the standard's state machine is, for error messages.
    const STATE_MACHINE: &'static str;
    /// The name of the one variable type the FMU has ("Real", "Float64").
    const REAL_TYPE: &'static str;
    /// Send one message (`message` is plain text, never a format).
    fn emit(&self, status: Status, category: &str, message: &str);
}

/// One instance: the plant, its FMI state and the importer's logger.
pub(crate) struct Component<L> {
    pub(crate) log: L,
    pub(crate) logging_on: bool,
    pub(crate) mode: Mode,
    pub(crate) plant: PlantInstance,
}

impl<L: Log> Component<L> {
    /// A new instance in state Instantiated; logs what it was built from (`logEvents`).
    pub(crate) fn new(log: L, logging_on: bool, plant: PlantInstance) -> Self {
        let c = Self { log, logging_on, mode: Mode::Instantiated, plant };
        c.info(&format!(
            "plant of scenario '{}' ({}), exchange interval {} s",
            c.plant.scenario().run.name,
            c.plant.scenario().plant.configuration.name(),
            c.plant.exchange_interval()
        ));
        c
    }

    /// A `logEvents` message, when debug logging is on.
    pub(crate) fn info(&self, message: &str) {
        if self.logging_on {
            self.log.emit(OK, "logEvents", message);
        }
    }

    /// A warning (always logged).
    pub(crate) fn warn(&self, message: &str) {
        self.log.emit(WARNING, "logStatusWarning", message);
    }

    /// Log an error of `call`, enter the error state, return the error status.
    pub(crate) fn fail(&mut self, call: &str, e: impl Display) -> Status {
        self.log.emit(ERROR, "logStatusError", &format!("{call}: {e}"));
        self.mode = Mode::Failed;
        ERROR
    }

    /// `Ok` when the instance is in one of `allowed`, else the error status (logged).
    pub(crate) fn require(&mut self, call: &str, allowed: &[Mode]) -> Result<(), Status> {
        if allowed.contains(&self.mode) {
            Ok(())
        } else {
            let m = self.mode;
            Err(self.fail(call, format!("not allowed in state {m:?} (allowed in {allowed:?}; {})", L::STATE_MACHINE)))
        }
    }

    /// Move from one of `from` to `to`.
    pub(crate) fn enter(&mut self, call: &str, from: &[Mode], to: Mode) -> Status {
        if let Err(s) = self.require(call, from) {
            return s;
        }
        self.mode = to;
        OK
    }

    /// `*SetDebugLogging`: switch the `logEvents` messages (errors and warnings are always logged); every
    /// category must be one of [`crate::LOG_CATEGORIES`].
    pub(crate) unsafe fn set_debug_logging(
        &mut self,
        call: &str,
        on: bool,
        categories: *const *const c_char,
        n: usize,
    ) -> Status {
        let Some(cats) = slice(categories, n) else { return self.fail(call, "categories is NULL") };
        for &c in cats {
            let name = text(c).unwrap_or_default();
            if !crate::LOG_CATEGORIES.iter().any(|(n, _)| *n == name) {
                let known: Vec<_> = crate::LOG_CATEGORIES.iter().map(|(n, _)| *n).collect();
                return self.fail(call, format!("unknown log category \"{name}\" (known: {known:?})"));
            }
        }
        self.logging_on = on;
        OK
    }

    /// `*Reset`: back to the equilibrium, inputs 0, state Instantiated.
    pub(crate) fn reset(&mut self) -> Status {
        self.plant.reset();
        let _ = self.plant.set_start_time(0.0);
        self.mode = Mode::Instantiated;
        OK
    }

    /// `*Terminate` from one of `from`.
    pub(crate) fn terminate(&mut self, call: &str, from: &[Mode]) -> Status {
        if let Err(s) = self.require(call, from) {
            return s;
        }
        self.info(&format!("terminated at t = {} s after {} exchanges", self.plant.time(), self.plant.exchanges()));
        self.mode = Mode::Terminated;
        OK
    }

    /// `fmi2GetReal` / `fmi3GetFloat64`: time, inputs as set, outputs of the current state (all scalars).
    pub(crate) unsafe fn get_reals(&mut self, call: &str, vrs: *const Vr, n: usize, values: *mut f64) -> Status {
        let (Some(vrs), Some(out)) = (slice(vrs, n), slice_mut(values, n)) else {
            return self.fail(call, "valueReferences or values is NULL");
        };
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            match self.plant.get(*vr) {
                Ok(v) => *o = v,
                Err(e) => return self.fail(call, e),
            }
        }
        OK
    }

    /// `fmi2SetReal` / `fmi3SetFloat64`: inputs, before the initialisation, during it and in step mode.
    pub(crate) unsafe fn set_reals(&mut self, call: &str, vrs: *const Vr, n: usize, values: *const f64) -> Status {
        if let Err(s) = self.require(call, &[Mode::Instantiated, Mode::Initialization, Mode::Step]) {
            return s;
        }
        let (Some(vrs), Some(vals)) = (slice(vrs, n), slice(values, n)) else {
            return self.fail(call, "valueReferences or values is NULL");
        };
        for (vr, v) in vrs.iter().zip(vals) {
            if let Err(e) = self.plant.set(*vr, *v) {
                return self.fail(call, e);
            }
        }
        OK
    }

    /// A getter or setter of a type the FMU has no variables of: fine for zero value references.
    pub(crate) fn no_such_type(&mut self, call: &str, type_name: &str, n: usize) -> Status {
        if n == 0 {
            OK
        } else {
            self.fail(
                call,
                format!("the plant FMU has no {type_name} variables (all its variables are {})", L::REAL_TYPE),
            )
        }
    }

    /// `*DoStep`: whole exchange intervals with the inputs held.
    pub(crate) fn do_step(&mut self, call: &str, t: f64, dt: f64) -> Status {
        if let Err(s) = self.require(call, &[Mode::Step]) {
            return s;
        }
        match self.plant.do_step(t, dt) {
            Ok(_) => OK,
            Err(e) => self.fail(call, e),
        }
    }

    /// `*GetFMUstate`: a copy of everything that changes (reuses `*state` when it is one of ours).
    pub(crate) unsafe fn get_state(&mut self, call: &str, state: *mut *mut c_void) -> Status {
        if state.is_null() {
            return self.fail(call, "FMUState is NULL");
        }
        let snap = self.plant.snapshot();
        if (*state).is_null() {
            *state = Box::into_raw(Box::new(snap)) as *mut c_void;
        } else {
            // SAFETY: a non-null *state is one this function made and free_state has not freed.
            *(*state as *mut Snapshot) = snap;
        }
        OK
    }

    /// `*SetFMUstate`: restore a state saved by [`Self::get_state`] (also after an error).
    pub(crate) unsafe fn set_state(&mut self, call: &str, state: *mut c_void) -> Status {
        if state.is_null() {
            return self.fail(call, "FMUState is NULL");
        }
        // SAFETY: made by get_state (the importer's contract).
        self.plant.restore(&*(state as *const Snapshot));
        if self.mode == Mode::Failed {
            self.mode = Mode::Step;
        }
        OK
    }
}

/// `*FreeFMUstate`.
pub(crate) unsafe fn free_state(state: *mut *mut c_void) -> Status {
    if !state.is_null() && !(*state).is_null() {
        // SAFETY: made by Component::get_state, freed once.
        drop(Box::from_raw(*state as *mut Snapshot));
        *state = std::ptr::null_mut();
    }
    OK
}

/// The new instance as the importer's pointer.
pub(crate) fn into_raw<L: Log>(c: Component<L>) -> *mut c_void {
    Box::into_raw(Box::new(c)) as *mut c_void
}

/// `*FreeInstance`.
pub(crate) unsafe fn free<L: Log>(instance: *mut c_void) {
    if !instance.is_null() {
        // SAFETY: made by into_raw, freed once (the importer's contract).
        drop(Box::from_raw(instance as *mut Component<L>));
    }
}

/// Run `f` on the instance behind `instance`; a panic is caught, logged and returned as `Fatal` (it never
/// crosses the C boundary), and the instance enters the error state.
pub(crate) unsafe fn with<L: Log>(
    instance: *mut c_void,
    call: &str,
    f: impl FnOnce(&mut Component<L>) -> Status,
) -> Status {
    if instance.is_null() {
        return ERROR;
    }
    let p = instance as *mut Component<L>;
    // SAFETY: a non-null instance is one into_raw made and free has not freed (the importer's side of the
    // FMI contract); calls on one instance are not concurrent.
    match catch_unwind(AssertUnwindSafe(|| f(unsafe { &mut *p }))) {
        Ok(s) => s,
        Err(e) => {
            let what = e
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            // SAFETY: as above; the closure's borrow ended with the panic.
            let c = unsafe { &mut *p };
            c.log.emit(FATAL, "logStatusError", &format!("{call}: internal error (panic): {what}"));
            c.mode = Mode::Failed;
            FATAL
        }
    }
}

/// Functions of capabilities the FMU does not have: log and return the error status. Expands to
/// `#[no_mangle] extern "C"` functions whose first argument is the instance, calling the invoking module's
/// `with`.
macro_rules! unsupported {
    // Several entry points refused for one reason, each documented as "`name`: note.":
    // `unsupported!("why", "note": f(a: T), g());`
    ($why:literal, $note:literal: $( $name:ident ( $($arg:ident : $ty:ty),* ) ),+ $(,)?) => {
        $(
            unsupported!(#[doc = concat!("`", stringify!($name), "`: ", $note, ".")] $name($($arg: $ty),*) $why);
        )+
    };
    ($(#[doc = $doc:expr])* $name:ident ( $($arg:ident : $ty:ty),* ) $why:literal) => {
        $(#[doc = $doc])*
        #[no_mangle]
        pub unsafe extern "C" fn $name(instance: *mut std::ffi::c_void, $($arg: $ty),*) -> Status {
            $(let _ = $arg;)*
            with(instance, stringify!($name), |p| p.fail(stringify!($name), $why))
        }
    };
}
pub(crate) use unsupported;

/// The `n` elements at `p` (an empty slice for n = 0); `None` for a null pointer with n > 0.
pub(crate) unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        Some(std::slice::from_raw_parts(p, n))
    }
}

/// As [`slice`], mutable.
pub(crate) unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        Some(std::slice::from_raw_parts_mut(p, n))
    }
}

/// A C string (lossy UTF-8); `None` for NULL.
pub(crate) unsafe fn text(p: *const c_char) -> Option<String> {
    if p.is_null() {
        None
    } else {
        Some(CStr::from_ptr(p).to_string_lossy().into_owned())
    }
}
