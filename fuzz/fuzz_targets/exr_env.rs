//! Fuzz the environment-map loader (EXR decoding + texel checks) with arbitrary bytes.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let path = std::env::temp_dir().join(format!("brume-fuzz-{}.exr", std::process::id()));
    if std::fs::write(&path, data).is_ok() {
        let _ = brume::scene::load_env_map(&path);
    }
});
