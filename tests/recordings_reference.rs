//! A recording of a (short) reference run made by `hmc run`: opens with the PyPI `mcap` reader, every
//! message validates against its channel's JSON Schema, the message counts equal what the nodes report they
//! published, and `hmc resim` reproduces it bit for bit (lockstep).

use crate::common;

use std::process::Command;

#[test]
fn the_reference_run_recording_validates_and_counts_match_the_nodes() {
    let dir = common::target_dir().join("test-recordings").join("reference");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mcap = dir.join("reference.mcap");
    let mut p = common::Proc::spawn(
        "hmc-run-reference",
        &["run", "--set", "run.duration=5", "--no-progress", "-o", mcap.to_str().unwrap()].map(String::from),
    );
    let status = p.wait_exit(std::time::Duration::from_secs(240)).expect("hmc run finishes");
    assert!(status.success(), "{}", p.log());

    let py = common::check_mcap(&mcap, false);
    assert_eq!(py["invalid"], 0, "{}", py["errors"]);
    let prefix = py["metadata"]["run"]["prefix"].as_str().expect("run metadata").to_string();
    let count = |rel: &str| py["per_topic"][format!("{prefix}/{rel}")].as_u64().unwrap_or(0);
    // Published counts as the nodes report them in their final node/<name>/status.
    let published =
        |node: &str, rel: &str| py["last_by_topic"][format!("{prefix}/node/{node}/status")]["published"][rel].as_u64();
    for (node, rel) in [("wind-node", "wind/loads"), ("controller-node", "controller/command")] {
        let n = published(node, rel)
            .unwrap_or_else(|| panic!("{node} reports no count for {rel}: {}", py["last_by_topic"]));
        assert_eq!(count(rel), n, "{rel}: recorded vs published by {node}");
    }
    // sim-server: one state per step 0..=N, N = duration / exchange interval = 500.
    let last = &py["last_by_topic"][format!("{prefix}/sim/status")];
    assert_eq!(last["state"], "finished", "{last}");
    assert_eq!(count("plant/state"), last["step"].as_u64().unwrap() + 1);

    let resim = Command::new(common::hmc()).arg("resim").arg(&mcap).output().unwrap();
    let text = String::from_utf8_lossy(&resim.stdout);
    assert!(
        resim.status.success() && text.contains("zero difference"),
        "{text}\n{}",
        String::from_utf8_lossy(&resim.stderr)
    );
}
