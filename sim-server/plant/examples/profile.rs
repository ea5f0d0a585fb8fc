//! Rough per-stage timing of the plant step (development aid).
use hmc_messages::scenario::Scenario;
use hmc_plant::couplings::tugger::TuggerLaw;
use hmc_plant::integrator::{forces, retract, Environment};
use std::time::Instant;
fn main() {
    let model = hmc_plant::PlantModel::new(&Scenario::default()).unwrap();
    let st = model.initial_state();
    let n = 200_000;
    let mut gen = hmc_plant::bodies::VecN::zeros();
    let env = Environment::default();
    let t = Instant::now();
    let mut acc = 0.0;
    for _ in 0..n {
        let r = forces(&model, &st.mech, &st.act, &env, TuggerLaw::Elastic, &st.faults, &mut gen);
        acc += r.hoist[0] + gen[7];
    }
    println!("forces {:.3} µs {acc}", t.elapsed().as_secs_f64() / n as f64 * 1e6);
    let t = Instant::now();
    let mut m = st.mech.clone();
    let dx = hmc_plant::bodies::VecN::repeat(1e-12);
    for _ in 0..n {
        retract(&model, &mut m, &dx);
    }
    println!("retract {:.3} µs", t.elapsed().as_secs_f64() / n as f64 * 1e6);
    let t = Instant::now();
    for _ in 0..n / 10 {
        let o = model.observe(&st);
        acc += o.sim_time;
    }
    println!("observe {:.3} µs", t.elapsed().as_secs_f64() / (n / 10) as f64 * 1e6);
    let t = Instant::now();
    let mut s = st.clone();
    let inp = hmc_plant::Inputs::default();
    for _ in 0..n / 10 {
        model.step_exchange(&mut s, &inp).unwrap();
    }
    println!("step_exchange {:.3} µs", t.elapsed().as_secs_f64() / (n / 10) as f64 * 1e6);
    let t = Instant::now();
    for _ in 0..200 {
        let _ = hmc_plant::integrator::build_implicit(&model, &st.mech, 0).unwrap();
    }
    println!("build_implicit {:.3} µs ({acc})", t.elapsed().as_secs_f64() / 200.0 * 1e6);
}
