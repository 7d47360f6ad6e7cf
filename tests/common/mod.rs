//! Shared helpers for the integration tests (each test binary uses a subset).
#![allow(dead_code)]

pub mod chi2;
pub mod child;
pub mod files;
pub mod scenes;
