//! `hmc resim`'s exit code tells the answer from an error (docs/recordings.md): 0 for a recording it
//! reproduces bit for bit, 2 for one it does not (the first divergence printed), 1 when it cannot re-simulate.
//! The recordings are written the way a lockstep run writes them, by the recordings' test support.

use crate::{common, recordings_support};

use std::process::Command;

fn resim(file: &std::path::Path) -> (Option<i32>, String) {
    let out = Command::new(common::hmc()).arg("resim").arg(file).output().expect("run hmc resim");
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    (out.status.code(), text)
}

#[test]
fn hmc_resim_exits_0_identical_2_diverged_1_error() {
    let dir = common::target_dir().join("test-recordings").join("resim-exit");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");

    let good = dir.join("good.mcap");
    recordings_support::write_lockstep(&good, 1.0, None);
    let (code, text) = resim(&good);
    assert_eq!(code, Some(0), "{text}");
    assert!(text.contains("zero difference"), "{text}");

    // Wind loads of step 37 altered after the plant used the original ones: state 38 differs.
    let bad = dir.join("bad.mcap");
    recordings_support::write_lockstep(&bad, 1.0, Some(37));
    let (code, text) = resim(&bad);
    assert_eq!(code, Some(2), "{text}");
    assert!(text.contains("FIRST DIVERGENCE at step 38"), "{text}");

    let (code, text) = resim(&dir.join("missing.mcap"));
    assert_eq!(code, Some(1), "{text}");
    assert!(text.contains("missing.mcap"), "{text}");
}
