//! Helpers of the fault-injection and security suites (`tests/faults_*.rs`, `tests/security_*.rs`).
//!
//! - [`scratch_dir`], [`free_port`]: per-test files and a loopback port.
//! - [`report`]: print a test's fault/bad-input tallies and keep them in
//!   `$CARGO_TARGET_TMPDIR/reliability/<test>.json`, from which `docs/RELIABILITY.md` is filled
//!   (`cat target/tmp/reliability/*.json`).

use std::path::PathBuf;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use anyhow::{Context, Result};

/// A fresh, empty directory under the cargo target's scratch space, named after `what`.
pub fn scratch_dir(what: &str) -> Result<PathBuf> {
    let nanos = SystemTime::now().duration_since(UNIX_EPOCH).map(|d| d.subsec_nanos()).unwrap_or(0);
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("{what}-{}-{nanos}", std::process::id()));
    std::fs::create_dir_all(&dir).with_context(|| format!("create {}", dir.display()))?;
    Ok(dir)
}

/// A TCP port on 127.0.0.1 that was free a moment ago.
pub fn free_port() -> Result<u16> {
    let l = std::net::TcpListener::bind("127.0.0.1:0").context("bind 127.0.0.1:0")?;
    Ok(l.local_addr()?.port())
}

/// Print the tallies of one test (`name: value` lines) and keep them as JSON for docs/RELIABILITY.md.
pub fn report(test: &str, tallies: &[(&str, u64)], wall: Duration) {
    let mut map = serde_json::Map::new();
    for (k, v) in tallies {
        map.insert((*k).to_string(), serde_json::json!(v));
    }
    map.insert("wall_time_s".into(), serde_json::json!((wall.as_secs_f64() * 10.0).round() / 10.0));
    let doc = serde_json::json!({ "test": test, "tallies": map });
    println!("RELIABILITY {}", doc);
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("reliability");
    if std::fs::create_dir_all(&dir).is_ok() {
        let _ = std::fs::write(dir.join(format!("{test}.json")), format!("{doc}\n"));
    }
}
