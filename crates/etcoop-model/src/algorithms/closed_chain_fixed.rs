//! One arm's share of the closed-chain system (theory §4) with fixed-size kernels for small `n`:
//! the same arithmetic as [`closed_chain_dynamics`](super::closed_chain::closed_chain_dynamics)'s
//! generic loop — Cholesky `M_i = L Lᵀ`, `y_i = M_i⁻¹(τ_i − τ_d,i − h_i)`, `X_i = M_i⁻¹ J_iᵀ`
//! (n × 3), the diagonal block `A_ii = J_i X_i` (3 × 3) and the right-hand side
//! `b_i = J_i y_i + J̇_i q̇_i − Ẇ_iᵀ ẋ_o + K_d ε̇_i + K_p ε_i` — on stack arrays of size `N`
//! (`const N`), with every floating-point operation in the same order, so the results are
//! bit-identical to the generic path (checked by `tests/closed_chain.rs`) and the work is
//! unrolled and free of bounds checks. Used for `n = 3`, the paper's arms. No allocation.
use crate::arm::ArmData;
use nalgebra::DMatrix;

/// Inputs and outputs of one arm's block.
pub(crate) struct ArmBlock<'a> {
    /// Arm scratch after `arm_terms` (M, J, J̇q̇, bias).
    pub d: &'a ArmData,
    /// `y_i` (n), written.
    pub y: &'a mut [f64],
    /// `X_i = M_i⁻¹ J_iᵀ` (n × 3, column-major), written.
    pub minv_jt: &'a mut DMatrix<f64>,
    /// `τ_i − ` … inputs.
    pub tau: &'a [f64],
    /// `τ_d,i`.
    pub tau_d: &'a [f64],
    /// Constraint matrix storage (3k × 3k, column-major) and its leading dimension.
    pub a: &'a mut [f64],
    /// Leading dimension of `a` (3k).
    pub nk: usize,
    /// Arm index.
    pub i: usize,
    /// Right-hand side rows of this arm (3), written.
    pub rhs: &'a mut [f64],
    /// `Ẇ_iᵀ ẋ_o`.
    pub gb: [f64; 3],
    /// `ε_i`, `ε̇_i` (3 each).
    pub eps: &'a [f64],
    /// `ε̇_i`.
    pub eps_dot: &'a [f64],
    /// Baumgarte gains.
    pub kp: f64,
    /// Baumgarte velocity gain.
    pub kd: f64,
}

#[inline(always)]
pub(crate) fn chol<const N: usize>(a: &mut [[f64; N]; N]) -> Result<(), (usize, f64)> {
    // a[i][j] = element (i, j); the generic kernel's loops, unrolled by the compiler.
    for j in 0..N {
        let mut d = a[j][j];
        for k in 0..j {
            let v = a[j][k];
            d -= v * v;
        }
        if d.is_nan() || d <= 0.0 || !d.is_finite() {
            return Err((j, d));
        }
        let d = d.sqrt();
        a[j][j] = d;
        let inv = 1.0 / d;
        for i in (j + 1)..N {
            let mut v = a[i][j];
            for k in 0..j {
                v -= a[i][k] * a[j][k];
            }
            a[i][j] = v * inv;
        }
    }
    Ok(())
}

#[inline(always)]
pub(crate) fn solve<const N: usize>(l: &[[f64; N]; N], b: &mut [f64; N]) {
    for k in 0..N {
        let yk = b[k] / l[k][k];
        b[k] = yk;
        for i in (k + 1)..N {
            b[i] -= l[i][k] * yk;
        }
    }
    for i in (0..N).rev() {
        let mut v = b[i];
        for k in (i + 1)..N {
            v -= l[k][i] * b[k];
        }
        b[i] = v / l[i][i];
    }
}

/// Fill one arm's block for `N` joints (the arm must have exactly `N`).
#[inline]
pub(crate) fn arm_block<const N: usize>(blk: ArmBlock) -> Result<(), (usize, f64)> {
    let d = blk.d;
    let ms = d.mass.as_slice();
    let js = d.jac.as_slice();
    let mut l = [[0.0; N]; N];
    for i in 0..N {
        for j in 0..N {
            l[i][j] = ms[i + N * j];
        }
    }
    chol(&mut l)?;
    let mut y = [0.0; N];
    for j in 0..N {
        y[j] = blk.tau[j] - blk.tau_d[j] - d.bias[j];
    }
    solve(&l, &mut y);
    blk.y[..N].copy_from_slice(&y);
    let mut x = [[0.0; N]; 3];
    for c in 0..3 {
        for j in 0..N {
            x[c][j] = js[c + 3 * j];
        }
        solve(&l, &mut x[c]);
    }
    let xs = blk.minv_jt.as_mut_slice();
    for c in 0..3 {
        xs[c * N..(c + 1) * N].copy_from_slice(&x[c]);
    }
    let (nk, i3) = (blk.nk, 3 * blk.i);
    for c in 0..3 {
        for r in 0..3 {
            let mut s = 0.0;
            for j in 0..N {
                s += js[r + 3 * j] * x[c][j];
            }
            blk.a[(i3 + r) + nk * (i3 + c)] = s;
        }
    }
    for r in 0..3 {
        let mut s = 0.0;
        for j in 0..N {
            s += js[r + 3 * j] * y[j];
        }
        blk.rhs[r] = s + d.jdot_qd[r] - blk.gb[r] + blk.kd * blk.eps_dot[r] + blk.kp * blk.eps[r];
    }
    Ok(())
}

/// `A_ij += W_iᵀ M_o⁻¹ W_j` and `b_i += W_iᵀ M_o⁻¹ G_o` for two arms on the stack 6 × 6 system
/// (`wt[i][r][c]` = element (r, c) of W_iᵀ): the generic tail's operations in its order. Shared
/// by [`tail_two_arms`] and the one-pass kernel (`closed_chain_planar3.rs`).
#[inline(always)]
pub(crate) fn couple_two_arms(
    wt: &[[[f64; 3]; 3]],
    inv_mo: [f64; 3],
    go: [f64; 3],
    a: &mut [[f64; 6]; 6],
    b: &mut [f64; 6],
) {
    for i in 0..2 {
        let wi = wt[i];
        for r in 0..3 {
            let mut s = 0.0;
            for c in 0..3 {
                s += wi[r][c] * go[c] * inv_mo[c];
            }
            b[3 * i + r] += s;
        }
        for j in 0..2 {
            let wj = wt[j];
            for c in 0..3 {
                for r in 0..3 {
                    let s = wi[r][0] * wj[c][0] * inv_mo[0]
                        + wi[r][1] * wj[c][1] * inv_mo[1]
                        + wi[r][2] * wj[c][2] * inv_mo[2];
                    a[3 * i + r][3 * j + c] += s;
                }
            }
        }
    }
}

/// `ẍ_o = M_o⁻¹(W F − G_o)` for two arms from the solved wrenches `f` (6): the generic tail's
/// operations in its order.
#[inline(always)]
pub(crate) fn object_acceleration(
    wt: &[[[f64; 3]; 3]],
    f: &[f64; 6],
    mo: [f64; 3],
    go: [f64; 3],
) -> [f64; 3] {
    let mut wf = [0.0; 3];
    for i in 0..2 {
        let wi = wt[i];
        for l in 0..3 {
            for r in 0..3 {
                wf[l] += wi[r][l] * f[3 * i + r];
            }
        }
    }
    for l in 0..3 {
        wf[l] = (wf[l] - go[l]) / mo[l];
    }
    wf
}

/// The coupled part for two arms (`k = 2`, a 6 × 6 system): `A_ij += W_iᵀ M_o⁻¹ W_j`,
/// `b_i += W_iᵀ M_o⁻¹ G_o`, Cholesky solve for `F`, then `ẍ_o = M_o⁻¹(W F − G_o)`. The generic
/// tail's arithmetic in the same order on a stack 6 × 6 array. Returns the failing pivot.
pub(crate) fn tail_two_arms(
    wt: &[[[f64; 3]; 3]],
    mo: [f64; 3],
    go: [f64; 3],
    a_store: &mut [f64],
    wrench: &mut [f64],
    xodd: &mut [f64; 3],
) -> Result<(), (usize, f64)> {
    const NK: usize = 6;
    let inv_mo = [1.0 / mo[0], 1.0 / mo[1], 1.0 / mo[2]];
    // a[row][col] = element (row, col) of the 6 × 6 matrix (column-major store: r + 6 c).
    let mut a = [[0.0; NK]; NK];
    for c in 0..NK {
        for r in 0..NK {
            a[r][c] = a_store[r + NK * c];
        }
    }
    let mut b = [0.0; NK];
    b.copy_from_slice(&wrench[..NK]);
    couple_two_arms(wt, inv_mo, go, &mut a, &mut b);
    chol(&mut a)?;
    solve(&a, &mut b);
    wrench[..NK].copy_from_slice(&b);
    // Keep the factor where the generic path keeps it (lower triangle, upper = the matrix).
    for c in 0..NK {
        for r in c..NK {
            a_store[r + NK * c] = a[r][c];
        }
        for r in 0..c {
            a_store[r + NK * c] = a[r][c];
        }
    }
    *xodd = object_acceleration(wt, &b, mo, go);
    Ok(())
}
