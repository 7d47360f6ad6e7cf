//! Subcommands of the `brume` binary.

pub mod render;
pub mod slice;
