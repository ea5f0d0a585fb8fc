//! Turbulence, TurbSim files and aerodynamic loads.
//!
//! Every file of this folder is a module of this one test binary (one release link instead of one per file).
//! Run one file's tests with its module as the filter:
//! `cargo test --release --workspace --test integration aero::`.

mod aero;
mod bts;
mod turbulence;
mod twist_sign;
