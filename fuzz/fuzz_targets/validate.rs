//! Arrays decoded from arbitrary bytes (see `quadfit_fuzz::decode_arrays`: up to 64 vertices
//! with NaN, ±inf, tiny and huge coordinates; up to 128 faces with out-of-range and repeated
//! indices) go through `TriMesh::new`, which must refuse exactly the invalid ones; valid meshes
//! then go through `validate`, `Connectivity::build`, `orientation_fix`, `repair` and, when
//! the connectivity builds, `compute_stencils` (every output finite).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(
    init: quadfit_fuzz::init(),
    |data: &[u8]| {
        quadfit_fuzz::check_arrays(data);
    }
);
