//! # hmc-plant — the 6-DOF single-blade installation system as a plain library
//!
//! The study's plant (van der Bend 2023, chapters 4–5, appendices D–E; every equation and parameter in
//! MODEL.md §1–4): crane tip, lower block with XY frame and gyroscopes, blade + yoke and two counterweights,
//! coupled by the main hoist, the tugger lines, the UQC, the XY-table and COG-shift cylinders and the power
//! swivel, under gravity and the wind loads the wind node computes. No I/O, no async, no threads, no time:
//! a step is a pure function of ([`PlantModel`], [`PlantState`], [`Inputs`]) and therefore deterministic.
//!
//! Shape (MuJoCo's model/data split): [`PlantModel`] holds everything fixed and is built once from the
//! scenario (parameters, derived unstretched lengths, the static-equilibrium start, the factorised implicit
//! operator); [`PlantState`] holds everything that changes; [`PlantModel::step_exchange`] advances one
//! exchange interval; [`PlantModel::observe`] gives the published `hmc_messages::PlantState`.
//!
//! ```
//! use hmc_messages::scenario::Scenario;
//! let mut sc = Scenario::default();
//! sc.run.duration = 1.0;
//! let model = hmc_plant::PlantModel::new(&sc).unwrap();
//! let last = hmc_plant::runner::run(&model, |_| Default::default(), |_| None, |_| {}).unwrap();
//! assert_eq!(model.observe(&last).step, 100);
//! ```
//!
//! See `docs/plant.md` for the model, frames, integrator and signs.

#![allow(clippy::needless_range_loop)] // index loops mirror the study's per-axis / per-line equations

pub mod actuators;
pub mod bodies;
pub mod configuration;
pub mod couplings;
pub mod equilibrium;
pub mod faults;
pub mod integrator;
pub mod linearise;
pub mod observe;
pub mod runner;
pub mod sensors;

pub use configuration::PlantModel;
pub use integrator::{PlantState, StepParameters};

/// Inputs held constant over one exchange interval.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Inputs {
    /// Aerodynamic force/moment on the blade COG (G axes) and optional vane loads.
    pub wind: hmc_messages::WindLoads,
    /// Actuator references. `None` ⇒ watchdog safe state: every cylinder holds its current stroke
    /// (reference = stroke), gyroscope precession-rate reference 0, power-swivel rate 0, wind vanes hold
    /// their angle; `flags.safe_state` is raised.
    pub command: Option<hmc_messages::Command>,
}

/// What can go wrong building or stepping the plant.
#[derive(Debug, thiserror::Error)]
pub enum PlantError {
    /// The scenario is invalid for the plant (names the key where known).
    #[error("plant configuration: {0}")]
    Config(String),
    /// The initial static equilibrium could not be found.
    #[error("static equilibrium not found: {0}")]
    Equilibrium(String),
    /// The state became non-finite or physically absurd.
    #[error("plant diverged at step {step} (t = {time:.3} s): {detail}")]
    Diverged {
        /// Exchange index at which the divergence was detected.
        step: u64,
        /// Simulation time \[s\].
        time: f64,
        /// What was detected.
        detail: String,
    },
    /// A numerical operation failed (singular implicit operator, ...).
    #[error("plant numerics: {0}")]
    Numerics(String),
}
