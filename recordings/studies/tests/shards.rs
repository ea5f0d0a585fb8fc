//! Sharding (issue #18): `hmc-study NAME --shard I/N` and `--merge DIR…` with the real binary, the real plant,
//! wind and controllers, on a tiny workability grid (the quick form: 3 controllers × 2 speeds × 1 direction,
//! 2 seeds, 60 s runs). The merged report must equal the unsharded one byte for byte; every bad merge must be
//! refused with the culprit named. CI cost: ≈ 40 runs of 60 s simulated time.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_hmc-study");
/// The tiny grid: the quick form, runs shortened to 60 s (20 s warm-up).
const TINY: [&str; 6] = ["--quick", "--duration", "60", "--warmup", "20", "--no-progress"];

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hmc-shards-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn study(bin: &Path, extra: &[&str], out: &Path) -> Output {
    Command::new(bin)
        .arg("workability")
        .args(TINY)
        .args(extra)
        .arg("--out")
        .arg(out)
        .env("RUST_LOG", "warn")
        .output()
        .expect("hmc-study starts")
}

fn ok(o: Output, what: &str) -> Output {
    assert!(o.status.success(), "{what} failed: {}", String::from_utf8_lossy(&o.stderr));
    o
}

fn err(o: Output, what: &str) -> String {
    assert!(!o.status.success(), "{what} should fail: {}", String::from_utf8_lossy(&o.stdout));
    String::from_utf8_lossy(&o.stderr).to_string()
}

fn mcaps(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir.join("runs"))
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.file_name().to_string_lossy().to_string()))
        .filter(|n| n.ends_with(".mcap"))
        .collect();
    v.sort();
    v
}

#[test]
fn two_shards_merge_into_the_unsharded_report_byte_for_byte() {
    let full = tmp("full");
    let s0 = tmp("s0");
    let s1 = tmp("s1");
    let merged = tmp("merged");
    ok(study(Path::new(BIN), &["-j", "2"], &full), "unsharded study");
    ok(study(Path::new(BIN), &["--shard", "0/2", "-j", "1"], &s0), "shard 0/2");
    ok(study(Path::new(BIN), &["--shard", "1/2", "-j", "1"], &s1), "shard 1/2");
    // Whole cells per shard: 6 cases round robin, 3 each, 2 seeds each.
    let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(s0.join("shard.json")).unwrap()).unwrap();
    assert_eq!(m["runs"].as_array().unwrap().len(), 6, "{m}");
    assert_eq!(m["runs_total"], 12);
    ok(study(Path::new(BIN), &["--merge", s0.to_str().unwrap(), s1.to_str().unwrap()], &merged), "merge");
    for f in ["kpis.csv", "summary.csv", "checks.csv", "workability.csv", "workability-limits.csv", "workability.md"] {
        let a = std::fs::read(full.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        let b = std::fs::read(merged.join(f)).unwrap_or_else(|e| panic!("merged {f}: {e}"));
        assert!(a == b, "{f} differs between the unsharded and the merged study");
    }
    // The CSV holds every cell with its window probability (12 runs in 6 cells).
    let csv = std::fs::read_to_string(full.join("workability.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 6);
    assert!(csv.lines().next().unwrap().contains("window_probability_lo95"));
    // --keep worst: one recording per cell, the same runs in both, each holding the run of the tables.
    let kept = mcaps(&full);
    assert_eq!(kept.len(), 6, "{kept:?}");
    assert_eq!(mcaps(&merged), kept);
    let stem = kept[0].trim_end_matches(".mcap");
    let result: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(full.join("runs").join(format!("{stem}.json"))).unwrap())
            .unwrap();
    let mut acc = hmc_studies::Kpis::new(20.0);
    hmc_studies::runners::read_states(&full.join("runs").join(&kept[0]), &mut |s, l| acc.push(s, l)).unwrap();
    let k = acc.finish().row();
    assert_eq!(
        k.max_radial_error,
        result["kpis"]["max_radial_error"].as_f64().unwrap(),
        "the recording is the run of the tables"
    );
    assert_eq!(k.samples, 4001.0);
    for svg in ["workability.svg", "workability-heatmap.svg"] {
        let text = std::fs::read_to_string(merged.join(svg)).unwrap();
        assert!(text.starts_with("<svg") && text.contains("hmc-sched"), "{svg}");
    }

    // A shard killed half-way (no shard.json, one result missing) resumes: only the missing run runs again.
    std::fs::remove_file(s1.join("shard.json")).unwrap();
    let runs = s1.join("runs");
    let jsons: Vec<PathBuf> = std::fs::read_dir(&runs)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    let before: Vec<_> = jsons.iter().map(|p| std::fs::metadata(p).unwrap().modified().unwrap()).collect();
    std::fs::remove_file(&jsons[0]).unwrap();
    let e = err(
        study(Path::new(BIN), &["--merge", s0.to_str().unwrap(), s1.to_str().unwrap()], &merged),
        "merge with an unfinished shard",
    );
    assert!(e.contains("not a finished shard") && e.contains(s1.to_str().unwrap()), "{e}");
    ok(study(Path::new(BIN), &["--shard", "1/2", "-j", "1"], &s1), "shard 1/2 resumed");
    for (p, t) in jsons.iter().zip(&before).skip(1) {
        assert_eq!(std::fs::metadata(p).unwrap().modified().unwrap(), *t, "{} ran again", p.display());
    }
    assert!(jsons[0].exists());
    let again = tmp("merged-again");
    ok(study(Path::new(BIN), &["--merge", s0.to_str().unwrap(), s1.to_str().unwrap()], &again), "merge after resume");
    assert_eq!(
        std::fs::read(full.join("workability.csv")).unwrap(),
        std::fs::read(again.join("workability.csv")).unwrap()
    );

    // Bad input, each refused with the culprit named and nothing merged.
    let bad = tmp("bad");
    let e = err(study(Path::new(BIN), &["--shard", "2/2"], &bad), "shard 2/2");
    assert!(e.contains("shard index 2 is out of range for 2 shards"), "{e}");
    let e = err(study(Path::new(BIN), &["--shard", "0/0"], &bad), "shard 0/0");
    assert!(e.contains("at least 1"), "{e}");
    let e = err(study(Path::new(BIN), &["--merge", s0.to_str().unwrap()], &bad), "merge without shard 1");
    assert!(e.contains("shard 1/2 is missing"), "{e}");
    let e = err(
        study(Path::new(BIN), &["--merge", s0.to_str().unwrap(), s0.to_str().unwrap()], &bad),
        "merge with shard 0 twice",
    );
    assert!(e.contains("shard 0/2 is given twice"), "{e}");
    // Other options (seed 1 only) make another plan: a shard of it does not merge with these.
    let other = tmp("other");
    ok(study(Path::new(BIN), &["--shard", "1/2", "--seeds", "1", "--keep", "none"], &other), "shard of another plan");
    let e = err(
        study(Path::new(BIN), &["--merge", s0.to_str().unwrap(), other.to_str().unwrap()], &bad),
        "merge of two plans",
    );
    assert!(e.contains("different study file or options") && e.contains(other.to_str().unwrap()), "{e}");
    // Another executable (the same program with one byte appended: another build as far as the identity goes).
    let exe = bad.join("hmc-study-other");
    std::fs::create_dir_all(&bad).unwrap();
    let mut bytes = std::fs::read(BIN).unwrap();
    bytes.push(0);
    std::fs::write(&exe, bytes).unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&exe, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    let foreign = tmp("foreign");
    ok(study(&exe, &["--shard", "1/2", "--keep", "none"], &foreign), "shard by another executable");
    let e = err(
        study(Path::new(BIN), &["--merge", s0.to_str().unwrap(), foreign.to_str().unwrap()], &bad),
        "merge of two executables",
    );
    assert!(e.contains("different hmc executables") && e.contains(foreign.to_str().unwrap()), "{e}");
    assert!(!bad.join("workability.csv").exists(), "nothing merged");
    for d in [full, s0, s1, merged, again, bad, other, foreign] {
        let _ = std::fs::remove_dir_all(d);
    }
}
