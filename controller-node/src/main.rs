//! `controller-node`: the study's HMC controller (or the one the scenario names) on the bus.

use clap::Parser;

#[derive(Debug, Parser)]
#[command(name = "controller-node", about = "HMC controller node (hmc-cosim)")]
struct Cli {
    #[command(flatten)]
    args: hmc_controller_node::ControllerNodeArgs,
}

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    hmc_controller_node::run(cli.args).await
}
