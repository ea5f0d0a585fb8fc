//! Sharding a study over a cluster's scheduler (Slurm job arrays, Kubernetes Indexed Jobs): `--shard I/N`
//! runs a deterministic 1/N of the study, `--merge DIR…` puts the shards' results together into the report
//! an unsharded run gives (the same CSVs byte for byte). The scheduler does the placement, the retries and
//! the waiting; this module only decides which runs belong to shard I and checks what it merges.
//!
//! - **Unit of a shard: a case** (a cell of a grid, all its seeds), case number c (in study order) going to
//!   shard c mod N. A shard thus holds whole cells, so it can record each cell's worst run itself (`--keep
//!   worst`), and round robin spreads the controllers and wind speeds (whose run times differ) evenly. At most
//!   as many shards as cases.
//! - A finished shard leaves `OUT/shard.json` ([`Manifest`]): the study, a hash of its complete plan (every
//!   run's scenario and warm-up), the executable's identity ([`crate::engine::code_id`]), I and N, and its
//!   runs. It is written last: a shard killed half-way has none, and running it again resumes it (per run,
//!   as any study).
//! - `--merge` refuses, each with the directory named: a directory without `shard.json` (shard not finished),
//!   shards of another study or other options than the merging command, shards run by different
//!   executables, different N, a shard index given twice, a shard missing, a run's result missing or not
//!   from that shard's plan (its fingerprint).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};

use crate::engine::{fingerprint_with, fnv1a, RunResult};
use crate::spec::Plan;

/// File name of a shard's manifest.
pub const MANIFEST: &str = "shard.json";

/// `I/N`: shard I of N (0 ≤ I < N).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShardSpec {
    /// Index, from 0.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl std::str::FromStr for ShardSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| format!("shard `{s}` is not of the form I/N (e.g. 0/4; Slurm: $SLURM_ARRAY_TASK_ID/N)"))?;
        let index: usize =
            i.trim().parse().map_err(|_| format!("shard index `{i}` of `{s}` is not a whole number ≥ 0"))?;
        let count: usize =
            n.trim().parse().map_err(|_| format!("shard count `{n}` of `{s}` is not a whole number ≥ 1"))?;
        if count == 0 {
            return Err(format!("shard `{s}`: the number of shards must be at least 1"));
        }
        if index >= count {
            return Err(format!("shard index {index} is out of range for {count} shards: give I/{count} with 0 ≤ I ≤ {} (Slurm: --array=0-{})", count - 1, count - 1));
        }
        Ok(Self { index, count })
    }
}

impl std::fmt::Display for ShardSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// What a finished shard says about itself.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Study name.
    pub study: String,
    /// Hash of the complete plan (every run's stem, scenario and warm-up, the quick flag).
    pub plan_hash: String,
    /// Identity of the executable that ran the shard.
    pub code: String,
    /// Runner (`in-process`, `cosim`).
    pub runner: String,
    /// The shard.
    pub shard: ShardSpec,
    /// Cases in the whole study.
    pub cases: usize,
    /// Runs in the whole study.
    pub runs_total: usize,
    /// The stems of this shard's runs.
    pub runs: Vec<String>,
}

/// Hash of a plan: what must be equal for shards to belong to one study.
pub fn plan_hash(plan: &Plan) -> String {
    let mut text = format!("study={}\nquick={}\n", plan.spec.name, plan.quick);
    for r in &plan.runs {
        text.push_str(&format!("{}\nwarmup={}\n{}\n", r.stem(), r.warmup, r.scenario.to_toml()));
    }
    format!("{:016x}", fnv1a(text.as_bytes()))
}

/// The part of `plan` that shard `s` runs: case positions p with p mod N = I, and their runs.
pub fn select(plan: &Plan, s: ShardSpec) -> Result<Plan> {
    if s.count > plan.cases.len() {
        bail!(
            "{} shards for study {} with {} cases: a shard holds whole cases (cells), so give at most {} shards",
            s.count,
            plan.spec.name,
            plan.cases.len(),
            plan.cases.len()
        );
    }
    let mine: Vec<usize> =
        plan.cases.iter().enumerate().filter(|(p, _)| p % s.count == s.index).map(|(_, c)| c.index).collect();
    let mut sub = plan.clone();
    sub.cases.retain(|c| mine.contains(&c.index));
    sub.runs.retain(|r| mine.contains(&r.case.index));
    Ok(sub)
}

/// Write the manifest of a finished shard.
pub fn write_manifest(out: &Path, full: &Plan, sub: &Plan, s: ShardSpec, runner: &str) -> Result<()> {
    let m = Manifest {
        study: full.spec.name.clone(),
        plan_hash: plan_hash(full),
        code: crate::engine::code_id().to_string(),
        runner: runner.to_string(),
        shard: s,
        cases: full.cases.len(),
        runs_total: full.runs.len(),
        runs: sub.runs.iter().map(|r| r.stem()).collect(),
    };
    let p = out.join(MANIFEST);
    let tmp = out.join(format!("{MANIFEST}.tmp"));
    std::fs::write(&tmp, serde_json::to_string_pretty(&m)?)
        .with_context(|| format!("cannot write {}", tmp.display()))?;
    std::fs::rename(&tmp, &p).with_context(|| format!("cannot write {}", p.display()))?;
    Ok(())
}

/// Read a shard directory's manifest.
pub fn read_manifest(dir: &Path) -> Result<Manifest> {
    let p = dir.join(MANIFEST);
    if !p.exists() {
        bail!(
            "{} is not a finished shard: it has no {MANIFEST} (a shard writes it when its last run is done; run that shard again, it resumes where it stopped)",
            dir.display()
        );
    }
    let text = hmc_messages::read_text_bounded(&p, hmc_messages::MAX_TEXT_FILE_BYTES)
        .with_context(|| format!("cannot read {}", p.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{} is not a shard manifest", p.display()))
}

/// Merge the shards in `dirs` into the results of the whole `plan` (plan order), checking that they are the
/// complete, consistent set. Also returns, per run, the directory it came from.
pub fn merge(plan: &Plan, runner: &str, dirs: &[PathBuf]) -> Result<(Vec<RunResult>, Vec<PathBuf>)> {
    if dirs.is_empty() {
        bail!("--merge needs the shard directories");
    }
    let want = plan_hash(plan);
    let mut manifests: Vec<(PathBuf, Manifest)> = Vec::new();
    for d in dirs {
        manifests.push((d.clone(), read_manifest(d)?));
    }
    let (d0, m0) = &manifests[0];
    for (d, m) in &manifests {
        if m.study != plan.spec.name {
            bail!(
                "shard {} ({}) is of study `{}`, not `{}`: merge shards of one study only",
                m.shard,
                d.display(),
                m.study,
                plan.spec.name
            );
        }
        if m.plan_hash != want {
            bail!(
                "shard {} ({}) was run from a different study file or options than this merge (plan {} against {}): \
                 merge with the same study file and the same --quick/--seeds/--duration/--set/--case as the shards",
                m.shard,
                d.display(),
                m.plan_hash,
                want
            );
        }
        if m.code != m0.code {
            bail!(
                "shards {} ({}) and {} ({}) were run by different hmc executables (code {} and {}): the runs of one study must come from one build; rerun one of them",
                m0.shard,
                d0.display(),
                m.shard,
                d.display(),
                m0.code,
                m.code
            );
        }
        if m.runner != runner {
            bail!(
                "shard {} ({}) ran with runner `{}`, this merge expects `{runner}` (--cosim on both or neither)",
                m.shard,
                d.display(),
                m.runner
            );
        }
        if m.shard.count != m0.shard.count {
            bail!(
                "shard {} ({}) is one of {} shards, shard {} ({}) one of {}",
                m.shard,
                d.display(),
                m.shard.count,
                m0.shard,
                d0.display(),
                m0.shard.count
            );
        }
    }
    let n = m0.shard.count;
    for i in 0..n {
        let with: Vec<&(PathBuf, Manifest)> = manifests.iter().filter(|(_, m)| m.shard.index == i).collect();
        match with.len() {
            0 => bail!(
                "shard {i}/{n} is missing: none of the {} directories given holds it (given: {}); run `--shard {i}/{n}` and merge again",
                dirs.len(),
                manifests.iter().map(|(d, m)| format!("{} = {}", d.display(), m.shard)).collect::<Vec<_>>().join(", ")
            ),
            1 => {}
            _ => bail!("shard {i}/{n} is given twice: {}", with.iter().map(|(d, _)| d.display().to_string()).collect::<Vec<_>>().join(" and ")),
        }
    }
    let mut results = Vec::with_capacity(plan.runs.len());
    let mut from = Vec::with_capacity(plan.runs.len());
    for run in &plan.runs {
        let pos = plan.cases.iter().position(|c| c.index == run.case.index).unwrap_or(0);
        let Some((dir, m)) = manifests.iter().find(|(_, m)| m.shard.index == pos % n) else {
            bail!("no shard holds run {}", run.stem());
        };
        let json = dir.join("runs").join(format!("{}.json", run.stem()));
        let text = std::fs::read_to_string(&json).with_context(|| {
            format!("shard {} ({}) lacks the result of run {}: {}", m.shard, dir.display(), run.stem(), json.display())
        })?;
        let r: RunResult =
            serde_json::from_str(&text).with_context(|| format!("{} is not a run result", json.display()))?;
        if r.fingerprint != fingerprint_with(run, runner, &m.code) {
            bail!(
                "{} (shard {}) is not the result of run {} of this plan (its fingerprint differs): rerun the shard",
                json.display(),
                m.shard,
                run.stem()
            );
        }
        results.push(r);
        from.push(dir.clone());
    }
    Ok((results, from))
}
