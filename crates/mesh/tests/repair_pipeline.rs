//! [`quadfit_mesh::repair_for_connectivity`], the pipeline of `quadfit ... --repair`: it makes
//! the meshes of `tests/data/topology` buildable without renumbering their vertices, reports
//! what it changed, and refuses a Möbius strip with a typed error.

use quadfit_mesh::{io, repair_for_connectivity, Connectivity, RepairError};
use std::path::PathBuf;

fn topology(name: &str) -> quadfit_mesh::TriMesh {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/topology")
        .join(name);
    io::read_path(&path).unwrap().mesh
}

#[test]
fn non_manifold_and_flipped_meshes_become_buildable_with_their_vertex_numbering() {
    for (name, cut_edges, flipped) in [
        ("nonmanifold_edge.obj", 1, None),
        ("flipped_face.obj", 0, Some(1)),
    ] {
        let mesh = topology(name);
        assert!(
            Connectivity::build(&mesh).is_err(),
            "{name} is broken as it is"
        );
        let r = repair_for_connectivity(&mesh).unwrap();
        assert!(Connectivity::build(&r.mesh).is_ok(), "{name}");
        assert_eq!(r.changes.cut_edges, cut_edges, "{name}");
        if let Some(f) = flipped {
            assert_eq!(r.changes.flipped_faces, f, "{name}");
        }
        let n = mesh.vertex_count();
        assert_eq!(
            &r.mesh.positions()[..n],
            mesh.positions(),
            "{name}: vertices kept in place"
        );
        assert!(r.original[..n]
            .iter()
            .enumerate()
            .all(|(i, &o)| o as usize == i));
        assert!(!r.changes.phrases().is_empty(), "{name}");
    }
}

#[test]
fn a_mobius_strip_is_a_typed_error() {
    let err = repair_for_connectivity(&topology("mobius.obj")).unwrap_err();
    assert!(matches!(err, RepairError::NonOrientable(_)), "{err:?}");
    assert!(!err.to_string().is_empty());
}
