//! The moving hub over the bus (issue #20): `hmc run` with `[hub] source = "tower"` — wind-node publishes
//! `hub/motion`, the recorder records it, sim-server moves the root's target by it; the recorded trajectory
//! written as the documented CSV and replayed with `source = "file"` gives the same targets bit for bit (and,
//! written as OpenFAST text output, the same motion about the file's mean position);
//! `hmc resim` re-simulates the lockstep recording with its recorded hub bit for bit and finds a tampered or
//! lost hub sample at its step; a real-time run takes its errors against the hub samples that reached it.
//! Real processes over real Zenoh on loopback, real MCAP files.

use crate::common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use hmc_messages::{HubMotion, PlantState};
use hmc_recordings::sink::{McapSink, RunInfo};
use hmc_recordings::Recording;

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
    resim_finds_the_recorded_hub(&dir, "tower.mcap");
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

    // The same trajectory as OpenFAST text output (ElastoDyn's inertial tower-top displacement, a 0.25 m static
    // fore-aft deflection on top, an unused channel between): replayed about the file's mean position.
    let offset = [0.25, -0.01, -0.002];
    let mut out = String::from(
        "\nPredictions were generated on 21-Dec-2026 at 10:00:00 using OpenFAST\n\nDescription from the FAST \
         input file: hub_motion test\n\nTime\tWind1VelX\tTwrTpTDxi\tTwrTpTDyi\tTwrTpTDzi\n(s)\t(m/s)\t(m)\t(m)\t(m)\n",
    );
    for s in &samples {
        let d = s.displacement;
        out.push_str(&format!(
            "{:e}\t1.5E+01\t{:e}\t{:e}\t{:e}\n",
            s.time,
            d[0] + offset[0],
            d[1] + offset[1],
            d[2] + offset[2]
        ));
    }
    std::fs::write(dir.join("hub.out"), out).expect("write OpenFAST output");
    let mut mean = [0.0; 3];
    for s in &samples {
        for (m, d) in mean.iter_mut().zip(s.displacement) {
            *m += d / samples.len() as f64;
        }
    }
    let (of_states, of_hubs) =
        run(&dir, "openfast.mcap", &["run.duration=4", "hub.source=\"file\"", "hub.file=\"hub.out\""]);
    assert_eq!(of_hubs.len(), hubs.len());
    for k in 1..=n {
        let got = of_states[&k].blade_root.target_displacement.expect("a moving hub");
        let want = hubs[&k].displacement;
        for a in 0..3 {
            assert!(
                (got[a] - (want[a] - mean[a])).abs() < 1e-9,
                "step {k}, axis {a}: OpenFAST hub {} m, the recorded one about its mean {} m",
                got[a],
                want[a] - mean[a]
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `hmc resim FILE`: (success, stdout + stderr).
fn resim(file: &Path) -> (bool, String) {
    let o = Command::new(common::hmc()).arg("resim").arg(file).stdin(Stdio::null()).output().expect("hmc resim");
    (o.status.success(), format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr)))
}

/// Copy recording `src` to `dst` (same metadata, channels and log times), each `hub/motion` payload through
/// `edit` (`None` drops it).
fn rewrite_hub(src: &Path, dst: &Path, mut edit: impl FnMut(HubMotion) -> Option<HubMotion>) {
    let rec = Recording::open(src).expect("open recording");
    let meta = |r: &str, k: &str| rec.meta(r, k).unwrap_or_else(|| panic!("metadata {r}.{k}")).to_string();
    let run_id = meta("run", "run_id");
    let info = RunInfo {
        run_id: run_id.clone(),
        prefix: meta("run", "prefix"),
        seed: meta("run", "seed").parse().expect("seed"),
        pacing: meta("run", "pacing"),
        scenario_toml: meta("scenario", "toml"),
        scenario_source: meta("scenario", "source"),
        extra: Default::default(),
    };
    let topics = hmc_messages::Topics::for_run(&run_id);
    let mut sink = McapSink::create(dst, &topics, &info, std::time::Duration::from_secs(1)).expect("create copy");
    for m in rec.messages() {
        let topic = rec.channels[&m.channel].topic.clone();
        let data = if topic.ends_with("/hub/motion") {
            match edit(hmc_messages::decode::<HubMotion>(&m.data).expect("recorded hub motion")) {
                Some(h) => hmc_messages::encode(&h),
                None => continue,
            }
        } else {
            m.data
        };
        sink.write(&topic, &data, m.log_time).expect("write copy");
    }
    sink.finish().expect("finish copy");
}

/// The lockstep moving-hub recording re-simulates bit for bit with its recorded hub; a hub sample moved by
/// 1 mm, or lost, shows at the state it is for; a file without the hub's samples is refused with the reason.
fn resim_finds_the_recorded_hub(dir: &Path, file: &str) {
    let (ok, text) = resim(&dir.join(file));
    assert!(ok && text.contains("401 bit-identical — zero difference"), "resim of {file}:\n{text}");

    let tampered = dir.join("tampered.mcap");
    rewrite_hub(&dir.join(file), &tampered, |mut h| {
        if h.step == 200 {
            h.displacement[0] += 1e-3;
            h.position[0] += 1e-3;
        }
        Some(h)
    });
    let (ok, text) = resim(&tampered);
    assert!(!ok, "a tampered hub sample must diverge:\n{text}");
    assert!(text.contains("200 bit-identical; FIRST DIVERGENCE at step 200 (t = 2.000 s)"), "{text}");

    let lost = dir.join("lost.mcap");
    rewrite_hub(&dir.join(file), &lost, |h| (h.step != 300).then_some(h));
    let (ok, text) = resim(&lost);
    assert!(!ok && text.contains("FIRST DIVERGENCE at step 300 "), "a lost hub sample shows at its step:\n{text}");
    assert!(text.contains("1 steps without a hub/motion sample (the previous hub held"), "{text}");

    let none = dir.join("no-hub.mcap");
    rewrite_hub(&dir.join(file), &none, |_| None);
    let (ok, text) = resim(&none);
    assert!(!ok && text.contains("holds no hub/motion messages"), "a file without the hub is refused:\n{text}");
    assert!(text.contains("[hub] source = \"tower\""), "{text}");
}

/// Real time with the moving hub: the run ends normally, the hub's samples and the plant states are recorded,
/// and every state's target is the nominal hub (before the first sample arrived) or a sample the source had
/// published by then (step ≤ the state's, never a later one; the newest held, so never an older one after a
/// newer), with the errors taken against it.
#[test]
fn a_real_time_run_takes_its_errors_against_the_moving_hub() {
    let dir = scratch("realtime");
    let sets = [
        "run.pacing=\"real_time\"",
        "run.duration=3",
        "hub.source=\"tower\"",
        "hub.significant_wave_height=1.5",
        "hub.peak_period=5.6",
        "hub.ramp_time=0",
    ];
    let (states, hubs) = run(&dir, "rt.mcap", &sets);
    let n = states.keys().max().copied().expect("states");
    assert!(n >= 290, "3 s of states at 100 Hz recorded, the last step {n}");
    assert!(hubs.len() as u64 >= n / 2, "hub/motion recorded: {} samples for {n} states", hubs.len());
    assert!(hubs.values().all(|h| h.source == "tower"));
    let mut last_used = 0u64;
    let mut moved = 0.0f64;
    for (&k, s) in states.iter().filter(|(&k, _)| k >= 1) {
        let d = s.blade_root.target_displacement.unwrap_or_else(|| panic!("step {k}: the target moves"));
        let used = if d == [0.0; 3] {
            0
        } else {
            let (&j, h) = hubs
                .range(..=k)
                .rev()
                .find(|(_, h)| h.displacement == d)
                .unwrap_or_else(|| panic!("step {k}: target displacement {d:?} is no sample of step ≤ {k}"));
            assert_eq!(s.blade_root.target, h.position, "step {k}: the target is sample {j}'s hub");
            assert_eq!(s.blade_root.target_velocity, Some(h.velocity), "step {k}");
            j
        };
        assert!(used >= last_used, "step {k}: sample {used} applied after sample {last_used}");
        last_used = used;
        // The errors are against that hub: e1 = p_hub − p_root, e_rad over x and z (eq. 2.8), e_ax along y (eq. 2.9).
        let e: Vec<f64> = (0..3).map(|i| s.blade_root.target[i] - s.blade_root.position[i]).collect();
        for i in 0..3 {
            assert!((s.blade_root.error[i] - e[i]).abs() <= 1e-9, "step {k}: error[{i}] against the moving hub");
        }
        assert!((s.blade_root.radial_error - e[0].hypot(e[2])).abs() <= 1e-9, "step {k}: radial error");
        assert!((s.blade_root.axial_error - e[1].abs()).abs() <= 1e-9, "step {k}: axial error");
        assert!(s.measurement.hub_error.is_some() && s.measurement.hub_velocity.is_some(), "step {k}");
        moved = moved.max(d[0].abs());
    }
    assert!(last_used > n / 2, "the hub's samples kept reaching the plant (the last used: {last_used} of {n})");
    assert!(moved > 1e-4, "the target moved fore-aft: {moved} m");
    let _ = std::fs::remove_dir_all(&dir);
}

/// An in-process study's recording of a moving-hub run holds `hub/motion` and re-simulates bit for bit.
#[test]
fn a_moving_hub_study_recording_resimulates_bit_for_bit() {
    let dir = scratch("study");
    std::fs::write(
        dir.join("hub-short.toml"),
        r#"name = "hub-short"
title = "moving hub, one short run"
seeds = [1]
warmup = 1.0
set = ['hub.source="tower"', 'hub.significant_wave_height=1.5', 'hub.peak_period=5.6', 'hub.ramp_time=0']

[[case]]
label = "hmc-tracking"
set = ["controller.hub_tracking.enabled=true"]
"#,
    )
    .expect("write study");
    let o = Command::new(common::hmc())
        .current_dir(&dir)
        .args(["study", "hub-short.toml", "--duration", "3", "--keep", "all", "--out", "out", "-j", "1"])
        .stdin(Stdio::null())
        .output()
        .expect("hmc study");
    let text = format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success(), "hmc study failed:\n{text}");
    let file = dir.join("out/runs/c00_seed1.mcap");
    let rec = Recording::open(&file).expect("study recording");
    let hub = rec.channel_id("hub/motion").expect("the study records hub/motion");
    assert_eq!(rec.counts.get(&hub), Some(&300), "samples 1..=300 of a 3 s run (state 0: the nominal hub)");
    let (ok, text) = resim(&file);
    assert!(ok && text.contains("301 bit-identical — zero difference"), "resim of the study's run:\n{text}");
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

/// Plant states of a recording by step.
fn recorded_states(file: &Path) -> BTreeMap<u64, PlantState> {
    let rec = Recording::open(file).expect("recording");
    rec.plant_states().expect("plant states").into_iter().map(|s| (s.step, s)).collect()
}

/// A trajectory file whose t = 0 sample is not the nominal hub starts both runners alike: state 0 at the nominal
/// hub (the contract, docs/scenario.md `[hub]`), state k at sample k, and the same plant states bit for bit in
/// the in-process study runner and in the co-simulation (every node its own process, lockstep). Before, the
/// in-process runner started state 0 from sample 0 and the two differed from the first state on.
#[test]
fn a_file_hub_that_starts_away_from_nominal_starts_in_process_and_on_the_bus_alike() {
    let dir = scratch("start");
    // 0.1 m fore-aft at t = 0, then a slow sway about it.
    let mut csv = String::from("# starts 0.1 m downwind of the nominal hub\ntime,x,y,z\n");
    for i in 0..=40 {
        let t = i as f64 * 0.1;
        csv.push_str(&format!("{t},{},{},0\n", 0.1 + 0.05 * (0.8 * t).sin(), 0.02 * (0.5 * t).sin()));
    }
    std::fs::write(dir.join("start.csv"), csv).expect("write csv");
    let sets = ["hub.source=\"file\"", "hub.file=\"start.csv\"", "run.seed=1", "controller.hub_tracking.enabled=true"];
    std::fs::write(
        dir.join("start.toml"),
        format!(
            "name = \"hub-start\"\ntitle = \"a file hub away from nominal at t = 0\"\nseeds = [1]\nwarmup = 1.0\nset = [{}]\n\n[[case]]\nlabel = \"hmc\"\n",
            sets.iter().map(|s| format!("'{s}'")).collect::<Vec<_>>().join(", ")
        ),
    )
    .expect("write study");
    let o = Command::new(common::hmc())
        .current_dir(&dir)
        .args(["study", "start.toml", "--duration", "2", "--keep", "all", "--out", "out", "-j", "1"])
        .stdin(Stdio::null())
        .output()
        .expect("hmc study");
    let text = format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success(), "hmc study failed:\n{text}");
    let in_process = recorded_states(&dir.join("out/runs/c00_seed1.mcap"));
    let mut bus_sets = vec!["run.duration=2"];
    bus_sets.extend(sets);
    run(&dir, "bus.mcap", &bus_sets);
    let bus = recorded_states(&dir.join("bus.mcap"));
    assert_eq!(bus.len(), 201, "2 s at 100 Hz");
    assert_eq!(in_process.len(), bus.len(), "one state per step in both");
    for (k, b) in &bus {
        let i = &in_process[k];
        if *k == 0 {
            assert_eq!(b.blade_root.target_displacement, Some([0.0; 3]), "state 0 on the bus: the nominal hub");
        }
        assert_eq!(i.blade_root.target_displacement, b.blade_root.target_displacement, "step {k}: the hub");
        assert_eq!(i.blade_root.position, b.blade_root.position, "step {k}: the root");
        assert_eq!(i.measurement.hub_error, b.measurement.hub_error, "step {k}: the measured root-to-hub error");
    }
    let d1 = bus[&1].blade_root.target_displacement.expect("a moving hub")[0];
    // t = 0.01 s: a tenth of the way from the row at 0 s (0.1 m) to the row at 0.1 s (linear interpolation).
    let want = 0.1 + 0.1 * (0.05 * (0.8f64 * 0.1).sin());
    assert!((d1 - want).abs() < 1e-12, "state 1 at the file's t = 0.01 s: {d1} m, the file {want} m");
    let _ = std::fs::remove_dir_all(&dir);
}
