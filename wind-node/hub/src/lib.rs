//! # hmc-hub — the hub as a moving target, as a plain library (no I/O)
//!
//! The study fixes the hub (assumption 11, §3.1) and names its motion the first piece of future work
//! (chapter 7): waves excite the tower, the hub sways, and the blade root must follow the hub, not a point in
//! space. This crate gives the hub's motion for `[hub] source`:
//!
//! - [`structure`]: the first fore-aft and side-side bending modes of the IEA 15 MW tower on its monopile
//!   (finite elements from the reference data's tower, monopile and RNA, every value cited in [`params`]);
//! - [`jonswap`]: irregular waves from a JONSWAP spectrum (H_s, T_p, γ) and their Morison load;
//! - [`tower`]: the two modes' dynamics under waves and wind drag (tower, nacelle, parked feathered rotor);
//! - [`trajectory`]: a recorded hub trajectory from a CSV file (text in, no file access here);
//! - [`HubMotionSource`]: either of them behind one call per exchange, giving the `hub/motion` payload.
//!
//! The source node (wind-node, which has the wind field the tower drag needs) is the I/O shell around it.

pub mod jonswap;
pub mod openfast;
pub mod params;
pub mod structure;
pub mod tower;
pub mod trajectory;

use hmc_messages::scenario::{HubSource, Scenario};
use hmc_messages::{HubMotion, SCHEMA_VERSION};

pub use tower::{HubKinematics, SeaConfig, Tower, TowerConfig};
pub use trajectory::Trajectory;

/// What can go wrong building a hub-motion source.
#[derive(Debug, thiserror::Error)]
pub enum HubError {
    /// A non-physical sea state (says what to change).
    #[error("hub sea state: {0}")]
    SeaState(String),
    /// The structural model could not be built.
    #[error("hub tower model: {0}")]
    Structure(String),
    /// A bad trajectory file: line (1-based; 0 = the file as a whole) and what is wrong.
    #[error("hub trajectory file, line {line}: {message}")]
    File {
        /// Line number.
        line: usize,
        /// What is wrong and what to do.
        message: String,
    },
    /// `source = "file"` without the file's text.
    #[error("hub trajectory file: {0}")]
    Missing(String),
}

/// The tower configuration a scenario asks for.
pub fn tower_config(s: &Scenario) -> TowerConfig {
    let h = &s.hub;
    let (u, d) = (s.wind.mean_speed, s.wind.direction);
    TowerConfig {
        sea: (h.significant_wave_height > 0.0).then(|| SeaConfig {
            hs: h.significant_wave_height,
            tp: h.peak_period,
            gamma: h.peak_enhancement,
            direction: h.wave_direction,
            components: h.wave_components as usize,
            cutoff: h.wave_cutoff_factor,
            seed: s.run.seed.wrapping_add(h.wave_seed_offset),
        }),
        wind_drag: h.wind_drag,
        mean_wind: [u * d.cos(), u * d.sin(), 0.0],
        shear_exponent: s.wind.shear_exponent,
        installed_blades: h.installed_blades,
        structural_damping: h.structural_damping,
        ramp_time: h.ramp_time,
    }
}

/// The nominal hub p_hub,0 in G \[m\]: the blade root's target, blade COG + root offset (MODEL.md §2).
pub fn nominal_hub(s: &Scenario) -> [f64; 3] {
    let (c, r) = (s.plant.geometry.blade_cog, s.plant.geometry.blade_root);
    [c[0] + r[0], c[1] + r[1], c[2] + r[2]]
}

/// A hub-motion source: the tower model or a recorded trajectory.
#[derive(Debug, Clone)]
pub enum HubMotionSource {
    /// The IEA 15 MW tower under waves and wind.
    Tower(Box<Tower>),
    /// A recorded trajectory.
    File(Trajectory),
}

impl HubMotionSource {
    /// The source of scenario `s`, `None` for the fixed hub. `file_text`: the contents of `hub.file` (read
    /// by the caller) for source `file`.
    pub fn from_scenario(s: &Scenario, file_text: Option<&str>) -> Result<Option<Self>, HubError> {
        Ok(match s.hub.source {
            HubSource::None => None,
            HubSource::Tower => Some(Self::Tower(Box::new(Tower::new(tower_config(s))?))),
            HubSource::File => {
                let text = file_text.ok_or_else(|| HubError::Missing(format!("`{}` was not read", s.hub.file)))?;
                Some(Self::File(Trajectory::parse(text)?))
            }
        })
    }

    /// `tower` or `file` (the payload's `source`).
    pub fn name(&self) -> &'static str {
        match self {
            Self::Tower(_) => "tower",
            Self::File(_) => "file",
        }
    }

    /// The hub at time 0.
    pub fn initial(&self) -> HubKinematics {
        match self {
            Self::Tower(t) => t.current(),
            Self::File(f) => {
                let (d, v) = f.at(0.0);
                HubKinematics { displacement: d, velocity: v, acceleration: [0.0; 3] }
            }
        }
    }

    /// Advance by `dt` to time `t` = previous + `dt` with hub-height wind `wind` (G, m/s; unused by a file).
    pub fn advance(&mut self, t: f64, dt: f64, wind: [f64; 3]) -> HubKinematics {
        match self {
            Self::Tower(tower) => tower.step(dt, wind),
            Self::File(f) => {
                let (d, v) = f.at(t);
                let (_, v0) = f.at(t - dt);
                let a = [(v[0] - v0[0]) / dt, (v[1] - v0[1]) / dt, (v[2] - v0[2]) / dt];
                HubKinematics { displacement: d, velocity: v, acceleration: a }
            }
        }
    }

    /// True when a file source has run past its last sample (the hub holds still from there).
    pub fn ended(&self, t: f64) -> bool {
        matches!(self, Self::File(f) if f.ended(t))
    }
}

/// The `hub/motion` payload of `kinematics` for plant-state `step` at `sim_time`.
pub fn message(seq: u64, step: u64, sim_time: f64, source: &str, nominal: [f64; 3], k: &HubKinematics) -> HubMotion {
    let d = k.displacement;
    HubMotion {
        schema_version: SCHEMA_VERSION,
        seq,
        step,
        sim_time,
        source: source.to_string(),
        position: [nominal[0] + d[0], nominal[1] + d[1], nominal[2] + d[2]],
        displacement: d,
        velocity: k.velocity,
        acceleration: k.acceleration,
    }
}
