//! `hmc-cosim`: the launcher and command-line interface of the hook-mounted-compensator co-simulation.
//!
//! `hmc` alone runs the embedded reference scenario (= `hmc run`): sim-server, wind-node, controller-node
//! and the recorder as separate processes over Zenoh on a free loopback port, then prints the KPIs. Each
//! node can also be started alone (`hmc sim-server`, `hmc wind-node`, ...), see docs/runtime.md.
//!
//! The `hmc` binary (`src/main.rs`) only calls [`cli::main`]. The code is this library so that it is compiled
//! once: a binary's unit tests compile the whole binary a second time as a test harness. Its tests are in the
//! end-to-end test binary (`tests/launcher_helpers.rs` and the others), so the library has no test target.

pub mod bench;
pub mod breakdown;
pub mod cli;
pub mod export_fmu;
pub mod in_process;
pub mod launcher;
pub mod null_node;
