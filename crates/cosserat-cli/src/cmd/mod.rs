//! Subcommands.
pub mod validate;
