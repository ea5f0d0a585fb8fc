//! Print the IEA 15 MW tower modes the hub-motion model uses, for 0, 1 and 2 installed blades, and the static
//! hub deflection under a mean wind: `cargo run --release -p hmc-hub --example tower_modes [MEAN_WIND_M_S [H_S T_P]]`.
//! With a sea state it also simulates 600 s of the tower under those waves (steady mean wind, seed 1) and
//! prints the hub's fore-aft sway: standard deviation, maximum and mean zero-upcrossing period.

fn main() {
    let wind: f64 = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(15.0);
    println!("installed_blades  plane      f [Hz]   T [s]   modal mass [t]  k [MN/m]  hub_vertical [-]");
    for blades in 0..=2 {
        match hmc_hub::structure::iea15mw_modes(blades) {
            Ok((fa, ss)) => {
                for m in [&fa, &ss] {
                    println!(
                        "{blades:>16}  {:<9}  {:>6.4}  {:>6.3}  {:>14.1}  {:>8.3}  {:>16.4}",
                        format!("{:?}", m.plane),
                        m.frequency_hz(),
                        1.0 / m.frequency_hz(),
                        m.modal_mass / 1e3,
                        m.modal_stiffness() / 1e6,
                        m.hub_vertical
                    );
                }
            }
            Err(e) => eprintln!("{e}"),
        }
    }
    let config = hmc_hub::TowerConfig {
        sea: None,
        wind_drag: true,
        mean_wind: [wind, 0.0, 0.0],
        shear_exponent: 0.2,
        installed_blades: 2,
        structural_damping: 0.01,
        ramp_time: 0.0,
    };
    match hmc_hub::Tower::new(config.clone()) {
        Ok(t) => println!("static hub deflection under {wind} m/s along x (2 blades): {:.4} m", t.static_offset()[0]),
        Err(e) => eprintln!("{e}"),
    }
    let arg = |i: usize| std::env::args().nth(i).and_then(|a| a.parse::<f64>().ok());
    if let (Some(hs), Some(tp)) = (arg(2), arg(3)) {
        let sea =
            hmc_hub::SeaConfig { hs, tp, gamma: 3.3, direction: 0.0, components: 256, cutoff: 4.0, seed: 1 + 104_729 };
        let mut tower = match hmc_hub::Tower::new(hmc_hub::TowerConfig { sea: Some(sea), ramp_time: 30.0, ..config }) {
            Ok(t) => t,
            Err(e) => return eprintln!("{e}"),
        };
        let dt = 0.01;
        let x: Vec<f64> = (0..60_000).map(|_| tower.step(dt, [wind, 0.0, 0.0]).displacement[0]).skip(10_000).collect();
        let mean = x.iter().sum::<f64>() / x.len() as f64;
        let std = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / x.len() as f64).sqrt();
        let max = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let ups = x.windows(2).filter(|w| w[0] - mean < 0.0 && w[1] - mean >= 0.0).count();
        let t_z = (x.len() as f64 * dt) / ups.max(1) as f64;
        println!("H_s {hs} m, T_p {tp} s (t = 100–600 s): hub fore-aft sway std {:.1} mm, max {:.1} mm, mean zero-upcrossing period {t_z:.2} s", std * 1e3, max * 1e3);
    }
}
