//! # hmc-studies — the study's comparison and sensitivity sweeps, in one command
//!
//! What the study (van der Bend 2023, chapter 5) did by hand in Simulink: the baseline-vs-HMC comparison of
//! table 5.2, the sensitivity cases S1–S7 of table 5.3 and the single-method comparison of tables 4.5/4.6 —
//! here each a study file (`recordings/studies/files/*.toml`, compiled in), run with `hmc study NAME`:
//!
//! - every (case, seed) is an independent run — in-process ([`runners::InProcess`], default) or the full
//!   co-simulation ([`runners::CoSim`], `--cosim`) — spread over worker threads, with a progress bar;
//! - resumable: a finished run leaves `OUT/runs/cNN_seedS.json` and is not run again (see [`engine`]);
//! - every run's recording is kept as a compact CSV (`OUT/runs/cNN_seedS.csv`, 10 Hz by default);
//! - results: `kpis.csv`, `summary.csv` (mean and spread over seeds), `summary.md`, `checks.csv` and a
//!   four-panel bar chart like figures 5.10–5.15/5.18 (`OUT/NAME.svg`), see [`report`].
//!
//! The crate also holds the rest of the post-processing that draws: `hmc report` on one recording
//! ([`recording_report`]) and `hmc design` ([`design_command`]) — every plot of the workspace is here.
//!
//! ```no_run
//! use clap::Parser;
//! #[derive(Parser)]
//! struct Cli {
//!     #[command(flatten)]
//!     study: hmc_studies::StudyArgs,
//! }
//! hmc_studies::run(Cli::parse_from(["hmc-study", "S1", "--quick"]).study).unwrap();
//! ```

pub mod design;
pub mod design_command;
pub mod engine;
pub mod mcap_out;
pub mod recording_report;
pub mod report;
pub mod runners;
pub mod shard;
pub mod spec;
pub mod workability;

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

pub use engine::{execute, CaseRunner, ExecOptions, RunResult};
/// The KPIs: the one implementation, `hmc-mcap`'s ([`Kpis`] accumulates, [`KpiRow`] is a row of `kpis.csv`).
pub use hmc_mcap::kpi::{KpiRow, Kpis};
pub use report::{CaseSummary, CheckOutcome};
pub use spec::{Plan, PlanOptions, StudySpec};

/// The built-in studies: name and study-file text (`recordings/studies/files/*.toml`, compiled in).
pub const BUILTIN: [(&str, &str); 12] = [
    ("reference", include_str!("../files/reference.toml")),
    ("S1", include_str!("../files/S1.toml")),
    ("S2", include_str!("../files/S2.toml")),
    ("S3", include_str!("../files/S3.toml")),
    ("S4", include_str!("../files/S4.toml")),
    ("S5", include_str!("../files/S5.toml")),
    ("S6", include_str!("../files/S6.toml")),
    ("S7", include_str!("../files/S7.toml")),
    ("single-methods", include_str!("../files/single-methods.toml")),
    ("controllers", include_str!("../files/controllers.toml")),
    ("workability", include_str!("../files/workability.toml")),
    ("hub", include_str!("../files/hub.toml")),
];

/// Arguments of `hmc study`.
#[derive(Debug, Clone, clap::Args)]
pub struct StudyArgs {
    /// A built-in study (`reference`, `S1` … `S7`, `single-methods`, `controllers`, `workability`, `hub`; see `--list`) or a study
    /// file (TOML: base scenario, cases or sweep, seeds; see docs/STUDY.md).
    #[arg(required_unless_present_any = ["list", "design_ff"])]
    pub study: Option<String>,
    /// List the built-in studies and exit.
    #[arg(long)]
    pub list: bool,
    /// Print the feed-forward gains derived from the 6-DOF linearisation of the reference scenario (with
    /// the `--set` overrides) and exit (docs/STUDY.md, "A better controller").
    #[arg(long)]
    pub design_ff: bool,
    /// Run the reduced form of the study (its `[quick]` section: shorter runs, one seed, fewer cases), as CI does.
    #[arg(long)]
    pub quick: bool,
    /// Seeds to run, replacing the study's (comma-separated).
    #[arg(long, value_delimiter = ',')]
    pub seeds: Option<Vec<u64>>,
    /// Run duration \[s\], replacing the study's.
    #[arg(long)]
    pub duration: Option<f64>,
    /// Warm-up dropped from the KPIs \[s\], replacing the study's.
    #[arg(long)]
    pub warmup: Option<f64>,
    /// Scenario override for every case, `key=value` (repeatable), e.g. `--set run.plant_step=0.005`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Run only the case with this label (repeatable).
    #[arg(long = "case", value_name = "LABEL")]
    pub cases: Vec<String>,
    /// Output directory (default `target/studies/NAME`, or `NAME-quick`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads (default: the available cores).
    #[arg(long, short = 'j')]
    pub jobs: Option<usize>,
    /// Run every case again, ignoring finished results.
    #[arg(long)]
    pub fresh: bool,
    /// Run each case as the full co-simulation (separate processes over Zenoh, `hmc run`) instead of in-process.
    #[arg(long)]
    pub cosim: bool,
    /// The `hmc` launcher used by `--cosim` (default: this executable).
    #[arg(long)]
    pub hmc_bin: Option<PathBuf>,
    /// Base Zenoh port of `--cosim` runs (each case gets its own port above it).
    #[arg(long, default_value_t = 17_500)]
    pub base_port: u16,
    /// Interval of the per-run CSV recording \[s\]; 0 records nothing.
    #[arg(long, default_value_t = 0.1)]
    pub record_interval: f64,
    /// Exit with an error when an expectation of the study does not hold.
    #[arg(long)]
    pub strict: bool,
    /// No progress bar.
    #[arg(long)]
    pub no_progress: bool,
    /// Run only shard I of N (`0/4` … `3/4`): the cases whose position in the study is I mod N, all their
    /// seeds, into `--out` (default `target/studies/NAME-shard-I-of-N`), finished by a `shard.json`. For a
    /// cluster's job array (deploy/slurm, deploy/kubernetes); merge with `--merge`.
    #[arg(long, value_name = "I/N", conflicts_with = "merge")]
    pub shard: Option<shard::ShardSpec>,
    /// Merge the finished shards in these directories into the study's report (in `--out`): the same files
    /// an unsharded run writes. Give the same study and options as the shards had.
    #[arg(long, value_name = "DIR", num_args = 1..)]
    pub merge: Vec<PathBuf>,
    /// Which runs keep an MCAP recording (`OUT/runs/cNN_seedS.mcap`, opened by `hmc report|resim|info` and
    /// Foxglove): `worst` of every case (default; one run in N seeds, the one to look at, so a study of
    /// thousands of runs does not fill the disk), `all`, or `none`.
    #[arg(long, value_enum, default_value_t = engine::Keep::Worst)]
    pub keep: engine::Keep,
}

impl StudyArgs {
    /// Arguments for study `name` with every default (quick or not).
    pub fn new(name: &str, quick: bool) -> Self {
        Self {
            study: Some(name.to_string()),
            list: false,
            design_ff: false,
            quick,
            seeds: None,
            duration: None,
            warmup: None,
            set: Vec::new(),
            cases: Vec::new(),
            out: None,
            jobs: None,
            fresh: false,
            cosim: false,
            hmc_bin: None,
            base_port: 17_500,
            record_interval: 0.1,
            strict: false,
            no_progress: true,
            shard: None,
            merge: Vec::new(),
            keep: engine::Keep::Worst,
        }
    }
}

/// A finished study: its plan, every run's result, the summaries, the checks, where it all went.
#[derive(Debug, Clone)]
pub struct StudyOutcome {
    /// The expanded study.
    pub plan: Plan,
    /// Every run.
    pub results: Vec<RunResult>,
    /// Mean and spread per case.
    pub summary: Vec<CaseSummary>,
    /// The study's expectations.
    pub checks: Vec<CheckOutcome>,
    /// Output directory.
    pub out: PathBuf,
    /// The shard run, when `--shard` was given (then no report was written: merge the shards).
    pub shard: Option<shard::ShardSpec>,
}

impl StudyOutcome {
    /// The summary of the case labelled `label`.
    pub fn case(&self, label: &str) -> Option<&CaseSummary> {
        self.summary.iter().find(|c| c.label == label)
    }
}

/// Load a built-in study by name (case-insensitive) or a study file by path; returns the spec and the
/// directory its `base` is relative to.
pub fn load_study(name_or_path: &str) -> Result<(StudySpec, Option<PathBuf>)> {
    if let Some((_, text)) = BUILTIN.iter().find(|(n, _)| n.eq_ignore_ascii_case(name_or_path)) {
        return Ok((StudySpec::parse(text).with_context(|| format!("built-in study {name_or_path}"))?, None));
    }
    let p = Path::new(name_or_path);
    if p.exists() {
        let spec = spec::read_study(p)?;
        return Ok((spec, p.parent().map(Path::to_path_buf)));
    }
    let names: Vec<&str> = BUILTIN.iter().map(|(n, _)| *n).collect();
    bail!("`{name_or_path}` is neither a built-in study ({}) nor a study file", names.join(", "))
}

/// Run a study and write its outputs; returns everything for callers (tests, reports).
pub fn run_study(args: &StudyArgs) -> Result<StudyOutcome> {
    let name = args.study.as_deref().context("no study given")?;
    let (spec, base_dir) = load_study(name)?;
    let opts = PlanOptions {
        quick: args.quick,
        seeds: args.seeds.clone(),
        duration: args.duration,
        warmup: args.warmup,
        set: args.set.clone(),
        cases: args.cases.clone(),
    };
    let plan = spec.plan(base_dir.as_deref(), &opts)?;
    let base_name = if args.quick { format!("{}-quick", spec.name) } else { spec.name.clone() };
    let out = args.out.clone().unwrap_or_else(|| {
        let dir = match args.shard {
            Some(s) => format!("{base_name}-shard-{}-of-{}", s.index, s.count),
            None => base_name.clone(),
        };
        PathBuf::from("target").join("studies").join(dir)
    });
    let runner_name = if args.cosim { "cosim" } else { "in-process" };
    if !args.merge.is_empty() {
        let (results, from) = shard::merge(&plan, runner_name, &args.merge)?;
        std::fs::create_dir_all(out.join("runs")).with_context(|| format!("cannot create {}", out.display()))?;
        // The merged directory holds every run's result and the kept recordings, as an unsharded run's.
        for (run, dir) in plan.runs.iter().zip(&from) {
            for ext in ["json", "mcap"] {
                let src = dir.join("runs").join(format!("{}.{ext}", run.stem()));
                let dst = out.join("runs").join(format!("{}.{ext}", run.stem()));
                if src.exists() && std::fs::canonicalize(&src).ok() != std::fs::canonicalize(&dst).ok() {
                    let _ = std::fs::remove_file(&dst);
                    if std::fs::hard_link(&src, &dst).is_err() {
                        std::fs::copy(&src, &dst)
                            .with_context(|| format!("cannot copy {} to {}", src.display(), dst.display()))?;
                    }
                }
            }
        }
        tracing::info!(study = %spec.name, shards = args.merge.len(), runs = results.len(), out = %out.display(), "merged");
        let written = report::write_all(&plan, &results, &out)?;
        return Ok(StudyOutcome { plan, results, summary: written.summary, checks: written.checks, out, shard: None });
    }
    let full = plan.clone();
    let plan = match args.shard {
        Some(s) => shard::select(&full, s)?,
        None => full.clone(),
    };
    let jobs = args.jobs.unwrap_or_else(|| std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1));
    let exec = ExecOptions {
        jobs,
        resume: !args.fresh,
        progress: !args.no_progress,
        record_interval: args.record_interval,
        keep: args.keep,
    };
    tracing::info!(study = %spec.name, runs = plan.runs.len(), jobs, out = %out.display(), "study");
    let results = if args.cosim {
        let hmc = match &args.hmc_bin {
            Some(p) => p.clone(),
            None => std::env::current_exe().context("cannot locate the hmc executable for --cosim; give --hmc-bin")?,
        };
        engine::execute(&plan, &runners::CoSim { hmc, base_port: args.base_port }, &out, &exec)?
    } else {
        engine::execute(&plan, &runners::InProcess, &out, &exec)?
    };
    if let Some(s) = args.shard {
        shard::write_manifest(&out, &full, &plan, s, runner_name)?;
        let summary = report::summarise(&plan, &results);
        return Ok(StudyOutcome { plan, results, summary, checks: Vec::new(), out, shard: Some(s) });
    }
    let written = report::write_all(&plan, &results, &out)?;
    Ok(StudyOutcome { plan, results, summary: written.summary, checks: written.checks, out, shard: None })
}

/// `hmc study ...`: run, print the summary table and the checks.
pub fn run(args: StudyArgs) -> Result<()> {
    if args.list {
        for (name, text) in BUILTIN {
            let title = StudySpec::parse(text).map(|s| s.title).unwrap_or_default();
            println!("{name:16} {title}");
        }
        return Ok(());
    }
    if args.design_ff {
        let s = hmc_messages::scenario::Scenario::from_toml_with("", &args.set).context("scenario for --design-ff")?;
        let d = design::feedforward_design(&s)?;
        println!(
            "feed-forward design from the 6-DOF linearisation (root height z held against the wind roll moment M_x):"
        );
        println!("  cog_gain  = {:.4}  (at {:.4} Hz, relative to 1/(M_cw2 g))", d.cog_gain, d.cog_frequency_hz);
        println!("  gyro_gain = {:.4}  (at {:.3} Hz, relative to 1/(n H_s))", d.gyro_gain, d.gyro_frequency_hz);
        println!("  |G z<-M_x| at {:.3} Hz = {:.3e} m/(N m)", d.gyro_frequency_hz, d.root_per_moment);
        println!("  f [Hz]   k_cog(f)   k_gy(f)");
        for (f, kc, kg) in design::feedforward_sweep(&s, &[0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0])? {
            println!("  {f:<8} {kc:<10.4} {kg:<10.4}");
        }
        return Ok(());
    }
    let o = run_study(&args)?;
    if let Some(s) = o.shard {
        let failed = o.results.iter().filter(|r| r.error.is_some()).count();
        println!(
            "shard {s} of study {}: {} runs in {} cases finished ({failed} failed) in {}\nmerge the shards with `hmc study {} --merge DIR…` (same options)",
            o.plan.spec.name,
            o.results.len(),
            o.plan.cases.len(),
            o.out.display(),
            args.study.as_deref().unwrap_or("")
        );
        return Ok(());
    }
    let title = if o.plan.spec.title.is_empty() { o.plan.spec.name.clone() } else { o.plan.spec.title.clone() };
    let mut text = match workability::summarise(&o.plan, &o.results) {
        Some(w) => w.markdown(),
        None => report::summary_md(&title, &o.summary, &o.plan.spec.study_values),
    };
    text.push('\n');
    let failed_runs: Vec<&RunResult> = o.results.iter().filter(|r| r.error.is_some()).collect();
    for r in &failed_runs {
        text.push_str(&format!("run `{}` seed {} failed: {}\n", r.label, r.seed, r.error.as_deref().unwrap_or("")));
    }
    let mut failed_checks = 0;
    for c in &o.checks {
        text.push_str(&format!("[{}] {} (value {:.4})\n", if c.passed { "ok" } else { "FAILED" }, c.what, c.value));
        failed_checks += (!c.passed) as usize;
    }
    text.push_str(&format!("results in {}\n", o.out.display()));
    // A closed pipe (`| head`) is not an error of the study.
    use std::io::Write as _;
    if let Err(e) = std::io::stdout().lock().write_all(text.as_bytes()) {
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            return Err(e).context("writing the summary");
        }
    }
    if args.strict && (failed_checks > 0 || !failed_runs.is_empty()) {
        bail!(
            "{failed_checks} expectation(s) of study {} do not hold, {} run(s) failed",
            o.plan.spec.name,
            failed_runs.len()
        );
    }
    Ok(())
}
