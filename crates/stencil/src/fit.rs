//! The least-squares quadratic fit (Algorithm 3.1, step 2, and Remark 3.1).
//!
//! With the basis `B = {1, u, v, u²/2, uv, v²/2}` and the design matrix `A` (rows `B(q_k)`), the
//! coefficient map is `C = (AᵀA)⁺ Aᵀ` (eq. (3.1)). Following Remark 3.1 the columns are scaled:
//! `A_s = A D`, `D = diag[1, 1/h, 1/h, 1/h², 1/h², 1/h²]`, `h = max_k |x_{i_k} − x_i|`, so that
//! `C = D (A_sᵀA_s)⁺ A_sᵀ` and the truncation of singular values below `1e-8` is scale free.
//! The normal matrix `M = A_sᵀA_s = Σ_k b_k b_kᵀ` (with `b_k = D B(q_k)`) is accumulated without
//! forming `A`. Fast path: Cholesky of `M` when its condition estimate is small (then
//! `M⁺ = M⁻¹` and both paths agree to rounding); otherwise an SVD of `M` with the truncation.

use crate::FitOptions;
use nalgebra::{Matrix6, Matrix6x3, SMatrix, Vector6};
use quadfit_mesh::Vec3;

/// How the normal equations of one vertex were solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FitMethod {
    /// Cholesky factorization of the scaled normal matrix (well conditioned, full rank).
    Cholesky,
    /// SVD pseudo-inverse of the scaled normal matrix with `rank` singular values kept.
    Svd {
        /// Number of singular values kept (6 = full rank).
        rank: u8,
    },
}

impl FitMethod {
    /// Whether the fit used all six basis functions of the quadratic fit.
    pub fn is_full_rank(&self) -> bool {
        self.has_full_rank(6)
    }

    /// Whether the fit used all `columns` basis functions (6 for the quadratic fits, 9 for the
    /// cubic fits of [`crate::Scheme::Cubic`]).
    pub fn has_full_rank(&self, columns: u8) -> bool {
        match self {
            FitMethod::Cholesky => true,
            FitMethod::Svd { rank } => *rank == columns,
        }
    }
}

/// Scaled basis row `b = D B(q) = [1, u/h, v/h, u²/(2h²), uv/h², v²/(2h²)]`.
pub(crate) fn scaled_basis(q: [f64; 2], inv_h: f64) -> Vector6<f64> {
    let (u, v) = (q[0] * inv_h, q[1] * inv_h);
    Vector6::new(1.0, u, v, 0.5 * u * u, u * v, 0.5 * v * v)
}

/// `Σ_k w_k b_k b_kᵀ` (`N×N`), accumulated point by point in its lower triangle, by columns in
/// plain arrays (no index checks in the point loops): entry `(i, j)`, `i ≥ j`, sums
/// `(w_k b_kj) b_ki` in point order, and the upper triangle is its mirror, so this is the plain
/// sum over the matrix bit for bit at half the work (tests).
pub(crate) struct NormalSum<const N: usize>([[f64; N]; N]);

impl<const N: usize> NormalSum<N> {
    /// The empty sum.
    pub(crate) fn new() -> Self {
        Self([[0.0; N]; N])
    }

    /// Adds `w b bᵀ`.
    pub(crate) fn add(&mut self, b: &[f64; N], w: f64) {
        for (j, column) in self.0.iter_mut().enumerate() {
            let a = w * b[j];
            for (m, &bi) in column[j..].iter_mut().zip(&b[j..]) {
                *m += a * bi;
            }
        }
    }

    /// The symmetric matrix of the sum.
    pub(crate) fn matrix(&self) -> SMatrix<f64, N, N> {
        SMatrix::from_fn(|i, j| self.0[j.min(i)][j.max(i)])
    }
}

/// `Σ_k b_k d_kᵀ` (`N×3`), accumulated point by point by columns in plain arrays: each entry
/// the same products summed in point order as the matrix sum of outer products.
pub(crate) struct MomentSum<const N: usize>([[f64; N]; 3]);

impl<const N: usize> MomentSum<N> {
    /// The empty sum.
    pub(crate) fn new() -> Self {
        Self([[0.0; N]; 3])
    }

    /// Adds `b dᵀ`.
    pub(crate) fn add(&mut self, b: &[f64; N], d: [f64; 3]) {
        for (column, &dc) in self.0.iter_mut().zip(&d) {
            for (r, &bi) in column.iter_mut().zip(b) {
                *r += bi * dc;
            }
        }
    }

    /// The `N×3` matrix of the sum.
    pub(crate) fn matrix(&self) -> SMatrix<f64, N, 3> {
        SMatrix::from_fn(|i, c| self.0[c][i])
    }
}

/// `M = Σ_k b_k b_kᵀ` over the parameters `q` (centre included).
pub(crate) fn scaled_normal_matrix(q: &[[f64; 2]], inv_h: f64) -> Matrix6<f64> {
    let mut m = NormalSum::new();
    for &p in q {
        m.add(&scaled_basis(p, inv_h).into(), 1.0);
    }
    m.matrix()
}

/// `Σ_{k≥1} b_k (x_k − x_0)ᵀ` (6×3) over the parameters `q` and the points (centre first;
/// pairs beyond the shorter of the two are ignored): the right-hand sides of the fit of the
/// positions (eq. (3.2)).
pub(crate) fn scaled_moments(q: &[[f64; 2]], points: &[[f64; 3]], inv_h: f64) -> Matrix6x3<f64> {
    let c = Vec3::from(points[0]);
    let mut r = MomentSum::new();
    for (&q, &p) in q.iter().zip(points).skip(1) {
        r.add(&scaled_basis(q, inv_h).into(), (Vec3::from(p) - c).0);
    }
    r.matrix()
}

/// The 1-norm of an `N×N` matrix (maximum absolute column sum).
pub(crate) fn norm1<const N: usize>(m: &SMatrix<f64, N, N>) -> f64 {
    m.column_iter()
        .map(|c| c.iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// `M⁺` of the scaled normal matrix, how it was obtained, and a condition estimate of `M`
/// (`‖M‖₁‖M⁻¹‖₁` on the fast path, `σ_max/σ_min` over all six singular values on the SVD path;
/// infinite when singular).
pub(crate) struct PseudoInverse {
    pub inverse: Matrix6<f64>,
    pub method: FitMethod,
    pub condition: f64,
}

/// Inverts (or pseudo-inverts) the scaled normal matrix `m` as described in the module docs.
pub(crate) fn pseudo_inverse(m: &Matrix6<f64>, opts: &FitOptions) -> PseudoInverse {
    if !opts.force_svd {
        if let Some(inverse) = cholesky_inverse(m) {
            let condition = norm1(m) * norm1(&inverse);
            if condition.is_finite() && condition < opts.max_cholesky_condition {
                return PseudoInverse {
                    inverse,
                    method: FitMethod::Cholesky,
                    condition,
                };
            }
        }
    }
    svd_pseudo_inverse(m, opts.singular_threshold)
}

/// `M⁻¹` of a symmetric positive definite 6×6 matrix from its Cholesky factor `M = L Lᵀ`:
/// `M⁻¹ = L⁻ᵀ L⁻¹`, with `L⁻¹` by forward substitution. `None` when a pivot is not positive
/// (not positive definite to working precision). A fixed-size kernel: the generic nalgebra
/// `Cholesky::inverse` spent most of the fit's time in its triangular solves (perf, 655k
/// icosphere), this is about three times faster and equally accurate (the fast-path test
/// checks it against the SVD to 1e-10).
pub(crate) fn cholesky_inverse<const N: usize>(
    m: &SMatrix<f64, N, N>,
) -> Option<SMatrix<f64, N, N>> {
    let mut l = [[0.0f64; N]; N];
    for j in 0..N {
        let d = m[(j, j)] - (0..j).map(|k| l[j][k] * l[j][k]).sum::<f64>();
        if !(d > 0.0 && d.is_finite()) {
            return None;
        }
        let ljj = d.sqrt();
        l[j][j] = ljj;
        for i in j + 1..N {
            let s = m[(i, j)] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>();
            l[i][j] = s / ljj;
        }
    }
    // `lt[j][i]` = `(L⁻¹)_ij`: L⁻¹ stored by columns, so both sums below run along rows.
    let mut lt = [[0.0f64; N]; N];
    for j in 0..N {
        lt[j][j] = 1.0 / l[j][j];
        for i in j + 1..N {
            let s: f64 = (j..i).map(|k| l[i][k] * lt[j][k]).sum();
            lt[j][i] = -s / l[i][i];
        }
    }
    // M⁻¹ = L⁻ᵀ L⁻¹ is symmetric, and entry (i, j) and (j, i) are the same sum of the same
    // products: the lower triangle is computed and mirrored.
    let mut inv = [[0.0f64; N]; N];
    for j in 0..N {
        for i in j..N {
            let x: f64 = (i..N).map(|k| lt[i][k] * lt[j][k]).sum();
            inv[j][i] = x;
            inv[i][j] = x;
        }
    }
    Some(SMatrix::from_fn(|i, j| inv[j][i]))
}

/// Remark 3.1: `M⁺ = V Σ⁺ Uᵀ` with singular values below `threshold` dropped.
fn svd_pseudo_inverse(m: &Matrix6<f64>, threshold: f64) -> PseudoInverse {
    let svd = m.svd(true, true);
    let (u, vt) = match (svd.u, svd.v_t) {
        (Some(u), Some(vt)) => (u, vt),
        _ => {
            return PseudoInverse {
                inverse: Matrix6::zeros(),
                method: FitMethod::Svd { rank: 0 },
                condition: f64::INFINITY,
            }
        }
    };
    let s = svd.singular_values;
    let mut inverse = Matrix6::zeros();
    let mut rank = 0u8;
    for i in 0..6 {
        if s[i] >= threshold && s[i].is_finite() {
            rank += 1;
            inverse += vt.row(i).transpose() * (u.column(i).transpose() / s[i]);
        }
    }
    let smax = s.max();
    let smin = s.min();
    PseudoInverse {
        inverse,
        method: FitMethod::Svd { rank },
        condition: if smin > 0.0 {
            smax / smin
        } else {
            f64::INFINITY
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hexagon_params() -> Vec<[f64; 2]> {
        let mut q = vec![[0.0, 0.0]];
        q.extend((0..6).map(|k| {
            let t = std::f64::consts::TAU * k as f64 / 6.0 + 0.1 * (k as f64).sin();
            [t.cos(), t.sin()]
        }));
        q
    }

    #[test]
    fn cholesky_and_svd_agree_on_a_well_posed_node_set() {
        let m = scaled_normal_matrix(&hexagon_params(), 1.0);
        let fast = pseudo_inverse(&m, &FitOptions::default());
        let slow = pseudo_inverse(
            &m,
            &FitOptions {
                force_svd: true,
                ..FitOptions::default()
            },
        );
        assert_eq!(fast.method, FitMethod::Cholesky);
        assert_eq!(slow.method, FitMethod::Svd { rank: 6 });
        let rel = (fast.inverse - slow.inverse).norm() / slow.inverse.norm();
        assert!(rel < 1e-12, "relative difference {rel}");
    }

    #[test]
    fn cholesky_inverse_inverts() {
        let m = scaled_normal_matrix(&hexagon_params(), 1.0);
        let inv = cholesky_inverse(&m).unwrap();
        assert!((m * inv - Matrix6::identity()).norm() < 1e-12);
        assert!((inv - inv.transpose()).norm() == 0.0);
        assert!(cholesky_inverse(&Matrix6::zeros()).is_none());
        assert!(cholesky_inverse(&-Matrix6::identity()).is_none());
    }

    /// The packed accumulation sums each entry's products in point order, as the plain
    /// `Σ_k b_k b_kᵀ` over the matrix does: the same bits.
    #[test]
    fn the_normal_matrix_is_the_plain_sum_of_outer_products_bit_for_bit() {
        let q: Vec<[f64; 2]> = (0..9)
            .map(|k| {
                let t = 0.7 * k as f64;
                [0.3 * t.cos() + 0.01 * k as f64, 0.2 * t.sin() - 0.02]
            })
            .collect();
        let inv_h = 1.0 / 0.37;
        let mut plain = Matrix6::<f64>::zeros();
        for &p in &q {
            let b = scaled_basis(p, inv_h);
            for j in 0..6 {
                for i in 0..6 {
                    plain[(i, j)] += b[i.max(j)] * b[i.min(j)];
                }
            }
        }
        let packed = scaled_normal_matrix(&q, inv_h);
        let bits = |m: &Matrix6<f64>| m.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&packed), bits(&plain));
    }

    /// `L⁻¹` stored by columns gives the textbook `L⁻ᵀ L⁻¹` (`L⁻¹` by rows, forward
    /// substitution): entry by entry the same sums in the same order, so the same bits.
    #[test]
    fn cholesky_inverse_is_the_textbook_one_bit_for_bit() {
        let m = scaled_normal_matrix(&hexagon_params(), 1.0) + Matrix6::identity() * 0.1;
        let mut l = Matrix6::<f64>::zeros();
        for j in 0..6 {
            let d = m[(j, j)] - (0..j).map(|k| l[(j, k)] * l[(j, k)]).sum::<f64>();
            l[(j, j)] = d.sqrt();
            for i in j + 1..6 {
                let s = m[(i, j)] - (0..j).map(|k| l[(i, k)] * l[(j, k)]).sum::<f64>();
                l[(i, j)] = s / l[(j, j)];
            }
        }
        let mut li = Matrix6::<f64>::zeros();
        for j in 0..6 {
            li[(j, j)] = 1.0 / l[(j, j)];
            for i in j + 1..6 {
                let s: f64 = (j..i).map(|k| l[(i, k)] * li[(k, j)]).sum();
                li[(i, j)] = -s / l[(i, i)];
            }
        }
        let textbook = Matrix6::from_fn(|i, j| {
            let (i, j) = (i.max(j), i.min(j));
            (i..6).map(|k| li[(k, i)] * li[(k, j)]).sum::<f64>()
        });
        let bits = |m: &Matrix6<f64>| m.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&cholesky_inverse(&m).unwrap()), bits(&textbook));
    }

    #[test]
    fn four_points_give_a_rank_deficient_minimum_norm_fit() {
        let q = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [-1.0, -1.0]];
        let m = scaled_normal_matrix(&q, 1.0);
        let p = pseudo_inverse(&m, &FitOptions::default());
        assert_eq!(p.method, FitMethod::Svd { rank: 4 });
        // M M⁺ M = M (Moore–Penrose).
        assert!((m * p.inverse * m - m).norm() < 1e-12);
        assert!(p.condition.is_infinite() || p.condition > 1e8);
    }
}
