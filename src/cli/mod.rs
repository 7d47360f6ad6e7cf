//! Subcommands of the `brume` binary.

pub mod bench;
pub mod farm;
pub mod info;
pub mod merge;
pub mod probe;
pub mod render;
pub mod slice;
