//! # hmc-recordings — record, replay and re-simulate hmc-cosim runs
//!
//! Everything that crosses Zenoh in a run is recorded into one MCAP file (`runs/<run id>.mcap` by default),
//! so that a run can be inspected in Foxglove, replayed to a new controller, re-simulated exactly and
//! summarised as the study's tables and figures. See `docs/recordings.md`. This crate is the Zenoh side; the
//! format (write, read, info, KPIs) is [`hmc_mcap`], which opens a recording without Zenoh.
//!
//! - [`mod@record`] (`hmc recorder`): subscribes to `<prefix>/**`; one channel per key expression, message
//!   encoding `json`, schema encoding `jsonschema` with the schemas generated from `hmc-messages`; log time
//!   = receive time, publish time = the payload's `sim_time`; metadata records `scenario` and `run` (seed,
//!   version, run id, prefix, pacing) and, at the end, `gaps`; zstd chunks finished every ≤ 0.5 s.
//! - [`mod@replay`] (`hmc replay`): publishes a recording back under a new prefix, with its timing or faster.
//! - [`mod@resim`] (`hmc resim`): feeds the recorded inputs to a fresh plant and compares the states bit for bit.
//! - [`mod@info`] (`hmc info`): topics, counts, rates, duration, gaps.
//!
//! `hmc report` (the KPIs as a table like the study's table 5.2, figures, Markdown) is post-processing without
//! Zenoh, with the rest of the plotting: `hmc_studies::recording_report`.

pub mod record;
pub mod replay;
pub mod resim;
pub mod run_end;

// The format itself (write, read, info, KPIs) is the Zenoh-free `hmc-mcap`; its modules are re-exported here
// so that `hmc_recordings::read::Recording` and the like keep their paths (`info` is both the module and its
// function, `hmc info`).
pub use hmc_mcap::McapSink;
pub use hmc_mcap::{info, kpi, read, scan, sink};
pub use hmc_mcap::{kpis_from_mcap, InfoArgs, Kpis, Recording, RecordingInfo};
pub use record::{record, record_run, record_run_with, record_with, RecordArgs, RecordSummary, RecordTap};
pub use replay::{replay, replay_run, ReplayArgs, ReplaySummary};
pub use resim::{resim, ResimArgs, ResimOutcome};
