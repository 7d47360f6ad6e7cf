//! Peer renderers in the same benchmark run (Mitsuba 3, pbrt-v4): a stub that reports them as
//! skipped. The full comparison lives on its own branch and replaces this file.

/// Where and how to run the peer comparison.
pub struct PeerOptions {
    pub out_dir: std::path::PathBuf,
    pub quick: bool,
    pub threads: Option<usize>,
}

/// The report's "Peers" section.
pub struct PeerSection {
    pub markdown: String,
}

/// Render the peer comparison scenes with brume and each available peer; Markdown for the report
/// (a "skipped: ..." paragraph when a peer is absent).
pub fn peer_section(opts: &PeerOptions) -> crate::Result<PeerSection> {
    let _ = (&opts.out_dir, opts.quick, opts.threads);
    Ok(PeerSection {
        markdown: "Skipped: the peer comparison (Mitsuba 3, pbrt-v4) is not part of this build.\n"
            .into(),
    })
}
