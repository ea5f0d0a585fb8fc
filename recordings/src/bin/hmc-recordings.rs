//! `hmc-recordings`: the recordings tools as one stand-alone binary (the `hmc` launcher wires the same
//! entry points as `hmc recorder`, `hmc replay`, `hmc resim`, `hmc info`, `hmc report`).

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "hmc-recordings", version, about = "Record, replay, re-simulate and report hmc-cosim runs (MCAP)")]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Record every topic of a run into an MCAP file.
    Record(hmc_recordings::RecordArgs),
    /// Publish a recording back onto Zenoh under a new prefix.
    Replay(hmc_recordings::ReplayArgs),
    /// Re-simulate a recording and compare the states bit for bit.
    Resim(hmc_recordings::ResimArgs),
    /// Topics, counts, rates, duration and gaps of a recording.
    Info(hmc_recordings::InfoArgs),
    /// KPI table, figures and a Markdown report of a recording.
    Report(hmc_recordings::ReportArgs),
}

#[tokio::main]
async fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    if !matches!(cli.command, Cmd::Record(_) | Cmd::Replay(_)) {
        // The nodes set up tracing from their --log argument; the file tools log warnings only.
        hmc_bus::init_tracing("warn");
    }
    let result = match cli.command {
        Cmd::Record(a) => hmc_recordings::record(a).await,
        Cmd::Replay(a) => hmc_recordings::replay(a).await,
        Cmd::Resim(a) => hmc_recordings::resim(a).map(|o| {
            if !o.identical() {
                // A divergence is the answer, reported above; exit code 2 lets scripts tell it apart.
                std::process::exit(2);
            }
        }),
        Cmd::Info(a) => hmc_recordings::info(a).map(|_| ()),
        Cmd::Report(a) => hmc_recordings::report(a).map(|_| ()),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
