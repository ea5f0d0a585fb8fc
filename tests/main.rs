//! The end-to-end tests: real `hmc` binaries as separate processes over loopback Zenoh, real MCAP files.
//!
//! One test binary for all of them (one link instead of one per file, see `Cargo.toml`); each module is one
//! capability and keeps its file. Run one with its module path as the filter:
//! `cargo test --release --workspace --test e2e faults_nodes::`. `tests/controller_doc.rs` is a binary of its own.
//!
//! The test harness runs two tests at a time (as many as the machine's cores), now also from different modules:
//! each test uses its own free port and run prefix, and tests of one module that must not overlap take that
//! module's lock.

mod common;
#[path = "common/faults.rs"]
#[allow(dead_code)]
mod faults;
// The recordings' test support (synthetic lockstep recordings), for `hmc resim`'s exit codes.
#[path = "../recordings/tests/support/mod.rs"]
#[allow(unused_imports)]
mod recordings_support;

mod controller_contract;
mod controller_cosim_matches_in_process;
mod faults_inputs;
mod faults_nodes;
mod faults_physical;
mod fmu_controller;
mod hub_motion;
mod launcher_helpers;
mod live_view_layout;
mod live_view_run;
mod plant_fmu;
mod python_controller;
mod recordings_kill9;
mod recordings_reference;
mod resim_exit_codes;
mod runtime_impostor;
mod runtime_launcher;
mod runtime_lockstep;
mod runtime_realtime;
mod runtime_run_files;
mod security_acl;
mod wind_node;
