//! Helpers shared by the acceptance tests.
#![allow(dead_code)]

use hmc_messages::scenario::{plant::Configuration, Scenario};
use hmc_messages::{BodyState, Command, PlantState, WindLoads, SCHEMA_VERSION};
use hmc_plant::{runner, PlantModel};
use nalgebra::{DMatrix, Quaternion, SymmetricEigen, UnitQuaternion};

pub fn scenario(c: Configuration, duration: f64) -> Scenario {
    let mut sc = Scenario::default();
    sc.plant.configuration = c;
    sc.run.duration = duration;
    sc
}

pub fn force(f: [f64; 3], m: [f64; 3]) -> WindLoads {
    WindLoads { schema_version: SCHEMA_VERSION, force: f, moment: m, ..Default::default() }
}

pub fn command() -> Command {
    Command { schema_version: SCHEMA_VERSION, controller_id: "test".into(), ..Default::default() }
}

/// Period from the zero crossings of `x − mean` (linear interpolation) in samples (t, x).
pub fn period(samples: &[(f64, f64)]) -> f64 {
    let mean = samples.iter().map(|s| s.1).sum::<f64>() / samples.len() as f64;
    let mut crossings = Vec::new();
    for w in samples.windows(2) {
        let (a, b) = (w[0].1 - mean, w[1].1 - mean);
        if a < 0.0 && b >= 0.0 {
            crossings.push(w[0].0 + (w[1].0 - w[0].0) * (-a) / (b - a));
        }
    }
    assert!(crossings.len() >= 3, "too few upward crossings: {}", crossings.len());
    (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64
}

/// Lowest natural period of K q = ω² M q (symmetric M positive definite) [s].
pub fn lowest_period(m: &DMatrix<f64>, k: &DMatrix<f64>) -> f64 {
    let chol = m.clone().cholesky().expect("M positive definite");
    let l_inv = chol.l().try_inverse().expect("invertible");
    let s = &l_inv * k * l_inv.transpose();
    let s = (&s + s.transpose()) * 0.5;
    let e = SymmetricEigen::new(s);
    let w2 = e.eigenvalues.iter().copied().fold(f64::INFINITY, f64::min);
    2.0 * std::f64::consts::PI / w2.sqrt()
}

pub fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

pub fn all_bodies(s: &PlantState) -> [[f64; 3]; 5] {
    let b = &s.bodies;
    [
        b.crane_tip.position,
        b.lower_block.position,
        b.blade.position,
        b.xy_counterweight.position,
        b.cog_counterweight.position,
    ]
}

/// A published body's attitude (its `quaternion`, w first).
pub fn attitude(b: &BodyState) -> UnitQuaternion<f64> {
    let [w, i, j, k] = b.quaternion;
    UnitQuaternion::from_quaternion(Quaternion::new(w, i, j, k))
}

/// Run `model` for its duration without wind or control: the last state and the largest distance any body
/// moved from where it started \[m\].
pub fn drift_without_loads(model: &PlantModel) -> (hmc_plant::PlantState, f64) {
    let p0 = all_bodies(&model.observe(&model.initial_state()));
    let mut worst = 0.0f64;
    let last = runner::run(
        model,
        |_| Default::default(),
        |_| None,
        |s| {
            for (a, b) in all_bodies(s).iter().zip(p0.iter()) {
                worst = worst.max(dist(*a, *b));
            }
        },
    )
    .unwrap();
    (last, worst)
}
