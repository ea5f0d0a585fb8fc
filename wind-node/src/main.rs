//! `wind-node`: the scenario's wind field and the blade/vane aerodynamics on the bus.

use clap::Parser;

#[derive(Debug, Parser)]
#[command(name = "wind-node", about = "Wind and aerodynamic loads node (hmc-cosim)")]
struct Cli {
    #[command(flatten)]
    args: hmc_wind_node::WindNodeArgs,
}

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    hmc_wind_node::run(cli.args).await
}
