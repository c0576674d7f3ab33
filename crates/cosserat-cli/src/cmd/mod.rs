//! Subcommands, one module each.

pub mod inspect;
pub mod run;
pub mod scenes;
pub mod validate;
