//! The library's integration tests: one test binary, shared fixtures.

mod analytic;
mod contact;
mod determinism;
mod dynamics;
mod estimators;
mod forces;
mod golden;
mod implicit;
mod layers;
mod materials;
mod mesh;
mod plates;
mod prestretch;
mod verify;
