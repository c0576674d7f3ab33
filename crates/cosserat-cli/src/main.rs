//! The `cosserat` command-line program.

use clap::{Parser, Subcommand};

mod cmd;
#[cfg(test)]
mod fuzz;
mod input;
mod output;
mod scenes;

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
    /// Time per simulation step by stage, threads and mesh size, beside the paper's Table 1.
    Bench(cmd::bench::BenchArgs),
    /// Estimator errors against exact surfaces (paper §6.1, Fig. 3).
    Validate(cmd::validate::ValidateArgs),
    /// Verification cases (patch tests, plates, membranes, cantilever) with errors, observed
    /// orders and gates.
    Verify(cmd::verify::VerifyArgs),
    /// Regenerate the paper's results section (Figs 3–8, Table 1) into a Markdown report.
    Paper(cmd::paper::PaperArgs),
    /// List the built-in scenes.
    Scenes(cmd::scenes::ScenesArgs),
    /// List the material presets (fabrics and the paper's sets) with SI values and sources.
    Materials(cmd::materials::MaterialsArgs),
    /// Run a scene (built-in name or number, or a TOML file) and write a run folder.
    Run(cmd::run::RunArgs),
    /// Static equilibrium of a scene at t = 0 (Newton's method), written into a run folder.
    Solve(cmd::run::solve::SolveArgs),
    /// The wrinkling study: tension and shear wrinkles against their scaling laws, and what the
    /// coupling φ does to them.
    Wrinkles(cmd::wrinkles::WrinklesArgs),
}

/// A reader that closes the pipe early (`cosserat materials | head -3`) ends the program as it
/// ends `ls` or `cat`: by the default action of SIGPIPE, silently. Rust ignores SIGPIPE, which
/// turns such a write into a panic of `println!` with a backtrace.
#[cfg(unix)]
fn default_sigpipe() {
    // SAFETY: setting a signal's disposition to its default at start-up, before any thread is
    // spawned; no handler runs Rust code.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

fn main() -> anyhow::Result<()> {
    #[cfg(unix)]
    default_sigpipe();
    let cli = Cli::parse();
    match cli.command {
        Command::Inspect(args) => cmd::inspect::run(&args),
        Command::Validate(a) => cmd::validate::run(&a),
        Command::Verify(a) => cmd::verify::run(&a),
        Command::Paper(a) => cmd::paper::run(&a),
        Command::Scenes(a) => cmd::scenes::run(&a),
        Command::Materials(a) => cmd::materials::run(&a),
        Command::Run(a) => cmd::run::run(&a),
        Command::Solve(a) => cmd::run::solve::run(&a),
        Command::Bench(a) => cmd::bench::run(&a),
        Command::Wrinkles(a) => cmd::wrinkles::run(&a),
    }
}
