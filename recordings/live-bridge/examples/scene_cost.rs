//! Cost figures of the live view's per-message work (docs/BENCHMARKS.md, "Live view"): decoding a plant
//! state, building the 3D scene (`viz/tf` + `viz/scene`) and encoding it as JSON, and the quick `sim_time`
//! scan done for every plant state. Prints µs per operation and the message sizes (best of 5 rounds).
//!
//! `cargo run --release -p hmc-live-bridge --example scene_cost`

use std::time::Instant;

use hmc_live_bridge::scene::{self as viz, SceneGeometry};
use hmc_live_bridge::view::{leading_sim_time, payload_sim_time, SceneCache};
use hmc_messages::scenario::Scenario;
use hmc_messages::PlantState;

fn best<F: FnMut()>(n: u32, mut f: F) -> f64 {
    (0..5)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..n {
                f();
            }
            t.elapsed().as_secs_f64() / f64::from(n) * 1e6
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() {
    let mut s = PlantState {
        step: 123_456,
        seq: 123_456,
        sim_time: 1234.56,
        configuration: "hmc".into(),
        ..Default::default()
    };
    s.schema_version = hmc_messages::SCHEMA_VERSION;
    for b in [
        &mut s.bodies.crane_tip,
        &mut s.bodies.lower_block,
        &mut s.bodies.blade,
        &mut s.bodies.xy_counterweight,
        &mut s.bodies.cog_counterweight,
    ] {
        b.quaternion = [0.9999, 0.01, 0.0, 0.01];
        b.position = [41.87, 0.123_456_789, 150.987_654_321];
    }
    let bytes = hmc_messages::encode(&s);
    let geo = SceneGeometry::from_scenario(&Scenario::default()).expect("the default plant builds");
    let n = 2000;
    let quick = best(n * 10, || {
        std::hint::black_box(leading_sim_time(std::hint::black_box(&bytes)));
    });
    let full = best(n, || {
        std::hint::black_box(payload_sim_time(std::hint::black_box(&bytes)));
    });
    let decode = best(n, || {
        std::hint::black_box(hmc_messages::decode::<PlantState>(std::hint::black_box(&bytes)).ok());
    });
    let (mut tf_len, mut scene_len) = (0, 0);
    let scene = best(n, || {
        let tf = serde_json::to_vec(&viz::frame_transforms(&s)).unwrap_or_default();
        let sc = serde_json::to_vec(&viz::scene_update(&s, &geo)).unwrap_or_default();
        tf_len = tf.len();
        scene_len = sc.len();
        std::hint::black_box((tf, sc));
    });
    let tf_build = best(n, || {
        std::hint::black_box(viz::frame_transforms(std::hint::black_box(&s)));
    });
    let scene_build = best(n, || {
        std::hint::black_box(viz::scene_update(std::hint::black_box(&s), &geo));
    });
    let sv = viz::scene_update(&s, &geo);
    let scene_encode = best(n, || {
        std::hint::black_box(serde_json::to_vec(std::hint::black_box(&sv)).ok());
    });
    let mut cache = SceneCache::default();
    let mut k = 0u64;
    let cached = best(n, || {
        k += 1;
        let mut st = s.clone();
        st.sim_time = k as f64 * 0.01;
        st.bodies.lower_block.position[0] += 1e-4 * k as f64;
        std::hint::black_box(serde_json::to_vec(cache.scene(&st, &geo)).ok());
    });
    let state_clone = best(n, || {
        std::hint::black_box(s.clone());
    });
    println!("incremental scene (SceneCache) + JSON encode: {:.2} µs", cached - state_clone);
    println!("  of which: transforms build {tf_build:.2} µs, scene build {scene_build:.2} µs, scene encode {scene_encode:.2} µs");
    println!("plant state JSON: {} bytes", bytes.len());
    println!("quick sim_time scan: {quick:.3} µs; full header parse: {full:.2} µs");
    println!("plant state decode + validation: {decode:.2} µs");
    println!("scene build + JSON encode: {scene:.2} µs (viz/tf {tf_len} bytes, viz/scene {scene_len} bytes)");
    println!(
        "per 100 exchanges (1 s of sim time) at the default 0.05 s grid: {:.0} µs, {:.1} kB to record",
        20.0 * (decode + tf_build + (cached - state_clone)) + 100.0 * quick,
        20.0 * (tf_len + scene_len) as f64 / 1e3
    );
}
