//! File outputs: atomic writes and mesh writers.

pub mod atomic;
pub mod meshio;
