//! Integration tests: analytic.
