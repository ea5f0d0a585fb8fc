//! Running a study's runs: each (case, seed) independently, spread over worker threads, with a progress bar,
//! resumable through one result file per run.
//!
//! Output directory layout (`OUT` = `--out`, default `target/studies/<name>[-quick]`):
//! - `OUT/runs/c03_seed2.json` — the run's [`RunResult`] (KPIs, fingerprint, wall time, error). Written last,
//!   atomically (write + rename), so a run interrupted half-way has no result file and is run again.
//! - `OUT/runs/c03_seed2.csv` — the run's recording: a compact CSV of the plant states every
//!   `record_interval` seconds (time, root position and errors, strokes, gyro angle, tugger tensions, UQC
//!   moment, power). The in-process fast path writes this; `--cosim` also keeps the run's MCAP next to it.
//!
//! A run is skipped when its result file exists, has no error and its fingerprint (a hash of the complete
//! scenario, the warm-up, the runner and the executable's bytes) matches: change any parameter, or rebuild
//! the physics, and the run is done again.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use anyhow::{Context, Result};
use hmc_messages::{PlantState, WindLoads};
use serde::{Deserialize, Serialize};

use crate::spec::{Plan, RunSpec};
use hmc_mcap::kpi::{KpiRow, Kpis};

/// Version of the KPI definitions; part of the fingerprint so that changed definitions re-run cases.
pub const KPI_VERSION: u32 = 2;

/// Something that runs one scenario and reports every plant state (one per exchange, from step 0).
pub trait CaseRunner: Sync {
    /// Name of the runner (`in-process`, `cosim`), part of the fingerprint.
    fn name(&self) -> &str;
    /// Run `run.scenario`; `dir` is where the run may keep files (its stem is `run.stem()`). `on_state` gets
    /// every state with the wind loads computed for it, when the runner knows them.
    fn run(&self, run: &RunSpec, dir: &Path, on_state: &mut dyn FnMut(&PlantState, Option<&WindLoads>)) -> Result<()>;
    /// Like [`CaseRunner::run`], also writing the run's MCAP recording at `mcap` when given. The default
    /// (runners that cannot record) refuses a path.
    fn run_recorded(
        &self,
        run: &RunSpec,
        dir: &Path,
        mcap: Option<&Path>,
        on_state: &mut dyn FnMut(&PlantState, Option<&WindLoads>),
    ) -> Result<()> {
        if let Some(p) = mcap {
            anyhow::bail!("runner {} cannot write the MCAP recording {}", self.name(), p.display());
        }
        self.run(run, dir, on_state)
    }
    /// True when the runner leaves `dir/<stem>.mcap` itself after every run (the co-simulation's recorder).
    fn writes_mcap(&self) -> bool {
        false
    }
}

/// The result of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// Case index in the study.
    pub case_index: usize,
    /// Case label.
    pub label: String,
    /// Seed.
    pub seed: u64,
    /// KPIs after the warm-up.
    pub kpis: KpiRow,
    /// Fingerprint of scenario + warm-up + runner (hex).
    pub fingerprint: String,
    /// Runner name.
    pub runner: String,
    /// Wall time of the run \[s\].
    pub wall_time: f64,
    /// Simulated time \[s\].
    pub sim_time: f64,
    /// Error that stopped the run, if any (the KPIs then cover the states before it).
    pub error: Option<String>,
}

/// 64-bit FNV-1a of `bytes` (stable across Rust versions, unlike `DefaultHasher`).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Identity of the running code: FNV-1a of this executable's bytes (so a rebuilt plant, wind model or
/// controller re-runs every case; an interrupted study continued with the same build resumes). Computed once.
pub fn code_id() -> &'static str {
    static ID: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    ID.get_or_init(|| {
        std::env::current_exe()
            .and_then(std::fs::read)
            .map(|b| format!("{:016x}", fnv1a(&b)))
            .unwrap_or_else(|_| "unknown".to_string())
    })
}

/// Fingerprint of a run for a runner: scenario, warm-up, runner, KPI definitions and [`code_id`].
pub fn fingerprint(run: &RunSpec, runner: &str) -> String {
    fingerprint_with(run, runner, code_id())
}

/// [`fingerprint`] for the executable identified by `code` (a shard's, when merging).
pub fn fingerprint_with(run: &RunSpec, runner: &str, code: &str) -> String {
    let text =
        format!("{}\nwarmup={}\nrunner={runner}\nkpi={KPI_VERSION}\ncode={code}", run.scenario.to_toml(), run.warmup);
    format!("{:016x}", fnv1a(text.as_bytes()))
}

/// Which runs keep their MCAP recording (`--keep`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, clap::ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Keep {
    /// The worst run of every case (highest max radial error; ties: the lowest seed), recorded by running it
    /// again once its case is finished (runs are deterministic: the recording reproduces its KPIs exactly).
    #[default]
    Worst,
    /// Every run (written while it runs).
    All,
    /// None.
    None,
}

/// Options of [`execute`].
#[derive(Debug, Clone)]
pub struct ExecOptions {
    /// Worker threads (≥ 1).
    pub jobs: usize,
    /// Skip runs whose result file matches (default true).
    pub resume: bool,
    /// Draw a progress bar (stderr, only on a terminal).
    pub progress: bool,
    /// Interval of the recorded CSV rows \[s\] (0: no recording).
    pub record_interval: f64,
    /// Which runs keep an MCAP recording.
    pub keep: Keep,
}

impl Default for ExecOptions {
    fn default() -> Self {
        Self { jobs: 1, resume: true, progress: false, record_interval: 0.1, keep: Keep::None }
    }
}

/// Where run `run`'s MCAP recording goes.
pub fn mcap_path(out: &Path, run: &RunSpec) -> PathBuf {
    out.join("runs").join(format!("{}.mcap", run.stem()))
}

/// Where run `run`'s files go.
pub fn run_paths(out: &Path, run: &RunSpec) -> (PathBuf, PathBuf) {
    let dir = out.join("runs");
    (dir.join(format!("{}.json", run.stem())), dir.join(format!("{}.csv", run.stem())))
}

/// A finished result that can be reused for `run`, if any.
pub fn cached(out: &Path, run: &RunSpec, runner: &str) -> Option<RunResult> {
    let (json, _) = run_paths(out, run);
    let text = std::fs::read_to_string(json).ok()?;
    let r: RunResult = serde_json::from_str(&text).ok()?;
    (r.error.is_none() && r.fingerprint == fingerprint(run, runner)).then_some(r)
}

const CSV_HEADER: &str = "sim_time_s,root_x_m,root_y_m,root_z_m,radial_error_m,axial_error_m,angle_error_rad,xy_stroke_x_m,xy_stroke_y_m,cog_stroke_m,gyro_angle_rad,tugger_pos_y_n,tugger_neg_y_n,uqc_moment_z_nm,total_power_w,wind_force_x_n,wind_moment_x_nm,wind_moment_z_nm,hub_wind_x_m_per_s";

fn csv_row(s: &PlantState, l: Option<&WindLoads>) -> String {
    let w = l
        .map(|l| format!("{:.1},{:.1},{:.1},{:.3}", l.force[0], l.moment[0], l.moment[2], l.hub_wind[0]))
        .unwrap_or_else(|| ",,,".into());
    let r = &s.blade_root;
    let a = &s.actuators;
    format!(
        "{:.3},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.1},{:.1},{:.1},{:.1},{w}",
        s.sim_time,
        r.position[0],
        r.position[1],
        r.position[2],
        r.radial_error,
        r.axial_error,
        r.angle_error,
        a.xy_table[0].stroke,
        a.xy_table[1].stroke,
        a.cog_shift.stroke,
        a.gyroscope.angle,
        s.lines.tuggers[0],
        s.lines.tuggers[1],
        s.uqc.moment[2],
        a.total_power
    )
}

/// Run one (case, seed): KPIs and recording; never panics on a failing runner (the error goes in the result).
pub fn run_one(
    run: &RunSpec,
    runner: &dyn CaseRunner,
    out: &Path,
    record_interval: f64,
    mcap: Option<&Path>,
) -> Result<RunResult> {
    let (json, csv) = run_paths(out, run);
    let dir = json.parent().map(Path::to_path_buf).unwrap_or_else(|| out.to_path_buf());
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    // A recording of an earlier version of this run is stale once the run is done again.
    if !runner.writes_mcap() {
        let old = mcap_path(out, run);
        if old.exists() && mcap != Some(old.as_path()) {
            std::fs::remove_file(&old)
                .with_context(|| format!("cannot remove the stale recording {}", old.display()))?;
        }
    }
    let mut acc = Kpis::new(run.warmup).with_mating(&run.scenario.mating);
    let mut rec = if record_interval > 0.0 {
        let f = std::fs::File::create(&csv).with_context(|| format!("cannot create recording {}", csv.display()))?;
        let mut w = std::io::BufWriter::new(f);
        writeln!(w, "{CSV_HEADER}")?;
        Some(w)
    } else {
        None
    };
    let mut next_row = 0.0;
    let mut last_t = 0.0;
    let mut write_err: Option<std::io::Error> = None;
    let start = Instant::now();
    let outcome = runner.run_recorded(run, &dir, mcap, &mut |s: &PlantState, l: Option<&WindLoads>| {
        acc.push(s, l);
        last_t = s.sim_time;
        if let Some(w) = rec.as_mut() {
            if s.sim_time + 1e-9 >= next_row {
                if let Err(e) = writeln!(w, "{}", csv_row(s, l)) {
                    write_err.get_or_insert(e);
                }
                next_row += record_interval;
            }
        }
    });
    if let Some(mut w) = rec {
        w.flush().with_context(|| format!("writing {}", csv.display()))?;
    }
    if let Some(e) = write_err {
        return Err(e).with_context(|| format!("writing {}", csv.display()));
    }
    let result = RunResult {
        case_index: run.case.index,
        label: run.case.label.clone(),
        seed: run.seed,
        kpis: acc.finish().row(),
        fingerprint: fingerprint(run, runner.name()),
        runner: runner.name().to_string(),
        wall_time: start.elapsed().as_secs_f64(),
        sim_time: last_t,
        error: outcome.err().map(|e| format!("{e:#}")),
    };
    let tmp = json.with_extension("json.tmp");
    std::fs::write(&tmp, serde_json::to_string_pretty(&result)?)
        .with_context(|| format!("cannot write {}", tmp.display()))?;
    std::fs::rename(&tmp, &json).with_context(|| format!("cannot rename {} to {}", tmp.display(), json.display()))?;
    Ok(result)
}

/// A progress bar of `len` runs drawn with `template` (hidden unless `show`).
fn progress_bar(show: bool, len: usize, template: &str, prefix: &str) -> indicatif::ProgressBar {
    if !show {
        return indicatif::ProgressBar::hidden();
    }
    let b = indicatif::ProgressBar::new(len as u64);
    b.set_style(
        indicatif::ProgressStyle::with_template(template).unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    b.set_prefix(prefix.to_string());
    b
}

/// Run `work` on every index of `todo` on up to `jobs` threads, ticking `bar` after each; once every
/// thread has stopped, the first error (in completion order) is returned.
fn for_each_parallel(
    jobs: usize,
    todo: &[usize],
    bar: &indicatif::ProgressBar,
    work: impl Fn(usize) -> Result<()> + Sync,
) -> Result<()> {
    let next = AtomicUsize::new(0);
    let first_error: Mutex<Option<anyhow::Error>> = Mutex::new(None);
    std::thread::scope(|scope| {
        for _ in 0..jobs.max(1).min(todo.len().max(1)) {
            scope.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::SeqCst);
                let Some(&i) = todo.get(k) else { break };
                if let Err(e) = work(i) {
                    if let Ok(mut fe) = first_error.lock() {
                        fe.get_or_insert(e);
                    }
                }
                bar.inc(1);
            });
        }
    });
    bar.finish_and_clear();
    match first_error.into_inner() {
        Ok(Some(e)) => Err(e),
        _ => Ok(()),
    }
}

/// Run every run of the plan not already finished; results in plan order.
pub fn execute(plan: &Plan, runner: &dyn CaseRunner, out: &Path, opts: &ExecOptions) -> Result<Vec<RunResult>> {
    std::fs::create_dir_all(out.join("runs")).with_context(|| format!("cannot create {}", out.display()))?;
    let n = plan.runs.len();
    let results: Mutex<Vec<Option<RunResult>>> = Mutex::new(vec![None; n]);
    let mut todo = Vec::new();
    for (i, run) in plan.runs.iter().enumerate() {
        match opts.resume.then(|| cached(out, run, runner.name())).flatten() {
            Some(r) => results.lock().map_err(|_| anyhow::anyhow!("result lock poisoned"))?[i] = Some(r),
            None => todo.push(i),
        }
    }
    let skipped = n - todo.len();
    if skipped > 0 {
        tracing::info!(skipped, "runs already finished (resumed)");
    }
    let bar = progress_bar(
        opts.progress,
        n,
        "{prefix} [{elapsed_precise}] {bar:30} {pos}/{len} runs, eta {eta} {msg}",
        &plan.spec.name,
    );
    bar.set_position(skipped as u64);
    for_each_parallel(opts.jobs, &todo, &bar, |i| {
        let run = &plan.runs[i];
        bar.set_message(format!("{} seed {}", run.case.label, run.seed));
        let mcap = (opts.keep == Keep::All && !runner.writes_mcap()).then(|| mcap_path(out, run));
        let r = run_one(run, runner, out, opts.record_interval, mcap.as_deref())?;
        if let Some(e) = &r.error {
            tracing::warn!(case = %r.label, seed = r.seed, "run failed: {e}");
        }
        if let Ok(mut v) = results.lock() {
            v[i] = Some(r);
        }
        Ok(())
    })?;
    let v = results.into_inner().map_err(|_| anyhow::anyhow!("result lock poisoned"))?;
    let results: Vec<RunResult> = v
        .into_iter()
        .enumerate()
        .map(|(i, r)| r.with_context(|| format!("run {} produced no result", plan.runs[i].stem())))
        .collect::<Result<_>>()?;
    keep_recordings(plan, &results, runner, out, opts)?;
    Ok(results)
}

/// The worst run of every case among `results` (highest max radial error, ties: lowest seed; failed runs
/// first, they are the ones to look at): (plan run index, result index).
pub fn worst_runs(plan: &Plan, results: &[RunResult]) -> Vec<usize> {
    let mut out = Vec::new();
    for case in &plan.cases {
        let mut best: Option<usize> = None;
        for (i, r) in results.iter().enumerate().filter(|(_, r)| r.case_index == case.index) {
            let worse = match best {
                None => true,
                Some(b) => {
                    let o = &results[b];
                    let key = |r: &RunResult| (r.error.is_some(), r.kpis.max_radial_error);
                    let (ka, kb) = (key(r), key(o));
                    ka.0 && !kb.0 || (ka.0 == kb.0 && (ka.1 > kb.1 || (ka.1 == kb.1 && r.seed < o.seed)))
                }
            };
            if worse {
                best = Some(i);
            }
        }
        out.extend(best);
    }
    out
}

/// Apply the `--keep` policy: record the worst run of every case (run again with an MCAP recording when the
/// runner does not record by itself) and remove the recordings the policy does not keep.
fn keep_recordings(
    plan: &Plan,
    results: &[RunResult],
    runner: &dyn CaseRunner,
    out: &Path,
    opts: &ExecOptions,
) -> Result<()> {
    let keep: Vec<usize> = match opts.keep {
        Keep::All => return Ok(()),
        Keep::None => Vec::new(),
        Keep::Worst => worst_runs(plan, results),
    };
    let todo: Vec<usize> =
        keep.iter().copied().filter(|&i| !runner.writes_mcap() && !mcap_path(out, &plan.runs[i]).exists()).collect();
    if !todo.is_empty() {
        tracing::info!(runs = todo.len(), "recording the worst run of every case as MCAP");
        let bar = progress_bar(
            opts.progress,
            todo.len(),
            "{prefix} [{elapsed_precise}] {bar:30} {pos}/{len} worst runs recorded, eta {eta}",
            &plan.spec.name,
        );
        for_each_parallel(opts.jobs, &todo, &bar, |i| {
            let run = &plan.runs[i];
            record_again(run, runner, &mcap_path(out, run), &results[i])
        })?;
    }
    for (i, run) in plan.runs.iter().enumerate() {
        let p = mcap_path(out, run);
        if !keep.contains(&i) && p.exists() {
            std::fs::remove_file(&p).with_context(|| format!("cannot remove {} (--keep)", p.display()))?;
        }
    }
    Ok(())
}

/// Run `run` again writing its MCAP recording at `path`; its KPIs must equal the first run's exactly.
fn record_again(run: &RunSpec, runner: &dyn CaseRunner, path: &Path, first: &RunResult) -> Result<()> {
    let mut acc = Kpis::new(run.warmup).with_mating(&run.scenario.mating);
    let outcome =
        runner.run_recorded(run, path.parent().unwrap_or(Path::new(".")), Some(path), &mut |s, l| acc.push(s, l));
    if let Err(e) = outcome {
        // A failed run leaves no recording (its unfinished `.mcap.tmp` is removed).
        let _ = std::fs::remove_file(path.with_extension("mcap.tmp"));
        if first.error.is_none() {
            return Err(e).with_context(|| format!("recording {} again", run.stem()));
        }
        return Ok(());
    }
    let k = acc.finish().row();
    if k != first.kpis {
        anyhow::bail!(
            "run {} recorded again gives other KPIs (max radial {} m against {} m): the run is not deterministic; its recording {} is not the run in the tables",
            run.stem(),
            k.max_radial_error,
            first.kpis.max_radial_error,
            path.display()
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::{PlanOptions, StudySpec};
    use std::sync::atomic::AtomicU64;

    /// A stand-in for the plant: the root error is A·U²·|sin(2π t / 10 s)| with A = 1e-3 s²/m, so its maximum
    /// over whole periods is A·U² exactly (sampled at the period's quarter points). Counts its runs.
    struct Analytic {
        runs: AtomicU64,
        fail_seed: Option<u64>,
    }

    impl CaseRunner for Analytic {
        fn name(&self) -> &str {
            "analytic"
        }
        fn run(
            &self,
            run: &RunSpec,
            _dir: &Path,
            on_state: &mut dyn FnMut(&PlantState, Option<&WindLoads>),
        ) -> Result<()> {
            self.runs.fetch_add(1, Ordering::SeqCst);
            let u = run.scenario.wind.mean_speed;
            let n = run.scenario.run.exchanges();
            for k in 0..=n {
                let t = k as f64 * run.scenario.run.exchange_interval;
                if Some(run.seed) == self.fail_seed && t > 1.0 {
                    anyhow::bail!("diverged on purpose at t = {t}");
                }
                let mut s = PlantState { step: k, sim_time: t, ..Default::default() };
                s.blade_root.radial_error = 1e-3 * u * u * (2.0 * std::f64::consts::PI * t / 10.0).sin().abs();
                on_state(&s, None);
            }
            Ok(())
        }
    }

    fn plan() -> crate::spec::Plan {
        StudySpec::parse(
            "name=\"t\"\nseeds=[1,2]\nwarmup=5.0\nset=[\"run.duration=20.0\"]\n[sweep]\nkey=\"wind.mean_speed\"\nvalues=[9.0,18.0]\n",
        )
        .unwrap()
        .plan(None, &PlanOptions::default())
        .unwrap()
    }

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("hmc-studies-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn runs_spread_over_threads_and_resume_skips_finished_runs() {
        let out = tmp("resume");
        let p = plan();
        let r = Analytic { runs: AtomicU64::new(0), fail_seed: None };
        let opts = ExecOptions { jobs: 2, ..Default::default() };
        let res = execute(&p, &r, &out, &opts).unwrap();
        assert_eq!(r.runs.load(Ordering::SeqCst), 4);
        // max of A U² |sin| over t ∈ [5, 20] s: the peaks at t = 7.5, 12.5, 17.5 s are sampled exactly.
        assert!((res[0].kpis.max_radial_error - 1e-3 * 81.0).abs() < 1e-12, "{:?}", res[0].kpis.max_radial_error);
        assert!((res[2].kpis.max_radial_error - 1e-3 * 324.0).abs() < 1e-12);
        // 15 s at 100 Hz after the warm-up, both ends included.
        assert_eq!(res[0].kpis.samples, 1501.0);
        // The recording holds a header and one row per 0.1 s (201 rows for 0 … 20 s).
        let csv = std::fs::read_to_string(out.join("runs").join("c00_seed1.csv")).unwrap();
        assert_eq!(csv.lines().count(), 1 + 201);
        // Again: nothing runs, same results.
        let again = execute(&p, &r, &out, &opts).unwrap();
        assert_eq!(r.runs.load(Ordering::SeqCst), 4);
        assert_eq!(again, res);
        // A changed scenario changes the fingerprint: only the changed runs run again.
        let mut p2 = p.clone();
        p2.runs[3].scenario.wind.mean_speed = 19.0;
        let _ = execute(&p2, &r, &out, &opts).unwrap();
        assert_eq!(r.runs.load(Ordering::SeqCst), 5);
        // `resume: false` runs everything.
        let _ = execute(&p, &r, &out, &ExecOptions { resume: false, ..opts.clone() }).unwrap();
        assert_eq!(r.runs.load(Ordering::SeqCst), 9);
        std::fs::remove_dir_all(&out).ok();
    }

    #[test]
    fn a_failing_run_is_recorded_with_its_error_and_run_again_on_resume() {
        let out = tmp("fail");
        let p = plan();
        let r = Analytic { runs: AtomicU64::new(0), fail_seed: Some(2) };
        let opts = ExecOptions { jobs: 1, record_interval: 0.0, ..Default::default() };
        let res = execute(&p, &r, &out, &opts).unwrap();
        assert!(res[0].error.is_none());
        let e = res[1].error.as_deref().unwrap();
        assert!(e.contains("diverged on purpose"), "{e}");
        assert!(!out.join("runs").join("c00_seed1.csv").exists(), "record_interval 0 records nothing");
        let _ = execute(&p, &r, &out, &opts).unwrap();
        // The two failed runs (seed 2 of both cases) ran again; the finished ones did not.
        assert_eq!(r.runs.load(Ordering::SeqCst), 6);
        std::fs::remove_dir_all(&out).ok();
    }

    #[test]
    fn fnv1a_matches_the_reference_vectors() {
        // FNV-1a 64 test vectors (Fowler/Noll/Vo): "" → cbf29ce484222325, "a" → af63dc4c8601ec8c.
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
    }
}
