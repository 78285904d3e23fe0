//! Malformed inputs: every file in `tests/data/bad/` gives its specific error (never a panic),
//! and random or mutated bytes give a `Result` from every reader.

use std::path::PathBuf;

use proptest::prelude::*;
use quadfit_mesh::io::{read_bytes, read_path, Format, Location, ReadError};

const FORMATS: [Format; 4] = [Format::Obj, Format::Ply, Format::Off, Format::Stl];

fn bad(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/bad")
        .join(name)
}

fn bad_bytes(name: &str) -> Vec<u8> {
    std::fs::read(bad(name)).unwrap()
}

fn read_bad(name: &str) -> ReadError {
    match read_path(bad(name)) {
        Ok(read) => panic!("{name} was accepted: {:?}", read.report),
        Err(e) => {
            // Every message is one line naming the format.
            let message = e.to_string();
            assert!(!message.contains('\n'), "{message}");
            e
        }
    }
}

/// Byte offset of the body of a binary PLY file.
fn ply_body_offset(bytes: &[u8]) -> u64 {
    let marker = b"end_header\n";
    let at = bytes
        .windows(marker.len())
        .position(|w| w == marker)
        .unwrap();
    (at + marker.len()) as u64
}

#[test]
fn truncated_binary_ply_reports_the_offset_in_the_second_face() {
    let body = ply_body_offset(&bad_bytes("truncated_binary.ply"));
    let err = read_bad("truncated_binary.ply");
    // 48 bytes of vertices, 13 of face 0, then the count byte of face 1.
    let expected = Location::Offset(body + 48 + 13 + 1);
    assert!(
        matches!(err, ReadError::Truncated { format: Format::Ply, at, .. } if at == expected),
        "{err}"
    );
}

#[test]
fn truncated_binary_stl_reports_the_incomplete_triangle() {
    let err = read_bad("truncated_binary.stl");
    assert!(
        matches!(
            err,
            ReadError::Truncated {
                format: Format::Stl,
                at: Location::Offset(184),
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn huge_ply_vertex_count_is_rejected_before_allocating() {
    let err = read_bad("huge_count.ply");
    assert!(
        matches!(
            err,
            ReadError::CountTooLarge {
                format: Format::Ply,
                at: Location::Line(3),
                declared: 4_000_000_000,
                max: 5,
                ..
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("4000000000"));
}

#[test]
fn huge_stl_triangle_count_is_rejected_before_allocating() {
    let err = read_bad("huge_count.stl");
    assert!(
        matches!(
            err,
            ReadError::CountTooLarge {
                format: Format::Stl,
                declared: 1_000_000_000,
                max: 1,
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn off_with_too_few_faces_is_truncated_at_the_end() {
    let err = read_bad("wrong_counts.off");
    assert!(
        matches!(
            err,
            ReadError::Truncated {
                format: Format::Off,
                at: Location::Line(10),
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn ascii_ply_with_too_few_faces_is_truncated_at_the_end() {
    let err = read_bad("wrong_counts.ply");
    assert!(
        matches!(
            err,
            ReadError::Truncated {
                format: Format::Ply,
                at: Location::Line(16),
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn non_numeric_obj_coordinate_names_the_line_and_token() {
    let err = read_bad("non_numeric.obj");
    assert!(
        matches!(
            err,
            ReadError::Syntax {
                format: Format::Obj,
                line: 3,
                ..
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("`zero`"), "{err}");
}

#[test]
fn non_numeric_off_index_names_the_line() {
    let err = read_bad("non_numeric.off");
    assert!(
        matches!(
            err,
            ReadError::Syntax {
                format: Format::Off,
                line: 6,
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn obj_index_out_of_range() {
    let err = read_bad("index_out_of_range.obj");
    assert!(
        matches!(
            err,
            ReadError::IndexOutOfRange {
                format: Format::Obj,
                at: Location::Line(5),
                face: 1,
                index: 9,
                vertex_count: 3
            }
        ),
        "{err}"
    );
}

#[test]
fn off_index_out_of_range() {
    let err = read_bad("index_out_of_range.off");
    assert!(
        matches!(
            err,
            ReadError::IndexOutOfRange {
                format: Format::Off,
                at: Location::Line(7),
                face: 1,
                index: 5,
                vertex_count: 3
            }
        ),
        "{err}"
    );
}

#[test]
fn ply_index_out_of_range() {
    let err = read_bad("index_out_of_range.ply");
    assert!(
        matches!(
            err,
            ReadError::IndexOutOfRange {
                format: Format::Ply,
                at: Location::Line(13),
                face: 0,
                index: 3,
                vertex_count: 3
            }
        ),
        "{err}"
    );
}

#[test]
fn negative_binary_ply_index_is_out_of_range_at_the_face_offset() {
    let body = ply_body_offset(&bad_bytes("negative_index.ply"));
    let err = read_bad("negative_index.ply");
    let expected = Location::Offset(body + 3 * 24);
    assert!(
        matches!(
            err,
            ReadError::IndexOutOfRange { format: Format::Ply, index: -2, at, .. } if at == expected
        ),
        "{err}"
    );
}

#[test]
fn nan_obj_coordinate() {
    let err = read_bad("nan_coordinate.obj");
    assert!(
        matches!(
            err,
            ReadError::NonFiniteCoordinate {
                format: Format::Obj,
                at: Location::Line(2),
                vertex: 1,
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn obj_index_zero_is_a_syntax_error() {
    let err = read_bad("zero_index.obj");
    assert!(
        matches!(
            err,
            ReadError::Syntax {
                format: Format::Obj,
                line: 4,
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn obj_face_with_two_corners_is_a_syntax_error() {
    let err = read_bad("two_corner_face.obj");
    assert!(
        matches!(
            err,
            ReadError::Syntax {
                format: Format::Obj,
                line: 3,
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn ply_header_without_end_header_is_truncated() {
    let err = read_bad("unterminated_header.ply");
    assert!(
        matches!(
            err,
            ReadError::Truncated {
                format: Format::Ply,
                at: Location::Line(5),
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn empty_file_is_empty_in_every_format() {
    assert!(matches!(
        read_bad("empty.obj"),
        ReadError::Empty {
            format: Format::Obj
        }
    ));
    for format in FORMATS {
        assert!(
            matches!(read_bytes(b"", format), Err(ReadError::Empty { format: f }) if f == format)
        );
        assert!(matches!(
            read_bytes(b" \r\n\t", format),
            Err(ReadError::Empty { .. })
        ));
    }
}

#[test]
fn garbage_gives_a_specific_error_in_every_format() {
    let garbage = bad_bytes("garbage.bin");
    let obj = read_bytes(&garbage, Format::Obj).unwrap_err();
    assert!(matches!(obj, ReadError::Syntax { line: 1, .. }), "{obj}");
    let ply = read_bytes(&garbage, Format::Ply).unwrap_err();
    assert!(matches!(ply, ReadError::Syntax { line: 1, .. }), "{ply}");
    let off = read_bytes(&garbage, Format::Off).unwrap_err();
    assert!(matches!(off, ReadError::Syntax { .. }), "{off}");
    // 916 bytes after the header: 18 whole records and part of the 19th.
    let stl = read_bytes(&garbage, Format::Stl).unwrap_err();
    assert!(
        matches!(
            stl,
            ReadError::Truncated {
                at: Location::Offset(984),
                ..
            }
        ),
        "{stl}"
    );
    // Unknown extension and no recognizable content.
    assert!(matches!(
        read_bad("garbage.bin"),
        ReadError::UnknownFormat { .. }
    ));
}

#[test]
fn missing_file_is_an_io_error_with_the_path() {
    let err = read_path(bad("does-not-exist.obj")).unwrap_err();
    assert!(matches!(err, ReadError::Io { .. }));
    assert!(err.to_string().contains("does-not-exist.obj"));
}

/// Small valid files to mutate.
fn seeds() -> Vec<(Format, Vec<u8>)> {
    let ply = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\
0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    let tristrips = std::fs::read(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/tristrips_be.ply"),
    )
    .unwrap();
    let mut stl = vec![0u8; 80];
    stl.extend_from_slice(&1u32.to_le_bytes());
    for value in [
        0.0f32, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0,
    ] {
        stl.extend_from_slice(&value.to_le_bytes());
    }
    stl.extend_from_slice(&[0, 0]);
    vec![
        (Format::Obj, b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\nf -3 -2 -1\n".to_vec()),
        (Format::Off, b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n".to_vec()),
        (Format::Ply, ply.to_vec()),
        (Format::Ply, tristrips),
        (Format::Stl, stl),
        (Format::Stl, b"solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n".to_vec()),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        for format in FORMATS {
            let _ = read_bytes(&bytes, format);
        }
    }

    #[test]
    fn mutated_valid_files_never_panic(
        seed in 0usize..6,
        edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..6),
        cut in any::<prop::sample::Index>(),
    ) {
        let (format, mut bytes) = seeds().swap_remove(seed);
        for (at, byte) in edits {
            let i = at.index(bytes.len());
            bytes[i] = byte;
        }
        for len in [bytes.len(), cut.index(bytes.len() + 1)] {
            for f in FORMATS {
                let _ = read_bytes(&bytes[..len], f);
            }
            let _ = read_bytes(&bytes[..len], format);
        }
    }
}
