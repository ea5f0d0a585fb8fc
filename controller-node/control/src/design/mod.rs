//! The study's linear design work (§3.5): its 1-DOF models ([`models`], chapter 3 and appendix C) and their
//! audit against the study's tables ([`audit`]), on the linear-systems types of [`hmc_linear`] (re-exported
//! here: [`StateSpace`], [`PidGains`], [`LoopAnalysis`], …). A linearisation of the 6-DOF plant
//! (`hmc_plant::linearise`) is analysed the same way: its `LinearModel` carries a [`StateSpace`].

pub mod audit;
pub mod models;

pub use hmc_linear::*;
