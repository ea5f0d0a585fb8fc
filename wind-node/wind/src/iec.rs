//! IEC 61400-1 Ed. 3 normal turbulence model: standard deviations, Kaimal spectra and the exponential
//! coherence (MODEL.md §5, study eq. 2.1–2.3). Pure functions of the parameters.

/// IEC 61400-1 Ed. 3 §6.3.1: σ_v = 0.8 σ_u [-].
pub const SIGMA_V_RATIO: f64 = 0.8;
/// IEC 61400-1 Ed. 3 §6.3.1: σ_w = 0.5 σ_u [-].
pub const SIGMA_W_RATIO: f64 = 0.5;
/// Kaimal integral length scales L_k = factor · Λ₁ for u, v, w (IEC 61400-1 Ed. 3 table B.1) [-].
pub const KAIMAL_LENGTH_FACTORS: [f64; 3] = [8.1, 2.7, 0.66];
/// Coherence decrement a in Coh = exp(−a √((f r/U)² + (b r/L_c)²)) (IEC 61400-1 Ed. 3 eq. B.2) [-].
pub const COHERENCE_DECREMENT: f64 = 12.0;
/// Coherence offset b (IEC 61400-1 Ed. 3 eq. B.2) [-].
pub const COHERENCE_OFFSET: f64 = 0.12;
/// Coherence scale L_c = 8.1 Λ₁ (IEC 61400-1 Ed. 3 eq. B.2) [-].
pub const COHERENCE_LENGTH_FACTOR: f64 = 8.1;

/// Longitudinal turbulence scale parameter Λ₁ = 0.7 min(z_hub, 60 m) \[m\] (IEC 61400-1 Ed. 3 eq. 5).
pub fn turbulence_scale(z_hub: f64) -> f64 {
    0.7 * z_hub.min(60.0)
}

/// NTM standard deviation of u for reference intensity `i_ref` at hub speed `u_hub`:
/// σ_u = I_ref (0.75 U + 5.6) [m/s] (study eq. 2.1).
pub fn ntm_sigma_u(i_ref: f64, u_hub: f64) -> f64 {
    i_ref * (0.75 * u_hub + 5.6)
}

/// Standard deviations (σ_u, σ_v, σ_w) [m/s] from σ_u.
pub fn sigmas(sigma_u: f64) -> [f64; 3] {
    [sigma_u, SIGMA_V_RATIO * sigma_u, SIGMA_W_RATIO * sigma_u]
}

/// Kaimal integral length scales (L_u, L_v, L_w) \[m\] at hub height `z_hub`.
pub fn kaimal_lengths(z_hub: f64) -> [f64; 3] {
    let lambda = turbulence_scale(z_hub);
    KAIMAL_LENGTH_FACTORS.map(|k| k * lambda)
}

/// One-sided Kaimal spectrum S(f) = σ² (4 L/U) / (1 + 6 f L/U)^{5/3} [(m/s)²/Hz] (study eq. 2.3).
pub fn kaimal_psd(f: f64, sigma: f64, length: f64, u_hub: f64) -> f64 {
    let lu = length / u_hub;
    sigma * sigma * 4.0 * lu / (1.0 + 6.0 * f * lu).powf(5.0 / 3.0)
}

/// Decay rate κ(f) of the IEC coherence Coh(r, f) = exp(−κ r) [1/m].
pub fn coherence_decay(f: f64, u_hub: f64, z_hub: f64) -> f64 {
    let lc = COHERENCE_LENGTH_FACTOR * turbulence_scale(z_hub);
    COHERENCE_DECREMENT * ((f / u_hub).powi(2) + (COHERENCE_OFFSET / lc).powi(2)).sqrt()
}

/// IEC exponential coherence of u between two points `r` metres apart at frequency `f` [-]
/// (IEC 61400-1 Ed. 3 eq. B.2).
pub fn coherence(r: f64, f: f64, u_hub: f64, z_hub: f64) -> f64 {
    (-coherence_decay(f, u_hub, z_hub) * r).exp()
}

/// Variance of the Kaimal spectrum between `f_lo` and `f_hi` (closed form) [(m/s)²].
/// ∫ σ² 4a/(1+6af)^{5/3} df = −σ² (1+6af)^{−2/3}, a = L/U.
pub fn kaimal_band_variance(f_lo: f64, f_hi: f64, sigma: f64, length: f64, u_hub: f64) -> f64 {
    let a = length / u_hub;
    let prim = |f: f64| -sigma * sigma * (1.0 + 6.0 * a * f).powf(-2.0 / 3.0);
    prim(f_hi) - prim(f_lo)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kaimal_spectrum_integrates_to_the_variance() {
        // ∫₀^∞ S df = σ² exactly (closed form); check numerically with a fine log-spaced trapezoid sum:
        // 0.5 % covers the truncation at 1e-6…1e4 Hz and the trapezoid error on 20 000 log steps.
        let (sigma, l, u) = (2.7, 340.2, 15.0);
        let n = 20_000;
        let (a, b) = (1e-6_f64.ln(), 1e4_f64.ln());
        let mut sum = 0.0;
        for i in 0..n {
            let f0 = (a + (b - a) * i as f64 / n as f64).exp();
            let f1 = (a + (b - a) * (i + 1) as f64 / n as f64).exp();
            sum += 0.5 * (kaimal_psd(f0, sigma, l, u) + kaimal_psd(f1, sigma, l, u)) * (f1 - f0);
        }
        assert!((sum / (sigma * sigma) - 1.0).abs() < 5e-3, "{sum}");
        assert!((kaimal_band_variance(0.0, 1e12, sigma, l, u) / (sigma * sigma) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn length_scales_and_ntm_follow_the_standard() {
        // z_hub = 150 m > 60 m ⇒ Λ₁ = 42 m, L_u = 340.2 m, L_v = 113.4 m, L_w = 27.72 m (exact arithmetic).
        let l = kaimal_lengths(150.0);
        assert!((l[0] - 340.2).abs() < 1e-9 && (l[1] - 113.4).abs() < 1e-9 && (l[2] - 27.72).abs() < 1e-9);
        // Class A at 15 m/s: 0.16 · 16.85 = 2.696 m/s (study table 2.1: TI 0.18).
        assert!((ntm_sigma_u(0.16, 15.0) - 2.696).abs() < 1e-12);
        // Coherence is 1 at r = 0 and exp(−12·0.12·r/L_c) at f = 0.
        assert_eq!(coherence(0.0, 0.3, 15.0, 150.0), 1.0);
        let c = coherence(10.0, 0.0, 15.0, 150.0);
        assert!((c - (-12.0 * 0.12 * 10.0 / 340.2_f64).exp()).abs() < 1e-12);
    }
}
