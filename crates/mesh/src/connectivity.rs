//! Connectivity of a triangle mesh: cyclically ordered one-rings, boundary loops, components,
//! Euler characteristic.
//!
//! For a vertex `i` with incident faces `[i, a, b]` (each rotated so that `i` comes first), the
//! one-ring `i_1 … i_n` is ordered so that `[i, i_k, i_{k+1}]` is a face (`docs/design.md` §2). An interior
//! vertex has a *closed* fan (`[i, i_n, i_1]` is a face too, n faces); a boundary vertex has an
//! *open* fan of `n − 1` faces that starts and ends on boundary edges: `i → i_1` and `i_n → i`
//! are boundary half-edges (edges with a single face).

use crate::{TriMesh, UnionFind};
use rayon::prelude::*;
use thiserror::Error;

/// Topological problems that prevent ordering the one-rings.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum TopologyError {
    /// An edge is shared by more than two faces.
    #[error("non-manifold edge ({a}, {b}) is shared by {face_count} faces (first: faces {first_faces:?})")]
    NonManifoldEdge {
        /// Smaller vertex index of the edge.
        a: u32,
        /// Larger vertex index of the edge.
        b: u32,
        /// Number of faces sharing it.
        face_count: usize,
        /// Two of those faces.
        first_faces: [u32; 2],
    },
    /// The faces around a vertex form more than one fan (e.g. two cones touching at their tips).
    #[error("non-manifold vertex {vertex}: its faces form {fans} separate fans")]
    NonManifoldVertex {
        /// The vertex.
        vertex: u32,
        /// Number of fans (at least 2).
        fans: usize,
    },
    /// Two faces traverse a shared edge in the same direction.
    #[error("inconsistent orientation: faces {faces:?} both traverse edge {from} -> {to}")]
    InconsistentOrientation {
        /// Start vertex of the doubled half-edge.
        from: u32,
        /// End vertex of the doubled half-edge.
        to: u32,
        /// The two faces.
        faces: [u32; 2],
    },
}

/// Where a vertex sits in the mesh.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VertexKind {
    /// Closed fan: the one-ring is a cycle.
    Interior,
    /// Open fan: the vertex lies on a boundary loop.
    Boundary,
    /// No incident face.
    Isolated,
}

/// The ordered one-ring of one vertex (borrowed from a [`Connectivity`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OneRing<'a> {
    center: u32,
    neighbors: &'a [u32],
    kind: VertexKind,
}

impl<'a> OneRing<'a> {
    /// The vertex this ring belongs to.
    pub fn center(&self) -> u32 {
        self.center
    }
    /// Neighbours `i_1 … i_n`, ordered so that `[i, i_k, i_{k+1}]` is a face.
    pub fn neighbors(&self) -> &'a [u32] {
        self.neighbors
    }
    /// Number of neighbours `n` (the valence).
    pub fn valence(&self) -> usize {
        self.neighbors.len()
    }
    /// Interior, boundary or isolated.
    pub fn kind(&self) -> VertexKind {
        self.kind
    }
    /// `true` for an interior vertex (closed fan).
    pub fn is_closed(&self) -> bool {
        self.kind == VertexKind::Interior
    }
    /// The faces of the fan as `(i_k, i_{k+1})` pairs: `n` for a closed fan, `n − 1` for an open one.
    pub fn fan_edges(&self) -> impl Iterator<Item = (u32, u32)> + 'a {
        let n = self.neighbors.len();
        let count = match self.kind {
            VertexKind::Interior => n,
            _ => n.saturating_sub(1),
        };
        let ring = self.neighbors;
        (0..count).map(move |k| (ring[k], ring[(k + 1) % n]))
    }
}

/// Ordered one-rings, boundary loops and components of a manifold, consistently oriented mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct Connectivity {
    ring_offsets: Vec<u32>,
    ring_neighbors: Vec<u32>,
    kinds: Vec<VertexKind>,
    boundary_loops: Vec<Vec<u32>>,
    face_component: Vec<u32>,
    components: Vec<ComponentInfo>,
    edge_count: usize,
    face_count: usize,
}

/// A half-edge `from → to` of face `face`, the building block of every topology pass here.
#[derive(Debug, Clone, Copy)]
pub(crate) struct HalfEdge {
    pub from: u32,
    pub to: u32,
    pub face: u32,
}

/// All half-edges of `faces`, sorted by undirected edge `(min, max)` then direction then face:
/// each run of equal undirected keys is one edge of the mesh.
pub(crate) fn sorted_half_edges(faces: &[[u32; 3]]) -> Vec<HalfEdge> {
    // A counting sort by the smaller endpoint, then a sort of each (small) bucket by
    // (larger endpoint, from, face): the order of one global sort by the full key, in O(F).
    let n = faces.iter().flatten().max().map_or(0, |&m| m as usize + 1);
    let half_edges = || {
        faces.iter().enumerate().flat_map(|(f, &[a, b, c])| {
            [(a, b), (b, c), (c, a)].map(|(from, to)| HalfEdge {
                from,
                to,
                face: f as u32,
            })
        })
    };
    let mut start = vec![0usize; n + 1];
    for e in half_edges() {
        start[e.from.min(e.to) as usize + 1] += 1;
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut h = vec![
        HalfEdge {
            from: 0,
            to: 0,
            face: 0
        };
        faces.len() * 3
    ];
    for e in half_edges() {
        let slot = &mut fill[e.from.min(e.to) as usize];
        h[*slot] = e;
        *slot += 1;
    }
    sort_buckets(&mut h, &start);
    h
}

/// Sorts every bucket `h[start[v]..start[v + 1]]` by (larger endpoint, from, face), blocks of
/// buckets in parallel (each bucket's order is fixed by its keys, so the result does not depend
/// on the thread count).
fn sort_buckets(h: &mut [HalfEdge], start: &[usize]) {
    /// Buckets (vertices) per parallel work item.
    const BLOCK: usize = 16384;
    let blocks = csr_blocks(h, start.len() - 1, BLOCK, |v| start[v]);
    blocks.into_par_iter().for_each(|(first, block)| {
        let last = (first + BLOCK).min(start.len() - 1);
        let bounds = &start[first..=last];
        for w in bounds.windows(2) {
            block[w[0] - bounds[0]..w[1] - bounds[0]]
                .sort_unstable_by_key(|e| (e.from.max(e.to), e.from, e.face));
        }
    });
}

/// The CSR array `data` of `n` vertices (vertex `v`'s entries from `offset(v)` to
/// `offset(v + 1)`) cut into the entries of blocks of `block` consecutive vertices, each with
/// its first vertex: disjoint slices for per-block parallel work.
fn csr_blocks<T>(
    data: &mut [T],
    n: usize,
    block: usize,
    offset: impl Fn(usize) -> usize,
) -> Vec<(usize, &mut [T])> {
    let mut blocks = Vec::with_capacity(n.div_ceil(block));
    let mut rest = data;
    for first in (0..n).step_by(block) {
        let last = (first + block).min(n);
        let (head, tail) = std::mem::take(&mut rest).split_at_mut(offset(last) - offset(first));
        blocks.push((first, head));
        rest = tail;
    }
    blocks
}

/// Undirected edges `(min, max)` with the number of faces on each, in lexicographic order, from
/// [`sorted_half_edges`] (what [`TriMesh::edges_with_face_counts`] returns).
pub(crate) fn edges_with_face_counts(h: &[HalfEdge]) -> Vec<((u32, u32), usize)> {
    edge_groups(h)
        .map(|g| ((g[0].from.min(g[0].to), g[0].from.max(g[0].to)), g.len()))
        .collect()
}

/// Groups of half-edges sharing one undirected edge.
pub(crate) fn edge_groups(h: &[HalfEdge]) -> impl Iterator<Item = &[HalfEdge]> {
    h.chunk_by(|x, y| x.from.min(x.to) == y.from.min(y.to) && x.from.max(x.to) == y.from.max(y.to))
}

impl Connectivity {
    /// Orders the one-rings of every vertex and finds boundary loops and components.
    ///
    /// Fails on the first non-manifold edge, inconsistently oriented edge or non-manifold vertex
    /// (see [`crate::validate()`] for a list of all problems and [`crate::repair()`] for re-orienting).
    /// Cost: `O(F log F)`; memory: a few words per half-edge.
    pub fn build(mesh: &TriMesh) -> Result<Self, TopologyError> {
        Self::build_with(mesh, &sorted_half_edges(mesh.faces()))
    }

    /// [`Connectivity::build`] with the mesh's [`sorted_half_edges`] already at hand.
    pub(crate) fn build_with(
        mesh: &TriMesh,
        half_edges: &[HalfEdge],
    ) -> Result<Self, TopologyError> {
        let faces = mesh.faces();
        let n = mesh.vertex_count();
        // One pass over the edges: the checks, the count and the boundary successor of every
        // vertex on a boundary edge.
        let mut edge_count = 0;
        let mut boundary_next = vec![u32::MAX; n];
        for group in edge_groups(half_edges) {
            edge_count += 1;
            check_edge_group(group)?;
            if let [h] = group {
                boundary_next[h.from as usize] = h.to;
            }
        }
        let (ring_offsets, ring_neighbors, kinds) = order_one_rings(n, faces)?;
        let boundary_loops = trace_boundary_loops(boundary_next);
        let vertex_component = vertex_components(n, faces);
        let face_component: Vec<u32> = faces
            .iter()
            .map(|f| vertex_component[f[0] as usize])
            .collect();
        let components = component_infos(
            &vertex_component,
            &face_component,
            &ring_offsets,
            &boundary_loops,
        );
        Ok(Self {
            ring_offsets,
            ring_neighbors,
            kinds,
            boundary_loops,
            face_component,
            components,
            edge_count,
            face_count: faces.len(),
        })
    }

    /// Number of vertices (including isolated ones).
    pub fn vertex_count(&self) -> usize {
        self.kinds.len()
    }

    /// The ordered one-ring of vertex `v`.
    pub fn one_ring(&self, v: usize) -> OneRing<'_> {
        let (s, e) = (
            self.ring_offsets[v] as usize,
            self.ring_offsets[v + 1] as usize,
        );
        OneRing {
            center: v as u32,
            neighbors: &self.ring_neighbors[s..e],
            kind: self.kinds[v],
        }
    }

    /// A 64-bit FNV-1a hash of the ordered one-rings and vertex kinds: equal for equal
    /// connectivities, so a structure built on one connectivity can check cheaply (one pass over
    /// the rings) that it is given the same one again.
    pub fn fingerprint(&self) -> u64 {
        const PRIME: u64 = 0x0000_0100_0000_01b3;
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut mix = |x: u64| {
            h ^= x;
            h = h.wrapping_mul(PRIME);
        };
        for &o in &self.ring_offsets {
            mix(u64::from(o));
        }
        for &v in &self.ring_neighbors {
            mix(u64::from(v));
        }
        for k in &self.kinds {
            mix(*k as u64);
        }
        h
    }

    /// `true` for every boundary vertex ([`VertexKind::Boundary`], an open fan): the same mask as
    /// [`TriMesh::boundary_vertex_mask`](crate::TriMesh::boundary_vertex_mask) on a manifold
    /// mesh, read from the kinds instead of sorting the edges again.
    pub fn boundary_vertex_mask(&self) -> Vec<bool> {
        self.kinds
            .iter()
            .map(|k| *k == VertexKind::Boundary)
            .collect()
    }

    /// Interior, boundary or isolated, for every vertex.
    pub fn vertex_kinds(&self) -> &[VertexKind] {
        &self.kinds
    }

    /// Valence (number of neighbours) of every vertex.
    pub fn valences(&self) -> Vec<usize> {
        self.ring_offsets
            .windows(2)
            .map(|w| (w[1] - w[0]) as usize)
            .collect()
    }

    /// Boundary loops, each a cycle of vertices in the direction of its boundary half-edges
    /// (the surface lies to the left, seen from outside).
    pub fn boundary_loops(&self) -> &[Vec<u32>] {
        &self.boundary_loops
    }

    /// Number of unique undirected edges `E`.
    pub fn edge_count(&self) -> usize {
        self.edge_count
    }

    /// Number of connected components (of faces; isolated vertices are not counted).
    pub fn component_count(&self) -> usize {
        self.components.len()
    }

    /// Component index of every face, numbered in order of first appearance.
    pub fn face_components(&self) -> &[u32] {
        &self.face_component
    }

    /// Number of vertices that belong to at least one face.
    pub fn referenced_vertex_count(&self) -> usize {
        self.kinds
            .iter()
            .filter(|k| **k != VertexKind::Isolated)
            .count()
    }

    /// Euler characteristic `χ = V − E + F`, with `V` counting only vertices that belong to a face.
    pub fn euler_characteristic(&self) -> i64 {
        self.referenced_vertex_count() as i64 - self.edge_count as i64 + self.face_count as i64
    }

    /// Per-component counts (vertices, edges, faces, boundary loops), indexed like
    /// [`Connectivity::face_components`].
    pub fn components(&self) -> &[ComponentInfo] {
        &self.components
    }

    /// Total genus `Σ_c g_c` over components, from `χ_c = 2 − 2 g_c − b_c` per component
    /// (`b_c` its boundary loops).
    pub fn genus(&self) -> i64 {
        self.components.iter().map(ComponentInfo::genus).sum()
    }
}

/// Counts of one connected component.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ComponentInfo {
    /// Vertices of the component.
    pub vertices: usize,
    /// Undirected edges of the component.
    pub edges: usize,
    /// Faces of the component.
    pub faces: usize,
    /// Boundary loops of the component.
    pub boundary_loops: usize,
}

impl ComponentInfo {
    /// `χ_c = V_c − E_c + F_c`.
    pub fn euler_characteristic(&self) -> i64 {
        self.vertices as i64 - self.edges as i64 + self.faces as i64
    }
    /// `g_c = (2 − χ_c − b_c) / 2` (orientable surfaces).
    pub fn genus(&self) -> i64 {
        (2 - self.euler_characteristic() - self.boundary_loops as i64) / 2
    }
}

/// Checks one undirected edge's half-edges: at most two faces, opposite directions.
fn check_edge_group(group: &[HalfEdge]) -> Result<(), TopologyError> {
    let e = group[0];
    if group.len() > 2 {
        return Err(TopologyError::NonManifoldEdge {
            a: e.from.min(e.to),
            b: e.from.max(e.to),
            face_count: group.len(),
            first_faces: [group[0].face, group[1].face],
        });
    }
    if group.len() == 2 && group[0].from == group[1].from {
        return Err(TopologyError::InconsistentOrientation {
            from: e.from,
            to: e.to,
            faces: [group[0].face, group[1].face],
        });
    }
    Ok(())
}

/// Per-vertex CSR lists of fan pairs `(a, b)`: face `[i, a, b]` contributes `a → b` to vertex
/// `i`, in face order (vertex `i`'s pairs are `pairs[offsets[i]..offsets[i + 1]]`). Also the
/// link edges of [`crate::validate()`]'s non-manifold vertex test.
pub(crate) fn fan_pairs(n: usize, faces: &[[u32; 3]]) -> (Vec<usize>, Vec<(u32, u32)>) {
    let mut offsets = vec![0usize; n + 1];
    for f in faces {
        for &v in f {
            offsets[v as usize + 1] += 1;
        }
    }
    for i in 0..n {
        offsets[i + 1] += offsets[i];
    }
    let mut fill = offsets.clone();
    let mut pairs = vec![(0u32, 0u32); faces.len() * 3];
    for &[a, b, c] in faces {
        for (i, p, q) in [(a, b, c), (b, c, a), (c, a, b)] {
            let slot = &mut fill[i as usize];
            pairs[*slot] = (p, q);
            *slot += 1;
        }
    }
    (offsets, pairs)
}

/// CSR offsets, ring neighbours and kinds of all vertices.
type OrderedRings = (Vec<u32>, Vec<u32>, Vec<VertexKind>);

/// Orders each vertex's fan into the one-ring of `docs/design.md` §2.
///
/// Requires manifold, consistently oriented edges (checked before), so that within one vertex
/// every neighbour appears at most once as the start and once as the end of a fan pair. A closed
/// fan starts at the neighbour that comes first in face order; an open fan at the neighbour
/// `i_1` that no pair ends in (the boundary half-edge `i → i_1`).
fn order_one_rings(n: usize, faces: &[[u32; 3]]) -> Result<OrderedRings, TopologyError> {
    /// Vertices per parallel work item.
    const BLOCK: usize = 8192;
    let (offsets, mut pairs) = fan_pairs(n, faces);
    // Split the fan pairs at block boundaries so that every block sorts its own fans.
    let blocks = csr_blocks(&mut pairs, n, BLOCK, |v| offsets[v]);
    // Each block orders its fans independently; the blocks are joined in vertex order, so the
    // result (and the first error reported) does not depend on the thread count.
    // Per block: ring lengths (not offsets), rings, kinds.
    let parts: Vec<Result<OrderedRings, TopologyError>> = blocks
        .into_par_iter()
        .map(|(first, block_pairs)| {
            let last = (first + BLOCK).min(n);
            let base = offsets[first];
            let mut lengths = Vec::with_capacity(last - first);
            let mut ring = Vec::with_capacity(block_pairs.len() + (last - first));
            let mut kinds = Vec::with_capacity(last - first);
            let mut ends = Vec::new();
            for v in first..last {
                let (s, e) = (offsets[v] - base, offsets[v + 1] - base);
                let before = ring.len();
                kinds.push(order_fan(
                    v as u32,
                    &mut block_pairs[s..e],
                    &mut ring,
                    &mut ends,
                )?);
                lengths.push((ring.len() - before) as u32);
            }
            Ok((lengths, ring, kinds))
        })
        .collect();
    let mut ring_offsets = Vec::with_capacity(n + 1);
    ring_offsets.push(0u32);
    let mut ring = Vec::with_capacity(pairs.len() + n);
    let mut kinds = Vec::with_capacity(n);
    for part in parts {
        let (lengths, block_ring, block_kinds) = part?;
        for len in lengths {
            ring_offsets.push(ring_offsets.last().copied().unwrap_or(0) + len);
        }
        ring.extend_from_slice(&block_ring);
        kinds.extend_from_slice(&block_kinds);
    }
    Ok((ring_offsets, ring, kinds))
}

/// Fans up to this many pairs are searched linearly, longer ones sorted (see [`order_fan`]).
const LINEAR_FAN: usize = 16;

/// Orders one vertex's fan pairs, appending the ring to `ring` (`ends`: scratch space).
fn order_fan(
    v: u32,
    fan: &mut [(u32, u32)],
    ring: &mut Vec<u32>,
    ends: &mut Vec<u32>,
) -> Result<VertexKind, TopologyError> {
    if fan.is_empty() {
        return Ok(VertexKind::Isolated);
    }
    let first_in_face_order = fan[0].0;
    // Manifold, consistently oriented edges (checked before) make every start and every end
    // unique within the fan, so a linear scan finds what a binary search of the sorted fan
    // finds; for small fans it is the faster of the two, and the fan stays in face order.
    let small = fan.len() <= LINEAR_FAN;
    if !small {
        fan.sort_unstable();
        ends.clear();
        ends.extend(fan.iter().map(|p| p.1));
        ends.sort_unstable();
    }
    let fan = &*fan;
    let next = |a: u32| -> Option<u32> {
        if small {
            fan.iter().find(|p| p.0 == a).map(|p| p.1)
        } else {
            fan.binary_search_by_key(&a, |p| p.0).ok().map(|k| fan[k].1)
        }
    };
    let is_end = |a: u32| {
        if small {
            fan.iter().any(|p| p.1 == a)
        } else {
            ends.binary_search(&a).is_ok()
        }
    };
    // Starts in sorted order either way (the first one is the boundary start).
    let mut starts = fan.iter().map(|p| p.0).filter(|&a| !is_end(a));
    let first_start = if small {
        starts.clone().min()
    } else {
        starts.next()
    };
    let other_starts = if small {
        starts.count().saturating_sub(1)
    } else {
        starts.count()
    };
    let non_manifold = |fans| TopologyError::NonManifoldVertex { vertex: v, fans };
    if other_starts > 0 {
        return Err(non_manifold(1 + other_starts));
    }
    let (start, kind) = match first_start {
        Some(s) => (s, VertexKind::Boundary),
        None => (first_in_face_order, VertexKind::Interior),
    };
    let begin = ring.len();
    ring.push(start);
    let mut current = start;
    let mut steps = 0;
    while let Some(b) = next(current) {
        steps += 1;
        if b == start || steps > fan.len() {
            break;
        }
        ring.push(b);
        current = b;
    }
    let expected = match kind {
        VertexKind::Interior => fan.len(),
        _ => fan.len() + 1,
    };
    if ring.len() - begin != expected {
        ring.truncate(begin);
        let mut sorted = fan.to_vec();
        sorted.sort_unstable();
        return Err(non_manifold(count_fans(&sorted)));
    }
    Ok(kind)
}

/// Number of separate fans in a vertex's sorted fan pairs (open chains plus closed cycles).
fn count_fans(fan: &[(u32, u32)]) -> usize {
    let mut used = vec![false; fan.len()];
    let index_of = |a: u32| fan.binary_search_by_key(&a, |p| p.0).ok();
    let ends: std::collections::HashSet<u32> = fan.iter().map(|p| p.1).collect();
    let walk = |k0: usize, used: &mut Vec<bool>| {
        let mut k = Some(k0);
        while let Some(i) = k.filter(|&i| !used[i]) {
            used[i] = true;
            k = index_of(fan[i].1);
        }
    };
    let mut fans = 0;
    for (k, pair) in fan.iter().enumerate() {
        if !ends.contains(&pair.0) {
            walk(k, &mut used);
            fans += 1;
        }
    }
    for k in 0..fan.len() {
        if !used[k] {
            walk(k, &mut used);
            fans += 1;
        }
    }
    fans
}

/// Boundary loops: cycles of half-edges without a twin, followed head to tail; `next[v]` is
/// the head of the boundary half-edge leaving `v` (`u32::MAX` for none), consumed on the way.
fn trace_boundary_loops(mut next: Vec<u32>) -> Vec<Vec<u32>> {
    let mut loops = Vec::new();
    for start in 0..next.len() {
        if next[start] == u32::MAX {
            continue;
        }
        let mut l = vec![start as u32];
        let mut v = std::mem::replace(&mut next[start], u32::MAX);
        while v as usize != start && v != u32::MAX {
            l.push(v);
            v = std::mem::replace(&mut next[v as usize], u32::MAX);
        }
        loops.push(l);
    }
    loops
}

/// Component index of every vertex (union–find over face corners), numbered in order of the
/// first face that touches the component; isolated vertices get `u32::MAX`. Works on any mesh,
/// manifold or not.
pub fn vertex_components(n: usize, faces: &[[u32; 3]]) -> Vec<u32> {
    let mut sets = UnionFind::new(n);
    for &[a, b, c] in faces {
        sets.union(a, b);
        sets.union(a, c);
    }
    let mut root_label = vec![u32::MAX; n];
    let mut count = 0u32;
    for f in faces {
        let r = sets.find(f[0]) as usize;
        if root_label[r] == u32::MAX {
            root_label[r] = count;
            count += 1;
        }
    }
    let mut label = vec![u32::MAX; n];
    for f in faces {
        for &v in f {
            label[v as usize] = root_label[sets.find(v) as usize];
        }
    }
    label
}

/// Vertex, edge, face and boundary-loop counts per component. Edges come from the one-rings
/// (CSR offsets `ring_offsets`): on a manifold mesh every edge is in the rings of both its
/// ends exactly once, so a component has half its vertices' ring lengths.
fn component_infos(
    vertex_component: &[u32],
    face_component: &[u32],
    ring_offsets: &[u32],
    boundary_loops: &[Vec<u32>],
) -> Vec<ComponentInfo> {
    let m = face_component
        .iter()
        .map(|&c| c as usize + 1)
        .max()
        .unwrap_or(0);
    let mut info = vec![ComponentInfo::default(); m];
    let mut ring_ends = vec![0usize; m];
    for (v, &c) in vertex_component.iter().enumerate() {
        if c != u32::MAX {
            info[c as usize].vertices += 1;
            ring_ends[c as usize] += (ring_offsets[v + 1] - ring_offsets[v]) as usize;
        }
    }
    for (i, ends) in info.iter_mut().zip(ring_ends) {
        i.edges = ends / 2;
    }
    for &c in face_component {
        info[c as usize].faces += 1;
    }
    for l in boundary_loops {
        info[vertex_component[l[0] as usize] as usize].boundary_loops += 1;
    }
    info
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_meshes::{bowtie, tetrahedron};
    use std::collections::HashSet;

    /// A `n × n` grid of quads on the unit square, each split along the same diagonal.
    pub(crate) fn grid(n: u32) -> TriMesh {
        let mut v = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                v.push([i as f64 / n as f64, j as f64 / n as f64, 0.0]);
            }
        }
        let id = |i: u32, j: u32| j * (n + 1) + i;
        let mut f = Vec::new();
        for j in 0..n {
            for i in 0..n {
                f.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                f.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        TriMesh::new(v, f).unwrap()
    }

    /// A torus grid with `m × n` vertices (valence 6 everywhere).
    fn torus(m: u32, n: u32) -> TriMesh {
        let mut v = Vec::new();
        for j in 0..n {
            for i in 0..m {
                let (u, w) = (
                    std::f64::consts::TAU * i as f64 / m as f64,
                    std::f64::consts::TAU * j as f64 / n as f64,
                );
                let r = 2.0 + w.cos();
                v.push([r * u.cos(), r * u.sin(), w.sin()]);
            }
        }
        let id = |i: u32, j: u32| (j % n) * m + (i % m);
        let mut f = Vec::new();
        for j in 0..n {
            for i in 0..m {
                f.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                f.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        TriMesh::new(v, f).unwrap()
    }

    /// Every consecutive ring pair is a face with the right orientation; open fans start and end
    /// on boundary edges.
    pub(crate) fn assert_rings_consistent(mesh: &TriMesh, conn: &Connectivity) {
        let mut directed = HashSet::new();
        for &[a, b, c] in mesh.faces() {
            directed.insert((a, b, c));
            directed.insert((b, c, a));
            directed.insert((c, a, b));
        }
        let boundary_edge = |a: u32, b: u32| {
            let has = |x: u32, y: u32| {
                mesh.faces()
                    .iter()
                    .any(|f| (0..3).any(|k| f[k] == x && f[(k + 1) % 3] == y))
            };
            has(a, b) != has(b, a)
        };
        for v in 0..mesh.vertex_count() {
            let ring = conn.one_ring(v);
            let mut count = 0;
            for (a, b) in ring.fan_edges() {
                assert!(
                    directed.contains(&(v as u32, a, b)),
                    "vertex {v}: ({a},{b})"
                );
                count += 1;
            }
            let incident = mesh
                .faces()
                .iter()
                .filter(|f| f.contains(&(v as u32)))
                .count();
            assert_eq!(count, incident, "vertex {v} fan covers all incident faces");
            if ring.kind() == VertexKind::Boundary {
                let nb = ring.neighbors();
                assert!(boundary_edge(v as u32, nb[0]));
                assert!(boundary_edge(v as u32, *nb.last().unwrap()));
            }
        }
    }

    #[test]
    fn tetrahedron_is_closed_genus_zero() {
        let m = tetrahedron();
        let c = Connectivity::build(&m).unwrap();
        assert_eq!(c.euler_characteristic(), 2);
        assert_eq!(c.genus(), 0);
        assert_eq!(c.edge_count(), 6);
        assert!(c.boundary_loops().is_empty());
        assert!(c.vertex_kinds().iter().all(|k| *k == VertexKind::Interior));
        assert_rings_consistent(&m, &c);
    }

    #[test]
    fn grid_has_one_boundary_loop_and_open_fans() {
        let m = grid(4);
        let c = Connectivity::build(&m).unwrap();
        assert_eq!(c.boundary_loops().len(), 1);
        assert_eq!(c.boundary_loops()[0].len(), 16);
        assert_eq!(c.euler_characteristic(), 1);
        assert_eq!(c.genus(), 0);
        assert_eq!(c.one_ring(0).kind(), VertexKind::Boundary);
        // Corner 0 has faces [0,1,6] and [0,6,5]: open fan 1, 6, 5.
        assert_eq!(c.one_ring(0).neighbors(), &[1, 6, 5]);
        assert_eq!(c.one_ring(12).valence(), 6);
        assert!(c.one_ring(12).is_closed());
        assert_rings_consistent(&m, &c);
    }

    #[test]
    fn boundary_loop_follows_face_orientation() {
        let m = grid(2);
        let c = Connectivity::build(&m).unwrap();
        let l = &c.boundary_loops()[0];
        // The surface lies to the left: the loop around the CCW square runs 0 → 1 → 2 → 5 …
        let p = l.iter().position(|&v| v == 0).unwrap();
        assert_eq!(l[(p + 1) % l.len()], 1);
    }

    #[test]
    fn torus_has_genus_one() {
        let m = torus(8, 6);
        let c = Connectivity::build(&m).unwrap();
        assert_eq!(c.euler_characteristic(), 0);
        assert_eq!(c.genus(), 1);
        assert!(c.valences().iter().all(|&k| k == 6));
        assert_rings_consistent(&m, &c);
    }

    #[test]
    fn two_components_are_counted() {
        let t = tetrahedron();
        let (mut v, mut f) = t.clone().into_parts();
        let (v2, f2) = t.into_parts();
        v.extend(v2.iter().map(|p| [p[0] + 3.0, p[1], p[2]]));
        f.extend(f2.iter().map(|x| x.map(|i| i + 4)));
        let c = Connectivity::build(&TriMesh::new(v, f).unwrap()).unwrap();
        assert_eq!(c.component_count(), 2);
        assert_eq!(c.euler_characteristic(), 4);
        assert_eq!(c.genus(), 0);
        assert_eq!(c.face_components(), &[0, 0, 0, 0, 1, 1, 1, 1]);
    }

    #[test]
    fn non_manifold_edge_is_rejected() {
        let v = vec![
            [0.0; 3],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let f = vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]];
        let err = Connectivity::build(&TriMesh::new(v, f).unwrap()).unwrap_err();
        assert!(matches!(
            err,
            TopologyError::NonManifoldEdge {
                a: 0,
                b: 1,
                face_count: 3,
                ..
            }
        ));
    }

    #[test]
    fn bowtie_vertex_is_rejected() {
        let err = Connectivity::build(&bowtie()).unwrap_err();
        assert_eq!(err, TopologyError::NonManifoldVertex { vertex: 0, fans: 2 });
    }

    /// A bipyramid: apexes 0 (top) and 1 (bottom) over a ring `2 … k+1`; with `open`, the
    /// bottom fan is left out (a disk around the top apex).
    fn bipyramid(k: u32, open: bool) -> TriMesh {
        let mut v = vec![[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]];
        for i in 0..k {
            let t = std::f64::consts::TAU * f64::from(i) / f64::from(k);
            v.push([t.cos(), t.sin(), 0.0]);
        }
        let r = |i: u32| 2 + i % k;
        let mut f: Vec<[u32; 3]> = (0..k).map(|i| [0, r(i), r(i + 1)]).collect();
        if !open {
            f.extend((0..k).map(|i| [1, r(i + 1), r(i)]));
        }
        TriMesh::new(v, f).unwrap()
    }

    #[test]
    fn small_and_large_fans_are_ordered_alike() {
        // Fans up to LINEAR_FAN pairs are scanned, longer ones sorted: both give the ring in
        // fan order from the same start, and the same errors.
        for k in [3, 6, LINEAR_FAN as u32, LINEAR_FAN as u32 + 1, 40] {
            let closed = bipyramid(k, false);
            let conn = Connectivity::build(&closed).unwrap();
            assert_rings_consistent(&closed, &conn);
            let top: Vec<u32> = (0..k).map(|i| 2 + i).collect();
            assert_eq!(conn.one_ring(0).neighbors(), &top[..], "k = {k}");
            let bottom: Vec<u32> = (0..k).map(|j| 2 + (1 + k - j) % k).collect();
            assert_eq!(conn.one_ring(1).neighbors(), &bottom[..], "k = {k}");
            // A closed fan starts at its first pair in face order: rotating the faces moves
            // the start.
            let (v, mut f) = bipyramid(k, true).into_parts();
            f.rotate_left(2);
            let conn = Connectivity::build(&TriMesh::new(v, f).unwrap()).unwrap();
            assert_eq!(conn.one_ring(0).kind(), VertexKind::Interior, "k = {k}");
            assert_eq!(conn.one_ring(0).neighbors()[0], 2 + 2 % k, "k = {k}");
            // An open fan starts at its boundary neighbour.
            let disk = bipyramid(k, true);
            let mut f = disk.faces().to_vec();
            f.remove(1);
            let disk = TriMesh::new(disk.positions().to_vec(), f).unwrap();
            let conn = Connectivity::build(&disk).unwrap();
            assert_eq!(conn.one_ring(0).kind(), VertexKind::Boundary);
            assert_eq!(conn.one_ring(0).neighbors()[0], 2 + 2, "k = {k}");
            assert_eq!(conn.one_ring(0).valence(), k as usize, "k = {k}");
            // Two such disks sharing the apex: two fans.
            let (mut v, mut f) = disk.into_parts();
            let shift = v.len() as u32 - 1;
            let copies: Vec<[f64; 3]> = v[2..].iter().map(|&[x, y, z]| [x + 3.0, y, z]).collect();
            v.extend(copies);
            let second: Vec<[u32; 3]> = f
                .iter()
                .map(|t| t.map(|i| if i == 0 { 0 } else { i + shift - 1 }))
                .collect();
            f.extend(second);
            let err = Connectivity::build(&TriMesh::new(v, f).unwrap()).unwrap_err();
            assert_eq!(
                err,
                TopologyError::NonManifoldVertex { vertex: 0, fans: 2 },
                "k = {k}"
            );
        }
    }

    #[test]
    fn connectivity_does_not_depend_on_the_thread_count() {
        // 40962 vertices (several blocks of the parallel bucket sorts and ring ordering), with
        // a face removed so that there are boundary fans and a boundary loop.
        let sphere = crate::shapes::icosphere(6, 1.0);
        let (v, mut f) = sphere.into_parts();
        f.remove(100);
        let mesh = TriMesh::new(v, f).unwrap();
        let build = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| Connectivity::build(&mesh).unwrap())
        };
        let one = build(1);
        assert_eq!(one.boundary_loops().len(), 1);
        for threads in [2, 5] {
            assert_eq!(build(threads), one, "{threads} threads");
        }
    }

    #[test]
    fn double_cone_tip_is_rejected() {
        // Two closed fans around vertex 0 (two tetrahedra glued at a vertex).
        let t = tetrahedron();
        let (mut v, mut f) = t.clone().into_parts();
        v.extend([[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]]);
        f.extend([[0, 5, 4], [0, 4, 6], [0, 6, 5], [4, 5, 6]]);
        let err = Connectivity::build(&TriMesh::new(v, f).unwrap()).unwrap_err();
        assert_eq!(err, TopologyError::NonManifoldVertex { vertex: 0, fans: 2 });
    }

    #[test]
    fn flipped_face_is_rejected() {
        let (v, mut f) = tetrahedron().into_parts();
        f[3] = [1, 3, 2];
        let err = Connectivity::build(&TriMesh::new(v, f).unwrap()).unwrap_err();
        assert!(matches!(err, TopologyError::InconsistentOrientation { .. }));
    }

    #[test]
    fn isolated_vertex_has_empty_ring() {
        let (mut v, f) = tetrahedron().into_parts();
        v.push([5.0, 5.0, 5.0]);
        let c = Connectivity::build(&TriMesh::new(v, f).unwrap()).unwrap();
        assert_eq!(c.one_ring(4).kind(), VertexKind::Isolated);
        assert_eq!(c.one_ring(4).valence(), 0);
        assert_eq!(c.euler_characteristic(), 2);
        assert_eq!(c.referenced_vertex_count(), 4);
    }

    #[test]
    fn single_triangle() {
        let v = vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let m = TriMesh::new(v, vec![[0, 1, 2]]).unwrap();
        let c = Connectivity::build(&m).unwrap();
        assert_eq!(c.one_ring(0).neighbors(), &[1, 2]);
        assert_eq!(c.boundary_loops(), &[vec![0, 1, 2]]);
        assert_eq!(c.euler_characteristic(), 1);
        assert_rings_consistent(&m, &c);
    }
}
