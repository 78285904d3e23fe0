//! Helpers shared by the stencil crate's test files.

use quadfit_stencil::MeshStencils;

/// The bit patterns of `x` (for exact comparisons that also tell `-0.0` from `0.0`).
pub fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

/// `a` and `b` hold the same stencils, weights, curvatures, normals and statuses, bit for bit.
pub fn assert_same(a: &MeshStencils, b: &MeshStencils) {
    assert_eq!(a.offsets(), b.offsets());
    assert_eq!(a.indices(), b.indices());
    assert_eq!(bits(a.laplace_weights()), bits(b.laplace_weights()));
    assert_eq!(bits(a.gh_weights()), bits(b.gh_weights()));
    for c in 0..3 {
        assert_eq!(bits(a.grad_weights(c)), bits(b.grad_weights(c)));
        assert_eq!(bits(a.diamond_weights(c)), bits(b.diamond_weights(c)));
    }
    assert_eq!(bits(&a.mean_curvatures()), bits(&b.mean_curvatures()));
    assert_eq!(
        bits(&a.gaussian_curvatures()),
        bits(&b.gaussian_curvatures())
    );
    let normals = |s: &MeshStencils| s.normals().into_iter().flatten().collect::<Vec<_>>();
    assert_eq!(bits(&normals(a)), bits(&normals(b)));
    assert_eq!(
        a.vertices().iter().map(|v| v.status).collect::<Vec<_>>(),
        b.vertices().iter().map(|v| v.status).collect::<Vec<_>>()
    );
}
