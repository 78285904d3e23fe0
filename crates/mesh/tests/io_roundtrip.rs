//! Write → read round trips: positions bit-identical, faces identical, in every written format;
//! PLY attributes appear in the header and their values parse back.

use proptest::prelude::*;
use quadfit_mesh::io::{
    read_bytes, write_obj, write_off, write_ply, Format, PlyEncoding, VertexAttributes, WriteError,
};
use quadfit_mesh::TriMesh;

/// Any finite f64, including subnormals and both zeros.
fn coordinate() -> impl Strategy<Value = f64> {
    use proptest::num::f64::{NEGATIVE, NORMAL, POSITIVE, SUBNORMAL, ZERO};
    prop_oneof![
        (POSITIVE | NEGATIVE | NORMAL | SUBNORMAL | ZERO),
        -10.0..10.0f64,
    ]
}

/// A random mesh: 3..40 vertices, faces with three distinct indices.
fn mesh() -> impl Strategy<Value = TriMesh> {
    (3usize..40).prop_flat_map(|n| {
        let positions = proptest::collection::vec([coordinate(), coordinate(), coordinate()], n);
        let face = (0..n as u32, 1..n as u32, 1..n as u32).prop_filter_map(
            "distinct corners",
            move |(a, db, dc)| {
                let n = n as u32;
                let (b, c) = ((a + db) % n, (a + dc) % n);
                (b != c).then_some([a, b, c])
            },
        );
        let faces = proptest::collection::vec(face, 0..60);
        (positions, faces).prop_map(|(v, f)| TriMesh::new(v, f).unwrap())
    })
}

fn bits(mesh: &TriMesh) -> Vec<[u64; 3]> {
    mesh.positions()
        .iter()
        .map(|p| p.map(f64::to_bits))
        .collect()
}

fn assert_same(read: &TriMesh, written: &TriMesh) {
    assert_eq!(bits(read), bits(written), "positions differ");
    assert_eq!(read.faces(), written.faces(), "faces differ");
}

fn ply_bytes(mesh: &TriMesh, attrs: &VertexAttributes, encoding: PlyEncoding) -> Vec<u8> {
    let mut out = Vec::new();
    write_ply(&mut out, mesh, attrs, encoding).unwrap();
    out
}

/// Splits a PLY file into its header lines and its body.
fn split_header(bytes: &[u8]) -> (Vec<String>, &[u8]) {
    let marker = b"end_header\n";
    let end = bytes
        .windows(marker.len())
        .position(|w| w == marker)
        .unwrap()
        + marker.len();
    let header = String::from_utf8(bytes[..end].to_vec()).unwrap();
    (header.lines().map(String::from).collect(), &bytes[end..])
}

/// Attributes for a mesh with `n` vertices, derived from `values`.
fn attributes(n: usize, values: &[f64]) -> VertexAttributes {
    let value = |i: usize| values[i % values.len()];
    VertexAttributes::new()
        .with_scalar("mean_curvature", (0..n).map(value).collect())
        .with_vector(
            "normal",
            (0..n)
                .map(|i| [value(i), value(i + 1), value(i + 2)])
                .collect(),
        )
        .with_vector(
            "velocity",
            (0..n).map(|i| [value(i + 3), 0.5, -0.0]).collect(),
        )
        .with_colors((0..n).map(|i| [i as u8, 255 - i as u8, 7]).collect())
}

const ATTRIBUTE_PROPERTIES: [&str; 10] = [
    "property double mean_curvature",
    "property double nx",
    "property double ny",
    "property double nz",
    "property double velocity_x",
    "property double velocity_y",
    "property double velocity_z",
    "property uchar red",
    "property uchar green",
    "property uchar blue",
];

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn ply_round_trips_in_every_encoding(mesh in mesh()) {
        for encoding in [PlyEncoding::Ascii, PlyEncoding::BinaryLittleEndian, PlyEncoding::BinaryBigEndian] {
            let bytes = ply_bytes(&mesh, &VertexAttributes::new(), encoding);
            let read = read_bytes(&bytes, Format::Ply).unwrap();
            assert_same(&read.mesh, &mesh);
            prop_assert_eq!(read.report.dropped_faces, 0);
        }
    }

    #[test]
    fn obj_round_trips(mesh in mesh()) {
        let mut bytes = Vec::new();
        write_obj(&mut bytes, &mesh).unwrap();
        let read = read_bytes(&bytes, Format::Obj).unwrap();
        assert_same(&read.mesh, &mesh);
    }

    #[test]
    fn off_round_trips(mesh in mesh()) {
        let mut bytes = Vec::new();
        write_off(&mut bytes, &mesh).unwrap();
        let read = read_bytes(&bytes, Format::Off).unwrap();
        assert_same(&read.mesh, &mesh);
    }

    #[test]
    fn ascii_ply_attributes_are_declared_and_parse_back(
        mesh in mesh(),
        values in proptest::collection::vec(coordinate(), 1..10),
    ) {
        let n = mesh.vertex_count();
        let attrs = attributes(n, &values);
        let bytes = ply_bytes(&mesh, &attrs, PlyEncoding::Ascii);
        let (header, body) = split_header(&bytes);
        for property in ATTRIBUTE_PROPERTIES {
            prop_assert!(header.iter().any(|l| l == property), "missing {}", property);
        }
        let body = std::str::from_utf8(body).unwrap();
        let value = |i: usize| values[i % values.len()];
        for (i, line) in body.lines().take(n).enumerate() {
            let tokens: Vec<&str> = line.split(' ').collect();
            prop_assert_eq!(tokens.len(), 13);
            let double = |k: usize| tokens[k].parse::<f64>().unwrap().to_bits();
            prop_assert_eq!(double(3), value(i).to_bits());
            prop_assert_eq!([double(4), double(5), double(6)], [value(i), value(i + 1), value(i + 2)].map(f64::to_bits));
            prop_assert_eq!([double(7), double(8), double(9)], [value(i + 3), 0.5, -0.0].map(f64::to_bits));
            prop_assert_eq!(&tokens[10..], &[(i as u8).to_string(), (255 - i as u8).to_string(), "7".to_string()]);
        }
        // Our reader skips the extra properties and still gets the mesh.
        assert_same(&read_bytes(&bytes, Format::Ply).unwrap().mesh, &mesh);
    }

    #[test]
    fn binary_ply_attributes_are_declared_and_decode_back(
        mesh in mesh(),
        values in proptest::collection::vec(coordinate(), 1..10),
    ) {
        let n = mesh.vertex_count();
        let attrs = attributes(n, &values);
        let bytes = ply_bytes(&mesh, &attrs, PlyEncoding::BinaryLittleEndian);
        let (header, body) = split_header(&bytes);
        prop_assert!(header.iter().any(|l| l == "format binary_little_endian 1.0"));
        for property in ATTRIBUTE_PROPERTIES {
            prop_assert!(header.iter().any(|l| l == property), "missing {}", property);
        }
        let record = 10 * 8 + 3;
        prop_assert_eq!(body.len(), n * record + mesh.face_count() * 13);
        let value = |i: usize| values[i % values.len()];
        for i in 0..n {
            let r = &body[i * record..(i + 1) * record];
            let double = |k: usize| u64::from_le_bytes(r[8 * k..8 * k + 8].try_into().unwrap());
            prop_assert_eq!(double(0), mesh.position(i)[0].to_bits());
            prop_assert_eq!(double(3), value(i).to_bits());
            prop_assert_eq!(double(6), value(i + 2).to_bits());
            prop_assert_eq!(double(9), (-0.0f64).to_bits());
            prop_assert_eq!(&r[80..], &[i as u8, 255 - i as u8, 7]);
        }
        assert_same(&read_bytes(&bytes, Format::Ply).unwrap().mesh, &mesh);
    }
}

fn triangle() -> TriMesh {
    TriMesh::new(
        vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        vec![[0, 1, 2]],
    )
    .unwrap()
}

#[test]
fn attribute_length_mismatch_is_an_error() {
    let attrs = VertexAttributes::new().with_scalar("k", vec![1.0, 2.0]);
    let err = write_ply(Vec::new(), &triangle(), &attrs, PlyEncoding::Ascii).unwrap_err();
    assert!(matches!(
        err,
        WriteError::AttributeLength { ref name, len: 2, vertex_count: 3 } if name == "k"
    ));
    let colors = VertexAttributes::new().with_colors(vec![[0; 3]; 4]);
    let err = write_ply(Vec::new(), &triangle(), &colors, PlyEncoding::Ascii).unwrap_err();
    assert!(matches!(err, WriteError::AttributeLength { len: 4, .. }));
}

#[test]
fn attribute_names_must_be_valid_and_distinct() {
    for attrs in [
        VertexAttributes::new().with_scalar("x", vec![0.0; 3]),
        VertexAttributes::new().with_scalar("two words", vec![0.0; 3]),
        VertexAttributes::new().with_scalar("", vec![0.0; 3]),
        VertexAttributes::new()
            .with_scalar("nx", vec![0.0; 3])
            .with_vector("normal", vec![[0.0; 3]; 3]),
        VertexAttributes::new()
            .with_scalar("red", vec![0.0; 3])
            .with_colors(vec![[0; 3]; 3]),
    ] {
        let err = write_ply(Vec::new(), &triangle(), &attrs, PlyEncoding::Ascii).unwrap_err();
        assert!(
            matches!(err, WriteError::InvalidAttributeName { .. }),
            "{err}"
        );
    }
}

#[test]
fn binary_ply_of_many_blocks_is_the_same_on_any_thread_count_and_reads_back() {
    // 40962 vertices and 81920 faces: several of the writer's parallel blocks (and the
    // reader's fast paths over all of them).
    let mesh = quadfit_mesh::shapes::icosphere(6, 1.0);
    let n = mesh.vertex_count();
    let values: Vec<f64> = (0..97).map(|i| (i as f64 * 0.37).sin() / 3.0).collect();
    let attrs = attributes(n, &values);
    for encoding in [
        PlyEncoding::BinaryLittleEndian,
        PlyEncoding::BinaryBigEndian,
    ] {
        let with_threads = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| ply_bytes(&mesh, &attrs, encoding))
        };
        let one = with_threads(1);
        assert_eq!(with_threads(3), one, "{encoding:?}");
        let read = read_bytes(&one, Format::Ply).unwrap();
        assert_same(&read.mesh, &mesh);
        // Per vertex x y z and the attributes' doubles, then the colour bytes; 13 bytes per face.
        let (header, body) = split_header(&one);
        let count = |p: &str| header.iter().filter(|l| l.starts_with(p)).count();
        let vertex_bytes = 8 * count("property double") + count("property uchar");
        assert_eq!(body.len(), n * vertex_bytes + mesh.face_count() * 13);
    }
}
