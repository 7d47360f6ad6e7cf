//! Fuzz the environment-map loader (EXR decoding + texel checks) with arbitrary bytes, the way a
//! scene loads a map: its header-based estimate checked against a 256 MiB budget first.
#![no_main]
use libfuzzer_sys::fuzz_target;

const BUDGET: u64 = 256 << 20;

fuzz_target!(|data: &[u8]| {
    let path = std::env::temp_dir().join(format!("brume-fuzz-{}.exr", std::process::id()));
    if std::fs::write(&path, data).is_ok() {
        match brume::light::env_map_bytes(&path) {
            Ok(bytes) if bytes <= BUDGET => {
                let _ = brume::scene::load_env_map(&path);
            }
            _ => {}
        }
    }
});
