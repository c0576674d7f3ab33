//! `cosserat scenes [--json] [--show NAME]`: list the built-in scenes, or print one's TOML.

use anyhow::{bail, Result};
use clap::Args;

use crate::scenes::BUILTINS;

/// Arguments of `cosserat scenes`.
#[derive(Args, Debug)]
pub struct ScenesArgs {
    /// Print the list as JSON: `[{"number", "name", "description"}]`.
    #[arg(long)]
    pub json: bool,
    /// Print the TOML of one built-in scene (name or number), to copy and edit.
    #[arg(long, value_name = "NAME")]
    pub show: Option<String>,
}

/// Runs `cosserat scenes`.
///
/// # Errors
/// `--show` with an unknown scene.
pub fn run(args: &ScenesArgs) -> Result<()> {
    if let Some(name) = &args.show {
        let found = BUILTINS
            .iter()
            .enumerate()
            .find(|(k, b)| b.name == name.as_str() || name.parse::<usize>().ok() == Some(k + 1));
        let Some((_, b)) = found else {
            let names: Vec<&str> = BUILTINS.iter().map(|b| b.name).collect();
            bail!(
                "no built-in scene `{name}`; the built-ins are {}",
                names.join(", ")
            );
        };
        print!("{}", b.toml);
        return Ok(());
    }
    if args.json {
        let list: Vec<serde_json::Value> = BUILTINS
            .iter()
            .enumerate()
            .map(|(k, b)| {
                serde_json::json!({"number": k + 1, "name": b.name, "description": b.about()})
            })
            .collect();
        println!("{}", serde_json::to_string_pretty(&list)?);
        return Ok(());
    }
    let width = BUILTINS.iter().map(|b| b.name.len()).max().unwrap_or(0);
    for (k, b) in BUILTINS.iter().enumerate() {
        println!("{:>2}  {:<width$}  {}", k + 1, b.name, b.about());
    }
    println!("\nRun one with `cosserat run NAME` (or its number); `cosserat scenes --show NAME` prints its TOML.");
    Ok(())
}
