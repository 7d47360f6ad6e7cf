//! Fuzz the raw-volume reader: the first bytes choose the sample kind, byte order, header size,
//! value policy and dims (small, so that many inputs match their file length exactly), the rest
//! is the file. Any panic, abort, hang or out-of-memory is a bug; errors are expected.
#![no_main]
use brume::grid::budget::MemoryBudget;
use brume::grid::policy::{Requirement, ValuePolicy};
use brume::grid::raw::{Endian, RawDesc, ScalarKind};
use brume::grid::Storage;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if data.len() < 6 {
        return;
    }
    let kinds = [
        ScalarKind::U8,
        ScalarKind::I8,
        ScalarKind::U16,
        ScalarKind::I16,
        ScalarKind::U32,
        ScalarKind::I32,
        ScalarKind::F32,
        ScalarKind::F64,
    ];
    let kind = kinds[(data[0] & 7) as usize];
    let endian = if data[0] & 8 != 0 {
        Endian::Big
    } else {
        Endian::Little
    };
    let storage = if data[0] & 16 != 0 {
        Storage::F16
    } else {
        Storage::F32
    };
    let requirement = match data[0] >> 5 & 3 {
        0 => Requirement::Any,
        1 => Requirement::Finite,
        _ => Requirement::NonNegative,
    };
    let sanitize = data[0] & 128 != 0;
    // Dims 1..=32 each (0 when the byte is 255, to exercise the range check); header 0..=15.
    let dim = |b: u8| if b == 255 { 0 } else { (b as usize & 31) + 1 };
    let dims = [dim(data[1]), dim(data[2]), dim(data[3])];
    let header_bytes = (data[4] & 15) as u64;
    let budget_bytes = 1u64 << (10 + (data[5] & 15));
    let path = std::env::temp_dir().join(format!("brume-fuzz-{}.raw", std::process::id()));
    if std::fs::write(&path, &data[6..]).is_err() {
        return;
    }
    let desc = RawDesc {
        path: path.clone(),
        dims,
        kind,
        endian,
        spacing: [1.0; 3],
        origin: [0.0; 3],
        header_bytes,
    };
    let mut budget = MemoryBudget::new(budget_bytes);
    if let Ok(l) = desc.load_checked(
        "fuzz",
        storage,
        ValuePolicy::new(requirement, sanitize),
        "fuzz data",
        &mut budget,
    ) {
        let g = l.grid;
        let _ = g.value_range();
        let _ = g.sample_index(glam::DVec3::new(1.5, 2.5, 0.5));
        assert!(l.estimate <= budget_bytes);
        if requirement != Requirement::Any {
            let (lo, hi) = g.value_range();
            assert!(lo.is_finite() && hi.is_finite());
            if requirement == Requirement::NonNegative {
                assert!(lo >= 0.0);
            }
        }
    }
});
