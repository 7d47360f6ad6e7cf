//! Subcommands of the `brume` binary.

pub mod bench;
pub mod info;
pub mod probe;
pub mod render;
pub mod slice;
