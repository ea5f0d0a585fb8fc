//! Feed-forward design from the 6-DOF linearisation (`hmc_plant::linearise`), analysed as the one
//! state-space type (`hmc_linear::StateSpace`) its `LinearModel` carries.
//!
//! The feed-forward controller (`hmc_control::FeedForwardController`) models the actuators' roll moments
//! in closed form: the COG counterweight at s carries −s M_cw2 g, the gyroscopes n H_s θ̇. The linearised
//! 6-DOF plant says how far that holds for the output that matters, the root height z: perfect
//! cancellation of the wind roll moment M_x by input u needs u = −G_{z←M_x}(jω)/G_{z←u}(jω) · M_x, so the
//! feed-forward gains relative to the closed-form model are
//!
//! - k_cog = Re\[−G_{z←M_x}/G_{z←s}\](jω_slow) · M_cw2 g (ω_slow: the low-pass corner 1/T_c),
//! - k_gy  = Re\[G_{z←M_x}/G_{z←θ̇}\](jω_gust) · n H_s (ω_gust: 0.1 Hz, the turbulence's energetic band; the
//!   controller commands θ̇_ff = −k_gy m_w/(n H_s), hence the sign).
//!
//! `hmc-study --design-ff` prints them; the default k_gy of `[controller.feedforward]` is this number (k_cog
//! defaults to 0: see its doc comment).

use anyhow::{anyhow, Result};
use hmc_messages::scenario::Scenario;

/// The feed-forward gains derived from the linearisation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeedForwardDesign {
    /// k_cog [-]: the stroke per wind roll moment that holds the root height, relative to 1/(M_cw2 g).
    pub cog_gain: f64,
    /// k_gy [-]: the precession rate per wind roll moment that holds the root height, relative to 1/(n H_s).
    pub gyro_gain: f64,
    /// Frequency of the COG design point \[Hz\].
    pub cog_frequency_hz: f64,
    /// Frequency of the gyroscope design point \[Hz\].
    pub gyro_frequency_hz: f64,
    /// |G_{z←M_x}| at the gust frequency [m/(N m)] (open loop, for the record).
    pub root_per_moment: f64,
}

/// The linearised plant around its static equilibrium and the channels the design reads.
struct Channels {
    lin: hmc_plant::linearise::LinearModel,
    /// Output: root height z.
    z: usize,
    /// Inputs: wind roll moment M_x, COG-shift and gyroscope-rate references.
    mx: usize,
    cog: usize,
    gyro: usize,
    /// M_cw2 g \[N\] and n H_s \[N m s\]: the closed-form models' gains.
    m_cw_g: f64,
    nh: f64,
}

impl Channels {
    fn of(s: &Scenario) -> Result<Self> {
        let model = hmc_plant::PlantModel::new(s).map_err(|e| anyhow!("plant: {e}"))?;
        let lin = hmc_plant::linearise::linearise(&model, &model.initial_state());
        let ss = &lin.ss;
        let e = |e| anyhow!("{e}");
        let z = ss.output_index("root z").map_err(e)?;
        let mx = ss.input_index("wind moment x").map_err(e)?;
        let cog = ss.input_index("cog_shift ref").map_err(e)?;
        let gyro = ss.input_index("gyro_rate ref").map_err(e)?;
        let (m_cw_g, nh) = (s.plant.cog_counterweight_weight(), s.plant.gyroscope.pair_momentum());
        Ok(Self { lin, z, mx, cog, gyro, m_cw_g, nh })
    }

    /// At `f` \[Hz\]: (k_cog, k_gy, |G_{z←M_x}|) of the module's formulas.
    fn ratios(&self, f: f64) -> Result<(f64, f64, f64)> {
        let w = 2.0 * std::f64::consts::PI * f;
        let r = |i: usize| self.lin.ss.response(i, self.z, w).map_err(|e| anyhow!("{e}"));
        let gm = r(self.mx)?;
        // The controller commands θ̇_ff = −k_gy m_w/(n H_s): cancellation θ̇ = −(G_{z←M_x}/G_{z←θ̇}) M_x.
        Ok(((-gm / r(self.cog)?).re * self.m_cw_g, (gm / r(self.gyro)?).re * self.nh, gm.norm()))
    }
}

/// Derive the feed-forward gains of scenario `s` (an HMC configuration) around its static equilibrium.
pub fn feedforward_design(s: &Scenario) -> Result<FeedForwardDesign> {
    let ch = Channels::of(s)?;
    let f_slow = 1.0 / (2.0 * std::f64::consts::PI * s.controller.feedforward.cog_time_constant);
    let f_gust = 0.1;
    let (cog_gain, _, _) = ch.ratios(f_slow)?;
    let (_, gyro_gain, root_per_moment) = ch.ratios(f_gust)?;
    Ok(FeedForwardDesign { cog_gain, gyro_gain, cog_frequency_hz: f_slow, gyro_frequency_hz: f_gust, root_per_moment })
}

/// The two ratios over frequency: (f \[Hz\], k_cog(f), k_gy(f)) as complex magnitudes' real parts, for the
/// design report.
pub fn feedforward_sweep(s: &Scenario, freqs: &[f64]) -> Result<Vec<(f64, f64, f64)>> {
    let ch = Channels::of(s)?;
    freqs.iter().map(|&f| ch.ratios(f).map(|(k_cog, k_gy, _)| (f, k_cog, k_gy))).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_feedforward_gyro_gain_is_the_linearised_plant_ratio() {
        // The default k_gy of [controller.feedforward] was derived with this function; a plant change that
        // moves the ratio by more than 10 % (the spread of k_gy over the 0.05–0.2 Hz gust band is ±15 %)
        // should re-derive it (`hmc-study --design-ff`). (k_cog defaults to 0, see its doc comment.)
        let s = Scenario::default();
        let d = feedforward_design(&s).unwrap();
        let p = &s.controller.feedforward;
        assert!(
            (d.gyro_gain / p.gyro_gain - 1.0).abs() < 0.10,
            "k_gy: linearisation {} vs default {}",
            d.gyro_gain,
            p.gyro_gain
        );
        // At very low frequency both actuators see the same joint compliance: the two ratios agree (1 %).
        let sweep = feedforward_sweep(&s, &[0.002]).unwrap();
        assert!((sweep[0].1 / sweep[0].2 - 1.0).abs() < 0.01, "{sweep:?}");
    }
}
