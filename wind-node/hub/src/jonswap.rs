//! Irregular long-crested waves: the JONSWAP spectrum (DNV-RP-C205 (2010) eq. 3.5.5.1) and its linear (Airy)
//! realisation in finite depth, with the Morison load on the monopile (DNV-RP-C205 §6.2).
//!
//! S(ω) = A·(5/16)·H_s²·ω_p⁴·ω⁻⁵·exp(−(5/4)(ω/ω_p)⁻⁴)·γ^exp(−(ω−ω_p)²/(2σ²ω_p²)), σ = 0.07 (ω ≤ ω_p), 0.09
//! above. DNV's normalisation A_γ = 1 − 0.287 ln γ is approximate; here A is computed so that the spectrum's
//! zeroth moment is exactly m₀ = H_s²/16 (the definition of H_s = 4√m₀), and A_γ is checked against it.
//!
//! The sea is a sum of N components with equal frequency bins up to `cutoff`·ω_p, each at a random frequency
//! inside its bin (so the record does not repeat with period 2π/Δω) and a random phase, amplitude
//! a_i = √(2 S(ω_i) Δω). Wave numbers from the dispersion relation ω² = g k tanh(k h). The kinematics are
//! evaluated at the monopile axis up to MSL (no stretching, HydroDyn's `WaveStMod = 0`).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::HubError;

/// Peak-width parameters σ below and above the peak (DNV-RP-C205 §3.5.5.1).
const SIGMA_BELOW: f64 = 0.07;
/// See [`SIGMA_BELOW`].
const SIGMA_ABOVE: f64 = 0.09;
/// Frequency steps per unit ω_p of the numerical normalisation of the spectrum (trapezoidal rule).
const NORMALISATION_STEPS_PER_PEAK: f64 = 4000.0;
/// Upper end of the normalisation integral as a multiple of ω_p (the ω⁻⁵ tail beyond holds < 10⁻⁶ of m₀).
const NORMALISATION_LIMIT: f64 = 60.0;

/// A JONSWAP spectrum.
#[derive(Debug, Clone, PartialEq)]
pub struct Jonswap {
    /// Significant wave height H_s \[m\].
    pub hs: f64,
    /// Peak period T_p \[s\].
    pub tp: f64,
    /// Peak enhancement γ [-].
    pub gamma: f64,
    /// Normalisation making ∫S dω = H_s²/16 [-].
    pub normalisation: f64,
}

impl Jonswap {
    /// The spectrum for H_s, T_p and γ. Non-physical values are refused with what to change: H_s > 0,
    /// T_p > 0, 1 ≤ γ ≤ 10, steepness within the breaking limit of DNV-RP-C205 §3.5.5.4.
    pub fn new(hs: f64, tp: f64, gamma: f64) -> Result<Self, HubError> {
        if !(hs.is_finite() && hs > 0.0) {
            return Err(HubError::SeaState(format!(
                "H_s = {hs} m: the significant wave height must be a positive number of metres"
            )));
        }
        if !(tp.is_finite() && tp > 0.0) {
            return Err(HubError::SeaState(format!(
                "T_p = {tp} s: the peak period must be a positive number of seconds"
            )));
        }
        if !(gamma.is_finite() && (1.0..=10.0).contains(&gamma)) {
            return Err(HubError::SeaState(format!(
                "γ = {gamma}: the JONSWAP peak enhancement must be in [1, 10] (3.3 typical, 1 = Pierson–Moskowitz)"
            )));
        }
        let (s, limit) =
            (hmc_messages::scenario::hub::steepness(hs, tp), hmc_messages::scenario::hub::limiting_steepness(tp));
        if s > limit {
            return Err(HubError::SeaState(format!(
                "H_s = {hs} m with T_p = {tp} s is steeper (1/{:.1}) than waves can be before they break (1/{:.1}, DNV-RP-C205 §3.5.5.4): lower H_s or raise T_p",
                1.0 / s,
                1.0 / limit
            )));
        }
        let mut j = Self { hs, tp, gamma, normalisation: 1.0 };
        let wp = j.peak_frequency();
        let n = (NORMALISATION_LIMIT * NORMALISATION_STEPS_PER_PEAK) as usize;
        let dw = NORMALISATION_LIMIT * wp / n as f64;
        let m0: f64 = (1..n).map(|i| j.density(i as f64 * dw)).sum::<f64>() * dw + 0.5 * j.density(n as f64 * dw) * dw;
        j.normalisation = hs * hs / 16.0 / m0;
        Ok(j)
    }

    /// Peak angular frequency ω_p = 2π/T_p [rad/s].
    pub fn peak_frequency(&self) -> f64 {
        2.0 * std::f64::consts::PI / self.tp
    }

    /// DNV's approximate normalisation A_γ = 1 − 0.287 ln γ [-].
    pub fn dnv_normalisation(&self) -> f64 {
        1.0 - 0.287 * self.gamma.ln()
    }

    /// Spectral density S(ω) [m² s/rad].
    pub fn density(&self, w: f64) -> f64 {
        if w <= 0.0 {
            return 0.0;
        }
        let wp = self.peak_frequency();
        let sigma = if w <= wp { SIGMA_BELOW } else { SIGMA_ABOVE };
        let r = w / wp;
        let peak = (-((w - wp) * (w - wp)) / (2.0 * sigma * sigma * wp * wp)).exp();
        self.normalisation * 5.0 / 16.0
            * self.hs
            * self.hs
            * wp.powi(4)
            * w.powi(-5)
            * (-1.25 * r.powi(-4)).exp()
            * self.gamma.powf(peak)
    }
}

/// Wave number k of angular frequency ω in depth h: ω² = g·k·tanh(k·h), by Newton from the deep-water value.
pub fn wave_number(w: f64, depth: f64, g: f64) -> f64 {
    let mut k = w * w / g;
    for _ in 0..50 {
        let th = (k * depth).tanh();
        let f = g * k * th - w * w;
        let df = g * th + g * k * depth * (1.0 - th * th);
        let step = f / df;
        k -= step;
        if step.abs() < 1e-14 * k {
            break;
        }
    }
    k
}

/// One wave component.
#[derive(Debug, Clone, PartialEq)]
pub struct Component {
    /// Amplitude a \[m\].
    pub amplitude: f64,
    /// Angular frequency ω [rad/s].
    pub omega: f64,
    /// Wave number k [rad/m].
    pub k: f64,
    /// Phase ε \[rad\].
    pub phase: f64,
}

/// A realisation of the sea at the monopile.
#[derive(Debug, Clone, PartialEq)]
pub struct Sea {
    /// The components.
    pub components: Vec<Component>,
    /// Water depth \[m\].
    pub depth: f64,
}

impl Sea {
    /// `n` components of `spectrum` up to `cutoff`·ω_p, phases and in-bin frequencies from `seed`.
    pub fn new(spectrum: &Jonswap, n: usize, cutoff: f64, depth: f64, g: f64, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let dw = cutoff * spectrum.peak_frequency() / n as f64;
        let components = (0..n)
            .map(|i| {
                let w = (i as f64 + rng.gen::<f64>()) * dw;
                let phase = rng.gen::<f64>() * 2.0 * std::f64::consts::PI;
                let amplitude = (2.0 * spectrum.density(w) * dw).sqrt();
                Component { amplitude, omega: w, k: wave_number(w.max(1e-9), depth, g), phase }
            })
            .collect();
        Self { components, depth }
    }

    /// Surface elevation η(t) at the monopile \[m\].
    pub fn elevation(&self, t: f64) -> f64 {
        self.components.iter().map(|c| c.amplitude * (c.omega * t + c.phase).cos()).sum()
    }

    /// Horizontal particle velocity and acceleration along the wave heading at height `z` ≤ 0 (MSL = 0) at
    /// time `t` [m/s, m/s²].
    pub fn kinematics(&self, z: f64, t: f64) -> (f64, f64) {
        let (mut u, mut a) = (0.0, 0.0);
        for c in &self.components {
            let decay = depth_decay(c.k, z, self.depth);
            let th = c.omega * t + c.phase;
            u += c.amplitude * c.omega * decay * th.cos();
            a -= c.amplitude * c.omega * c.omega * decay * th.sin();
        }
        (u, a)
    }
}

/// cosh(k(z+h))/sinh(kh), the depth decay of the horizontal particle motion (linear wave theory).
pub fn depth_decay(k: f64, z: f64, depth: f64) -> f64 {
    let kh = k * depth;
    if kh > 20.0 {
        (k * z).exp() // deep water, avoiding overflow
    } else {
        (k * (z + depth)).cosh() / kh.sinh()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_spectrum_integrates_to_hs_squared_over_16() {
        for (hs, tp, gamma) in [(1.0, 6.0, 3.3), (1.5, 5.0, 3.3), (1.5, 9.0, 1.0), (4.52, 9.45, 2.0)] {
            let j = Jonswap::new(hs, tp, gamma).unwrap();
            // Independent quadrature (Simpson, a different grid) of the normalised density.
            let (n, top) = (200_000usize, 40.0 * j.peak_frequency());
            let h = top / n as f64;
            let mut m0 = j.density(0.0) + j.density(top);
            for i in 1..n {
                m0 += j.density(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
            }
            m0 *= h / 3.0;
            assert!((m0 / (hs * hs / 16.0) - 1.0).abs() < 1e-4, "H_s {hs}, T_p {tp}: m0 {m0}");
            // DNV's closed-form normalisation agrees with the exact one within its stated accuracy.
            assert!(
                (j.dnv_normalisation() / j.normalisation - 1.0).abs() < 0.03,
                "{} vs {}",
                j.dnv_normalisation(),
                j.normalisation
            );
        }
    }

    #[test]
    fn the_realised_sea_has_the_spectrum_variance() {
        let j = Jonswap::new(1.5, 6.0, 3.3).unwrap();
        let sea = Sea::new(&j, 512, 4.0, 30.0, 9.80665, 42);
        let (dt, n) = (0.25, 40_000);
        let var: f64 = (0..n).map(|i| sea.elevation(i as f64 * dt).powi(2)).sum::<f64>() / n as f64;
        // Sum of a_i²/2 is m₀ up to the cut-off; the time average over 10 000 s samples it to a few %.
        let m0 = 1.5f64 * 1.5 / 16.0;
        assert!((var / m0 - 1.0).abs() < 0.05, "variance {var} vs m0 {m0}");
    }

    #[test]
    fn non_physical_sea_states_are_refused() {
        assert!(Jonswap::new(-1.0, 6.0, 3.3).unwrap_err().to_string().contains("positive"));
        assert!(Jonswap::new(1.0, f64::NAN, 3.3).is_err());
        let e = Jonswap::new(3.0, 4.0, 3.3).unwrap_err().to_string();
        assert!(e.contains("break") && e.contains("DNV"), "{e}");
        assert!(Jonswap::new(1.0, 6.0, 0.5).is_err());
    }

    #[test]
    fn the_dispersion_relation_is_solved() {
        let (g, h) = (9.80665, 30.0);
        for w in [0.3, 1.0, 2.5] {
            let k = wave_number(w, h, g);
            assert!((g * k * (k * h).tanh() / (w * w) - 1.0).abs() < 1e-12);
        }
        // Deep water: k = ω²/g.
        assert!((wave_number(3.0, 1000.0, g) / (9.0 / g) - 1.0).abs() < 1e-12);
    }
}
