//! The mechanical modes of the plant at its static equilibrium (actuators held): frequency, modal damping and
//! the largest entries of each mode shape, for a scenario given as `--set key=value` overrides of the
//! defaults. Run: `cargo run --release -p hmc-plant --example modes -- --set plant.configuration=\"baseline\"`.
//!
//! What it is for: comparing the assembly's modes (the 0.1 Hz yaw mode of load, hoist and tuggers above all)
//! with the study's (table 3.6, appendix D's decays), issue #13.

use hmc_messages::scenario::Scenario;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut sets = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match (a.as_str(), it.clone().next()) {
            ("--set", Some(v)) => {
                sets.push(v.clone());
                it.next();
            }
            _ => {
                eprintln!("usage: modes [--set key=value]...");
                std::process::exit(2);
            }
        }
    }
    let s = match Scenario::from_toml_with("", &sets) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("scenario: {e}");
            std::process::exit(2);
        }
    };
    let model = match hmc_plant::PlantModel::new(&s) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("plant: {e}");
            std::process::exit(1);
        }
    };
    let lin = hmc_plant::linearise::linearise(&model, &model.initial_state());
    println!("configuration {:?}, tuggers {}", s.plant.configuration, s.plant.tugger.enabled);
    println!("{:>9} {:>9} {:>8}  largest entries of the shape", "f [Hz]", "period [s]", "zeta");
    for m in hmc_plant::linearise::modes(&lin) {
        let mut entries: Vec<(usize, f64)> = m.shape.iter().copied().enumerate().collect();
        entries.sort_by(|a, b| b.1.abs().partial_cmp(&a.1.abs()).unwrap_or(std::cmp::Ordering::Equal));
        let shape: Vec<String> = entries
            .iter()
            .take(4)
            .filter(|(_, v)| v.abs() >= 0.05)
            .map(|(i, v)| format!("{} {v:+.2}", lin.ss.states[*i]))
            .collect();
        let period = if m.freq_hz > 0.0 { 1.0 / m.freq_hz } else { f64::INFINITY };
        println!("{:>9.4} {:>9.2} {:>8.4}  {}", m.freq_hz, period, m.damping, shape.join(", "));
    }
}
