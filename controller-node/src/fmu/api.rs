//! What the FMI 2.0 and FMI 3.0 bindings (fmi2.rs, fmi3.rs) share: the [`Fmi`] calls the controller makes,
//! the status codes and their check, the FMU's log messages, and loading the shared library.
//!
//! Both standards number their status alike (OK 0, Warning 1, Discard 2, Error 3, Fatal 4; FMI 2.0 also
//! Pending 5). Every call's status is checked the same way: Warning is logged, Discard is a failed step,
//! Error/Fatal end the instance.

use std::ffi::{c_char, c_int, CStr, CString};
use std::path::Path;

use super::model::FmiVersion;
use super::FmuError;

/// `fmi2Status` / `fmi3Status` (a C enum).
pub type Status = c_int;
pub const OK: Status = 0;
pub const WARNING: Status = 1;
pub const DISCARD: Status = 2;
pub const ERROR: Status = 3;
pub const FATAL: Status = 4;
pub const PENDING: Status = 5;

/// The calls the controller makes on one co-simulation instance, whatever its FMI version (docs/fmi.md,
/// "Timing rules"). The instance is terminated (when initialised) and freed when dropped.
pub trait Fmi {
    /// Into initialisation at start time `start`: FMI 2.0 `fmi2SetupExperiment` + `fmi2EnterInitializationMode`,
    /// FMI 3.0 `fmi3EnterInitializationMode` (no tolerance, no stop time).
    fn enter_initialization(&mut self, start: f64) -> Result<(), FmuError>;
    /// `ExitInitializationMode`: the instance steps from now on.
    fn exit_initialization(&mut self) -> Result<(), FmuError>;
    /// `Reset`: back to the instantiated state (parameters at their start values).
    fn reset(&mut self) -> Result<(), FmuError>;
    /// `fmi2SetReal` / `fmi3SetFloat64` of scalars.
    fn set_real(&mut self, vr: &[u32], v: &[f64]) -> Result<(), FmuError>;
    /// `fmi2GetReal` / `fmi3GetFloat64` of scalars.
    fn get_real(&mut self, vr: &[u32], v: &mut [f64]) -> Result<(), FmuError>;
    /// `fmi2SetInteger` / `fmi3SetInt32` of one scalar.
    fn set_integer(&mut self, vr: u32, v: i32) -> Result<(), FmuError>;
    /// `fmi2SetBoolean` / `fmi3SetBoolean` of one scalar.
    fn set_boolean(&mut self, vr: u32, v: bool) -> Result<(), FmuError>;
    /// `DoStep(t, h)` over the whole interval; `Discard` is [`FmuError::Discard`].
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), FmuError>;
}

/// Name of a status in `version` (`fmi2OK`, `fmi3Discard`, …).
pub fn status_name(version: FmiVersion, s: Status) -> String {
    let name = match s {
        OK => "OK",
        WARNING => "Warning",
        DISCARD => "Discard",
        ERROR => "Error",
        FATAL => "Fatal",
        PENDING if version == FmiVersion::V2 => "Pending",
        _ => return format!("unknown status {s}"),
    };
    format!("{}{name}", version.prefix())
}

/// The result of call `what` that returned `s`.
pub fn check(version: FmiVersion, what: &str, s: Status) -> Result<(), FmuError> {
    match s {
        OK => Ok(()),
        WARNING => {
            tracing::warn!("{what} returned {}", status_name(version, s));
            Ok(())
        }
        DISCARD => Err(FmuError::Discard(format!("{what} returned {}", status_name(version, s)))),
        _ => Err(FmuError::Call(format!("{what} returned {}", status_name(version, s)))),
    }
}

/// A C string from the FMU (NULL reads as empty).
///
/// # Safety
/// `p` is NULL or a NUL-terminated string that lives for the call.
pub unsafe fn c_text(p: *const c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        CStr::from_ptr(p).to_string_lossy().into_owned()
    }
}

/// A Rust string for the FMU, refused when it holds a NUL byte.
pub fn c_string(s: &str) -> Result<CString, FmuError> {
    CString::new(s).map_err(|_| FmuError::ModelDescription(format!("NUL byte in \"{s}\"")))
}

/// Log one message of the FMU's logger callback, at the level of its status.
pub fn log_message(version: FmiVersion, instance: &str, status: Status, category: &str, message: &str) {
    match status {
        OK => tracing::debug!(fmu = instance, category, "{message}"),
        WARNING => tracing::warn!(fmu = instance, category, "{message}"),
        _ => tracing::error!(fmu = instance, category, status = status_name(version, status), "{message}"),
    }
}

/// Declares `Library`, the bound functions of one FMU's shared library (kept alive with it), and
/// `Library::load`, which binds each field to the standard's function of that name. One entry per C signature:
/// `Alias = fn(arguments) -> Result: field = "fmiXName", …;` declares `type Alias = unsafe extern "C" fn(…)` and
/// binds the functions of that signature (fmi2.rs, fmi3.rs).
///
/// Each signature must be the one the standard gives those names (fmi2FunctionTypes.h, fmi3FunctionTypes.h);
/// `load` relies on it.
macro_rules! fmi_library {
    ($version:expr, $standard:literal, {
        $($(#[$doc:meta])* $alias:ident = fn($($arg:ty),* $(,)?) $(-> $ret:ty)?: $($field:ident = $symbol:literal),+;)+
    }) => {
        $($(#[$doc])* type $alias = unsafe extern "C" fn($($arg),*) $(-> $ret)?;)+

        #[doc = concat!("The bound functions of one ", $standard, " FMU's library (kept alive with it).")]
        pub struct Library {
            _lib: SharedLibrary,
            $($($field: $alias,)+)+
        }

        impl Library {
            #[doc = concat!("Load the shared library and bind the ", $standard, " functions (plain names: no prefix).")]
            pub fn load(path: &Path) -> Result<Self, FmuError> {
                let lib = SharedLibrary::open(path, $version)?;
                // SAFETY: each field's type is the standard's signature for its name (the macro's contract);
                // the library lives in `_lib` as long as the pointers.
                unsafe { Ok(Self { $($($field: lib.function($symbol)?,)+)+ _lib: lib }) }
            }
        }
    };
}
pub(crate) use fmi_library;

/// An FMU's shared library, with its functions looked up by name.
pub struct SharedLibrary {
    lib: libloading::Library,
    path: String,
    version: FmiVersion,
}

impl SharedLibrary {
    /// Load the library of an FMI `version` FMU.
    pub fn open(path: &Path, version: FmiVersion) -> Result<Self, FmuError> {
        // SAFETY: loading a library runs its initialisers: the FMU is code the user chose to run.
        let lib = unsafe { libloading::Library::new(path) }
            .map_err(|e| FmuError::Library(format!("cannot load {}: {e}", path.display())))?;
        Ok(Self { lib, path: path.display().to_string(), version })
    }

    /// The function `name` (plain FMI names: no prefix).
    ///
    /// # Safety
    /// `T` is the function pointer type the standard gives `name`; the pointer is used only while `self` lives.
    pub unsafe fn function<T: Copy>(&self, name: &str) -> Result<T, FmuError> {
        let symbol = format!("{name}\0");
        let s: libloading::Symbol<T> = self.lib.get(symbol.as_bytes()).map_err(|e| {
            let v = match self.version {
                FmiVersion::V2 => "FMI 2.0",
                FmiVersion::V3 => "FMI 3.0",
            };
            FmuError::Library(format!("{} has no function {name} (not an {v} FMU?): {e}", self.path))
        })?;
        Ok(*s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statuses_are_named_and_checked_alike_in_both_versions() {
        assert_eq!(status_name(FmiVersion::V2, DISCARD), "fmi2Discard");
        assert_eq!(status_name(FmiVersion::V3, FATAL), "fmi3Fatal");
        assert_eq!(status_name(FmiVersion::V3, PENDING), "unknown status 5");
        for v in [FmiVersion::V2, FmiVersion::V3] {
            assert!(check(v, "x", OK).is_ok() && check(v, "x", WARNING).is_ok());
            assert!(check(v, "x", DISCARD).is_err_and(|e| e.is_step_fault()));
            let e = check(v, "DoStep", ERROR).unwrap_err();
            assert!(!e.is_step_fault() && e.to_string().contains(&format!("{}Error", v.prefix())), "{e}");
        }
    }
}
