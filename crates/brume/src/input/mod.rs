//! Input files: how brume opens them and which ones a scene read.
//!
//! - [`open`]: only regular files (a device such as `/dev/zero` would read forever, a FIFO would
//!   block until a writer comes), and never more than a stated length;
//! - [`record`](mod@record): every reader notes the path it opens ([`note`]); [`record()`]
//!   collects those notes while a scene loads, and [`hash_files`] turns them into the content
//!   hashes that checkpoints and parts record.

pub mod open;
pub mod record;

pub use open::{read_regular, read_regular_text, regular_len};
pub use record::{changed, hash_files, note, record, scene_hash, InputFile};
