//! Hostile files and messages (issue #14 items 4 and 5): a damaged recording never aborts or hangs a
//! reader, and one bad bus message does not spoil the post-processing.
//!
//! The fuzz test runs every reader (`info`, KPIs, `report`, `resim`) on each damaged copy in a child
//! process (this test binary, re-run on one file), so that an abort — the `memory allocation of … failed`
//! the `mcap` crate's reader died of — is seen as a failed case, not as the end of the test run.

use crate::support;

use std::path::{Path, PathBuf};
use std::process::{Command as Proc, Stdio};
use std::time::{Duration, Instant};

use hmc_recordings::*;
use hmc_studies::recording_report::{report, ReportArgs};
use support::*;

/// Each reader run on a damaged file must finish within this [s]. An undamaged 2 s recording takes the
/// four readers ≈ 0.05 s; the limit leaves room for a loaded 2-core machine, and a hang (the old reader
/// spun for > 60 s on an uncompressed size of 2^31) is far beyond it.
const CASE_LIMIT: Duration = Duration::from_secs(20);

/// Environment variable telling the child which file to read.
const CHILD_FILE: &str = "HMC_HOSTILE_CHILD_FILE";

/// splitmix64: a seeded, dependency-free source of case parameters.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n.max(1)
    }
}

/// Run every reader on `file`; one line per reader, `ok …` or `err …`.
fn read_all(file: &Path) -> Vec<String> {
    let mut out = Vec::new();
    let line = |what: &str, r: anyhow::Result<String>| match r {
        Ok(s) => format!("{what}: ok {s}"),
        Err(e) => format!("{what}: err {e:#}"),
    };
    let rec = Recording::open(file);
    out.push(line(
        "open",
        rec.as_ref()
            .map(|r| format!("{} messages, {}", r.total_messages(), r.defect()))
            .map_err(|e| anyhow::anyhow!("{e:#}")),
    ));
    if let Ok(rec) = rec {
        let i = hmc_recordings::info::describe(&rec);
        out.push(format!("info: ok {} messages", i.messages));
        out.push(line(
            "kpis",
            kpi::kpis_of_recording(&rec, None).map(|(k, s)| format!("{} samples, {} skipped", k.samples, s.skipped)),
        ));
        out.push(line("resim", resim::resim_recording(&rec, true).map(|o| o.summary())));
    }
    let dir = file.with_extension("rep");
    out.push(line(
        "report",
        report(ReportArgs {
            file: file.into(),
            baseline: None,
            out: Some(dir),
            skip_before: None,
            allow_truncated: true,
            no_figures: true,
        })
        .map(|o| format!("{} samples", o.kpis.samples)),
    ));
    out
}

/// The child's side: read the file named by the environment and print the results.
#[test]
fn child_reader() {
    let Ok(file) = std::env::var(CHILD_FILE) else { return };
    for l in read_all(Path::new(&file)) {
        println!("HOSTILE {l}");
    }
    println!("HOSTILE done");
}

/// Outcome of one case in a child process.
struct Case {
    lines: Vec<String>,
    elapsed: Duration,
}

fn run_child(file: &Path) -> Result<Case, String> {
    let t0 = Instant::now();
    // This module's `child_reader` test, by its path inside the test binary (`hostile::child_reader`).
    let child_test = match module_path!().split_once("::") {
        Some((_crate, module)) => format!("{module}::child_reader"),
        None => "child_reader".to_string(),
    };
    let mut child = Proc::new(std::env::current_exe().expect("test binary"))
        .args(["--exact", &child_test, "--nocapture", "--test-threads", "1"])
        .env(CHILD_FILE, file)
        .env("RUST_BACKTRACE", "0")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("spawn: {e}"))?;
    loop {
        match child.try_wait() {
            Ok(Some(_)) => break,
            Ok(None) if t0.elapsed() > CASE_LIMIT => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(format!("HANG: no result within {CASE_LIMIT:?}"));
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(5)),
            Err(e) => return Err(format!("wait: {e}")),
        }
    }
    let out = child.wait_with_output().map_err(|e| format!("output: {e}"))?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<String> = stdout.lines().filter_map(|l| l.strip_prefix("HOSTILE ").map(str::to_string)).collect();
    if !out.status.success() || lines.last().map(String::as_str) != Some("done") {
        return Err(format!(
            "ABORT/PANIC ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
                .lines()
                .filter(|l| !l.is_empty())
                .take(6)
                .collect::<Vec<_>>()
                .join(" | ")
        ));
    }
    Ok(Case { lines, elapsed: t0.elapsed() })
}

/// Offsets of the top-level chunk records of a clean file, and of their uncompressed-size fields.
fn chunk_offsets(bytes: &[u8]) -> Vec<usize> {
    let mut out = Vec::new();
    let mut p = 8usize;
    while p + 9 <= bytes.len() {
        let op = bytes[p];
        let n = u64::from_le_bytes(bytes[p + 1..p + 9].try_into().unwrap()) as usize;
        if op == 0x06 {
            out.push(p);
        }
        if op == 0x02 {
            break;
        }
        p += 9 + n;
    }
    out
}

/// Offset of a chunk's `uncompressed_size` field: after opcode (1), length (8), start and end times (16).
const UNCOMPRESSED_SIZE_AT: usize = 1 + 8 + 16;

fn recording(dir: &Path) -> PathBuf {
    let f = dir.join("clean.mcap");
    // 2 s at 100 Hz, a chunk every 25 steps: ≈ 8 chunks, like a long recording's many.
    write_lockstep_with(&f, 2.0, None, Some(25), &|_| Vec::new());
    f
}

/// Every error a reader gives must say what is wrong and where: a byte offset, or that the file is not
/// MCAP / has nothing readable.
fn assert_clear(case: &str, lines: &[String]) {
    for l in lines {
        if let Some((_, e)) = l.split_once(": err ") {
            let clear = e.contains("offset")
                || e.contains("not an MCAP file")
                || e.contains("no readable message")
                || e.contains("holds no")
                || e.contains("scenario")
                || e.contains("re-simulation stopped");
            assert!(clear, "{case}: unclear error `{l}`");
            assert!(!e.contains("killed?") || e.contains("truncated"), "{case}: `killed?` for damage: {l}");
        }
    }
}

#[test]
fn the_issue_s_size_fields_end_in_a_clear_error_naming_the_chunk_offset() {
    let dir = scratch("hostile-sizes");
    let clean = std::fs::read(recording(&dir)).unwrap();
    let chunks = chunk_offsets(&clean);
    assert!(chunks.len() >= 4, "{} chunks", chunks.len());
    for (i, size) in [1u64 << 31, 1 << 50].into_iter().enumerate() {
        let mut b = clean.clone();
        let at = chunks[1] + UNCOMPRESSED_SIZE_AT;
        b[at..at + 8].copy_from_slice(&size.to_le_bytes());
        let f = dir.join(format!("size{i}.mcap"));
        std::fs::write(&f, &b).unwrap();
        let t0 = Instant::now();
        let rec = Recording::open(&f).expect("the other chunks are readable");
        assert!(t0.elapsed() < Duration::from_secs(5), "{:?}", t0.elapsed());
        assert!(!rec.complete);
        let want = format!("corrupt chunk at offset {}: uncompressed size {size} bytes", chunks[1]);
        assert!(rec.corruption.iter().any(|c| c.starts_with(&want)), "{:?} lacks `{want}`", rec.corruption);
        let e = rec.require_complete(false).unwrap_err().to_string();
        assert!(e.contains(&want) && !e.contains("killed?"), "{e}");
        // The damaged chunk's 25 steps are lost, the rest is read.
        let n = rec.total_messages();
        assert!(n > 300 && n < 603, "{n} messages");
        rec.require_complete(true).unwrap();
    }
    // Bytes flipped inside a compressed chunk: that chunk is skipped (zstd or CRC error), the rest read.
    let mut b = clean.clone();
    let mid = (chunks[2] + chunks[3]) / 2;
    for k in 0..10 {
        b[mid + k] ^= 0x5A;
    }
    let f = dir.join("flipped.mcap");
    std::fs::write(&f, &b).unwrap();
    let rec = Recording::open(&f).unwrap();
    assert_eq!(rec.corruption.len(), 1, "{:?}", rec.corruption);
    assert!(rec.corruption[0].starts_with(&format!("corrupt chunk at offset {}: ", chunks[2])), "{:?}", rec.corruption);
}

#[test]
fn fuzzed_recordings_never_abort_or_hang_a_reader() {
    let dir = scratch("hostile-fuzz");
    let clean_path = recording(&dir);
    let clean = std::fs::read(&clean_path).unwrap();
    let chunks = chunk_offsets(&clean);
    let base = run_child(&clean_path).expect("the clean file reads");
    assert!(base.lines.iter().all(|l| !l.contains(": err ")), "{:?}", base.lines);

    let cases: u64 = std::env::var("HMC_HOSTILE_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(300);
    let mut rng = Rng(0x1405_2024);
    let (mut errors, mut partial, mut slowest) = (0u64, 0u64, Duration::ZERO);
    let mut failures = Vec::new();
    for case in 0..cases {
        let mut b = clean.clone();
        let what = match case % 3 {
            // 1-10 random bytes set to random values anywhere.
            0 => {
                let n = 1 + rng.below(10);
                for _ in 0..n {
                    let at = rng.below(b.len() as u64) as usize;
                    b[at] = rng.next() as u8;
                }
                format!("{n} random bytes")
            }
            // A run of 1-10 bytes flipped inside one chunk (its header or its compressed records).
            1 => {
                let c = chunks[rng.below(chunks.len() as u64) as usize];
                let at = c + rng.below(400) as usize;
                let n = 1 + rng.below(10) as usize;
                for x in &mut b[at..(at + n).min(clean.len())] {
                    *x ^= 1 << rng.below(8);
                }
                format!("{n} bytes flipped at {at} (chunk at {c})")
            }
            // A size or length field replaced: a chunk's uncompressed size, or a record's length.
            _ => {
                let c = chunks[rng.below(chunks.len() as u64) as usize];
                let v = match rng.below(5) {
                    0 => 1u64 << 31,
                    1 => 1u64 << 50,
                    2 => rng.next(),
                    3 => rng.below(1 << 20),
                    _ => u64::MAX,
                };
                let at = if rng.below(2) == 0 { c + UNCOMPRESSED_SIZE_AT } else { c + 1 };
                b[at..at + 8].copy_from_slice(&v.to_le_bytes());
                format!("field at {at} (chunk at {c}) set to {v}")
            }
        };
        let f = dir.join(format!("case{case}.mcap"));
        std::fs::write(&f, &b).unwrap();
        match run_child(&f) {
            Ok(r) => {
                slowest = slowest.max(r.elapsed);
                assert_clear(&format!("case {case} ({what})"), &r.lines);
                if r.lines.iter().any(|l| l.starts_with("open: err")) {
                    errors += 1;
                } else {
                    partial += 1;
                }
                let _ = std::fs::remove_file(&f);
            }
            Err(e) => failures.push(format!("case {case} ({what}): {e} — kept as {}", f.display())),
        }
    }
    eprintln!("{cases} cases: {partial} read (in part), {errors} refused with an error; slowest {slowest:?}");
    assert!(failures.is_empty(), "{} of {cases} cases failed:\n{}", failures.len(), failures.join("\n"));
    assert!(partial > 0, "some damage leaves the rest of the file readable");
}

#[test]
fn one_bad_bus_message_does_not_spoil_the_post_processing() {
    // The issue's probes: `{}` on plant/state, random bytes on wind/loads, a 2 MiB payload on plant/state.
    let dir = scratch("hostile-messages");
    let f = dir.join("bad-messages.mcap");
    let inject = |k: u64| -> Vec<(&'static str, Vec<u8>)> {
        match k {
            19 => vec![("plant/state", b"{}".to_vec())],
            33 => vec![("wind/loads", vec![0xC3, 0x28, 0x00, 0xFF, 0x7B, 0x22])],
            41 => vec![("plant/state", vec![b' '; 2 << 20])],
            47 => vec![("controller/command", b"[1,2,3]".to_vec())],
            _ => Vec::new(),
        }
    };
    let sc = write_lockstep_with(&f, 0.6, None, None, &inject);
    let n = sc.run.exchanges() + 1;

    let k = kpi::kpis_from_mcap(&f).expect("KPIs from the rest");
    assert_eq!(k.samples, n, "every real state counted, the 2 bad ones skipped");
    let rec = Recording::open(&f).unwrap();
    let (_, skipped) = kpi::kpis_of_recording(&rec, None).unwrap();
    assert_eq!((skipped.seen, skipped.skipped), (n + 2, 2), "{skipped:?}");
    assert!(skipped.first.as_deref().is_some_and(|s| s.starts_with("#20: ")), "{skipped:?}");

    let out = resim::resim_recording(&rec, false).unwrap();
    assert!(out.identical(), "{}", out.summary());
    assert_eq!(out.steps_compared, n);

    let rep = report(ReportArgs {
        file: f.clone(),
        baseline: None,
        out: Some(dir.join("rep")),
        skip_before: None,
        allow_truncated: false,
        no_figures: true,
    })
    .expect("report from the rest");
    assert_eq!(rep.kpis.samples, n);
    let md = std::fs::read_to_string(&rep.markdown).unwrap();
    assert!(md.contains("undecodable messages skipped") && md.contains("plant/state: 2 of"), "{md}");
    let i = info(InfoArgs { file: f.clone(), allow_truncated: false }).expect("info");
    assert_eq!(i.messages, rec.total_messages());
}

#[test]
fn endless_or_special_paths_are_refused_without_reading_them() {
    // `hmc run -o /dev/full` used to make the launcher read /dev/full for KPIs until the kernel killed it.
    for p in ["/dev/full", "/dev/zero", "/dev/null"] {
        if !Path::new(p).exists() {
            continue;
        }
        let t0 = Instant::now();
        let e = Recording::open(Path::new(p)).err().unwrap_or_else(|| panic!("{p} opened"));
        assert!(format!("{e:#}").contains("not a regular file"), "{p}: {e:#}");
        assert!(kpi::kpis_from_mcap(p).is_err());
        assert!(t0.elapsed() < Duration::from_secs(1), "{p}: {:?}", t0.elapsed());
    }
    let e = hmc_messages::scenario::Scenario::load(Some(Path::new("/dev/zero")), &[]).unwrap_err();
    assert!(e.to_string().contains("limit"), "{e}");
}
