//! The library's integration tests: one test binary, shared fixtures.

mod air;
mod analytic;
mod checkpoint;
mod colliders;
mod contact;
mod determinism;
mod dynamics;
mod estimators;
mod forces;
mod golden;
mod implicit;
mod layers;
mod materials;
mod membrane;
mod mesh;
mod plates;
mod prestretch;
mod reliability;
mod verify;
mod wrinkle;
