//! The cubic fits' held cull ([`FitOptions::hold_cull`]): refreshed stencils keep the planning
//! pass's kept points, so the curvatures are continuous in the positions.

use quadfit_mesh::shapes::{folded_grid, torus_grid};
use quadfit_mesh::{Connectivity, TriMesh};
use quadfit_stencil::{compute_stencils, FitOptions};

/// The flat grid on `[−1, 1]²` (12 × 12 cells) folded along `x = 0` by `angle`.
fn folded(angle: f64) -> TriMesh {
    folded_grid(12, angle)
}

/// The largest `|H_i|` change when stencils planned on the fold at `π/2 − δ` are refreshed
/// on the fold at `π/2 + δ`.
fn largest_change(opts: &FitOptions, delta: f64) -> f64 {
    let right = std::f64::consts::FRAC_PI_2;
    let (before_mesh, after_mesh) = (folded(right - delta), folded(right + delta));
    let conn = Connectivity::build(&before_mesh).unwrap();
    let mut st = compute_stencils(&before_mesh, &conn, opts);
    let before = st.mean_curvatures();
    st.refresh(&after_mesh, &conn).unwrap();
    st.mean_curvatures()
        .iter()
        .zip(&before)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

/// At a right-angled fold the points of one side have vertex normals perpendicular to those of
/// the other, so the cull `n_k · n_0 > 0` changes sign when the fold angle passes `π/2`: turning
/// it by `2·10⁻⁸` moves `H` by O(1) near the crease. With the cull held the same motion
/// changes `H` by about as much as it moves the points.
#[test]
fn held_cull_keeps_the_cubic_curvatures_continuous() {
    let delta = 1e-8;
    let free = largest_change(&FitOptions::cubic(), delta);
    let held = largest_change(
        &FitOptions {
            hold_cull: true,
            ..FitOptions::cubic()
        },
        delta,
    );
    println!(
        "largest |ΔH| for a turn of {:e}: cull re-decided {free:e}, held {held:e}",
        2.0 * delta
    );
    assert!(free > 1e-2, "{free}");
    assert!(held < 1e-5, "{held}");
}

/// On the mesh it was planned on, the held cull is the cull: identical stencils.
#[test]
fn held_cull_changes_nothing_where_the_mesh_has_not_moved() {
    let mesh = torus_grid(48, 6, 1.0, 0.3);
    let conn = Connectivity::build(&mesh).unwrap();
    let free = compute_stencils(&mesh, &conn, &FitOptions::cubic());
    let mut held = compute_stencils(
        &mesh,
        &conn,
        &FitOptions {
            hold_cull: true,
            ..FitOptions::cubic()
        },
    );
    assert_eq!(free.mean_curvatures(), held.mean_curvatures());
    held.refresh(&mesh, &conn).unwrap();
    assert_eq!(free.mean_curvatures(), held.mean_curvatures());
    assert_eq!(free.laplace_weights(), held.laplace_weights());
}
