//! Benchmarks of the wind library (plain `harness = false` bench, no extra dependency):
//! `cargo bench -p hmc-wind --bench wind`. Prints the best and median of repeated runs.
//!
//! - generation of the reference box: 600 s at 20 Hz on the default blade grid (33 × 5 points, 5 m), goal ≤ 2 s;
//! - `Aero::loads` per exchange with 50 sections in that box, goal ≤ 20 µs.

use std::hint::black_box;
use std::time::Instant;

use hmc_messages::scenario::Scenario;
use hmc_messages::{BodyState, PlantState};
use hmc_wind::{generate, Aero, TurbulenceSpec, WindField};

fn stats(mut v: Vec<f64>) -> (f64, f64) {
    v.sort_by(|a, b| a.total_cmp(b));
    (v[0], v[v.len() / 2])
}

fn main() {
    let s = Scenario::default();
    let spec = TurbulenceSpec::from_params(&s.wind, s.run.duration, s.run.seed);
    let mut times = vec![];
    let mut last = None;
    for _ in 0..5 {
        let t0 = Instant::now();
        let b = generate(black_box(&spec)).expect("generates");
        times.push(t0.elapsed().as_secs_f64());
        last = Some(b);
    }
    let b = last.expect("ran");
    let (best, median) = stats(times);
    println!(
        "generate: {} × {} grid, {} steps ({} s at {} Hz): best {:.3} s, median {:.3} s (goal ≤ 2 s)",
        b.ny,
        b.nz,
        b.nt,
        spec.duration,
        1.0 / spec.dt,
        best,
        median
    );

    let field = WindField::from_box(b, s.wind.box_center, s.wind.direction);
    let aero = Aero::from_scenario(&s).expect("aero");
    let mut state = PlantState::default();
    state.bodies.blade = BodyState {
        position: [41.87, 0.0, 150.0],
        quaternion: [0.9999, 0.01, 0.005, 0.002],
        velocity: [0.1, 0.0, -0.05],
        angular_velocity: [0.001, 0.002, -0.001],
        ..Default::default()
    };
    let n = 60_000;
    let mut per_call = vec![];
    for _ in 0..5 {
        let t0 = Instant::now();
        let mut acc = 0.0;
        for k in 0..n {
            state.sim_time = k as f64 * 0.01;
            let l = aero.loads(black_box(&field), black_box(&state));
            acc += l.force[0];
        }
        black_box(acc);
        per_call.push(t0.elapsed().as_secs_f64() / n as f64 * 1e6);
    }
    let (best, median) = stats(per_call);
    println!(
        "loads: {} sections, {n} exchanges (a 600 s run at 100 Hz): best {best:.2} µs, median {median:.2} µs per call (goal ≤ 20 µs)",
        aero.sections()
    );
}
