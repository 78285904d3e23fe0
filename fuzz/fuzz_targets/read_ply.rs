//! Arbitrary bytes read as PLY: never a panic; on success every face index is in range and
//! every coordinate finite.
#![no_main]

use libfuzzer_sys::fuzz_target;
use quadfit_mesh::io::Format;

fuzz_target!(|data: &[u8]| {
    quadfit_fuzz::check_read(data, Format::Ply);
});
