//! Small dense kernels that work in place on preallocated `DMatrix`/`DVector` storage, so the
//! simulation hot path never allocates: Cholesky factor/solve, matrix–vector products into
//! buffers, and the smallest singular value of a small matrix.
use nalgebra::{DMatrix, DVector};

/// In-place Cholesky factorisation of the leading `n×n` block of `a` (lower triangle, `A = L Lᵀ`).
/// Returns `Err((row, pivot))` if a pivot is not positive (or not finite). Works on the
/// column-major storage directly (element `(i, k)` at `i + k·rows`).
pub fn cholesky_in_place(a: &mut DMatrix<f64>, n: usize) -> Result<(), (usize, f64)> {
    let m = a.nrows();
    let s = a.as_mut_slice();
    for j in 0..n {
        let mut d = s[j + j * m];
        for k in 0..j {
            let v = s[j + k * m];
            d -= v * v;
        }
        if d.is_nan() || d <= 0.0 || !d.is_finite() {
            return Err((j, d));
        }
        let d = d.sqrt();
        s[j + j * m] = d;
        let inv = 1.0 / d;
        for i in (j + 1)..n {
            let mut v = s[i + j * m];
            for k in 0..j {
                v -= s[i + k * m] * s[j + k * m];
            }
            s[i + j * m] = v * inv;
        }
    }
    Ok(())
}

/// Solve `L Lᵀ x = b` in place (`b` becomes `x`), with `l` from [`cholesky_in_place`].
pub fn cholesky_solve_in_place(l: &DMatrix<f64>, n: usize, b: &mut [f64]) {
    let m = l.nrows();
    let s = l.as_slice();
    let b = &mut b[..n];
    // Forward: L y = b, column-oriented (column k of L is contiguous).
    for k in 0..n {
        let col = &s[k * m..k * m + n];
        let yk = b[k] / col[k];
        b[k] = yk;
        for i in (k + 1)..n {
            b[i] -= col[i] * yk;
        }
    }
    // Backward: Lᵀ x = y, row i of Lᵀ is column i of L.
    for i in (0..n).rev() {
        let col = &s[i * m..i * m + n];
        let mut v = b[i];
        for k in (i + 1)..n {
            v -= col[k] * b[k];
        }
        b[i] = v / col[i];
    }
}

/// `y = A x` for the leading `rows × cols` block.
pub fn mat_vec(a: &DMatrix<f64>, x: &[f64], y: &mut [f64]) {
    let (r, c) = a.shape();
    for (i, yi) in y.iter_mut().enumerate().take(r) {
        let mut s = 0.0;
        for j in 0..c {
            s += a[(i, j)] * x[j];
        }
        *yi = s;
    }
}

/// `y = Aᵀ x`.
pub fn mat_t_vec(a: &DMatrix<f64>, x: &[f64], y: &mut [f64]) {
    let (r, c) = a.shape();
    for (j, yj) in y.iter_mut().enumerate().take(c) {
        let mut s = 0.0;
        for i in 0..r {
            s += a[(i, j)] * x[i];
        }
        *yj = s;
    }
}

/// Smallest singular value of a (small) matrix, via the eigenvalues of `AᵀA` or `AAᵀ`
/// (whichever is smaller). Allocates: use at set-up and in checks, not in the hot path.
pub fn sigma_min(a: &DMatrix<f64>) -> f64 {
    let (r, c) = a.shape();
    let g = if r <= c {
        a * a.transpose()
    } else {
        a.transpose() * a
    };
    let ev = g.symmetric_eigenvalues();
    ev.iter()
        .cloned()
        .fold(f64::INFINITY, f64::min)
        .max(0.0)
        .sqrt()
}

/// Euclidean norm of a slice.
pub fn norm(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// Copy a slice into a `DVector` of the same length.
pub fn to_dvector(x: &[f64]) -> DVector<f64> {
    DVector::from_column_slice(x)
}

/// Smallest eigenvalue of the symmetric leading `n × n` block of `a`, by cyclic Jacobi rotations
/// in place (`a` is destroyed). No allocation; for small matrices (n ≲ 10). Golub & Van Loan,
/// *Matrix Computations*, 4th ed., §8.5.
pub fn symmetric_min_eigenvalue_in_place(a: &mut DMatrix<f64>, n: usize) -> f64 {
    for _sweep in 0..60 {
        let mut off = 0.0;
        let mut diag = 0.0;
        for p in 0..n {
            diag += a[(p, p)] * a[(p, p)];
            for q in (p + 1)..n {
                off += a[(p, q)] * a[(p, q)];
            }
        }
        if off <= 1e-30 * diag.max(f64::MIN_POSITIVE) {
            break;
        }
        for p in 0..n {
            for q in (p + 1)..n {
                let apq = a[(p, q)];
                if apq == 0.0 {
                    continue;
                }
                let theta = (a[(q, q)] - a[(p, p)]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let akp = a[(k, p)];
                    let akq = a[(k, q)];
                    a[(k, p)] = c * akp - s * akq;
                    a[(k, q)] = s * akp + c * akq;
                }
                for k in 0..n {
                    let apk = a[(p, k)];
                    let aqk = a[(q, k)];
                    a[(p, k)] = c * apk - s * aqk;
                    a[(q, k)] = s * apk + c * aqk;
                }
            }
        }
    }
    (0..n).map(|i| a[(i, i)]).fold(f64::INFINITY, f64::min)
}

/// Smallest singular value of `j` (r × c) using `gram` (at least `min(r, c)` square) as scratch:
/// the square root of the smallest eigenvalue of `jᵀj` (c ≤ r) or `j jᵀ` (r < c). No allocation.
pub fn sigma_min_into(j: &DMatrix<f64>, gram: &mut DMatrix<f64>) -> f64 {
    let (r, c) = j.shape();
    let m = r.min(c);
    for a in 0..m {
        for b in 0..m {
            let mut s = 0.0;
            if c <= r {
                for k in 0..r {
                    s += j[(k, a)] * j[(k, b)];
                }
            } else {
                for k in 0..c {
                    s += j[(a, k)] * j[(b, k)];
                }
            }
            gram[(a, b)] = s;
        }
    }
    symmetric_min_eigenvalue_in_place(gram, m).max(0.0).sqrt()
}

/// Smallest singular value of a 3 × 3 matrix `a` (row-major), in closed form. With
/// `G = aᵀa` and its eigenvalues `λ₁ ≥ λ₂ ≥ λ₃`: `λ₁` by the trigonometric solution of the
/// characteristic cubic (Smith 1961; accurate because it is the largest), then the two others from
/// `λ₂λ₃ = det(a)²/λ₁` and `λ₂ + λ₃ = (c₂ − λ₂λ₃)/λ₁`, where `c₂ = Σ λ_iλ_j` is the sum of the
/// squared 2 × 2 minors of `a` (Cauchy–Binet), and `λ₃ = λ₂λ₃ / ((s + √(s² − 4p))/2)`: no
/// cancellation near a singularity. No allocation, no iteration (≈ 200 flops against ≈ 3 k
/// instructions of an iterative SVD). A zero matrix gives 0.
pub fn sigma_min_3x3(a: &[[f64; 3]; 3]) -> f64 {
    let det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
        - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
        + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
    let mut c2 = 0.0;
    for (i, j) in [(0, 1), (0, 2), (1, 2)] {
        for (k, l) in [(0, 1), (0, 2), (1, 2)] {
            let m = a[i][k] * a[j][l] - a[i][l] * a[j][k];
            c2 += m * m;
        }
    }
    let mut g = [[0.0; 3]; 3];
    for (r, gr) in g.iter_mut().enumerate() {
        for (c, v) in gr.iter_mut().enumerate() {
            *v = a[0][r] * a[0][c] + a[1][r] * a[1][c] + a[2][r] * a[2][c];
        }
    }
    let p1 = g[0][1] * g[0][1] + g[0][2] * g[0][2] + g[1][2] * g[1][2];
    let q = (g[0][0] + g[1][1] + g[2][2]) / 3.0;
    let (d0, d1, d2) = (g[0][0] - q, g[1][1] - q, g[2][2] - q);
    let p2 = d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * p1;
    let l1 = if p2 <= 0.0 {
        q
    } else {
        let p = (p2 / 6.0).sqrt();
        // B = (G − q 1) / p, r = det(B) / 2 ∈ [−1, 1].
        let b = |r: usize, c: usize| (g[r][c] - if r == c { q } else { 0.0 }) / p;
        let det_b = b(0, 0) * (b(1, 1) * b(2, 2) - b(1, 2) * b(2, 1))
            - b(0, 1) * (b(1, 0) * b(2, 2) - b(1, 2) * b(2, 0))
            + b(0, 2) * (b(1, 0) * b(2, 1) - b(1, 1) * b(2, 0));
        let phi = (0.5 * det_b).clamp(-1.0, 1.0).acos() / 3.0;
        q + 2.0 * p * phi.cos()
    };
    if l1 <= 0.0 {
        return 0.0;
    }
    let prod = det * det / l1;
    let sum = ((c2 - prod) / l1).max(0.0);
    let disc = (sum * sum - 4.0 * prod).max(0.0).sqrt();
    let big = 0.5 * (sum + disc);
    if big <= 0.0 {
        return 0.0;
    }
    (prod / big).max(0.0).sqrt()
}
