//! `hmc run`'s run ids and recording files (issue #14, item 3): two runs started in the same second get
//! their own run id and file; an existing recording is never overwritten silently nor shared; a run whose
//! recording does not give its KPIs exits non-zero. Real `hmc run` processes over real Zenoh on loopback.

use crate::common;

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::hmc;

fn scratch(tag: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("runfiles-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch dir");
    d
}

/// `hmc run` with null nodes in `dir`, `extra` arguments appended.
fn hmc_run(dir: &std::path::Path, extra: &[&str]) -> Command {
    let mut c = Command::new(hmc());
    c.current_dir(dir)
        .args(["run", "--wind", "null", "--controller", "null", "--no-progress"])
        .args(extra)
        .env("NO_COLOR", "1")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    c
}

fn text(o: &std::process::Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

#[test]
fn two_runs_started_in_the_same_second_have_their_own_run_id_and_file() {
    let dir = scratch("same-second");
    // Started together (within a few ms): the same UTC second unless it just ticked over; either way both
    // must finish, each with its own id and recording.
    let a = hmc_run(&dir, &["--set", "run.duration=2"]).spawn().expect("hmc run a");
    let b = hmc_run(&dir, &["--set", "run.duration=2"]).spawn().expect("hmc run b");
    let (a, b) = (a.wait_with_output().expect("run a"), b.wait_with_output().expect("run b"));
    let (ta, tb) = (text(&a), text(&b));
    assert!(a.status.success(), "run a failed ({}):\n{ta}", a.status);
    assert!(b.status.success(), "run b failed ({}):\n{tb}", b.status);
    let id = |t: &str| t.lines().find_map(|l| l.strip_prefix("HMC_RUN=")).map(String::from).expect("HMC_RUN= printed");
    let (ia, ib) = (id(&ta), id(&tb));
    assert_ne!(ia, ib, "two runs share a run id");
    for (t, i) in [(&ta, &ia), (&tb, &ib)] {
        let file = dir.join("runs").join(format!("{i}.mcap"));
        assert!(file.exists(), "{} missing:\n{t}", file.display());
        assert!(t.contains("KPIs of"), "KPIs of run {i}:\n{t}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_existing_recording_is_refused_unless_overwrite_and_never_shared() {
    let dir = scratch("existing");
    let file = dir.join("kept.mcap");
    std::fs::write(&file, b"a recording the user wants to keep").expect("write");
    let o = hmc_run(&dir, &["--set", "run.duration=1", "-o", "kept.mcap"]).output().expect("hmc run");
    let t = text(&o);
    assert!(!o.status.success(), "an existing output must be refused:\n{t}");
    assert!(t.contains("already exists") && t.contains("--overwrite"), "the error says what to do:\n{t}");
    assert_eq!(std::fs::read(&file).expect("read"), b"a recording the user wants to keep", "file untouched");

    // Two recorders on one file: the second is refused (the file is locked while written), even with
    // --overwrite, and the first run's recording stays whole.
    let shared = dir.join("shared.mcap");
    let first = hmc_run(&dir, &["--set", "run.duration=3", "-o", "shared.mcap"]).spawn().expect("first run");
    let t0 = Instant::now();
    while std::fs::metadata(&shared).map(|m| m.len()).unwrap_or(0) == 0 {
        assert!(t0.elapsed() < Duration::from_secs(60), "the first run never started recording");
        std::thread::sleep(Duration::from_millis(20));
    }
    let second =
        hmc_run(&dir, &["--set", "run.duration=1", "--overwrite", "-o", "shared.mcap"]).output().expect("second run");
    let t2 = text(&second);
    assert!(!second.status.success(), "a second recorder on a file in use must fail:\n{t2}");
    assert!(t2.contains("being written by another process"), "the error names the cause:\n{t2}");
    let o1 = first.wait_with_output().expect("first run");
    let t1 = text(&o1);
    assert!(o1.status.success(), "the first run is not disturbed ({}):\n{t1}", o1.status);
    assert!(t1.contains("KPIs of"), "{t1}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_run_whose_recording_gives_no_kpis_exits_non_zero() {
    let dir = scratch("no-kpis");
    let file = dir.join("damaged.mcap");
    let child = hmc_run(&dir, &["--set", "run.pacing=\"real_time\"", "--set", "run.duration=4", "-o", "damaged.mcap"])
        .spawn()
        .expect("hmc run");
    // Once a few chunks are on disk, damage the first one as another program writing into the file would
    // (it does not take the recorder's lock): the recording ends up damaged, and the KPIs cannot be read.
    let size = || std::fs::metadata(&file).map(|m| m.len()).unwrap_or(0);
    let t0 = Instant::now();
    let mut first = 0;
    while first == 0 || size() < 2 * first {
        assert!(t0.elapsed() < Duration::from_secs(60), "the recording never grew ({} bytes)", size());
        if first == 0 {
            first = size();
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    {
        use std::io::{Seek, SeekFrom, Write};
        let mut f = std::fs::OpenOptions::new().write(true).open(&file).expect("open for writing");
        f.seek(SeekFrom::Start(first / 2)).expect("seek");
        f.write_all(&vec![0xA5; (first / 2).min(4_000) as usize]).expect("damage");
    }
    let o = child.wait_with_output().expect("hmc run");
    let t = text(&o);
    assert!(t.contains("no KPIs from"), "the KPI error is printed:\n{t}");
    assert!(!o.status.success(), "no KPIs must give a non-zero exit:\n{t}");
    assert!(t.contains("KPIs cannot be computed"), "the exit reason says why:\n{t}");
    let _ = std::fs::remove_dir_all(&dir);
}
