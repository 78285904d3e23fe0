//! Format features: PLY tristrips, types and skipped properties; OBJ polygons, relative
//! indices and ignored records; STL welding and ascii/binary detection; OFF variants;
//! format detection and `write_path`.

use std::path::PathBuf;

use quadfit_mesh::io::{
    read_bytes, read_path, write_path, Format, Location, ReadError, VertexAttributes, WriteError,
};
use quadfit_mesh::TriMesh;

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data")
        .join(name)
}

#[test]
fn big_endian_ply_tristrips_alternate_orientation_and_restart() {
    let read = read_path(data("tristrips_be.ply")).unwrap();
    // Strip 3 0 4 1 5 2, restart, strip 0 1 4 4 5 (its last two triangles are degenerate).
    assert_eq!(
        read.mesh.faces(),
        &[[3, 0, 4], [4, 0, 1], [4, 1, 5], [5, 1, 2], [0, 1, 4]]
    );
    assert_eq!(read.mesh.vertex_count(), 6);
    assert_eq!(read.mesh.position(5), [2.0, 1.0, 0.0]);
    assert_eq!(read.report.triangles_from_strips, 5);
    assert_eq!(read.report.dropped_faces, 0);
    // All strip triangles face +z like the first.
    for f in 0..read.mesh.face_count() {
        assert!(
            read.mesh.face_area_vector(f)[2] > 0.0,
            "triangle {f} flipped"
        );
    }
}

#[test]
fn obj_quads_negative_indices_and_ignored_records() {
    let obj = b"####\n# a cube side and a pentagon\n####\nmtllib cube.mtl\no side\n\
v 0 0 0\nv 1 0 0\nv 1 1 0 1.0\nv 0 1 0 0.5 0.5 0.5\nvt 0 0\nvt 1 0\nvn 0 0 1\n\
g front\nusemtl red\ns 1\nf 1/1/1 2/2/1 3/2/1 4/1/1\nf -4//1 -2//1 -1//1\n\
v 2 0 0\nv 2 1 0\nv 1.5 2 0\nf 2 5 6 7 3\nl 1 2\np 1\n";
    let read = read_bytes(obj, Format::Obj).unwrap();
    assert_eq!(read.mesh.vertex_count(), 7);
    assert_eq!(
        read.mesh.faces(),
        &[
            [0, 1, 2],
            [0, 2, 3],
            [0, 2, 3],
            [1, 4, 5],
            [1, 5, 6],
            [1, 6, 2]
        ]
    );
    let report = &read.report;
    assert_eq!(report.polygons_triangulated, 2);
    assert_eq!(report.triangles_from_polygons, 2 + 3);
    assert_eq!(report.ignored["vt"], 2);
    assert_eq!(report.ignored["vn"], 1);
    for kind in ["mtllib", "o", "g", "usemtl", "s", "l", "p"] {
        assert_eq!(report.ignored[kind], 1, "{kind}");
    }
}

#[test]
fn obj_forward_references_crlf_and_line_continuation() {
    let obj = b"f 1 2 \\\r\n 3\r\nv 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\n";
    let read = read_bytes(obj, Format::Obj).unwrap();
    assert_eq!(read.mesh.faces(), &[[0, 1, 2]]);
}

#[test]
fn obj_negative_index_before_enough_vertices_is_out_of_range() {
    let err = read_bytes(b"v 0 0 0\nv 1 0 0\nf -1 -2 -3\nv 0 1 0\n", Format::Obj).unwrap_err();
    assert!(matches!(
        err,
        ReadError::IndexOutOfRange {
            index: -3,
            vertex_count: 2,
            at: Location::Line(3),
            ..
        }
    ));
}

#[test]
fn faces_repeating_a_vertex_are_dropped_and_reported() {
    let obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 2\nf 1 2 3\nf 2 4 3 2\n";
    let read = read_bytes(obj, Format::Obj).unwrap();
    // The quad 2 4 3 2 closes on itself: (2,4,3) is kept, (2,3,2) is dropped.
    assert_eq!(read.mesh.faces(), &[[0, 1, 2], [1, 3, 2]]);
    assert_eq!(read.report.dropped_faces, 2);
    assert_eq!(
        read.report.dropped_face_locations,
        vec![Location::Line(5), Location::Line(7)]
    );
    let off = b"OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 0 1\n3 0 1 2\n";
    let read = read_bytes(off, Format::Off).unwrap();
    assert_eq!(read.mesh.face_count(), 1);
    assert_eq!(read.report.dropped_face_locations, vec![Location::Line(6)]);
}

/// A binary STL file with the given header text and triangles.
fn binary_stl(header: &[u8], triangles: &[[[f32; 3]; 3]]) -> Vec<u8> {
    let mut bytes = header.to_vec();
    bytes.resize(80, b' ');
    bytes.extend_from_slice(&(triangles.len() as u32).to_le_bytes());
    for triangle in triangles {
        bytes.extend_from_slice(&[0u8; 12]); // normal, ignored
        for corner in triangle {
            for c in corner {
                bytes.extend_from_slice(&c.to_le_bytes());
            }
        }
        bytes.extend_from_slice(&[0, 0]);
    }
    bytes
}

const SQUARE: [[[f32; 3]; 3]; 2] = [
    [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]],
    [[-0.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]], // -0.0 welds with 0.0
];

#[test]
fn binary_stl_starting_with_solid_is_read_as_binary_and_welded() {
    let bytes = binary_stl(b"solid square exported as binary", &SQUARE);
    let read = read_bytes(&bytes, Format::Stl).unwrap();
    assert_eq!(read.mesh.vertex_count(), 4);
    assert_eq!(read.mesh.faces(), &[[0, 1, 2], [0, 2, 3]]);
    assert_eq!(read.report.welded_vertices, 2);
    assert_eq!(read.mesh.position(0)[0].to_bits(), 0.0f64.to_bits());
}

#[test]
fn binary_stl_triangle_degenerate_after_welding_is_dropped() {
    let sliver = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0]];
    let bytes = binary_stl(b"", &[SQUARE[0], sliver]);
    let read = read_bytes(&bytes, Format::Stl).unwrap();
    assert_eq!(read.mesh.face_count(), 1);
    assert_eq!(read.report.dropped_faces, 1);
    assert_eq!(
        read.report.dropped_face_locations,
        vec![Location::Offset(134)]
    );
    assert_eq!(read.report.welded_vertices, 3);
}

#[test]
fn ascii_stl_is_welded() {
    let stl = b"solid square\r\n  facet normal 0 0 1\r\n    outer loop\r\n      vertex 0 0 0\r\n\
      vertex 1 0 0\r\n      vertex 1 1 0\r\n    endloop\r\n  endfacet\r\n\
  facet normal 0 0 1\n    outer loop\n      vertex 0 0 0\n      vertex 1 1 0\n\
      vertex 0 1 0\n    endloop\n  endfacet\nendsolid square\n";
    let read = read_bytes(stl, Format::Stl).unwrap();
    assert_eq!(read.mesh.vertex_count(), 4);
    assert_eq!(read.mesh.faces(), &[[0, 1, 2], [0, 2, 3]]);
    assert_eq!(read.report.welded_vertices, 2);
}

#[test]
fn ascii_stl_missing_endfacet_is_truncated() {
    let stl = b"solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\n";
    let err = read_bytes(stl, Format::Stl).unwrap_err();
    assert!(
        matches!(
            err,
            ReadError::Truncated {
                at: Location::Line(8),
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn off_variants_with_comments_colours_and_polygons() {
    let off = b"COFF # coloured\n# counts follow\n5 2 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n\
1 1 0 0 0 255 255\n0 1 0 9 9 9 255\n2 0 0 1 1 1 255\n4 0 1 2 3 0.5 0.5 0.5\n3 1 4 2\n";
    let read = read_bytes(off, Format::Off).unwrap();
    assert_eq!(read.mesh.vertex_count(), 5);
    assert_eq!(read.mesh.faces(), &[[0, 1, 2], [0, 2, 3], [1, 4, 2]]);
    assert_eq!(read.report.polygons_triangulated, 1);
    let noff = b"NOFF 3 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n";
    assert_eq!(read_bytes(noff, Format::Off).unwrap().mesh.face_count(), 1);
}

#[test]
fn ascii_ply_skips_unknown_properties_and_elements() {
    let ply = b"ply\r\nformat ascii 1.0\r\ncomment made by hand\r\nobj_info test\r\n\
element vertex 4\r\nproperty uchar red\r\nproperty float x\r\nproperty list uchar float uv_list\r\n\
property short y\r\nproperty double z\r\nelement face 2\r\nproperty uchar flags\r\n\
property list uchar uint vertex_index\r\nproperty list int int extra\r\nelement edge 1\r\n\
property int v1\r\nproperty int v2\r\nend_header\r\n\
9 0 2 7 8 0 0\r\n9 1 0 0 1\r\n9 1 1 0 1 -0\r\n9 0 0 1 1e0\r\n\
0 4 0 1 2 3 0\r\n1 3 0 2 3 2 7 7\r\n0 1\r\n";
    let err = read_bytes(ply, Format::Ply);
    // `list uchar float` is not allowed: list items are indices.
    assert!(matches!(
        err,
        Err(ReadError::Unsupported {
            at: Location::Line(8),
            ..
        })
    ));
    let ply = String::from_utf8(ply.to_vec())
        .unwrap()
        .replace("list uchar float uv_list", "list uchar int uv_list");
    let read = read_bytes(ply.as_bytes(), Format::Ply).unwrap();
    assert_eq!(
        read.mesh.positions(),
        &[
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 1.0],
            [1.0, 1.0, -0.0],
            [0.0, 1.0, 1.0]
        ]
    );
    assert_eq!(read.mesh.faces(), &[[0, 1, 2], [0, 2, 3], [0, 2, 3]]);
    assert_eq!(read.report.ignored["element edge"], 1);
}

#[test]
fn binary_ply_with_mixed_types_and_skipped_lists() {
    let mut bytes = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\n\
property char x\nproperty list ushort uint weights\nproperty ushort y\nproperty float64 z\n\
element material 2\nproperty list uchar uchar name\nelement face 1\n\
property list uchar short vertex_indices\nend_header\n"
        .to_vec();
    let vertex = |x: i8, weights: &[u32], y: u16, z: f64, out: &mut Vec<u8>| {
        out.push(x as u8);
        out.extend_from_slice(&(weights.len() as u16).to_le_bytes());
        for w in weights {
            out.extend_from_slice(&w.to_le_bytes());
        }
        out.extend_from_slice(&y.to_le_bytes());
        out.extend_from_slice(&z.to_le_bytes());
    };
    vertex(-1, &[5, 6], 0, 0.5, &mut bytes);
    vertex(1, &[], 0, 0.5, &mut bytes);
    vertex(0, &[1], 65535, 0.5, &mut bytes);
    bytes.extend_from_slice(&[3, b'a', b'b', b'c', 0]); // two materials
    bytes.push(3);
    for i in [0i16, 1, 2] {
        bytes.extend_from_slice(&i.to_le_bytes());
    }
    let read = read_bytes(&bytes, Format::Ply).unwrap();
    assert_eq!(
        read.mesh.positions(),
        &[[-1.0, 0.0, 0.5], [1.0, 0.0, 0.5], [0.0, 65535.0, 0.5]]
    );
    assert_eq!(read.mesh.faces(), &[[0, 1, 2]]);
    assert_eq!(read.report.ignored["element material"], 2);
}

/// A PLY with fixed-size vertex records (`float x`, `uchar red`, `double y`, `short z`) and a
/// face element with only the index list, ascii or binary (`big`: big-endian).
fn fixed_record_ply(encoding: &str, vertices: &[[f64; 3]], faces: &[Vec<i32>]) -> Vec<u8> {
    let mut out = format!(
        "ply\nformat {encoding} 1.0\nelement vertex {}\nproperty float x\nproperty uchar red\n\
property double y\nproperty short z\nelement face {}\nproperty list uchar int vertex_indices\n\
end_header\n",
        vertices.len(),
        faces.len()
    )
    .into_bytes();
    let big = encoding == "binary_big_endian";
    let b4 = |x: [u8; 4]| {
        if big {
            x.into_iter().rev().collect::<Vec<_>>()
        } else {
            x.to_vec()
        }
    };
    for &[x, y, z] in vertices {
        if encoding == "ascii" {
            out.extend_from_slice(format!("{} 7 {y} {z}\n", x as f32).as_bytes());
            continue;
        }
        out.extend(b4((x as f32).to_le_bytes()));
        out.push(7);
        let y = y.to_le_bytes();
        out.extend(if big {
            y.into_iter().rev().collect::<Vec<_>>()
        } else {
            y.to_vec()
        });
        let z = (z as i16).to_le_bytes();
        out.extend(if big { [z[1], z[0]] } else { z });
    }
    for f in faces {
        if encoding == "ascii" {
            let list: Vec<String> = f.iter().map(ToString::to_string).collect();
            out.extend_from_slice(format!("{} {}\n", f.len(), list.join(" ")).as_bytes());
            continue;
        }
        out.push(f.len() as u8);
        for &i in f {
            out.extend(b4(i.to_le_bytes()));
        }
    }
    out
}

#[test]
fn binary_ply_fast_path_hands_odd_records_to_the_general_reader() {
    // Triangles, then a quad, a triangle repeating a vertex, and triangles again: the binary
    // reader's fast path stops at each odd record and resumes after it; the ascii reader (no
    // fast path) is the reference.
    let vertices: Vec<[f64; 3]> = (0..6)
        .map(|i| [i as f64 * 0.5, 1.0 / (i as f64 + 1.0), (i % 3) as f64])
        .collect();
    let faces = vec![
        vec![0, 1, 2],
        vec![1, 3, 2],
        vec![2, 3, 4, 5],
        vec![3, 3, 4],
        vec![0, 2, 5],
        vec![4, 1, 0],
    ];
    let ascii = read_bytes(&fixed_record_ply("ascii", &vertices, &faces), Format::Ply).unwrap();
    assert_eq!(ascii.report.polygons_triangulated, 1);
    assert_eq!(ascii.report.dropped_faces, 1);
    for encoding in ["binary_little_endian", "binary_big_endian"] {
        let read = read_bytes(&fixed_record_ply(encoding, &vertices, &faces), Format::Ply).unwrap();
        assert_eq!(read.mesh, ascii.mesh, "{encoding}");
        assert_eq!(read.report.polygons_triangulated, 1);
        assert_eq!(read.report.triangles_from_polygons, 2);
        assert_eq!(read.report.dropped_faces, 1);
    }
}

#[test]
fn binary_ply_fast_path_errors_name_the_record() {
    let vertices: Vec<[f64; 3]> = (0..4).map(|i| [i as f64, 1.0, 2.0]).collect();
    let faces = vec![vec![0, 1, 2], vec![1, 3, 2], vec![0, 3, 9], vec![0, 2, 3]];
    let bytes = fixed_record_ply("binary_little_endian", &vertices, &faces);
    let body = bytes
        .windows(11)
        .position(|w| w == b"end_header\n")
        .unwrap()
        + 11;
    let (vertex_size, face_size) = (4 + 1 + 8 + 2, 1 + 3 * 4);
    // Face 2 has index 9 of 4: reported at its record's offset, as without the fast path.
    let face2 = (body + 4 * vertex_size + 2 * face_size) as u64;
    match read_bytes(&bytes, Format::Ply) {
        Err(ReadError::IndexOutOfRange {
            at: Location::Offset(at),
            face: 2,
            index: 9,
            vertex_count: 4,
            ..
        }) => assert_eq!(at, face2),
        other => panic!("{other:?}"),
    }
    // A NaN y in vertex 2.
    let mut nan = vertices.clone();
    nan[2][1] = f64::NAN;
    let bytes = fixed_record_ply("binary_little_endian", &nan, &faces[..2]);
    match read_bytes(&bytes, Format::Ply) {
        Err(ReadError::NonFiniteCoordinate {
            at: Location::Offset(at),
            vertex: 2,
            ..
        }) => assert_eq!(at, (body + 2 * vertex_size) as u64),
        other => panic!("{other:?}"),
    }
    // Truncated in face 1: the general reader's message.
    let bytes = fixed_record_ply("binary_little_endian", &vertices, &faces[..2]);
    let err = read_bytes(&bytes[..bytes.len() - 3], Format::Ply).unwrap_err();
    assert!(matches!(err, ReadError::Truncated { .. }), "{err}");
}

#[test]
fn format_from_extension_and_content() {
    assert_eq!(
        Format::from_path("a/b/Mesh.Obj".as_ref()),
        Some(Format::Obj)
    );
    assert_eq!(Format::from_path("x.off".as_ref()), Some(Format::Off));
    assert_eq!(Format::from_path("x.STL".as_ref()), Some(Format::Stl));
    assert_eq!(Format::from_path("x".as_ref()), None);
    assert_eq!(Format::sniff(b"OFF\n0 0 0\n"), Some(Format::Off));
    assert_eq!(Format::sniff(b"solid x\nendsolid x\n"), Some(Format::Stl));
    assert_eq!(
        Format::sniff(&binary_stl(b"solid", &SQUARE)),
        Some(Format::Stl)
    );
    assert_eq!(Format::sniff(b"hello world"), None);
}

fn tmp(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name)
}

#[test]
fn write_path_chooses_the_format_and_reads_back() {
    let mesh = TriMesh::new(
        vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
    )
    .unwrap();
    let attrs = VertexAttributes::new().with_scalar("k", vec![1.0, 2.0, 3.0, 4.0]);
    for name in ["io_formats.ply", "io_formats.OBJ", "io_formats.off"] {
        let path = tmp(name);
        let attrs = if name.ends_with("ply") {
            attrs.clone()
        } else {
            VertexAttributes::new()
        };
        write_path(&path, &mesh, &attrs).unwrap();
        let read = read_path(&path).unwrap();
        assert_eq!(read.mesh, mesh, "{name}");
    }
    // Sniffed when the extension says nothing.
    std::fs::copy(tmp("io_formats.ply"), tmp("io_formats.mesh")).unwrap();
    assert_eq!(
        read_path(tmp("io_formats.mesh")).unwrap().report.format,
        Format::Ply
    );
    assert!(matches!(
        write_path(tmp("io_formats_attrs.obj"), &mesh, &attrs),
        Err(WriteError::AttributesNotSupported {
            format: Format::Obj
        })
    ));
    assert!(matches!(
        write_path(tmp("io_formats.stl"), &mesh, &VertexAttributes::new()),
        Err(WriteError::UnsupportedExtension { .. })
    ));
    assert!(matches!(
        write_path(tmp("no-such-dir/x.ply"), &mesh, &VertexAttributes::new()),
        Err(WriteError::File { .. })
    ));
}
