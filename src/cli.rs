//! The `hmc` command line: its subcommands and their dispatch to the nodes' and tools' libraries.
//!
//! `src/main.rs` only calls [`main`]; everything else lives here, in the library, so that it is compiled once
//! (a binary with unit tests is compiled a second time as its test harness).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "hmc", version, about = "Hook-mounted motion compensation co-simulation (hmc-cosim)")]
pub struct Cli {
    #[command(subcommand)]
    // None: `hmc run` with its defaults.
    pub command: Option<Cmd>,
}

#[derive(Subcommand)]
pub enum Cmd {
    /// Run a scenario: every node as a separate process, recording, KPIs (the default).
    Run(crate::launcher::RunArgs),
    /// The co-simulation server (plant, pacing, watchdog, control queryable).
    SimServer(hmc_sim_server::SimServerArgs),
    /// The wind node (turbulence, aerodynamic loads).
    WindNode(hmc_wind_node::WindNodeArgs),
    /// The controller node (the scenario's controller).
    ControllerNode(hmc_controller_node::ControllerNodeArgs),
    /// The recorder (every topic of a run into one MCAP file); `--live`: also serve the run to Foxglove.
    Recorder(RecorderArgs),
    /// Publish a recording back under a new prefix.
    Replay(hmc_recordings::ReplayArgs),
    /// Re-simulate a recording and compare the states bit for bit.
    Resim(hmc_recordings::ResimArgs),
    /// Describe a recording (topics, counts, rates, gaps).
    Info(hmc_recordings::InfoArgs),
    /// KPI report of a recording (table like the study's table 5.2, figures).
    Report(hmc_studies::recording_report::ReportArgs),
    /// Linear controller design toolkit (margins, bandwidths of the study's 1-DOF models).
    Design(hmc_studies::design_command::DesignArgs),
    /// Studies: the study's comparison and sensitivity sweeps over scenarios and seeds (see docs/STUDY.md).
    Study(hmc_studies::StudyArgs),
    /// Live bridge: serve the run's topics to Foxglove over WebSocket on 127.0.0.1 (see docs/live-view.md).
    Bridge(hmc_live_bridge::BridgeArgs),
    /// Write the JSON Schemas of every payload to a folder.
    Schemas {
        /// Output folder.
        #[arg(long, default_value = "docs/schemas")]
        dir: PathBuf,
    },
    /// Print the effective scenario (file + overrides) as TOML, every key.
    Scenario {
        #[command(flatten)]
        scenario: hmc_messages::scenario::ScenarioArgs,
    },
    /// Export the plant with its wind model as an FMI 3.0 co-simulation FMU (see docs/fmi.md).
    ExportFmu(crate::export_fmu::ExportFmuArgs),
    /// Runtime benchmarks: lockstep exchanges/s, real-time jitter and latency.
    Bench(crate::bench::BenchArgs),
    /// A stand-in wind node or controller answering with zero loads / neutral commands (runtime tests).
    NullNode(crate::null_node::NullNodeArgs),
}

/// `hmc recorder`: the recorder's arguments and its live-view option.
#[derive(Debug, Clone, clap::Args)]
pub struct RecorderArgs {
    #[command(flatten)]
    pub record: hmc_recordings::RecordArgs,
    #[command(flatten)]
    pub live: hmc_live_bridge::LiveArgs,
}

/// `hmc schemas`: one JSON Schema file per payload type in `dir`.
pub fn write_schemas(dir: &std::path::Path) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    for (name, schema) in hmc_messages::schemas() {
        let path = dir.join(format!("{name}.json"));
        let text = serde_json::to_string_pretty(&schema)? + "\n";
        std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))?;
        println!("{}", path.display());
    }
    Ok(())
}

/// Run one subcommand. `Ok` carries the exit code of a finished command: success, or [`RESIM_DIVERGED`].
pub async fn dispatch(cmd: Cmd) -> Result<ExitCode> {
    let done = match cmd {
        Cmd::Run(a) => {
            hmc_bus::init_tracing("warn");
            crate::launcher::run(a).await
        }
        Cmd::SimServer(a) => {
            hmc_bus::init_tracing(&a.common.log);
            crate::in_process::sim_server(a).await
        }
        Cmd::WindNode(a) => {
            hmc_bus::init_tracing(&a.common.log);
            hmc_wind_node::run(a).await
        }
        Cmd::ControllerNode(a) => {
            hmc_bus::init_tracing(&a.common.log);
            hmc_controller_node::run(a).await
        }
        Cmd::Recorder(a) => {
            hmc_bus::init_tracing(&a.record.common.log);
            hmc_live_bridge::recorder(a.record, a.live).await
        }
        Cmd::Replay(a) => {
            hmc_bus::init_tracing(&a.log);
            hmc_recordings::replay(a).await
        }
        Cmd::Resim(a) => {
            if !hmc_recordings::resim(a)?.identical() {
                // A divergence is the answer (reported above), not an error: exit code 2 lets scripts tell it apart.
                eprintln!("hmc: re-simulation differs from the recording");
                return Ok(ExitCode::from(RESIM_DIVERGED));
            }
            Ok(())
        }
        Cmd::Info(a) => hmc_recordings::info(a).map(|_| ()),
        Cmd::Report(a) => hmc_studies::recording_report::report(a).map(|_| ()),
        Cmd::Design(a) => hmc_studies::design_command::run_design(&a),
        Cmd::Study(a) => hmc_studies::run(a),
        Cmd::Bridge(a) => {
            hmc_bus::init_tracing(&a.common.log);
            hmc_live_bridge::run(a).await
        }
        Cmd::Schemas { dir } => write_schemas(&dir),
        Cmd::Scenario { scenario } => {
            let s = scenario.load().map_err(|e| anyhow::anyhow!("{e}"))?;
            print!("{}", s.to_toml());
            Ok(())
        }
        Cmd::ExportFmu(a) => crate::export_fmu::run(a),
        Cmd::Bench(a) => {
            hmc_bus::init_tracing("warn");
            crate::bench::run(a).await
        }
        Cmd::NullNode(a) => {
            hmc_bus::init_tracing(&a.common.log);
            crate::null_node::run(a).await
        }
    };
    done.map(|()| ExitCode::SUCCESS)
}

/// `hmc resim`'s exit code when the re-simulated states differ from the recorded ones (1 is an error).
pub const RESIM_DIVERGED: u8 = 2;

/// The `hmc` binary: parse the command line, run the subcommand, print an error as `hmc: error: ...`.
#[tokio::main]
pub async fn main() -> ExitCode {
    let cli = Cli::parse();
    let cmd = cli.command.unwrap_or_else(|| {
        #[derive(Parser)]
        struct Defaults {
            #[command(flatten)]
            run: crate::launcher::RunArgs,
        }
        Cmd::Run(Defaults::parse_from(["hmc"]).run)
    });
    match dispatch(cmd).await {
        Ok(code) => code,
        Err(e) => {
            eprintln!("hmc: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
