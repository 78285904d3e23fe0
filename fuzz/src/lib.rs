//! Shared checks of the quadfit fuzz targets (see `fuzz/README.md`).
//!
//! Every check panics — which libFuzzer reports as a crash — when a library call panics or
//! breaks a promise of its documentation:
//!
//! * readers: no panic; on `Ok`, the mesh satisfies the [`TriMesh`] invariants (every face
//!   index `<` vertex count, no repeated corner, every coordinate finite), the report names the
//!   format asked for, and writing the mesh out and reading it back gives it bit for bit;
//! * [`TriMesh::new`]: `Err` exactly when the arrays break an invariant, never a panic;
//! * [`validate`], [`Connectivity::build`], [`repair`], [`orientation_fix`]: no panic, and
//!   `validate(..).blocks_connectivity()` agrees with `Connectivity::build`;
//! * [`compute_stencils`]: no panic, every weight, normal and curvature finite, every stencil
//!   index in range.

use quadfit_mesh::io::{
    read_bytes, write_obj, write_off, write_ply, Format, PlyEncoding, ReadMesh, VertexAttributes,
    MAX_DROPPED_LOCATIONS,
};
use quadfit_mesh::{orientation_fix, repair, validate, Connectivity, RepairOptions, TriMesh};
use quadfit_stencil::{compute_stencils, FitOptions, Scheme};

/// Largest vertex count [`decode_arrays`] produces (keeps the stencil pass fast).
pub const MAX_VERTICES: usize = 64;
/// Largest face count [`decode_arrays`] produces.
pub const MAX_FACES: usize = 128;

/// Asserts the [`TriMesh`] invariants on a mesh a library call returned.
pub fn assert_mesh_invariants(mesh: &TriMesh, what: &str) {
    let n = mesh.vertex_count();
    for (v, p) in mesh.positions().iter().enumerate() {
        assert!(
            p.iter().all(|c| c.is_finite()),
            "{what}: vertex {v} has a non-finite coordinate {p:?}"
        );
    }
    for (f, face) in mesh.faces().iter().enumerate() {
        assert!(
            face.iter().all(|&i| (i as usize) < n),
            "{what}: face {f} = {face:?} out of range for {n} vertices"
        );
        assert!(
            face[0] != face[1] && face[1] != face[2] && face[0] != face[2],
            "{what}: face {f} = {face:?} repeats a vertex"
        );
    }
}

/// Reads `data` as `format` and checks the result (see the module docs).
pub fn check_read(data: &[u8], format: Format) {
    let Ok(ReadMesh { mesh, report }) = read_bytes(data, format) else {
        return;
    };
    assert_mesh_invariants(&mesh, "reader");
    assert_eq!(report.format, format, "report names another format");
    assert!(report.dropped_face_locations.len() <= MAX_DROPPED_LOCATIONS);
    assert!(report.dropped_face_locations.len() <= report.dropped_faces);
    check_round_trip(&mesh);
}

/// Writes `mesh` in every written format and reads it back: positions bit-identical, faces
/// identical (the promise of `crates/mesh/tests/io_roundtrip.rs`).
pub fn check_round_trip(mesh: &TriMesh) {
    if mesh.vertex_count() == 0 {
        return; // an empty file reads as `ReadError::Empty`
    }
    let bits = |m: &TriMesh| -> Vec<[u64; 3]> {
        m.positions().iter().map(|p| p.map(f64::to_bits)).collect()
    };
    let mut outputs: Vec<(&str, Format, Vec<u8>)> = Vec::new();
    let mut buf = Vec::new();
    write_obj(&mut buf, mesh).expect("write_obj to a Vec");
    outputs.push(("OBJ", Format::Obj, std::mem::take(&mut buf)));
    write_off(&mut buf, mesh).expect("write_off to a Vec");
    outputs.push(("OFF", Format::Off, std::mem::take(&mut buf)));
    for encoding in [
        PlyEncoding::Ascii,
        PlyEncoding::BinaryLittleEndian,
        PlyEncoding::BinaryBigEndian,
    ] {
        write_ply(&mut buf, mesh, &VertexAttributes::new(), encoding).expect("write_ply to a Vec");
        outputs.push(("PLY", Format::Ply, std::mem::take(&mut buf)));
    }
    for (name, format, bytes) in outputs {
        let back = read_bytes(&bytes, format)
            .unwrap_or_else(|e| panic!("{name} written by quadfit does not read back: {e}"));
        assert_eq!(bits(&back.mesh), bits(mesh), "{name} round trip: positions");
        assert_eq!(back.mesh.faces(), mesh.faces(), "{name} round trip: faces");
    }
}

/// Cursor over fuzz bytes; reads past the end give `None`.
struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn u8(&mut self) -> Option<u8> {
        let (&b, rest) = self.0.split_first()?;
        self.0 = rest;
        Some(b)
    }
    fn array<const N: usize>(&mut self) -> Option<[u8; N]> {
        let (head, rest) = self.0.split_first_chunk::<N>()?;
        self.0 = rest;
        Some(*head)
    }
}

/// Arrays for [`TriMesh::new`] and the options of the later passes, decoded from fuzz bytes.
#[derive(Debug, Clone)]
pub struct Arrays {
    /// Vertex positions (may hold NaN and infinities).
    pub positions: Vec<[f64; 3]>,
    /// Faces (indices may be out of range or repeated).
    pub faces: Vec<[u32; 3]>,
    /// Repairs to run (besides [`RepairOptions::all`]).
    pub repair: RepairOptions,
    /// Options of the stencil pass.
    pub fit: FitOptions,
}

/// Decodes fuzz bytes (the encoding `fuzz/make_validate_seeds.py` writes):
///
/// * byte 0: vertex count `n = b % 65`;
/// * byte 1: flags — bits 0–4 the [`RepairOptions`] fields in order, bits 5 and 7 the scheme
///   (5 and 7: [`Scheme::Corrected`], 5 alone: [`Scheme::Paper`], 7 alone: [`Scheme::Cubic`],
///   neither: adaptive), bit 6 `force_svd`;
/// * `3 n` coordinates, each a tag byte `t`: `t < 0x80` is the grid value `(t − 64) / 8`,
///   `t = 0xff` is followed by 8 bytes of a little-endian `f64` (any bits: NaN, ±inf,
///   subnormals), any other `t` is `(t − 0xc0) · 2^e` with `e` the next byte as `i8`
///   (tiny and huge magnitudes);
/// * then faces until the bytes run out (at most [`MAX_FACES`]), 3 indices each, an index a
///   byte `b < 0xff` meaning `b` (so up to 254, beyond any `n`) or `0xff` followed by a
///   little-endian `u32`.
///
/// Missing bytes read as zero for the header and coordinates; a partial face is dropped.
pub fn decode_arrays(data: &[u8]) -> Arrays {
    let mut b = Bytes(data);
    let n = b.u8().unwrap_or(0) as usize % (MAX_VERTICES + 1);
    let flags = b.u8().unwrap_or(0);
    let bit = |i: u32| flags & (1 << i) != 0;
    let repair = RepairOptions {
        weld_duplicates: bit(0),
        drop_degenerate_faces: bit(1),
        drop_duplicate_faces: bit(2),
        reorient: bit(3),
        drop_isolated_vertices: bit(4),
    };
    let fit = FitOptions {
        scheme: match (bit(5), bit(7)) {
            (true, true) => Scheme::Corrected,
            (true, false) => Scheme::Paper,
            (false, true) => Scheme::Cubic,
            (false, false) => Scheme::Adaptive,
        },
        force_svd: bit(6),
        ..FitOptions::default()
    };
    let mut coordinate = || -> f64 {
        match b.u8().unwrap_or(64) {
            t @ 0..0x80 => (t as f64 - 64.0) / 8.0,
            0xff => f64::from_le_bytes(b.array().unwrap_or([0; 8])),
            t => (t as f64 - 192.0) * 2f64.powi(b.u8().unwrap_or(0) as i8 as i32 * 8),
        }
    };
    let positions: Vec<[f64; 3]> = (0..n)
        .map(|_| [coordinate(), coordinate(), coordinate()])
        .collect();
    let mut index = || -> Option<u32> {
        match b.u8()? {
            0xff => Some(u32::from_le_bytes(b.array()?)),
            i => Some(i as u32),
        }
    };
    let mut faces = Vec::new();
    while faces.len() < MAX_FACES {
        let (Some(i), Some(j), Some(k)) = (index(), index(), index()) else {
            break;
        };
        faces.push([i, j, k]);
    }
    Arrays {
        positions,
        faces,
        repair,
        fit,
    }
}

/// Whether the arrays satisfy the [`TriMesh`] invariants (the specification `TriMesh::new`
/// is checked against).
fn arrays_are_valid(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> bool {
    positions.iter().flatten().all(|c| c.is_finite())
        && faces.iter().all(|f| {
            f.iter().all(|&i| (i as usize) < positions.len())
                && f[0] != f[1]
                && f[1] != f[2]
                && f[0] != f[2]
        })
}

/// The `validate` target: [`TriMesh::new`] on decoded arrays, then every mesh pass.
pub fn check_arrays(data: &[u8]) {
    let arrays = decode_arrays(data);
    let expected_ok = arrays_are_valid(&arrays.positions, &arrays.faces);
    let mesh = match TriMesh::new(arrays.positions.clone(), arrays.faces.clone()) {
        Ok(mesh) => {
            assert!(expected_ok, "TriMesh::new accepted invalid arrays");
            mesh
        }
        Err(e) => {
            assert!(!expected_ok, "TriMesh::new refused valid arrays: {e}");
            return;
        }
    };
    assert_mesh_invariants(&mesh, "TriMesh::new");
    check_mesh(&mesh, &arrays.repair, &arrays.fit);
}

/// Every mesh pass on a valid mesh (see the module docs).
pub fn check_mesh(mesh: &TriMesh, repair_options: &RepairOptions, fit: &FitOptions) {
    let n = mesh.vertex_count();
    let report = validate(mesh);
    let _ = report.problems.iter().map(ToString::to_string).count();

    let conn = Connectivity::build(mesh);
    assert_eq!(
        report.blocks_connectivity(),
        conn.is_err(),
        "validate's blocks_connectivity() disagrees with Connectivity::build: {:?} vs {:?}",
        report.problems,
        conn.as_ref().err()
    );
    if let Ok(conn) = &conn {
        assert_eq!(conn.vertex_count(), n);
        for v in 0..n {
            let ring = conn.one_ring(v);
            assert!(ring.neighbors().iter().all(|&j| (j as usize) < n));
        }
        let _ = (
            conn.euler_characteristic(),
            conn.genus(),
            conn.boundary_loops(),
        );
    }

    if let Ok(fix) = orientation_fix(mesh) {
        assert_eq!(fix.flip.len(), mesh.face_count());
        let mut faces = mesh.faces().to_vec();
        fix.apply(&mut faces);
        let flipped = TriMesh::new(mesh.positions().to_vec(), faces)
            .expect("re-oriented faces still form a mesh");
        let _ = validate(&flipped);
    }

    for options in [RepairOptions::all(), *repair_options] {
        if let Ok((fixed, rep)) = repair(mesh, options) {
            assert_mesh_invariants(&fixed, "repair");
            assert_eq!(rep.vertex_map.len(), n, "repair: vertex_map length");
            assert!(rep
                .vertex_map
                .iter()
                .flatten()
                .all(|&v| (v as usize) < fixed.vertex_count()));
            let _ = rep.summary_lines();
            let _ = validate(&fixed);
            let _ = Connectivity::build(&fixed);
        }
    }

    if let Ok(conn) = &conn {
        check_stencils(mesh, conn, fit);
    }
    check_round_trip(mesh);
}

/// [`compute_stencils`]: every output finite, every index in range.
pub fn check_stencils(mesh: &TriMesh, conn: &Connectivity, fit: &FitOptions) {
    let n = mesh.vertex_count();
    let s = compute_stencils(mesh, conn, fit);
    assert_eq!(s.vertex_count(), n);
    assert!(
        s.indices().iter().all(|&j| (j as usize) < n),
        "stencil index out of range"
    );
    let finite = |name: &str, values: &[f64]| {
        if let Some((k, x)) = values.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            panic!("compute_stencils: {name}[{k}] = {x}");
        }
    };
    finite("laplace", s.laplace_weights());
    finite("gh", s.gh_weights());
    for c in 0..3 {
        finite("grad", s.grad_weights(c));
        finite("diamond", s.diamond_weights(c));
    }
    for (v, c) in s.vertices().iter().enumerate() {
        let mut values = vec![c.mean_curvature, c.gaussian_curvature];
        values.extend(c.normal);
        values.extend(c.principal_curvatures);
        values.extend(c.principal_directions.iter().flatten());
        if values.iter().any(|x| !x.is_finite()) {
            panic!("compute_stencils: vertex {v} has a non-finite value: {c:?}");
        }
    }
}

/// Runs the stencil pass on one thread (libFuzzer runs one input at a time; the machine is
/// shared). Call once from the target's `init`.
pub fn init() {
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build_global();
}
