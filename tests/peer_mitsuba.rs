//! brume against Mitsuba 3.

use brume::bench::peer::{self, PeerOptions};

/// The whole peer section at `quick` settings (needs Mitsuba; run by hand with `--ignored`).
#[test]
#[ignore]
fn peer_section_quick() {
    let dir = std::env::temp_dir().join("brume_peer_section");
    std::fs::create_dir_all(&dir).unwrap();
    let s = peer::peer_section(&PeerOptions {
        out_dir: dir,
        quick: std::env::var("BRUME_PEER_FULL").is_err(),
        threads: Some(2),
    })
    .unwrap();
    println!("{}", s.markdown);
}
