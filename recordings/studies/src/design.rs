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

use anyhow::{anyhow, Context, Result};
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

fn index(names: &[String], starts: &str) -> Result<usize> {
    names.iter().position(|n| n.starts_with(starts)).with_context(|| format!("linearisation has no `{starts}` channel"))
}

/// Derive the feed-forward gains of scenario `s` (an HMC configuration) around its static equilibrium.
pub fn feedforward_design(s: &Scenario) -> Result<FeedForwardDesign> {
    let model = hmc_plant::PlantModel::new(s).map_err(|e| anyhow!("plant: {e}"))?;
    let lin = hmc_plant::linearise::linearise(&model, &model.initial_state());
    let ss = &lin.ss;
    let z = index(&lin.ss.outputs, "root z")?;
    let mx = index(&lin.ss.inputs, "wind moment x")?;
    let cog = index(&lin.ss.inputs, "cog_shift ref")?;
    let gyro = index(&lin.ss.inputs, "gyro_rate ref")?;
    let tc = s.controller.feedforward.cog_time_constant;
    let f_slow = 1.0 / (2.0 * std::f64::consts::PI * tc);
    let f_gust = 0.1;
    let w = |f: f64| 2.0 * std::f64::consts::PI * f;
    let resp = |input: usize, f: f64| ss.response(input, z, w(f)).map_err(|e| anyhow!("{e}"));
    let m_cw_g = s.plant.cog_counterweight_weight();
    let nh = s.plant.gyroscope.pair_momentum();
    let cog_gain = (-resp(mx, f_slow)? / resp(cog, f_slow)?).re * m_cw_g;
    // The controller commands θ̇_ff = −k_gy m_w/(n H_s): cancellation θ̇ = −(G_{z←M_x}/G_{z←θ̇}) M_x.
    let gyro_gain = (resp(mx, f_gust)? / resp(gyro, f_gust)?).re * nh;
    Ok(FeedForwardDesign {
        cog_gain,
        gyro_gain,
        cog_frequency_hz: f_slow,
        gyro_frequency_hz: f_gust,
        root_per_moment: resp(mx, f_gust)?.norm(),
    })
}

/// The two ratios over frequency: (f \[Hz\], k_cog(f), k_gy(f)) as complex magnitudes' real parts, for the
/// design report.
pub fn feedforward_sweep(s: &Scenario, freqs: &[f64]) -> Result<Vec<(f64, f64, f64)>> {
    let model = hmc_plant::PlantModel::new(s).map_err(|e| anyhow!("plant: {e}"))?;
    let lin = hmc_plant::linearise::linearise(&model, &model.initial_state());
    let ss = &lin.ss;
    let z = index(&lin.ss.outputs, "root z")?;
    let mx = index(&lin.ss.inputs, "wind moment x")?;
    let cog = index(&lin.ss.inputs, "cog_shift ref")?;
    let gyro = index(&lin.ss.inputs, "gyro_rate ref")?;
    let m_cw_g = s.plant.cog_counterweight_weight();
    let nh = s.plant.gyroscope.pair_momentum();
    freqs
        .iter()
        .map(|&f| {
            let w = 2.0 * std::f64::consts::PI * f;
            let r = |i: usize| ss.response(i, z, w).map_err(|e| anyhow!("{e}"));
            let gm = r(mx)?;
            Ok((f, (-gm / r(cog)?).re * m_cw_g, (gm / r(gyro)?).re * nh))
        })
        .collect()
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
