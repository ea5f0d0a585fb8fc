//! `info`, `report`, `resim` and `replay` on good, truncated and foreign files: clear errors, no panic; the
//! report writes its table, figures and Markdown.

use crate::support;

use std::path::{Path, PathBuf};

use hmc_recordings::*;
use hmc_studies::recording_report::{report, ReportArgs, ReportOutput};
use support::*;

fn info_of(file: &Path, allow: bool) -> anyhow::Result<RecordingInfo> {
    info(InfoArgs { file: file.into(), allow_truncated: allow })
}
fn resim_of(file: &Path) -> anyhow::Result<ResimOutcome> {
    resim(ResimArgs { file: file.into(), allow_truncated: false, keep_going: false })
}
fn report_of(file: &Path, out: &Path) -> anyhow::Result<ReportOutput> {
    report(ReportArgs {
        file: file.into(),
        baseline: None,
        out: Some(out.into()),
        skip_before: None,
        allow_truncated: false,
        no_figures: true,
    })
}
fn replay_of(file: &Path) -> anyhow::Result<ReplaySummary> {
    let rt = tokio::runtime::Runtime::new().unwrap();
    let args = ReplayArgs {
        file: file.into(),
        zenoh: zargs(free_port(), "bad", None),
        speed: 1.0,
        max: true,
        timeline: hmc_recordings::replay::Timeline::Log,
        start: None,
        end: None,
        looping: false,
        topics: vec![],
        paused: false,
        delay: 0.0,
        allow_truncated: false,
        log: "warn".into(),
    };
    rt.block_on(replay_run(args))
}

fn all_fail(file: &Path, dir: &Path, needle: &str) {
    for (what, r) in [
        ("info", info_of(file, false).map(|_| ())),
        ("resim", resim_of(file).map(|_| ())),
        ("report", report_of(file, &dir.join("rep")).map(|_| ())),
        ("replay", replay_of(file).map(|_| ())),
    ] {
        let e = r.expect_err(what);
        let text = format!("{e:#}");
        assert!(text.contains(needle), "{what} on {}: `{text}` lacks `{needle}`", file.display());
    }
}

fn good(dir: &Path) -> PathBuf {
    let f = dir.join("good.mcap");
    write_lockstep(&f, 0.5, None);
    f
}

#[test]
fn foreign_empty_missing_and_truncated_files_get_clear_errors() {
    let dir = scratch("files-bad");
    let foreign = dir.join("foreign.mcap");
    std::fs::write(&foreign, b"PK\x03\x04 this is a zip file, not MCAP").unwrap();
    all_fail(&foreign, &dir, "not an MCAP file");
    let empty = dir.join("empty.mcap");
    std::fs::write(&empty, b"").unwrap();
    all_fail(&empty, &dir, "not an MCAP file");
    all_fail(&dir.join("missing.mcap"), &dir, "cannot read recording");

    let bytes = std::fs::read(good(&dir)).unwrap();
    // Cut in the middle: the complete chunks before the cut are recovered, the file is reported truncated.
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 6 / 10]).unwrap();
    all_fail(&cut, &dir, "truncated");
    let described = info_of(&cut, true).expect("--allow-truncated describes what was recovered");
    assert!(!described.complete && described.messages > 0);
    // Cut inside the first records: nothing to recover.
    let head = dir.join("head.mcap");
    std::fs::write(&head, &bytes[..20]).unwrap();
    all_fail(&head, &dir, "truncated before its first message");
}

#[test]
fn info_counts_topics_and_the_report_draws_every_figure() {
    let dir = scratch("files-good");
    let f = good(&dir);
    let i = info_of(&f, false).unwrap();
    assert!(i.complete);
    let st = i.topics.iter().find(|t| t.topic == "plant/state").unwrap();
    assert_eq!(st.count, 51, "0.5 s at 100 Hz: steps 0..=50");
    assert_eq!(st.schema.as_deref(), Some("PlantState"));
    assert_eq!(i.lost(), 0);
    assert_eq!(i.sim_duration, Some(0.5));

    let out = report(ReportArgs {
        file: f.clone(),
        baseline: Some(f.clone()),
        out: Some(dir.join("report")),
        skip_before: None,
        allow_truncated: false,
        no_figures: false,
    })
    .unwrap();
    assert_eq!(out.figures.len(), 14, "7 figures × (SVG, PNG)");
    for fig in &out.figures {
        let len = std::fs::metadata(fig).unwrap().len();
        assert!(len > 1000, "{} is {len} bytes", fig.display());
    }
    let md = std::fs::read_to_string(&out.markdown).unwrap();
    assert!(md.contains("| Max. radial error |") && md.contains("root_xz.svg") && md.contains("reduction [%]"), "{md}");
    // Against itself every reduction is exactly 0.
    assert!(md.contains("| 0.0 | [mm] |"), "{md}");
    assert_eq!(out.kpis.samples, 51);
}
