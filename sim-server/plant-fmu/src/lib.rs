//! # hmc-plant-fmu — the plant with its wind model as an FMI 3.0 co-simulation FMU
//!
//! The shared library this crate builds (`libhmc_plant_fmu.so`) is the binary of the FMU that
//! `hmc export-fmu OUT.fmu [--scenario FILE] [--set k=v]` packs (docs/fmi.md, "The plant as an FMU"):
//!
//! ```text
//! OUT.fmu
//! ├── modelDescription.xml              [`description::model_description`] of the scenario
//! ├── binaries/x86_64-linux/hmc_plant.so  this library (binaries/linux64/ for FMI 2.0)
//! └── resources/scenario.toml           the effective scenario (every key); resources/wind.bts for a bts wind
//! ```
//!
//! - [`variables`]: the inputs (actuator references, the fields of `controller/command`) and outputs (fields of
//!   `plant/state` and `wind/loads`), value references, units.
//! - [`instance`]: one instance as plain Rust: `hmc_plant` and `hmc_wind` stepping exactly as the lockstep
//!   co-simulation does (state k → wind loads k and command k → step to k + 1).
//! - `component`: what both C APIs share (the instance behind the importer's pointer, its state machine,
//!   logging, panic catching, the Float64 getters and setters, FMU states); [`fmi2`] and [`fmi3`] are the two
//!   standards' signatures and loggers around it.
//! - [`fmi2`]: the FMI 2.0 C functions on the same instance (`hmc export-fmu --fmi-version 2`, for importers
//!   without FMI 3.0 such as libcosim).
//! - [`fmi3`]: the FMI 3.0 C functions (every function of `fmi3Functions.h`; what the FMU does not support —
//!   model exchange, scheduled execution, event mode, other variable types, serialised states, derivatives —
//!   returns `fmi3Error` with a log message).

mod component;
pub mod description;
pub mod fmi2;
pub mod fmi3;
pub mod instance;
pub mod variables;

/// `modelName` of the FMU.
pub const MODEL_NAME: &str = "hmc-plant";
/// `modelIdentifier`: the FMU's binary is `binaries/<platform>/hmc_plant.so`.
pub const MODEL_IDENTIFIER: &str = "hmc_plant";
/// The FMI version of an exported FMU: the same library implements both APIs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmiVersion {
    /// FMI 2.0 co-simulation (for importers without FMI 3.0, e.g. libcosim).
    V2,
    /// FMI 3.0 co-simulation (the default).
    V3,
}

impl FmiVersion {
    /// The folder under `binaries/` of the only platform the FMU has a binary for.
    pub fn platform(self) -> &'static str {
        match self {
            Self::V2 => "linux64",
            Self::V3 => "x86_64-linux",
        }
    }

    /// `fmiVersion`.
    pub fn name(self) -> &'static str {
        match self {
            Self::V2 => "2.0",
            Self::V3 => "3.0",
        }
    }
}
/// File name of this crate's shared library as cargo builds it (next to the `hmc` binary).
pub const LIBRARY_FILE: &str = "libhmc_plant_fmu.so";
/// The scenario in the FMU's `resources/` folder.
pub const SCENARIO_RESOURCE: &str = "scenario.toml";
/// `wind.bts_file` in the FMU's `resources/` folder, when the scenario's wind is a TurbSim file.
pub const BTS_RESOURCE: &str = "wind.bts";
/// `Command.controller_id` of the commands the FMU builds from its inputs.
pub const MASTER_ID: &str = "fmi3-master";
/// Log categories (`<LogCategories>`): name, what they carry.
pub const LOG_CATEGORIES: [(&str, &str); 3] = [
    ("logStatusError", "errors: the call returned fmi3Error or fmi3Fatal, with what to do"),
    ("logStatusWarning", "warnings: e.g. a stop time beyond the periodic turbulence box"),
    ("logEvents", "instantiation and initialisation (the scenario and exchange interval used)"),
];

/// This build's source fingerprint (`build.rs`: a hash of every file the FMU is built from). It is in the
/// shared library as these bytes, which `hmc export-fmu` looks for in the library it packs
/// ([`library_matches_this_build`]).
pub const SOURCE_FINGERPRINT: &str = concat!("hmc-plant-fmu-sources-", env!("HMC_PLANT_FMU_SOURCES"));

/// Whether the shared library `binary` was built from the same sources as this code: it contains
/// [`SOURCE_FINGERPRINT`]. A library next to `hmc` that cargo did not rebuild after a change to the plant
/// (it builds the cdylib only with `--workspace`) fails this.
pub fn library_matches_this_build(binary: &[u8]) -> bool {
    let tag = SOURCE_FINGERPRINT.as_bytes();
    binary.windows(tag.len()).any(|w| w == tag)
}

/// `instantiationToken`: this crate's version and a hash of the variable table and of the build's source
/// fingerprint, so that a binary only instantiates with a modelDescription.xml that has its variables and
/// was written from the same sources.
pub fn instantiation_token() -> String {
    // FNV-1a, 64 bit: the same on every platform for the same sources (the fingerprint changes with them).
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |s: &str| {
        for b in s.bytes().chain([0u8]) {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for v in variables::variables() {
        let role = match v.role {
            variables::Role::Independent => "independent",
            variables::Role::Input(_) => "input",
            variables::Role::Output(_) => "output",
        };
        eat(&v.vr.to_string());
        eat(v.name);
        eat(v.unit);
        eat(role);
    }
    eat(SOURCE_FINGERPRINT);
    format!("{{hmc-plant-fmu-{}-{h:016x}}}", env!("CARGO_PKG_VERSION"))
}
