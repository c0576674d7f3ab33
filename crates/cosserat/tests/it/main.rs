//! The library's integration tests: one test binary, shared fixtures.

mod analytic;
mod determinism;
mod estimators;
mod forces;
mod mesh;
