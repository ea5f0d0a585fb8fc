//! Errors of the wind library.

/// Everything that can go wrong building a wind field or the aerodynamic model.
#[derive(Debug, thiserror::Error)]
pub enum WindError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// File path.
        path: String,
        /// Cause.
        source: std::io::Error,
    },
    /// A TurbSim .bts file is malformed (truncated, wrong id, impossible header values, ...).
    #[error("{path}: not a valid TurbSim full-field .bts file: {message}")]
    Bts {
        /// File path.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// A wind-field or aero parameter is unusable (the message names it).
    #[error("wind parameter {key}: {message}")]
    Parameter {
        /// Scenario key, e.g. `wind.grid_ny`.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// The embedded blade or polar table is inconsistent (a build defect, reported rather than panicking).
    #[error("embedded blade data {table}: {message}")]
    Data {
        /// Table name.
        table: &'static str,
        /// What is wrong.
        message: String,
    },
}

impl WindError {
    pub(crate) fn param(key: &str, message: impl Into<String>) -> Self {
        Self::Parameter { key: key.into(), message: message.into() }
    }
}
