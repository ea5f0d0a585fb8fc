//! # hmc-mcap — the MCAP format of hmc-cosim runs, without Zenoh
//!
//! One recording format, one reader, one set of KPIs, for every tool that opens a run: the recorder node
//! (`hmc-recordings`, which adds Zenoh on top), `hmc info`, `hmc report`, `hmc resim`, the studies (whose runs
//! are written with [`sink::McapSink`] too) and the tests. Nothing here touches the network. See
//! docs/recordings.md.
//!
//! - [`sink`]: writing — one channel per key expression, JSON messages, JSON-Schema schemas generated from
//!   `hmc-messages`, zstd chunks finished every ≤ `flush_interval` so a killed writer leaves a readable file;
//!   the sequence-gap bookkeeping ([`sink::GapCounter`]).
//! - [`scan`]: the bounded streaming reader for hostile files (every allocation bounded by the file's sizes).
//! - [`read`]: a recording opened: metadata (scenario, run, gaps), channels, decoded messages by topic.
//! - [`mod@info`]: topics, counts, rates, duration, gaps (`hmc info`).
//! - [`kpi`]: the study's key performance indicators (MODEL.md §7, table 5.2), the one implementation used by
//!   `hmc report`, the studies' tables, the examples and the tests.

pub mod info;
pub mod kpi;
pub mod read;
pub mod scan;
pub mod sink;

pub use info::{info, InfoArgs, RecordingInfo};
pub use kpi::{kpis_from_mcap, Kpis};
pub use read::Recording;
pub use sink::McapSink;
