//! Arbitrary bytes read in the format [`Format::sniff`] picks (as `read_path` does for a file
//! without a known extension); bytes no format fits are read as every format in turn. Small
//! meshes that read then go through the mesh passes of the `validate` target.
#![no_main]

use libfuzzer_sys::fuzz_target;
use quadfit_mesh::io::{read_bytes, Format};
use quadfit_mesh::RepairOptions;
use quadfit_stencil::FitOptions;

fuzz_target!(
    init: quadfit_fuzz::init(),
    |data: &[u8]| {
        let formats = match Format::sniff(data) {
            Some(format) => vec![format],
            None => vec![Format::Obj, Format::Ply, Format::Off, Format::Stl],
        };
        for format in formats {
            quadfit_fuzz::check_read(data, format);
            if let Ok(read) = read_bytes(data, format) {
                let mesh = &read.mesh;
                if mesh.vertex_count() <= quadfit_fuzz::MAX_VERTICES
                    && mesh.face_count() <= quadfit_fuzz::MAX_FACES
                {
                    quadfit_fuzz::check_mesh(mesh, &RepairOptions::none(), &FitOptions::default());
                }
            }
        }
    }
);
