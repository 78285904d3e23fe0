//! Edge flips on a triangle mesh with a face-per-edge table.

use std::collections::HashMap;

/// An undirected edge `(min, max)`.
pub(crate) type Edge = (u32, u32);

/// A planned edge flip: the two faces on the edge and what they become.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Flip {
    /// Indices of the faces `[a, b, c]` and `[b, a, d]` on the flipped edge `(a, b)`.
    pub old_faces: [u32; 2],
    /// Their replacements `[a, d, c]` and `[d, b, c]`.
    pub new_faces: [[u32; 3]; 2],
}

/// Faces plus, for every undirected edge, the faces using it, kept in sync under flips.
pub(crate) struct FlipMesh {
    faces: Vec<[u32; 3]>,
    edge_faces: HashMap<Edge, Vec<u32>>,
    valence: Vec<usize>,
}

/// `(min(a, b), max(a, b))`.
fn key(a: u32, b: u32) -> Edge {
    (a.min(b), a.max(b))
}

/// `face` rotated so that it starts with the directed side `a → b` or `b → a`, if it has one.
fn starting_with_side(face: [u32; 3], a: u32, b: u32) -> Option<[u32; 3]> {
    (0..3)
        .map(|k| [face[k], face[(k + 1) % 3], face[(k + 2) % 3]])
        .find(|f| key(f[0], f[1]) == key(a, b))
}

impl FlipMesh {
    /// The table of `faces` over `vertex_count` vertices.
    pub(crate) fn new(vertex_count: usize, faces: Vec<[u32; 3]>) -> Self {
        let mut edge_faces: HashMap<Edge, Vec<u32>> = HashMap::new();
        for (f, &[a, b, c]) in faces.iter().enumerate() {
            for (i, j) in [(a, b), (b, c), (c, a)] {
                edge_faces.entry(key(i, j)).or_default().push(f as u32);
            }
        }
        let mut valence = vec![0; vertex_count];
        for &(a, b) in edge_faces.keys() {
            valence[a as usize] += 1;
            valence[b as usize] += 1;
        }
        Self {
            faces,
            edge_faces,
            valence,
        }
    }

    /// All edges, sorted (a deterministic order, independent of hashing).
    pub(crate) fn sorted_edges(&self) -> Vec<Edge> {
        let mut edges: Vec<Edge> = self.edge_faces.keys().copied().collect();
        edges.sort_unstable();
        edges
    }

    /// Number of distinct neighbours of vertex `v`.
    pub(crate) fn valence(&self, v: u32) -> usize {
        self.valence[v as usize]
    }

    /// The flip of `edge`: with `[a, b, c]` and `[b, a, d]` the consistently oriented faces on
    /// the edge, they become `[a, d, c]` and `[d, b, c]`. `None` for a boundary or non-manifold
    /// edge, inconsistent orientation, or when `(c, d)` is already an edge (the flip would
    /// create a duplicate edge).
    pub(crate) fn plan(&self, edge: Edge) -> Option<Flip> {
        let [f1, f2] = self.edge_faces.get(&edge)?.as_slice().try_into().ok()?;
        let [a, b, c] = starting_with_side(self.faces[f1 as usize], edge.0, edge.1)?;
        let [q, p, d] = starting_with_side(self.faces[f2 as usize], edge.0, edge.1)?;
        let consistent = (q, p) == (b, a) && c != d;
        (consistent && !self.edge_faces.contains_key(&key(c, d))).then_some(Flip {
            old_faces: [f1, f2],
            new_faces: [[a, d, c], [d, b, c]],
        })
    }

    /// Applies a flip planned by [`Self::plan`] on the current state: edge `(a, b)` disappears,
    /// `(c, d)` appears, side `(a, d)` moves to the first face and `(b, c)` to the second.
    pub(crate) fn apply(&mut self, flip: Flip) {
        let [f1, f2] = flip.old_faces;
        let [[a, d, c], [_, b, _]] = flip.new_faces;
        self.faces[f1 as usize] = flip.new_faces[0];
        self.faces[f2 as usize] = flip.new_faces[1];
        self.edge_faces.remove(&key(a, b));
        self.edge_faces.insert(key(c, d), vec![f1, f2]);
        self.reassign(key(a, d), f2, f1);
        self.reassign(key(b, c), f1, f2);
        for v in [a, b] {
            self.valence[v as usize] -= 1;
        }
        for v in [c, d] {
            self.valence[v as usize] += 1;
        }
    }

    /// In the face list of `edge`, replaces face `from` by face `to`.
    fn reassign(&mut self, edge: Edge, from: u32, to: u32) {
        let faces = self
            .edge_faces
            .get_mut(&edge)
            .expect("side of a flipped quad");
        for f in faces.iter_mut().filter(|f| **f == from) {
            *f = to;
        }
    }

    /// The faces.
    pub(crate) fn into_faces(self) -> Vec<[u32; 3]> {
        self.faces
    }
}
