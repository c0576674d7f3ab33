//! File outputs: atomic writes, mesh writers, figures and animation frames.

pub mod atomic;
pub mod bodies;
pub mod gltf;
pub mod meshio;
pub mod plot;
pub mod render;
pub mod run_folder;
