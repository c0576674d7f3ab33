//! Subcommands, one module each.

pub mod figures;
pub mod inspect;
pub mod paper;
pub mod validate;
