//! The progress bar on stderr: the CLI's [`Progress`] display of a render (samples per pixel
//! done of the total, speed, estimated error, ETA), drawn with indicatif.

use brume::render::{Progress, ProgressSink};
use std::sync::Arc;

/// An indicatif bar, hidden until the render starts.
struct Bar(indicatif::ProgressBar);

impl Progress for Bar {
    fn start(&self, total_spp: u32) {
        self.0.set_length(total_spp as u64);
        self.0.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} spp  {msg}  ETA {eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
    }

    fn update(&self, spp: u64, status: &str) {
        self.0.set_position(spp);
        self.0.set_message(status.to_string());
    }

    fn finish(&self) {
        self.0.finish_and_clear();
    }
}

/// A progress bar on stderr for one render.
pub fn bar() -> ProgressSink {
    ProgressSink(Arc::new(Bar(indicatif::ProgressBar::new(0))))
}
