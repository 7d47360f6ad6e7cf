//! Fuzz the scene pipeline (parse → validate → build) with arbitrary TOML text: it must return
//! Ok or an error, never panic. Paths in the input are resolved against a folder that does not
//! exist, so no real file is read. A 256 MiB budget bounds procedural bakes and the film.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let opts = brume::scene::LoadOptions {
            max_memory: Some(256 << 20),
            sanitize: data.first().is_some_and(|b| b & 1 != 0),
        };
        let _ = brume::scene::load_str_with(
            text,
            std::path::Path::new("/nonexistent/fuzz.toml"),
            &opts,
        );
    }
});
