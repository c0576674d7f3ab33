//! The `cosserat` command-line program.

use clap::{Parser, Subcommand};

mod output;

/// cosserat: cloth and thin elastic sheets as discrete Cosserat surfaces.
#[derive(Parser, Debug)]
#[command(name = "cosserat", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Load a mesh file (OBJ or PLY) and describe it.
    Inspect,
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Inspect => Ok(()),
    }
}
