//! Integration tests: estimators.
