//! Fuzz target: parse arbitrary bytes as a `.vdb` file and read every grid. Any panic, abort,
//! hang or out-of-memory is a bug; errors are the expected outcome for garbage.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(mut f) =
        brume::vdb::VdbFile::from_bytes(std::path::Path::new("fuzz.vdb"), data.to_vec())
    else {
        return;
    };
    f.set_memory_budget(256 << 20);
    for i in 0..f.grids().len() {
        if let Ok(g) = f.read_index(i) {
            let _ = g.active_voxel_count();
            let _ = g.index_bbox();
            let _ = g.value(glam::IVec3::new(1, 2, 3));
            // The conversion to brume's grid, under a budget and the strictest policy.
            let mut budget = brume::grid::budget::MemoryBudget::new(256 << 20);
            let policy = brume::grid::policy::ValuePolicy::new(
                brume::grid::policy::Requirement::NonNegative,
                i % 2 == 1,
            );
            let _ = brume::vdb::to_grid_checked(
                &g,
                brume::vdb::Component::Axis(0),
                brume::grid::Storage::F32,
                std::path::Path::new("fuzz.vdb"),
                policy,
                "fuzz",
                &mut budget,
            );
        }
    }
});
