//! Integration tests: mesh.
