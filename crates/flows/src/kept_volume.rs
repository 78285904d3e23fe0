//! The volumes surface diffusion keeps (`docs/design.md` 4.4): one per connected component whose
//! volume is defined, each kept separately.
//!
//! A component's signed volume is `V_c = Σ_{f ∈ c} x_a · (x_b × x_c) / 6`. It is kept when the
//! component is closed or when every one of its boundary vertices is fixed: then `V_c` changes
//! only by the volume the free vertices sweep, whatever the origin, and no material crosses the
//! held boundary (the no-flux condition of surface diffusion). A component with a free boundary
//! vertex keeps no volume. Components share no vertex, so the constraints `a_cᵀ s = 0`
//! (`a_c = ∂V_c/∂s`, supported on component `c`) are independent and each is projected out on
//! its own.

use crate::surface::volume_gradient_at;
use quadfit_mesh::{Connectivity, TriMesh, Vec3};

/// Marks a vertex or face whose component keeps no volume.
const NOT_KEPT: u32 = u32::MAX;

/// The kept volumes of a mesh, by component.
#[derive(Debug, Clone)]
pub(crate) struct KeptVolumes {
    /// Kept-component index of every vertex, or [`NOT_KEPT`] (N).
    vertex_component: Vec<u32>,
    /// Kept-component index of every face, or [`NOT_KEPT`] (M).
    face_component: Vec<u32>,
    /// `true` for the vertices that move (N).
    free: Vec<bool>,
    /// The initial volume of every kept component (C).
    initial: Vec<f64>,
}

impl KeptVolumes {
    /// The components of `mesh` whose volume is kept (closed, or every boundary vertex in
    /// `fixed`, and at least one free vertex) with their current volumes; `None` when there is
    /// none.
    pub(crate) fn new(mesh: &TriMesh, conn: &Connectivity, fixed: &[bool]) -> Option<Self> {
        let faces = mesh.faces();
        let components = conn.component_count();
        let boundary = conn.boundary_vertex_mask();
        let mut keeps = vec![true; components];
        let mut moves = vec![false; components];
        for (f, &c) in faces.iter().zip(conn.face_components()) {
            for &v in f {
                let v = v as usize;
                keeps[c as usize] &= !boundary[v] || fixed[v];
                moves[c as usize] |= !fixed[v];
            }
        }
        let mut kept_index = vec![NOT_KEPT; components];
        let mut count = 0u32;
        for c in 0..components {
            if keeps[c] && moves[c] {
                kept_index[c] = count;
                count += 1;
            }
        }
        if count == 0 {
            return None;
        }
        let face_component: Vec<u32> = conn
            .face_components()
            .iter()
            .map(|&c| kept_index[c as usize])
            .collect();
        let mut vertex_component = vec![NOT_KEPT; mesh.vertex_count()];
        for (f, &c) in faces.iter().zip(&face_component) {
            for &v in f {
                vertex_component[v as usize] = c;
            }
        }
        let mut kept = Self {
            vertex_component,
            face_component,
            free: fixed.iter().map(|&f| !f).collect(),
            initial: vec![0.0; count as usize],
        };
        kept.initial = kept.volumes(mesh.positions(), faces);
        Some(kept)
    }

    /// Number of kept components.
    pub(crate) fn len(&self) -> usize {
        self.initial.len()
    }

    /// `V_c` of every kept component at `positions` (C).
    pub(crate) fn volumes(&self, positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Vec<f64> {
        let mut v = vec![0.0; self.len()];
        for (f, &c) in faces.iter().zip(&self.face_component) {
            if c != NOT_KEPT {
                let [a, b, d] = f.map(|k| Vec3::from(positions[k as usize]));
                v[c as usize] += a.dot(b.cross(d)) / 6.0;
            }
        }
        v
    }

    /// `a` with the entries of vertices in no kept component set to zero: the stacked
    /// constraint rows `a_c`, one per component (N).
    pub(crate) fn restrict(&self, a: &[f64]) -> Vec<f64> {
        a.iter()
            .zip(&self.vertex_component)
            .map(|(&x, &c)| if c == NOT_KEPT { 0.0 } else { x })
            .collect()
    }

    /// `Σ_{j ∈ c} x_j y_j w_j` for every kept component `c` (C).
    fn dots(&self, x: &[f64], y: &[f64], w: impl Fn(usize) -> f64) -> Vec<f64> {
        let mut sums = vec![0.0; self.len()];
        for (k, &c) in self.vertex_component.iter().enumerate() {
            if c != NOT_KEPT {
                sums[c as usize] += x[k] * y[k] * w(k);
            }
        }
        sums
    }

    /// `g − Σ_c (gᵀA⁻¹a_c / a_cᵀA⁻¹a_c) a_c`: the part of a gradient along every constraint
    /// `a_cᵀs = 0` (its steepest descent `−A⁻¹(·)` then satisfies them).
    pub(crate) fn project_out_gradient(&self, g: &[f64], a: &[f64], areas: &[f64]) -> Vec<f64> {
        let inverse_area = |k: usize| 1.0 / areas[k].max(f64::MIN_POSITIVE);
        let (ga, aa) = (self.dots(g, a, inverse_area), self.dots(a, a, inverse_area));
        let coefficients: Vec<f64> = ga
            .iter()
            .zip(&aa)
            .map(|(ga, aa)| if *aa > 0.0 { ga / aa } else { 0.0 })
            .collect();
        (0..g.len())
            .map(|k| match self.vertex_component[k] {
                NOT_KEPT => g[k],
                c => g[k] - coefficients[c as usize] * a[k],
            })
            .collect()
    }

    /// `s − Σ_c (a_cᵀs / a_cᵀA⁻¹a_c) A⁻¹a_c`: the diag(A)-orthogonal projection of a step onto
    /// every `a_cᵀs = 0`.
    pub(crate) fn project_out_step(&self, s: &[f64], a: &[f64], areas: &[f64]) -> Vec<f64> {
        let inverse_area = |k: usize| 1.0 / areas[k].max(f64::MIN_POSITIVE);
        let (sa, aa) = (self.dots(s, a, |_| 1.0), self.dots(a, a, inverse_area));
        (0..s.len())
            .map(|k| match self.vertex_component[k] {
                c if c != NOT_KEPT && aa[c as usize] > 0.0 => {
                    let c = c as usize;
                    s[k] - sa[c] / aa[c] * a[k] * inverse_area(k)
                }
                _ => s[k],
            })
            .collect()
    }

    /// Moves the free vertices of every kept component by `c ∇V_c`, one `c` per component, so
    /// that its volume is the initial one again (two Newton steps: `V(x + c∇V) ≈ V + c|∇V|²`
    /// over the free vertices); `None` if a position is not finite or a component's gradient
    /// vanishes or is not finite.
    pub(crate) fn restore(&self, positions: &mut [[f64; 3]], faces: &[[u32; 3]]) -> Option<()> {
        for _ in 0..2 {
            if positions.iter().flatten().any(|x| !x.is_finite()) {
                return None;
            }
            let gv = volume_gradient_at(positions, faces);
            let mut norm2 = vec![0.0; self.len()];
            for (k, &c) in self.vertex_component.iter().enumerate() {
                if c != NOT_KEPT && self.free[k] {
                    norm2[c as usize] += gv[k].dot(gv[k]);
                }
            }
            if norm2.iter().any(|n| n.is_nan() || *n <= 0.0) {
                return None;
            }
            let shifts: Vec<f64> = self
                .volumes(positions, faces)
                .iter()
                .zip(&self.initial)
                .zip(&norm2)
                .map(|((v, v0), n)| (v0 - v) / n)
                .collect();
            for (k, p) in positions.iter_mut().enumerate() {
                let c = self.vertex_component[k];
                if c != NOT_KEPT && self.free[k] {
                    for (x, gk) in p.iter_mut().zip(gv[k].0) {
                        *x += shifts[c as usize] * gk;
                    }
                }
            }
        }
        Some(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadfit_mesh::shapes::icosphere;

    /// Two unit icospheres, the second shifted by `offset` along x.
    fn two_spheres(offset: f64) -> TriMesh {
        let a = icosphere(2, 1.0);
        let n = a.vertex_count() as u32;
        let mut positions = a.positions().to_vec();
        positions.extend(a.positions().iter().map(|p| [p[0] + offset, p[1], p[2]]));
        let mut faces = a.faces().to_vec();
        faces.extend(a.faces().iter().map(|f| f.map(|v| v + n)));
        TriMesh::new(positions, faces).unwrap()
    }

    /// [`two_spheres`] 3 apart, nothing fixed, and its kept volumes.
    fn two_spheres_kept() -> (TriMesh, KeptVolumes) {
        let mesh = two_spheres(3.0);
        let conn = Connectivity::build(&mesh).unwrap();
        let kept = KeptVolumes::new(&mesh, &conn, &vec![false; mesh.vertex_count()]).unwrap();
        (mesh, kept)
    }

    #[test]
    fn every_closed_component_keeps_its_own_volume() {
        let (mesh, kept) = two_spheres_kept();
        assert_eq!(kept.len(), 2);
        // Shrink the first sphere by 0.1 % and grow the second by 0.1 %: the total volume barely
        // changes, each component's does.
        let n = mesh.vertex_count() / 2;
        let mut p: Vec<[f64; 3]> = mesh
            .positions()
            .iter()
            .enumerate()
            .map(|(k, x)| {
                let (s, c) = if k < n { (0.999, 0.0) } else { (1.001, 3.0) };
                [c + s * (x[0] - c), s * x[1], s * x[2]]
            })
            .collect();
        kept.restore(&mut p, mesh.faces()).unwrap();
        let after = kept.volumes(&p, mesh.faces());
        for (v, v0) in after.iter().zip(&kept.initial) {
            assert!((v - v0).abs() <= 1e-9 * v0.abs(), "{v} vs {v0}");
        }
    }

    #[test]
    fn an_open_component_keeps_its_volume_only_with_its_boundary_held() {
        // The upper half of an icosphere: open, one boundary loop.
        let sphere = icosphere(2, 1.0);
        let keep: Vec<[u32; 3]> = sphere
            .faces()
            .iter()
            .copied()
            .filter(|f| f.iter().all(|&v| sphere.positions()[v as usize][2] > -1e-9))
            .collect();
        let mesh = TriMesh::new(sphere.positions().to_vec(), keep).unwrap();
        let conn = Connectivity::build(&mesh).unwrap();
        let boundary = conn.boundary_vertex_mask();
        assert!(boundary.iter().any(|&b| b));
        let free = vec![false; mesh.vertex_count()];
        assert!(KeptVolumes::new(&mesh, &conn, &free).is_none());
        let kept = KeptVolumes::new(&mesh, &conn, &boundary).unwrap();
        // Push the cap in: the restored volume, measured from two origins, is the initial one
        // and the held boundary has not moved.
        let mut p: Vec<[f64; 3]> = mesh
            .positions()
            .iter()
            .zip(&boundary)
            .map(|(x, &b)| if b { *x } else { [x[0], x[1], 0.998 * x[2]] })
            .collect();
        kept.restore(&mut p, mesh.faces()).unwrap();
        let v = kept.volumes(&p, mesh.faces())[0];
        assert!((v - kept.initial[0]).abs() <= 1e-9 * kept.initial[0].abs());
        for ((x, x0), &b) in p.iter().zip(mesh.positions()).zip(&boundary) {
            if b {
                assert_eq!(x, x0);
            }
        }
        let shift = |q: &[[f64; 3]]| -> Vec<[f64; 3]> {
            q.iter()
                .map(|x| [x[0] + 5.0, x[1] - 2.0, x[2] + 1.0])
                .collect()
        };
        let (moved, start) = (shift(&p), shift(mesh.positions()));
        let dv = kept.volumes(&moved, mesh.faces())[0] - kept.volumes(&start, mesh.faces())[0];
        assert!(
            dv.abs() <= 1e-9,
            "the swept volume depends on the origin: {dv}"
        );
    }

    #[test]
    fn projected_steps_satisfy_every_constraint() {
        let (mesh, kept) = two_spheres_kept();
        let n = mesh.vertex_count();
        let a: Vec<f64> = volume_gradient_at(mesh.positions(), mesh.faces())
            .iter()
            .map(|g| g.norm())
            .collect();
        let areas: Vec<f64> = (0..n).map(|k| 0.5 + (k % 7) as f64 / 7.0).collect();
        let s: Vec<f64> = (0..n)
            .map(|k| ((k * 31) % 11) as f64 / 11.0 - 0.3)
            .collect();
        let p = kept.project_out_step(&s, &a, &areas);
        let g = kept.project_out_gradient(&s, &a, &areas);
        let steepest: Vec<f64> = g.iter().zip(&areas).map(|(x, w)| -x / w).collect();
        for v in [&p, &steepest] {
            let per = kept.dots(v, &a, |_| 1.0);
            let scale = kept.dots(&s, &a, |_| 1.0);
            for (x, y) in per.iter().zip(&scale) {
                assert!(x.abs() <= 1e-12 * y.abs().max(1.0), "a_cᵀs = {x}");
            }
        }
    }
}
