//! Subcommands, one module each.

pub mod bench;
pub mod figures;
pub mod inspect;
pub mod materials;
pub mod paper;
pub mod run;
pub mod scenes;
pub mod validate;
pub mod verify;
pub mod wrinkles;
