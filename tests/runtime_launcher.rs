//! The `hmc` launcher and CLI: a whole run, clean shutdown on Ctrl-C, scenario errors, shipped files.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use common::{hmc, wait_until, Proc};
use hmc_messages::scenario::Scenario;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Children of `pid` (from /proc).
fn children_of(pid: u32) -> Vec<u32> {
    let mut out = Vec::new();
    let Ok(dir) = std::fs::read_dir("/proc") else { return out };
    for e in dir.flatten() {
        let Ok(p) = e.file_name().to_string_lossy().parse::<u32>() else { continue };
        if let Ok(stat) = std::fs::read_to_string(format!("/proc/{p}/stat")) {
            // Field 4 (after the parenthesised command name) is the parent pid.
            if let Some(rest) = stat.rsplit_once(')').map(|(_, r)| r) {
                if rest.split_whitespace().nth(1).and_then(|s| s.parse::<u32>().ok()) == Some(pid) {
                    out.push(p);
                }
            }
        }
    }
    out
}

fn alive(pid: u32) -> bool {
    // A zombie (exited, not yet reaped by its parent) counts as gone.
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .map(|s| s.rsplit_once(')').and_then(|(_, r)| r.split_whitespace().next()).is_some_and(|st| st != "Z"))
        .unwrap_or(false)
}

#[test]
fn hmc_run_completes_a_short_scenario_records_it_and_prints_the_kpis() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("launch-{}", std::process::id()));
    let mcap = dir.join("short.mcap");
    let mut p = Proc::spawn(
        "hmc-run",
        &["run", "--set", "run.duration=5", "--no-progress", "-o", mcap.to_str().unwrap()].map(String::from),
    );
    let st = p.wait_exit(Duration::from_secs(120)).unwrap_or_else(|| panic!("hmc run did not finish:\n{}", p.log()));
    let log = p.log();
    assert!(st.success(), "hmc run failed ({st}):\n{log}");
    assert!(mcap.exists(), "recording written:\n{log}");
    assert!(log.contains("KPIs of"), "KPIs printed:\n{log}");
    assert!(log.contains("Finished at step 500"), "sim-server summary printed:\n{log}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn ctrl_c_stops_every_node_and_leaves_no_orphan() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("sigint-{}", std::process::id()));
    let mcap = dir.join("interrupted.mcap");
    let mut p = Proc::spawn(
        "hmc-run-sigint",
        &["run", "--wind", "null", "--controller", "null", "--no-progress", "-o", mcap.to_str().unwrap()]
            .map(String::from),
    );
    // sim-server, recorder, wind and controller stand-ins.
    wait_until(Duration::from_secs(20), "four child processes", || children_of(p.pid()).len() == 4);
    let kids = children_of(p.pid());
    wait_until(Duration::from_secs(30), "the run stepping", || p.log().contains("nodes alive") || mcap.exists());
    std::thread::sleep(Duration::from_millis(500));
    p.signal(libc::SIGINT);
    let st = p.wait_exit(Duration::from_secs(20)).unwrap_or_else(|| panic!("launcher still running:\n{}", p.log()));
    assert!(!st.success(), "an interrupted run exits non-zero");
    for k in kids {
        assert!(!alive(k), "child {k} survived the launcher:\n{}", p.log());
    }
    assert!(p.log().contains("Stopped"), "sim-server stopped cleanly:\n{}", p.log());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn unknown_scenario_keys_are_refused_naming_the_key() {
    let out = Command::new(hmc()).args(["run", "--set", "run.duraton=1"]).output().expect("hmc");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("duraton"), "{err}");
    let out = Command::new(hmc()).args(["scenario", "--set", "run.exchange_interval=0.003"]).output().expect("hmc");
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("run.exchange_interval"));
}

#[test]
fn the_reference_scenario_file_lists_every_key_with_its_default() {
    let path = repo().join("scenarios/reference.toml");
    let text = std::fs::read_to_string(&path).expect("scenarios/reference.toml");
    let parsed = Scenario::from_toml(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(parsed, Scenario::default(), "reference.toml must parse to the embedded default");
    // Every key of the default (as `hmc scenario` prints it) is written out, not left implicit.
    let lines: std::collections::HashSet<&str> = text.lines().map(str::trim).collect();
    for l in Scenario::default().to_toml().lines().map(str::trim).filter(|l| !l.is_empty()) {
        assert!(lines.contains(l), "reference.toml lacks `{l}` (regenerate it with `hmc scenario`)");
    }
    // `hmc scenario` prints the same effective scenario.
    let out = Command::new(hmc()).arg("scenario").output().expect("hmc scenario");
    assert!(out.status.success());
    let dumped = Scenario::from_toml(&String::from_utf8_lossy(&out.stdout)).expect("dump parses");
    assert_eq!(dumped, Scenario::default());
}

fn json5_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        if p.is_dir() {
            json5_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "json5") {
            out.push(p);
        }
    }
}

#[test]
fn every_shipped_zenoh_config_has_multicast_scouting_off() {
    let mut files = Vec::new();
    json5_files(&repo().join("configs"), &mut files);
    assert!(files.len() >= 4, "{files:?}");
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let compact: String =
            text.lines().filter(|l| !l.trim_start().starts_with("//")).collect::<String>().split_whitespace().collect();
        assert!(compact.contains("multicast:{enabled:false"), "{} must disable multicast scouting", f.display());
    }
    for name in ["loopback-router", "loopback-client", "zenohd-router", "multihost-client"] {
        let f = repo().join(format!("configs/{name}.json5"));
        let c = zenoh::Config::from_file(&f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        let v: serde_json::Value = serde_json::from_str(&format!("{c}")).expect("config as JSON");
        assert_eq!(v["scouting"]["multicast"]["enabled"], serde_json::json!(false), "{name}");
    }
}

/// The command line of `pid` (NUL-separated in /proc), as one string with spaces.
fn cmdline(pid: u32) -> String {
    std::fs::read(format!("/proc/{pid}/cmdline"))
        .map(|b| String::from_utf8_lossy(&b).replace('\0', " "))
        .unwrap_or_default()
}

/// Issue #14, item 8: a sim-server killed with SIGKILL under `hmc run` used to leave the launcher waiting
/// 10 s for the nodes (they only noticed at their end-of-run timeout). The launcher now sees the signal,
/// says so, SIGTERMs every node at once, and still prints the KPIs of what the recorder received.
#[test]
fn a_killed_sim_server_ends_the_run_at_once_and_keeps_the_recording() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("kill-server-{}", std::process::id()));
    let mcap = dir.join("killed.mcap");
    let mut p = Proc::spawn(
        "hmc-run-kill-server",
        &[
            "run",
            "--wind",
            "null",
            "--controller",
            "null",
            "--no-progress",
            "--set",
            "run.pacing=\"real_time\"",
            "--set",
            "run.duration=600",
            "-o",
            mcap.to_str().unwrap(),
        ]
        .map(String::from),
    );
    wait_until(Duration::from_secs(20), "four child processes", || children_of(p.pid()).len() == 4);
    let kids = children_of(p.pid());
    let server = *kids
        .iter()
        .find(|k| cmdline(**k).contains(" sim-server"))
        .unwrap_or_else(|| panic!("no sim-server among {kids:?}:\n{}", p.log()));
    // Stepping and recording for a while (real time, so the file stays small; 600 s do not end in this test).
    wait_until(Duration::from_secs(60), "the run stepping", || p.log().contains("nodes alive") && mcap.exists());
    std::thread::sleep(Duration::from_secs(2));
    // SAFETY: kill(2) on a child of our child, found in /proc above.
    unsafe {
        libc::kill(server as libc::pid_t, libc::SIGKILL);
    }
    let st = p.wait_exit(Duration::from_secs(60)).unwrap_or_else(|| panic!("launcher still running:\n{}", p.log()));
    let log = p.log();
    assert!(!st.success(), "a run whose sim-server was killed exits non-zero:\n{log}");
    assert!(
        log.contains("sim-server was killed (signal 9); stopping every node"),
        "the launcher names the killed sim-server and stops the nodes at once:\n{log}"
    );
    assert!(
        !log.contains("still running 10 s after the run ended"),
        "no node was left to the launcher's 10 s end-of-run timeout:\n{log}"
    );
    for k in kids {
        assert!(!alive(k), "child {k} ({}) survived the launcher:\n{log}", cmdline(k));
    }
    // The recorder closed the file on SIGTERM: a complete MCAP with everything it received, and its KPIs.
    assert!(log.contains("KPIs of"), "the KPIs of the recording up to the kill are printed:\n{log}");
    let report = common::check_mcap(&mcap, false);
    let states: u64 = report["per_topic"]
        .as_object()
        .map(|t| t.iter().filter(|(k, _)| k.ends_with("/plant/state")).filter_map(|(_, v)| v.as_u64()).sum())
        .unwrap_or(0);
    assert!(states > 100, "the plant states recorded until the kill are in the file ({states}): {report}");
    assert_eq!(report["invalid"].as_u64(), Some(0), "every recorded message valid: {report}");
    assert_eq!(report["truncated"].as_bool(), Some(false), "the recorder closed the file: {report}");
    let _ = std::fs::remove_dir_all(&dir);
}
