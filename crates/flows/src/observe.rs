//! What is watched at every step: time, area, enclosed volume, Willmore energy, max |H|, the
//! solver's iterations and residual, the flow's own energy and the minimum face angle.

use quadfit_assembly::Operators;
use quadfit_mesh::{Connectivity, TriMesh, Vec3};

/// One row of the per-step log.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// Step number (0 = initial state).
    pub step: usize,
    /// Flow time `t`.
    pub time: f64,
    /// Surface area `Σ_f |f|`.
    pub area: f64,
    /// Enclosed volume of a closed mesh (`None` with boundary).
    pub volume: Option<f64>,
    /// Willmore energy `W = ∫ H² dA ≈ Σ_i H_i² A_i` with the barycentric vertex areas `A_i`
    /// (a third of every incident face); `4π` for a round sphere.
    pub willmore_energy: f64,
    /// `max_i |H_i|`.
    pub max_abs_h: f64,
    /// Iterations of the linear solver in the step (1 for a direct solve, 0 at step 0).
    pub solver_iterations: usize,
    /// Relative residual `‖A x − b‖/‖b‖` of the step's solve (0 at step 0).
    pub residual: f64,
    /// The energy the flow decreases (`Σ_i A_i f(H_i, K_i)` for the curvature energies, the
    /// area for mean curvature flow and surface diffusion).
    pub energy: f64,
    /// The smallest interior angle of any face, in degrees.
    pub min_angle: f64,
    /// The energy step's accepted step length `α` (1 for the semi-implicit schemes and step 0).
    pub step_length: f64,
    /// Whether the energy step kept its tangential redistribution.
    pub redistributed: bool,
}

/// The CSV header of [`Observation::csv_row`].
pub const CSV_HEADER: &str =
    "step,time,area,volume,willmore_energy,max_abs_h,solver_iterations,residual,energy,min_angle,step_length,redistributed";

impl Observation {
    /// The observation as a CSV row matching [`CSV_HEADER`] (volume empty for open meshes).
    pub fn csv_row(&self) -> String {
        format!(
            "{},{},{},{},{},{},{},{},{},{},{},{}",
            self.step,
            self.time,
            self.area,
            self.volume.map_or(String::new(), |v| v.to_string()),
            self.willmore_energy,
            self.max_abs_h,
            self.solver_iterations,
            self.residual,
            self.energy,
            self.min_angle,
            self.step_length,
            u8::from(self.redistributed)
        )
    }
}

/// The observers of a flow's state, `ops` assembled on `mesh`.
pub(crate) fn observation(
    step: usize,
    time: f64,
    mesh: &TriMesh,
    conn: &Connectivity,
    ops: &Operators,
    residual: f64,
) -> Observation {
    let h = ops.stencils().mean_curvatures();
    let closed = conn.boundary_loops().is_empty();
    Observation {
        step,
        time,
        area: mesh.area(),
        volume: closed.then(|| mesh.signed_volume()),
        willmore_energy: willmore_energy(mesh, &h),
        max_abs_h: h.iter().fold(0.0, |m, x| m.max(x.abs())),
        solver_iterations: usize::from(step > 0),
        residual,
        energy: mesh.area(),
        min_angle: crate::surface::min_angle_degrees(mesh),
        step_length: 1.0,
        redistributed: false,
    }
}

/// Barycentric vertex areas: a third of every incident face's area.
pub fn barycentric_areas(mesh: &TriMesh) -> Vec<f64> {
    let mut a = vec![0.0; mesh.vertex_count()];
    for (f, face) in mesh.faces().iter().enumerate() {
        let third = Vec3::from(mesh.face_area_vector(f)).norm() / 3.0;
        for &v in face {
            a[v as usize] += third;
        }
    }
    a
}

/// `Σ_i H_i² A_i` with [`barycentric_areas`].
pub fn willmore_energy(mesh: &TriMesh, mean_curvature: &[f64]) -> f64 {
    barycentric_areas(mesh)
        .iter()
        .zip(mean_curvature)
        .map(|(a, h)| h * h * a)
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadfit_mesh::shapes::icosphere;

    #[test]
    fn areas_sum_to_the_surface_area_and_sphere_energy_is_four_pi() {
        let m = icosphere(3, 2.0);
        let a = barycentric_areas(&m);
        assert!((a.iter().sum::<f64>() - m.area()).abs() < 1e-10);
        let h = vec![-0.5; m.vertex_count()];
        let w = willmore_energy(&m, &h);
        assert!((w - 4.0 * std::f64::consts::PI).abs() < 0.02 * w);
        let o = Observation {
            step: 3,
            time: 0.5,
            area: 1.0,
            volume: None,
            willmore_energy: w,
            max_abs_h: 0.5,
            solver_iterations: 1,
            residual: 1e-15,
            energy: 2.0,
            min_angle: 30.0,
            step_length: 1.0,
            redistributed: false,
        };
        assert_eq!(
            o.csv_row().split(',').count(),
            CSV_HEADER.split(',').count()
        );
        assert!(o.csv_row().starts_with("3,0.5,1,,"));
    }
}
