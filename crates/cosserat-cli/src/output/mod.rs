//! Run outputs: figures and animation frames.

pub mod render;
