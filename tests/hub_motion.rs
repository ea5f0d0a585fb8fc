//! The moving hub over the bus (issue #20): `hmc run` with `[hub] source = "tower"` — wind-node publishes
//! `hub/motion`, the recorder records it, sim-server moves the root's target by it; the recorded trajectory
//! written as the documented CSV and replayed with `source = "file"` gives the same targets bit for bit.
//! Real processes over real Zenoh on loopback, real MCAP files.

use crate::common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use hmc_messages::{HubMotion, PlantState};

fn scratch(tag: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("hub-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch dir");
    d
}

/// Run `hmc run` in `dir` recording to `out`, with `sets`; returns the recorded plant states and hub samples
/// by step.
fn run(dir: &Path, out: &str, sets: &[&str]) -> (BTreeMap<u64, PlantState>, BTreeMap<u64, HubMotion>) {
    let mut c = Command::new(common::hmc());
    c.current_dir(dir).args(["run", "--no-progress", "-o", out]);
    for s in sets {
        c.args(["--set", s]);
    }
    let o = c.stdin(Stdio::null()).output().expect("hmc run");
    let text = format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success(), "hmc run {sets:?} failed:\n{text}");
    let bytes = std::fs::read(dir.join(out)).expect("recording");
    let (mut states, mut hubs) = (BTreeMap::new(), BTreeMap::new());
    for m in mcap::MessageStream::new(&bytes).expect("mcap") {
        let m = m.expect("message");
        if m.channel.topic.ends_with("/plant/state") {
            let s: PlantState = hmc_messages::decode(&m.data).expect("recorded state");
            states.insert(s.step, s);
        } else if m.channel.topic.ends_with("/hub/motion") {
            assert_eq!(
                m.channel.schema.as_ref().map(|s| s.name.as_str()),
                Some("HubMotion"),
                "the recorder names the schema"
            );
            let h: HubMotion = hmc_messages::decode(&m.data).expect("recorded hub motion");
            hubs.insert(h.step, h);
        }
    }
    (states, hubs)
}

#[test]
fn the_tower_hub_is_published_recorded_applied_and_replays_from_its_csv() {
    let dir = scratch("tower");
    let tower = [
        "run.duration=4",
        "hub.source=\"tower\"",
        "hub.significant_wave_height=1.5",
        "hub.peak_period=5.6",
        "hub.ramp_time=0",
    ];
    let (states, hubs) = run(&dir, "tower.mcap", &tower);
    let n = states.keys().max().copied().expect("states");
    assert_eq!(n, 400, "4 s at 100 Hz");
    // One sample for every state after the first (state 0: the tower at rest at the nominal hub); the answer to
    // the last state carries step N + 1, which no state uses.
    assert!(
        (1..=n).all(|k| hubs.contains_key(&k)) && hubs.keys().all(|&k| (1..=n + 1).contains(&k)),
        "hub/motion samples for steps 1..=N(+1): {}",
        hubs.len()
    );
    assert_eq!(states[&0].blade_root.target_displacement, Some([0.0; 3]));
    let mut moved = 0.0f64;
    for k in 1..=n {
        let (s, h) = (&states[&k], &hubs[&k]);
        assert_eq!(h.source, "tower");
        assert_eq!(
            s.blade_root.target_displacement,
            Some(h.displacement),
            "step {k}: the plant's hub is the published one"
        );
        assert_eq!(s.blade_root.target, h.position, "step {k}");
        assert_eq!(s.blade_root.target_velocity, Some(h.velocity));
        assert!(s.measurement.hub_error.is_some());
        moved = moved.max(h.displacement[0].abs());
    }
    assert!(moved > 1e-4, "the waves move the hub fore-aft: {moved} m");

    // The recorded trajectory as the documented CSV, replayed as a file source: the same targets.
    let samples: Vec<hmc_hub::trajectory::Sample> =
        std::iter::once(hmc_hub::trajectory::Sample { time: 0.0, displacement: [0.0; 3], velocity: Some([0.0; 3]) })
            .chain(hubs.values().map(|h| hmc_hub::trajectory::Sample {
                time: h.sim_time,
                displacement: h.displacement,
                velocity: Some(h.velocity),
            }))
            .collect();
    std::fs::write(dir.join("hub.csv"), hmc_hub::Trajectory::to_csv(&samples)).expect("write csv");
    let (replayed, rhubs) = run(&dir, "file.mcap", &["run.duration=4", "hub.source=\"file\"", "hub.file=\"hub.csv\""]);
    assert_eq!(rhubs.len(), hubs.len());
    for k in 1..=n {
        assert_eq!(rhubs[&k].source, "file");
        assert_eq!(replayed[&k].blade_root.target, states[&k].blade_root.target, "step {k}: replayed target");
        assert_eq!(replayed[&k].blade_root.target_velocity, states[&k].blade_root.target_velocity, "step {k}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_hub_file_or_sea_state_stops_the_run_with_the_reason() {
    let dir = scratch("bad");
    std::fs::write(dir.join("bad.csv"), "time,x,y,z\n0,0,0,0\n0.1,0.0,oops,0\n").expect("write");
    for (sets, want) in [
        (vec!["run.duration=1", "hub.source=\"file\"", "hub.file=\"bad.csv\""], "line 3"),
        (vec!["run.duration=1", "hub.source=\"file\"", "hub.file=\"missing.csv\""], "missing.csv"),
        (
            vec!["run.duration=1", "hub.source=\"tower\"", "hub.significant_wave_height=3", "hub.peak_period=4"],
            "DNV-RP-C205",
        ),
    ] {
        let mut c = Command::new(common::hmc());
        c.current_dir(&dir).args(["run", "--no-progress", "-o", "x.mcap", "--overwrite"]);
        for s in &sets {
            c.args(["--set", s]);
        }
        let o = c.stdin(Stdio::null()).output().expect("hmc run");
        let text = format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
        assert!(!o.status.success(), "{sets:?} must fail:\n{text}");
        assert!(text.contains(want), "{sets:?}: the error names `{want}`:\n{text}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
