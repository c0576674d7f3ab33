//! The library's integration tests: one test binary, shared fixtures.

mod analytic;
mod estimators;
mod forces;
mod mesh;
mod plates;
