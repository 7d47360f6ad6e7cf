pub mod peer;
pub mod vol;
