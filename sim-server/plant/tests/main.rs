//! The plant checked against physics and the study.
//!
//! Every file of this folder is a module of this one test binary (one release link instead of one per file).
//! Run one file's tests with its module as the filter:
//! `cargo test --release --workspace --test integration actuators_and_faults::`.

mod common;

mod actuators_and_faults;
mod couplings_against_the_study;
mod equilibrium_and_pendulum;
mod methods_and_signs;
mod moving_hub;
mod planar_models;
