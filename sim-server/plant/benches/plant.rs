//! Benchmarks (figures for the lead): steps per second of the HMC configuration and the time to simulate
//! the 600 s reference scenario in-process (goal ≥ 1000× real time, ≤ 0.6 s).
//! Run: `cargo bench -p hmc-plant --bench plant`.

use criterion::{criterion_group, criterion_main, Criterion};
use hmc_messages::scenario::Scenario;
use hmc_messages::{Command, WindLoads, SCHEMA_VERSION};
use hmc_plant::{runner, Inputs, PlantModel};

fn wind(s: &hmc_messages::PlantState) -> WindLoads {
    let t = s.sim_time;
    WindLoads {
        schema_version: SCHEMA_VERSION,
        force: [40e3 + 15e3 * (0.3 * t).sin(), 5e3, 2e3],
        moment: [1e4, 2e5 * (0.13 * t).sin(), 5e4],
        ..Default::default()
    }
}

fn controller(s: &hmc_messages::PlantState) -> Option<Command> {
    let e = s.blade_root.error; // e₁ = p_hub − p_root (truth; the reference scenario has no sensor model)
    Some(Command {
        schema_version: SCHEMA_VERSION,
        controller_id: "bench".into(),
        // A proportional stand-in for the HMC controller (K_p = 1 on the XY table as in table 3.5; the sign
        // of the gyroscope loop from docs/plant.md), enough to make the actuators work during the benchmark.
        xy_table: [e[0], e[1]],
        gyro_rate: -e[2],
        cog_shift: 0.0,
        ..Default::default()
    })
}

fn bench(c: &mut Criterion) {
    let model = PlantModel::new(&Scenario::default()).expect("reference scenario");
    let mut g = c.benchmark_group("plant");
    g.sample_size(10);
    let mut state = model.initial_state();
    let inputs = Inputs { wind: wind(&model.observe(&state)), command: controller(&model.observe(&state)) };
    g.bench_function("hmc_step_exchange (5 plant steps)", |b| {
        b.iter(|| model.step_exchange(&mut state, &inputs).expect("step"))
    });
    g.bench_function("hmc_observe", |b| b.iter(|| model.observe(&state)));
    g.bench_function("reference_600s_in_process (60000 exchanges, wind + P controller)", |b| {
        b.iter(|| runner::run(&model, wind, controller, |_| {}).expect("run"))
    });
    g.bench_function("build_model_with_equilibrium", |b| {
        b.iter(|| PlantModel::new(&Scenario::default()).expect("model"))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
