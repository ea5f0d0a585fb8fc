//! Acceptance tests of the IEC Kaimal turbulence generator (Veers' method): spectrum, standard deviations,
//! coherence, determinism. Long realisations on small grids keep each test to about a second.

use hmc_messages::scenario::wind::ScaleIec;
use hmc_wind::analysis::welch;
use hmc_wind::{generate, iec, FlowBox, TurbulenceSpec};

/// The study's reference case (U = 15 m/s, TI = 0.18, hub 150 m) on a grid of `ny` × `nz` points with the
/// given spacing, `duration` long, sampled every `dt`, no scaling.
fn spec(ny: usize, nz: usize, spacing: f64, duration: f64, dt: f64, seed: u64) -> TurbulenceSpec {
    TurbulenceSpec {
        mean_speed: 15.0,
        sigma_u: 0.18 * 15.0,
        z_hub: 150.0,
        shear_exponent: 0.0,
        grid_width: spacing * (ny - 1) as f64,
        grid_height: spacing * (nz - 1) as f64,
        ny,
        nz,
        dt,
        duration,
        seed,
        coherent_vw: true,
        scale: ScaleIec::None,
    }
}

fn fluctuation(b: &FlowBox, iz: usize, iy: usize, c: usize) -> Vec<f64> {
    let s = b.series(iz, iy, c);
    let m = s.iter().sum::<f64>() / s.len() as f64;
    s.iter().map(|x| x - m).collect()
}

fn std(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

#[test]
fn hub_spectrum_follows_kaimal_in_every_octave_from_0_01_to_1_hz() {
    // 7200 s at 4 Hz (Nyquist 2 Hz > 1 Hz): Welch with 400 s Hann segments (Δf = 0.0025 Hz, 35 segments).
    // Both the estimate and the target are averaged over the same bins of each octave; ±15 % is the
    // acceptance tolerance (Welch's statistical error per octave is ~5–8 % here).
    let dt = 0.25;
    let b = generate(&spec(3, 3, 10.0, 7200.0, dt, seed())).expect("generates");
    let (iz, iy) = b.nearest_point(0.0, 150.0);
    let u = fluctuation(&b, iz, iy, 0);
    let w = welch(&u, &u, dt, 1600).expect("long enough");
    let [l_u, _, _] = iec::kaimal_lengths(150.0);
    let target: Vec<f64> = w.freq.iter().map(|f| iec::kaimal_psd(*f, 2.7, l_u, 15.0)).collect();
    let mut f_lo: f64 = 0.01;
    while f_lo < 1.0 {
        let f_hi = (2.0 * f_lo).min(1.0);
        let est = w.band_mean(&w.pxx, f_lo, f_hi).expect("bins in band");
        let tgt = w.band_mean(&target, f_lo, f_hi).expect("bins in band");
        let ratio = est / tgt;
        println!("octave {f_lo:.3}–{f_hi:.3} Hz: estimate / Kaimal = {ratio:.3}");
        assert!((ratio - 1.0).abs() < 0.15, "octave {f_lo}–{f_hi} Hz: ratio {ratio}");
        f_lo = f_hi;
    }
}

#[test]
fn standard_deviations_match_the_ntm_over_a_long_realisation() {
    // One hour at 20 Hz. Targets σ_u = 2.7, σ_v = 0.8 σ_u, σ_w = 0.5 σ_u (IEC 61400-1 §6.3.1). The box misses
    // the spectrum below 1/3600 Hz (≈ 1.3 % of σ_u, closed form below), so 5 % is the acceptance tolerance with
    // room for the realisation's scatter.
    let s = spec(3, 3, 10.0, 3600.0, 0.05, 11);
    let b = generate(&s).expect("generates");
    let (iz, iy) = b.nearest_point(0.0, 150.0);
    let lengths = iec::kaimal_lengths(150.0);
    for (c, target) in s.sigmas().into_iter().enumerate() {
        let sigma = std(&fluctuation(&b, iz, iy, c));
        let resolved = iec::kaimal_band_variance(1.0 / 3600.0, 10.0, target, lengths[c], 15.0).sqrt();
        println!("component {c}: σ = {sigma:.4} m/s, NTM {target:.4}, resolved by the box {resolved:.4}");
        assert!((sigma / target - 1.0).abs() < 0.05, "component {c}: σ {sigma} vs {target}");
    }
}

#[test]
fn scale_iec_hub_gives_the_exact_ntm_sigma_on_a_short_box() {
    // A 600 s box resolves only ~92 % of σ_u; ScaleIEC = hub rescales the hub point to the target exactly
    // (the only error left is f32 storage, 1e-6 relative).
    let mut s = spec(5, 3, 10.0, 600.0, 0.05, 3);
    s.scale = ScaleIec::Hub;
    let b = generate(&s).expect("generates");
    let (iz, iy) = b.nearest_point(0.0, 150.0);
    for (c, target) in s.sigmas().into_iter().enumerate() {
        let sigma = std(&fluctuation(&b, iz, iy, c));
        assert!((sigma / target - 1.0).abs() < 1e-4, "component {c}: {sigma} vs {target}");
    }
    // The mean at hub height is the mean speed (zero-mean fluctuations, no shear): 1e-4 m/s for f32 sums.
    let u = b.series(iz, iy, 0);
    assert!((u.iter().sum::<f64>() / u.len() as f64 - 15.0).abs() < 1e-4);
}

#[test]
fn coherence_at_10_and_40_m_follows_the_iec_model() {
    // Points 10 m and 40 m apart across the wind at hub height, 2 h at 4 Hz, Welch with 64 s segments
    // (225 segments). The co-coherence Re(Pxy)/√(PxxPyy) estimates the real IEC coherence without the
    // positive bias of |γ|; averaged per octave it must be within the acceptance tolerance 0.1 of the model
    // (averaged over the same bins).
    let dt = 0.25;
    let b = generate(&spec(5, 2, 10.0, 7200.0, dt, 5)).expect("generates");
    let a = fluctuation(&b, 0, 0, 0);
    for (iy, r) in [(1usize, 10.0f64), (4, 40.0)] {
        let x = fluctuation(&b, 0, iy, 0);
        let w = welch(&a, &x, dt, 256).expect("long enough");
        let coh = w.co_coherence();
        let model: Vec<f64> = w.freq.iter().map(|f| iec::coherence(r, *f, 15.0, 150.0)).collect();
        let mut f_lo: f64 = 0.02;
        while f_lo < 1.0 {
            let f_hi = (2.0 * f_lo).min(1.0);
            let est = w.band_mean(&coh, f_lo, f_hi).expect("bins");
            let m = w.band_mean(&model, f_lo, f_hi).expect("bins");
            println!("r = {r} m, {f_lo:.2}–{f_hi:.2} Hz: estimate {est:.3}, IEC {m:.3}");
            assert!((est - m).abs() < 0.1, "r = {r}: band {f_lo}–{f_hi}: {est} vs {m}");
            f_lo = f_hi;
        }
    }
}

#[test]
fn the_same_seed_gives_the_same_box_and_another_seed_another() {
    let a = generate(&spec(4, 3, 10.0, 120.0, 0.1, 42)).expect("generates");
    let b = generate(&spec(4, 3, 10.0, 120.0, 0.1, 42)).expect("generates");
    let c = generate(&spec(4, 3, 10.0, 120.0, 0.1, 43)).expect("generates");
    assert_eq!(a, b);
    assert_ne!(a.data, c.data);
}

#[test]
fn impossible_specs_are_errors_not_panics() {
    let mut s = spec(4, 3, 10.0, 120.0, 0.1, 1);
    s.ny = 1;
    assert!(generate(&s).unwrap_err().to_string().contains("wind.grid_ny"));
    let mut s = spec(4, 3, 10.0, 120.0, 0.1, 1);
    s.mean_speed = f64::NAN;
    assert!(generate(&s).unwrap_err().to_string().contains("wind.mean_speed"));
    let mut s = spec(4, 3, 10.0, 120.0, 0.1, 1);
    s.grid_height = 400.0;
    assert!(generate(&s).unwrap_err().to_string().contains("wind.grid_height"));
}

/// Seed of the spectrum test; `HMC_WIND_TEST_SEED` lets a developer check other realisations.
fn seed() -> u64 {
    std::env::var("HMC_WIND_TEST_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(7)
}

#[test]
fn the_reference_scenario_box_covers_the_blade_and_has_the_ntm_sigma_at_the_hub() {
    // Default scenario: 600 s Kaimal box, U = 15 m/s, TI = 0.18, ScaleIEC = hub.
    let s = hmc_messages::scenario::Scenario::default();
    let field = hmc_wind::WindField::from_scenario(&s).expect("field");
    let b = field.flow_box().expect("a Kaimal field has a box");
    // 5 m square spacing (docs/plant.md, decision 8), and the blade's row (z = 150 m) is a grid row, not
    // interpolated between two independent ones.
    assert_eq!((b.ny, b.nz, b.nt), (33, 5, 12_000));
    assert!((b.dy - 5.0).abs() < 1e-12 && (b.dz - 5.0).abs() < 1e-12, "{} × {}", b.dy, b.dz);
    let k = (s.wind.box_center[2] - b.z_first) / b.dz;
    assert!((k - k.round()).abs() < 1e-9, "hub height between rows: {k}");
    // The grid spans y = 30 ± 80 m in G at x = 41.87: root (y = −28.62) and tip (y = 88.56) are inside.
    let (lo, hi) = (s.wind.box_center[1] + b.y_first, s.wind.box_center[1] + b.y_first + b.dy * (b.ny - 1) as f64);
    assert!(lo < -28.62 && hi > 88.56, "{lo}…{hi}");
    // σ_u at the grid's hub point (centre node, z = 150 m) equals the target (ScaleIEC = hub) up to f32
    // storage (1e-3 is generous); its mean is U.
    let (iz, iy) = b.nearest_point(0.0, 150.0);
    let u = b.series(iz, iy, 0);
    let mean = u.iter().sum::<f64>() / u.len() as f64;
    let sigma = (u.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / u.len() as f64).sqrt();
    assert!((sigma / 2.7 - 1.0).abs() < 1e-3, "{sigma}");
    assert!((mean - 15.0).abs() < 1e-3, "{mean}");
    // Sampled through the field at the root and the tip, the wind differs (turbulence varies along the span)
    // but both average to ≈ U·(z/z_hub)^0.2 = 15 m/s at hub height (±0.3 m/s: 600 s of low-frequency turbulence).
    let (mut root, mut tip, mut diff) = (0.0, 0.0, 0.0f64);
    let n = 6000;
    for k in 0..n {
        let t = k as f64 * 0.1;
        let r = field.velocity(t, [41.87, -28.62, 150.0]);
        let p = field.velocity(t, [41.87, 88.56, 150.0]);
        root += r[0] / n as f64;
        tip += p[0] / n as f64;
        diff = diff.max((r[0] - p[0]).abs());
    }
    assert!((root - 15.0).abs() < 0.3 && (tip - 15.0).abs() < 0.3, "{root} {tip}");
    assert!(diff > 1.0, "{diff}");
}
