//! One-ring ordering on closed and open meshes: for every vertex, consecutive neighbours form a
//! face with the right orientation, the fan covers every incident face, and open fans start and
//! end on boundary edges.

use quadfit_mesh::shapes::{
    graph_grid, icosphere, torus_grid, valence_irregular, GraphSurface, IrregularOptions, Torus,
};
use quadfit_mesh::{io, Connectivity, TopologyError, TriMesh, VertexKind};
use std::collections::{HashMap, HashSet};
use std::path::Path;

fn check_rings(mesh: &TriMesh) -> Connectivity {
    let conn = Connectivity::build(mesh).expect("manifold, consistently oriented");
    let mut directed = HashSet::new();
    let mut half_edge_count: HashMap<(u32, u32), usize> = HashMap::new();
    let mut incident = vec![0usize; mesh.vertex_count()];
    for &[a, b, c] in mesh.faces() {
        for (x, y, z) in [(a, b, c), (b, c, a), (c, a, b)] {
            directed.insert((x, y, z));
            *half_edge_count.entry((x, y)).or_default() += 1;
            incident[x as usize] += 1;
        }
    }
    let is_boundary_edge = |a: u32, b: u32| {
        half_edge_count.contains_key(&(a, b)) != half_edge_count.contains_key(&(b, a))
    };
    for (v, &incident_faces) in incident.iter().enumerate() {
        let ring = conn.one_ring(v);
        let fan: Vec<(u32, u32)> = ring.fan_edges().collect();
        assert_eq!(fan.len(), incident_faces, "vertex {v}");
        for (a, b) in fan {
            assert!(
                directed.contains(&(v as u32, a, b)),
                "vertex {v}: [{v}, {a}, {b}] is not a face"
            );
        }
        match ring.kind() {
            VertexKind::Boundary => {
                let n = ring.neighbors();
                assert!(
                    is_boundary_edge(v as u32, n[0]) && is_boundary_edge(v as u32, n[n.len() - 1])
                );
            }
            VertexKind::Interior => {
                assert!(ring
                    .neighbors()
                    .iter()
                    .all(|&n| !is_boundary_edge(v as u32, n)));
            }
            VertexKind::Isolated => assert_eq!(incident_faces, 0),
        }
    }
    conn
}

#[test]
fn closed_families() {
    let ico = check_rings(&icosphere(3, 1.0));
    assert_eq!((ico.euler_characteristic(), ico.genus()), (2, 0));
    let torus = check_rings(&torus_grid(24, 12, 1.0, 0.4));
    assert_eq!(torus.genus(), 1);
    let t = Torus {
        major: 1.0,
        minor: 0.4,
    };
    let irregular = valence_irregular(
        &torus_grid(32, 16, 1.0, 0.4),
        &t,
        3,
        &IrregularOptions::default(),
    );
    let c = check_rings(&irregular);
    assert_eq!(c.genus(), 1);
    let v = c.valences();
    assert!(v.iter().min() <= Some(&3) && v.iter().max() >= Some(&9));
}

#[test]
fn open_patch() {
    let c = check_rings(&graph_grid(8, &GraphSurface::default()));
    assert_eq!(c.boundary_loops().len(), 1);
    assert_eq!(c.boundary_loops()[0].len(), 32);
}

#[test]
fn bundled_suzanne() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/suzanne.obj");
    let mesh = io::read_path(&path).unwrap().mesh;
    // Suzanne repeats one face and has a third face on edge (70, 138): non-manifold. The error
    // names the edge.
    match Connectivity::build(&mesh) {
        Err(TopologyError::NonManifoldEdge { a: 70, b: 138, .. }) => {}
        other => panic!("expected the non-manifold edge (70, 138), got {other:?}"),
    }
}

#[test]
fn icosphere_with_open_hole() {
    let mesh = icosphere(2, 1.0);
    let (v, mut f) = mesh.into_parts();
    f.truncate(f.len() - 3);
    let c = check_rings(&TriMesh::new(v, f).unwrap());
    assert_eq!(c.boundary_loops().len(), 1);
    assert!(!c.boundary_loops().is_empty());
}

#[test]
/// The manifold ones; beetle (non-manifold edges), cow (one non-manifold vertex) and teapot
/// (non-manifold vertices) are refused by `Connectivity::build` with the element named.
fn shared_meshes_that_are_manifold() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/meshes");
    if !dir.exists() {
        eprintln!("skipping: {} not found", dir.display());
        return;
    }
    for name in ["spot", "rocker-arm", "fandisk", "woody"] {
        let mesh = io::read_path(dir.join(format!("{name}.obj"))).unwrap().mesh;
        let c = check_rings(&mesh);
        if name == "rocker-arm" {
            assert_eq!(c.genus(), 1);
        }
    }
}

/// The connectivity's boundary mask (from the vertex kinds) equals the mesh's (from the edges).
#[test]
fn connectivity_and_mesh_boundary_masks_agree() {
    let patch = graph_grid(6, &GraphSurface::default());
    for mesh in [patch, icosphere(1, 1.0)] {
        let conn = Connectivity::build(&mesh).unwrap();
        assert_eq!(conn.boundary_vertex_mask(), mesh.boundary_vertex_mask());
    }
}
