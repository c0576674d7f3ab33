//! The `cosserat` command-line program.

mod cmd;
mod input;
// The writers are used by commands that are not wired yet (`run`, `validate`, `inspect
// --geometry`); the tests in `tests/io.rs` exercise them.
#[allow(dead_code)]
mod output;

use clap::{Parser, Subcommand};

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
    Inspect(cmd::inspect::InspectArgs),
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Inspect(args) => cmd::inspect::run(&args),
    }
}
