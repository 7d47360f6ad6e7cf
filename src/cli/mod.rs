//! Subcommands of the `brume` binary.

/// `println!` for the subcommands' reports: when stdout is closed (`brume info f.vdb | head -1`)
/// the process ends quietly (see [`stdout_closed`]) instead of panicking.
macro_rules! outln {
    ($($t:tt)*) => {
        $crate::cli::out_line(format_args!($($t)*))
    };
}

pub mod bench;
pub mod farm;
pub mod info;
pub mod merge;
pub mod outputs;
pub mod probe;
pub mod progress;
pub mod render;
pub mod slice;

/// The exit status when stdout was closed by the reader: 128 + SIGPIPE, what a shell reports
/// for a tool killed by a broken pipe.
pub const BROKEN_PIPE_EXIT: u8 = 141;

/// Write one line to stdout; a closed stdout ends the process quietly, another write error
/// ends it with a one-line message (never a panic).
pub fn out_line(args: std::fmt::Arguments) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    if let Err(e) = out
        .write_fmt(args)
        .and_then(|()| out.write_all(b"\n"))
        .and_then(|()| out.flush())
    {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(BROKEN_PIPE_EXIT.into());
        }
        eprintln!("error: writing to stdout: {e}");
        std::process::exit(1);
    }
}

/// Whether `e` comes from writing to a closed pipe (the reader of stdout went away).
pub fn stdout_closed(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}
