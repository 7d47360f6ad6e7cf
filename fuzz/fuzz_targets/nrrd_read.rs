//! Fuzz the NRRD reader with arbitrary bytes written to a temporary attached-header file.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let path = std::env::temp_dir().join(format!("brume-fuzz-{}.nrrd", std::process::id()));
    if std::fs::write(&path, data).is_ok() {
        let _ = brume::grid::nrrd::load(&path, "fuzz");
    }
});
