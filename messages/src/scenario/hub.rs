//! `[hub]`: the turbine hub as a moving target (issue #20; the study's assumption 11, §3.1, fixed it, and its
//! chapter 7 names hub motion the first piece of future work).
//!
//! - `source = "none"` (default): the study's fixed hub at p_hub,0 = (41.87, −28.62, 150.00) m. Nothing is
//!   published on `hub/motion` and every plant state is exactly what it was before the hub could move.
//! - `source = "tower"`: the first fore-aft and side-side modes of the IEA 15 MW tower on its monopile
//!   (hmc-hub's `structure` module), parked and feathered rotor, excited by irregular long-crested waves
//!   (JONSWAP: `significant_wave_height` H_s, `peak_period` T_p, `peak_enhancement` γ, heading
//!   `wave_direction`) and, with `wind_drag`, by the wind on the tower, nacelle and rotor.
//! - `source = "file"`: a recorded hub trajectory, the CSV of docs/scenario.md (`file`).
//!
//! A non-physical sea state is refused: H_s/T_p beyond the limiting steepness of DNV-RP-C205 (2010) §3.5.5.4,
//! S_p = 2π·H_s/(g·T_p²) ≤ 1/15 for T_p ≤ 8 s, ≤ 1/25 for T_p ≥ 15 s, linear in between.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::{check_range, ScenarioError};

/// Standard gravity for the wave steepness [m/s²] (the plant's own g is `plant.gravity`; the sea-state check
/// uses the value the DNV steepness limit is written with).
pub const STEEPNESS_GRAVITY: f64 = 9.80665;

/// Limiting average wave steepness S_p = 2π·H_s/(g·T_p²) of a sea state with peak period `tp` \[s\], DNV-RP-C205
/// (2010) §3.5.5.4: 1/15 for T_p ≤ 8 s, 1/25 for T_p ≥ 15 s, linear interpolation in between.
pub fn limiting_steepness(tp: f64) -> f64 {
    const T_SHORT: f64 = 8.0;
    const T_LONG: f64 = 15.0;
    const S_SHORT: f64 = 1.0 / 15.0;
    const S_LONG: f64 = 1.0 / 25.0;
    if tp <= T_SHORT {
        S_SHORT
    } else if tp >= T_LONG {
        S_LONG
    } else {
        S_SHORT + (S_LONG - S_SHORT) * (tp - T_SHORT) / (T_LONG - T_SHORT)
    }
}

/// Average wave steepness S_p = 2π·H_s/(g·T_p²) [-].
pub fn steepness(hs: f64, tp: f64) -> f64 {
    2.0 * std::f64::consts::PI * hs / (STEEPNESS_GRAVITY * tp * tp)
}

/// Where the hub's motion comes from.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum HubSource {
    /// The study's fixed hub (default).
    #[default]
    None,
    /// The IEA 15 MW monopile tower model under waves and wind.
    Tower,
    /// A recorded trajectory from `hub.file`.
    File,
}

/// `[hub]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct HubParams {
    /// `none` (fixed hub, the study), `tower` or `file`.
    pub source: HubSource,
    /// Significant wave height H_s \[m\] (source `tower`).
    pub significant_wave_height: f64,
    /// Spectral peak period T_p \[s\] (source `tower`).
    pub peak_period: f64,
    /// JONSWAP peak-enhancement factor γ [-] (3.3: the JONSWAP mean; 1: Pierson–Moskowitz).
    pub peak_enhancement: f64,
    /// Wave heading: direction the waves travel to, from G x (the rotor axis, fore-aft) towards G y \[rad\].
    pub wave_direction: f64,
    /// Number of wave components of the irregular sea [-] (equal frequency spacing up to `wave_cutoff_factor`·ω_p).
    pub wave_components: u32,
    /// Highest wave frequency as a multiple of the peak frequency ω_p [-].
    pub wave_cutoff_factor: f64,
    /// Added to `run.seed` for the wave phases (so waves and turbulence are independent) [-].
    pub wave_seed_offset: u64,
    /// Time over which the wave excitation ramps in from zero (cosine ramp), so the tower starts at rest
    /// without a start-up transient \[s\].
    pub ramp_time: f64,
    /// Include the wind drag on tower, nacelle and the parked rotor (source `tower`).
    pub wind_drag: bool,
    /// Blades already on the hub (0..=2 while a blade is being installed) [-]: their mass adds to the tower top.
    pub installed_blades: u32,
    /// Structural damping ratio of the tower modes [-] (1 %: `TwrFADmp`/`TwrSSDmp` of the IEA 15 MW monopile
    /// ElastoDyn tower file).
    pub structural_damping: f64,
    /// Recorded trajectory for source `file`: a CSV with columns `time,x,y,z` (hub displacement in G [s, m]),
    /// optionally `vx,vy,vz` [m/s]; see docs/scenario.md. Relative paths are relative to the working directory.
    pub file: String,
}

impl Default for HubParams {
    fn default() -> Self {
        Self {
            source: HubSource::None,
            significant_wave_height: 1.0,
            peak_period: 6.0,
            peak_enhancement: 3.3,
            wave_direction: 0.0,
            wave_components: 256,
            wave_cutoff_factor: 4.0,
            wave_seed_offset: 104_729,
            ramp_time: 30.0,
            wind_drag: true,
            installed_blades: 2,
            structural_damping: 0.01,
            file: String::new(),
        }
    }
}

impl HubParams {
    /// Check ranges; errors name the key (`hub.<field>`). The sea state is checked against the DNV limiting
    /// steepness only when the tower model uses it.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        check_range("hub.significant_wave_height", self.significant_wave_height, 0.0, 30.0)?;
        check_range("hub.peak_period", self.peak_period, 1.0, 30.0)?;
        check_range("hub.peak_enhancement", self.peak_enhancement, 1.0, 10.0)?;
        check_range(
            "hub.wave_direction",
            self.wave_direction,
            -2.0 * std::f64::consts::PI,
            2.0 * std::f64::consts::PI,
        )?;
        check_range("hub.wave_components", f64::from(self.wave_components), 1.0, 10_000.0)?;
        check_range("hub.wave_cutoff_factor", self.wave_cutoff_factor, 1.5, 20.0)?;
        check_range("hub.ramp_time", self.ramp_time, 0.0, 3_600.0)?;
        check_range("hub.installed_blades", f64::from(self.installed_blades), 0.0, 2.0)?;
        check_range("hub.structural_damping", self.structural_damping, 0.0, 0.5)?;
        match self.source {
            HubSource::Tower => {
                let (hs, tp) = (self.significant_wave_height, self.peak_period);
                let (s, limit) = (steepness(hs, tp), limiting_steepness(tp));
                if s > limit {
                    return Err(ScenarioError::range("hub.significant_wave_height", hs, format!(
                            "with hub.peak_period = {tp} s the sea state's steepness 2π·H_s/(g·T_p²) = 1/{:.1} is beyond \
                             the breaking limit 1/{:.1} (DNV-RP-C205 §3.5.5.4): lower H_s to at most {:.2} m or raise T_p",
                            1.0 / s,
                            1.0 / limit,
                            limit * STEEPNESS_GRAVITY * tp * tp / (2.0 * std::f64::consts::PI)
                        )));
                }
            }
            HubSource::File if self.file.trim().is_empty() => {
                return Err(ScenarioError::Key {
                    key: "hub.file".into(),
                    message: "source = \"file\" needs the path of a hub trajectory CSV (columns time,x,y,z; see docs/scenario.md)".into(),
                });
            }
            _ => {}
        }
        Ok(())
    }
}

/// `[controller.hub_tracking]`: how the HMC and the scheduled HMC follow a moving hub (issue #20). With the
/// study's fixed hub neither key changes anything.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct HubTrackingParams {
    /// Track the hub: the loops act on the measured root-to-hub error `measurement.hub_error` (the relative
    /// measurement the study's chapter 7 asks for). `false`: they act on the root's error against the
    /// *nominal* hub p_hub,0, as a controller that only knows where the hub should be.
    pub enabled: bool,
    /// Feed-forward gain of the measured hub motion onto the XY-table stroke references [-] (0 = off): the
    /// table is moved by gain·(d̂_hub + lead·v̂_hub) in the hook frame, d̂_hub = ê₁ + p̂_root − p_hub,0.
    pub feedforward_gain: f64,
    /// Lead time of the feed-forward on the measured hub velocity \[s\] (compensates the servo and PID lag).
    pub feedforward_lead: f64,
    /// Which axes of G follow the hub when `enabled`: `[x, y, z]` (x fore-aft along the rotor axis, y
    /// side-side along the blade, z up). An axis set to false acts on its error against the nominal hub and
    /// gets no feed-forward, e.g. `[false, true, true]` keeps the XY table's x stroke for the wind (the x
    /// stroke is what limits fore-aft tracking, docs/RESULTS.md "The hub moves"). All three by default.
    pub axes: [bool; 3],
}

impl Default for HubTrackingParams {
    fn default() -> Self {
        Self { enabled: true, feedforward_gain: 0.0, feedforward_lead: 0.0, axes: [true; 3] }
    }
}

impl HubTrackingParams {
    /// Check ranges (`controller.hub_tracking.<field>`).
    pub fn validate(&self) -> Result<(), ScenarioError> {
        check_range("controller.hub_tracking.feedforward_gain", self.feedforward_gain, -10.0, 10.0)?;
        check_range("controller.hub_tracking.feedforward_lead", self.feedforward_lead, 0.0, 10.0)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    #[test]
    fn the_default_is_the_fixed_hub() {
        assert_eq!(Scenario::default().hub.source, HubSource::None);
    }

    #[test]
    fn a_breaking_sea_state_is_refused_with_what_to_do() {
        // T_p = 4 s: limit 1/15 ⇒ H_s ≤ 1.66 m; 3 m is beyond it.
        let e = Scenario::from_toml_with(
            "",
            &["hub.source=\"tower\"".into(), "hub.significant_wave_height=3.0".into(), "hub.peak_period=4.0".into()],
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("hub.significant_wave_height") && e.contains("DNV") && e.contains("1.66"), "{e}");
        // The same sea state is fine with a fixed hub (not used), and H_s = 1.5 m, T_p = 6 s is physical.
        Scenario::from_toml_with("", &["hub.significant_wave_height=3.0".into(), "hub.peak_period=4.0".into()])
            .unwrap();
        Scenario::from_toml_with("", &["hub.source=\"tower\"".into(), "hub.significant_wave_height=1.5".into()])
            .unwrap();
        let e = Scenario::from_toml_with("", &["hub.source=\"tower\"".into(), "hub.peak_period=-3".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("hub.peak_period"), "{e}");
        let e =
            Scenario::from_toml_with("", &["hub.source=\"tower\"".into(), "hub.significant_wave_height=nan".into()])
                .unwrap_err()
                .to_string();
        assert!(e.contains("hub.significant_wave_height"), "{e}");
    }

    #[test]
    fn the_limiting_steepness_follows_dnv() {
        assert_eq!(limiting_steepness(5.0), 1.0 / 15.0);
        assert_eq!(limiting_steepness(20.0), 1.0 / 25.0);
        let mid = limiting_steepness(11.5);
        assert!((mid - 0.5 * (1.0 / 15.0 + 1.0 / 25.0)).abs() < 1e-12);
    }

    #[test]
    fn a_file_source_needs_a_file() {
        let e = Scenario::from_toml_with("", &["hub.source=\"file\"".into()]).unwrap_err().to_string();
        assert!(e.contains("hub.file"), "{e}");
    }
}
