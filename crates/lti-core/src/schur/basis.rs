//! The basis change of a factorization: `A = V T V⁻¹` with `V = D U`, `D` the balancing
//! scale (the identity without balancing) and, when the block-triangular split applied,
//! `U = P Ub` (`P` the permutation, `Ub = blockdiag(U_i)`). [`SchurBasis`] moves vectors and
//! Gramians between the state basis and Schur coordinates; every case (dense or split `U`,
//! balanced or not) is decided here, so its callers do not branch on the factorization.

use crate::kernels::{mirror_upper, strided, symmetric_part, Dims, Nn, NnUpper, Strided};
use crate::simd::dispatch;
use nalgebra::DMatrix;

/// Which Lyapunov equation a congruence serves; it fixes where `D` goes.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(crate) enum Equation {
    /// `A X + X Aᵀ + Q = 0`: `Q̃ = V⁻¹ Q V⁻ᵀ`, `X = V Y Vᵀ`.
    Direct,
    /// `Aᵀ X + X A + Q = 0`: `Q̃ = Vᵀ Q V`, `X = V⁻ᵀ Y V⁻¹`.
    Adjoint,
}

/// `V` of a real Schur factorization (see the module docs), owned by
/// [`RealSchur`](super::RealSchur) and filled by its factorization.
#[derive(Debug, Clone)]
pub(crate) struct SchurBasis {
    /// `U` (`P Ub` when split; of the balanced matrix `D⁻¹ A D` when balanced).
    pub(super) u: DMatrix<f64>,
    /// `Uᵀ`, kept so that the transforms are plain products.
    pub(super) ut: DMatrix<f64>,
    /// Balancing scaling `D` (all ones when not balanced).
    pub(super) d: Vec<f64>,
    pub(super) balanced: bool,
    /// Start offsets of the diagonal blocks of `Pᵀ A P` (plus `n` at the end); `[0, n]` when
    /// `A` is irreducible or the splitting is off.
    pub(super) block_starts: Vec<usize>,
    /// `true` when the last factorization split `A` into several diagonal blocks; then
    /// `U = P Ub` with `Ub` = [`SchurBasis::ub`] block diagonal and `P` from `perm`.
    pub(super) split: bool,
    /// The permutation of the last split factorization: position `r` of `Pᵀ A P` is index
    /// `perm[r]` of `A` (meaningful only when `split`).
    pub(super) perm: Vec<usize>,
    /// `Ub = blockdiag(U_i)` (valid when `split`).
    pub(super) ub: DMatrix<f64>,
    /// `Ubᵀ` (valid when `split`).
    pub(super) ubt: DMatrix<f64>,
}

impl Default for SchurBasis {
    fn default() -> Self {
        Self {
            u: DMatrix::zeros(0, 0),
            ut: DMatrix::zeros(0, 0),
            d: Vec::new(),
            balanced: false,
            block_starts: Vec::new(),
            split: false,
            perm: Vec::new(),
            ub: DMatrix::zeros(0, 0),
            ubt: DMatrix::zeros(0, 0),
        }
    }
}

impl SchurBasis {
    /// Order `n`.
    fn n(&self) -> usize {
        self.u.nrows()
    }

    /// `out = V⁻¹ m` for the column-major `n x k` matrix `m` (`x ↦ V⁻¹ x` on each column);
    /// `sc` is `n k` scratch. Shapes are the caller's to check; `n, k > 0`.
    pub(crate) fn inv_v_times(&self, m: &[f64], k: usize, sc: &mut [f64], out: &mut [f64]) {
        let n = self.n();
        let mv = m;
        let inv_d = |i: usize| if self.balanced { 1.0 / self.d[i] } else { 1.0 };
        if self.split {
            let perm = &self.perm;
            for j in 0..k {
                for r in 0..n {
                    let i = perm[r];
                    sc[j * n + r] = mv[j * n + i] * inv_d(i);
                }
            }
            mul_left_blocks(&self.block_starts, &self.ubt, sc, k, out);
        } else {
            for j in 0..k {
                for i in 0..n {
                    sc[j * n + i] = mv[j * n + i] * inv_d(i);
                }
            }
            crate::kernels::nn(Nn {
                d: Dims { m: n, n: k, k: n },
                alpha: 1.0,
                a: Strided {
                    data: self.ut.as_slice(),
                    ld: n,
                },
                b: Strided { data: sc, ld: n },
                bt: false,
                beta: 0.0,
                c: out,
                ldc: n,
            });
        }
    }

    /// `out = m V` for the column-major `r x n` matrix `m` (`x ↦ x V` on each row); `sc` is
    /// `r n` scratch. Shapes are the caller's to check; `n, r > 0`.
    pub(crate) fn times_v(&self, m: &[f64], r: usize, sc: &mut [f64], out: &mut [f64]) {
        let n = self.n();
        let mv = m;
        let dd = |i: usize| if self.balanced { self.d[i] } else { 1.0 };
        if self.split {
            let perm = &self.perm;
            for c in 0..n {
                let j = perm[c];
                let s = dd(j);
                for (o, &v) in sc[c * r..(c + 1) * r]
                    .iter_mut()
                    .zip(&mv[j * r..(j + 1) * r])
                {
                    *o = v * s;
                }
            }
            mul_right_blocks(&self.block_starts, sc, r, &self.ub, out);
        } else {
            for c in 0..n {
                let s = dd(c);
                for (o, &v) in sc[c * r..(c + 1) * r]
                    .iter_mut()
                    .zip(&mv[c * r..(c + 1) * r])
                {
                    *o = v * s;
                }
            }
            crate::kernels::nn(Nn {
                d: Dims { m: r, n, k: n },
                alpha: 1.0,
                a: Strided { data: sc, ld: r },
                b: Strided {
                    data: self.u.as_slice(),
                    ld: n,
                },
                bt: false,
                beta: 0.0,
                c: out,
                ldc: r,
            });
        }
    }

    /// `y ← Q̃` (`V⁻¹ sym(Q) V⁻ᵀ` for [`Equation::Direct`], `Vᵀ sym(Q) V` for
    /// [`Equation::Adjoint`]; at least its upper triangle, which is all the back-substitution
    /// reads). `qs` and `w` are `n x n` scratch (`qs` holds `sym(Q)` meanwhile). With a split
    /// `U`, `Pᵀ sym(Q) P` is gathered and multiplied by the diagonal blocks only (`Σ_i s_i² n`
    /// instead of `n³` per product).
    pub(crate) fn congruence_in(
        &self,
        q: &DMatrix<f64>,
        qs: &mut DMatrix<f64>,
        w: &mut DMatrix<f64>,
        y: &mut DMatrix<f64>,
        kind: Equation,
    ) {
        if self.split {
            let n = self.n();
            let perm = &self.perm;
            {
                let qs = qs.as_mut_slice();
                let qv = q.as_slice();
                for c in 0..n {
                    let j = perm[c];
                    for r in 0..n {
                        let i = perm[r];
                        let v = 0.5 * (qv[j * n + i] + qv[i * n + j]);
                        qs[c * n + r] = self.balance_in(v, i, j, kind);
                    }
                }
            }
            // W = Qp Ub (column blocks), Y = Ubᵀ W (row blocks).
            mul_right_blocks(
                &self.block_starts,
                qs.as_slice(),
                n,
                &self.ub,
                w.as_mut_slice(),
            );
            mul_left_blocks(
                &self.block_starts,
                &self.ubt,
                w.as_slice(),
                n,
                y.as_mut_slice(),
            );
        } else {
            let n = self.n();
            symmetric_part(q.as_slice(), qs.as_mut_slice(), n);
            if self.balanced {
                let qs = qs.as_mut_slice();
                for j in 0..n {
                    for i in 0..n {
                        qs[j * n + i] = self.balance_in(qs[j * n + i], i, j, kind);
                    }
                }
            }
            square_product(qs, &self.u, w);
            // Q̃ is symmetric and the back-substitution reads its upper triangle only.
            square_product_upper(&self.ut, w, y);
        }
    }

    /// `x ← V Y Vᵀ` ([`Equation::Direct`]) or `V⁻ᵀ Y V⁻¹` ([`Equation::Adjoint`]), exactly
    /// symmetric (upper triangle computed, mirrored). `y` holds `Y` and is overwritten
    /// (scratch, like `w`). With a split `U`, `Xp = Ub Y Ubᵀ` is formed blockwise and
    /// scattered to `x[perm r, perm c]`.
    pub(crate) fn congruence_out(
        &self,
        y: &mut DMatrix<f64>,
        w: &mut DMatrix<f64>,
        x: &mut DMatrix<f64>,
        kind: Equation,
    ) {
        if self.split {
            let n = self.n();
            mul_right_blocks(
                &self.block_starts,
                y.as_slice(),
                n,
                &self.ubt,
                w.as_mut_slice(),
            );
            mul_left_blocks(
                &self.block_starts,
                &self.ub,
                w.as_slice(),
                n,
                y.as_mut_slice(),
            );
            let perm = &self.perm;
            let xp = y.as_slice();
            let xs = x.as_mut_slice();
            for c in 0..n {
                for r in 0..=c {
                    let (i, j) = (perm[r], perm[c]);
                    let v = self.balance_out(0.5 * (xp[c * n + r] + xp[r * n + c]), i, j, kind);
                    xs[j * n + i] = v;
                    xs[i * n + j] = v;
                }
            }
        } else {
            let n = self.n();
            square_product(y, &self.ut, w);
            square_product_upper(&self.u, w, x);
            let xs = x.as_mut_slice();
            if self.balanced {
                for j in 0..n {
                    for i in 0..=j {
                        xs[j * n + i] = self.balance_out(xs[j * n + i], i, j, kind);
                    }
                }
            }
            mirror_upper(xs, n);
        }
    }

    /// Entry `(i, j)` of `Q` moved into balanced coordinates (`A = D Ab D⁻¹`): the direct
    /// equation needs `D⁻¹ Q D⁻¹`, the adjoint `D Q D`. Identity when not balanced.
    #[inline]
    fn balance_in(&self, v: f64, i: usize, j: usize, kind: Equation) -> f64 {
        if !self.balanced {
            v
        } else if kind == Equation::Direct {
            v / (self.d[i] * self.d[j])
        } else {
            v * (self.d[i] * self.d[j])
        }
    }

    /// Entry `(i, j)` of the solution moved back out of balanced coordinates (the inverse of
    /// [`Self::balance_in`]).
    #[inline]
    fn balance_out(&self, v: f64, i: usize, j: usize, kind: Equation) -> f64 {
        if !self.balanced {
            v
        } else if kind == Equation::Direct {
            v * (self.d[i] * self.d[j])
        } else {
            v / (self.d[i] * self.d[j])
        }
    }
}

/// `out = a b` for square `n x n` matrices (allocation-free kernel).
fn square_product(a: &DMatrix<f64>, b: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    let n = a.nrows();
    crate::kernels::nn(Nn {
        d: Dims { m: n, n, k: n },
        alpha: 1.0,
        a: strided(a),
        b: strided(b),
        bt: false,
        beta: 0.0,
        c: out.as_mut_slice(),
        ldc: n,
    });
}

/// `out = a b` on and above the diagonal only (square `n x n`; the rest of `out` holds
/// garbage), for products known to be symmetric: 4/7 of the flops of [`square_product`] at
/// n = 28.
fn square_product_upper(a: &DMatrix<f64>, b: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    let n = a.nrows();
    dispatch(NnUpper {
        n,
        k: n,
        a: strided(a),
        b: strided(b),
        c: out.as_mut_slice(),
        ldc: n,
    });
}

/// Blocks up to this order are multiplied by hand-written loops; larger ones by the
/// register-blocked kernel of [`crate::kernels`].
const SMALL_BLOCK: usize = 4;

/// `out = m · blockdiag(B_k)` where `m` is `rows x n` (column-major slice) and the diagonal
/// blocks of `b` (an `n x n` block-diagonal matrix, blocks at `starts`) are its only nonzeros:
/// column block `k` of `out` is `m[:, k] · B_k`.
fn mul_right_blocks(starts: &[usize], m: &[f64], rows: usize, b: &DMatrix<f64>, out: &mut [f64]) {
    let nb = b.nrows();
    let bv = b.as_slice();
    for w in starts.windows(2) {
        let (o, s) = (w[0], w[1] - w[0]);
        if s > SMALL_BLOCK {
            // out[:, o..o+s] = m[:, o..o+s] · B_k
            crate::kernels::nn(Nn {
                d: Dims {
                    m: rows,
                    n: s,
                    k: s,
                },
                alpha: 1.0,
                a: Strided {
                    data: &m[o * rows..],
                    ld: rows,
                },
                b: Strided {
                    data: &bv[o * nb + o..],
                    ld: nb,
                },
                bt: false,
                beta: 0.0,
                c: &mut out[o * rows..],
                ldc: rows,
            });
            continue;
        }
        for c in 0..s {
            let oc = &mut out[(o + c) * rows..(o + c + 1) * rows];
            let b0 = bv[(o + c) * nb + o];
            for (y, &x) in oc.iter_mut().zip(&m[o * rows..(o + 1) * rows]) {
                *y = b0 * x;
            }
            for k in 1..s {
                let bk = bv[(o + c) * nb + o + k];
                for (y, &x) in oc.iter_mut().zip(&m[(o + k) * rows..(o + k + 1) * rows]) {
                    *y += bk * x;
                }
            }
        }
    }
}

/// `out = blockdiag(B_k) · m` with `m` `n x cols`: row block `k` of `out` is `B_k · m[k, :]`.
fn mul_left_blocks(starts: &[usize], b: &DMatrix<f64>, m: &[f64], cols: usize, out: &mut [f64]) {
    let n = b.nrows();
    let bv = b.as_slice();
    let (mv, ov) = (&m[..n * cols], &mut out[..n * cols]);
    for w in starts.windows(2) {
        let (o, s) = (w[0], w[1] - w[0]);
        if s > SMALL_BLOCK {
            // out[o..o+s, :] = B_k · m[o..o+s, :]
            crate::kernels::nn(Nn {
                d: Dims {
                    m: s,
                    n: cols,
                    k: s,
                },
                alpha: 1.0,
                a: Strided {
                    data: &bv[o * n + o..],
                    ld: n,
                },
                b: Strided {
                    data: &mv[o..],
                    ld: n,
                },
                bt: false,
                beta: 0.0,
                c: &mut ov[o..],
                ldc: n,
            });
            continue;
        }
        match s {
            // A 1x1 block of `Ub` is exactly 1 (see `RealSchur::factor_blocks`).
            1 => {
                for (oc, mc) in ov.chunks_exact_mut(n).zip(mv.chunks_exact(n)) {
                    oc[o] = bv[o * n + o] * mc[o];
                }
            }
            2 => {
                let (b00, b10) = (bv[o * n + o], bv[o * n + o + 1]);
                let (b01, b11) = (bv[(o + 1) * n + o], bv[(o + 1) * n + o + 1]);
                for (oc, mc) in ov.chunks_exact_mut(n).zip(mv.chunks_exact(n)) {
                    let (x0, x1) = (mc[o], mc[o + 1]);
                    oc[o] = b00 * x0 + b01 * x1;
                    oc[o + 1] = b10 * x0 + b11 * x1;
                }
            }
            _ => {
                for (oc, mc) in ov.chunks_exact_mut(n).zip(mv.chunks_exact(n)) {
                    let mut acc = [0.0f64; SMALL_BLOCK];
                    for (k, &x) in mc[o..o + s].iter().enumerate() {
                        let bcol = &bv[(o + k) * n + o..(o + k) * n + o + s];
                        for (a, &bb) in acc[..s].iter_mut().zip(bcol) {
                            *a += bb * x;
                        }
                    }
                    oc[o..o + s].copy_from_slice(&acc[..s]);
                }
            }
        }
    }
}
