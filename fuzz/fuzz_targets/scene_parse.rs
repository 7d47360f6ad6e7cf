//! Fuzz the scene pipeline (parse → validate → build) with arbitrary TOML text: it must return
//! Ok or an error, never panic. Paths in the input are resolved against a folder that does not
//! exist, so no real file is read.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = brume::scene::Scene::from_str(text, std::path::Path::new("/nonexistent/fuzz.toml"));
    }
});
