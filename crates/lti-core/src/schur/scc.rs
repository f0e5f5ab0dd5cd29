//! The block-triangular split: strongly connected components of the nonzero pattern of `A`
//! (Tarjan) give a symmetric permutation to block upper triangular form, whose diagonal
//! blocks are factored one by one.

use super::{dense_scratch_len, factor_dense, RealSchur};

impl RealSchur {
    /// Factors the block upper triangular `Pᵀ A P` block by block. On entry `t` holds `A`
    /// (balanced), `scc.perm` the permutation and `block_starts` the block offsets.
    pub(super) fn factor_blocks(
        &mut self,
        n: usize,
        cap: usize,
    ) -> std::result::Result<usize, (usize, usize)> {
        let perm = &self.basis.perm;
        // B = Pᵀ A P: B[r, c] = A[perm[r], perm[c]], built in `scratch`, then copied to `t`.
        let scratch = &mut self.scc.fbuf;
        scratch.resize(3 * n * n + dense_scratch_len(n), 0.0);
        let (b, rest) = scratch.split_at_mut(n * n);
        let a = self.t.as_slice();
        for c in 0..n {
            let src = &a[perm[c] * n..(perm[c] + 1) * n];
            for (dst, &pr) in b[c * n..(c + 1) * n].iter_mut().zip(perm.iter()) {
                *dst = src[pr];
            }
        }
        let t = self.t.as_mut_slice();
        t.copy_from_slice(b);
        let u = self.basis.u.as_mut_slice();
        u.iter_mut().for_each(|x| *x = 0.0);
        let ub = self.basis.ub.as_mut_slice();
        ub.iter_mut().for_each(|x| *x = 0.0);
        let (hb, rest) = rest.split_at_mut(n * n);
        let (zb, rest) = rest.split_at_mut(n * n);
        let ws = rest;
        let mut total = 0usize;
        for blk in self.basis.block_starts.windows(2) {
            let (o, e) = (blk[0], blk[1]);
            let s = e - o;
            if s == 1 {
                self.wr[o] = t[o * n + o];
                self.wi[o] = 0.0;
                u[o * n + perm[o]] = 1.0;
                ub[o * n + o] = 1.0;
                continue;
            }
            // Factor the diagonal block B_ii = U_i T_i U_iᵀ in a contiguous s x s buffer.
            let hb = &mut hb[..s * s];
            let zb = &mut zb[..s * s];
            for c in 0..s {
                hb[c * s..(c + 1) * s].copy_from_slice(&t[(o + c) * n + o..(o + c) * n + e]);
            }
            let its = factor_dense(
                hb,
                zb,
                s,
                &mut ws[..dense_scratch_len(s)],
                &mut self.wr[o..e],
                &mut self.wi[o..e],
                cap - total,
            )
            .map_err(|(its, row)| (total + its, o + row))?;
            total += its;
            for c in 0..s {
                t[(o + c) * n + o..(o + c) * n + e].copy_from_slice(&hb[c * s..(c + 1) * s]);
            }
            // Rows o..e of the columns right of the block: U_iᵀ B[i, j].
            for col in t[e * n..].chunks_exact_mut(n) {
                let x = &mut ws[..s];
                for (xk, zk) in x.iter_mut().zip(zb.chunks_exact(s)) {
                    *xk = zk.iter().zip(&col[o..e]).map(|(p, q)| p * q).sum();
                }
                col[o..e].copy_from_slice(x);
            }
            // Columns o..e of the rows above the block: B[k, i] U_i (into `b` as scratch).
            if o > 0 {
                let out = &mut b[..o * s];
                out.iter_mut().for_each(|x| *x = 0.0);
                for (oc, zc) in out.chunks_exact_mut(o).zip(zb.chunks_exact(s)) {
                    for (k, &zkc) in zc.iter().enumerate() {
                        let src = &t[(o + k) * n..(o + k) * n + o];
                        for (y, &v) in oc.iter_mut().zip(src) {
                            *y += zkc * v;
                        }
                    }
                }
                for (c, oc) in out.chunks_exact(o).enumerate() {
                    t[(o + c) * n..(o + c) * n + o].copy_from_slice(oc);
                }
            }
            // U = P blockdiag(U_i): U[perm[o + r], o + c] = U_i[r, c].
            for c in 0..s {
                let ucol = &mut u[(o + c) * n..(o + c + 1) * n];
                for r in 0..s {
                    ucol[perm[o + r]] = zb[c * s + r];
                }
                ub[(o + c) * n + o..(o + c) * n + e].copy_from_slice(&zb[c * s..(c + 1) * s]);
            }
        }
        Ok(total)
    }
}

/// Scratch of the strongly-connected-components search (Tarjan, iterative) and of the
/// block-wise factorization; kept across refactors so that nothing is allocated when the order
/// is unchanged.
#[derive(Debug, Clone, Default)]
pub(super) struct Scc {
    index: Vec<usize>,
    low: Vec<usize>,
    next: Vec<usize>,
    stack: Vec<usize>,
    call: Vec<usize>,
    comp: Vec<usize>,
    on_stack: Vec<bool>,
    count: Vec<usize>,
    fbuf: Vec<f64>,
}

impl Scc {
    /// Strongly connected components of the graph with an edge `i → j` for every off-diagonal
    /// `a[i, j] ≠ 0` (column-major `n x n`). Fills `perm` so that `Pᵀ A P` is block upper
    /// triangular with the components as diagonal blocks, in topological order (original order
    /// inside a block), and `starts` with the block offsets followed by `n`. Returns the number
    /// of blocks.
    pub(super) fn run(
        &mut self,
        a: &[f64],
        n: usize,
        starts: &mut Vec<usize>,
        perm: &mut Vec<usize>,
    ) -> usize {
        const UNSEEN: usize = usize::MAX;
        self.index.clear();
        self.index.resize(n, UNSEEN);
        self.low.resize(n, 0);
        self.next.resize(n, 0);
        self.comp.resize(n, 0);
        self.on_stack.clear();
        self.on_stack.resize(n, false);
        self.stack.clear();
        self.call.clear();
        let mut counter = 0;
        let mut ncomp = 0;
        for root in 0..n {
            if self.index[root] != UNSEEN {
                continue;
            }
            self.index[root] = counter;
            self.low[root] = counter;
            counter += 1;
            self.next[root] = 0;
            self.stack.push(root);
            self.on_stack[root] = true;
            self.call.push(root);
            while let Some(&v) = self.call.last() {
                let mut child = None;
                while self.next[v] < n {
                    let w = self.next[v];
                    self.next[v] += 1;
                    if w == v || a[w * n + v] == 0.0 {
                        continue;
                    }
                    if self.index[w] == UNSEEN {
                        child = Some(w);
                        break;
                    }
                    if self.on_stack[w] {
                        self.low[v] = self.low[v].min(self.index[w]);
                    }
                }
                if let Some(w) = child {
                    self.index[w] = counter;
                    self.low[w] = counter;
                    counter += 1;
                    self.next[w] = 0;
                    self.stack.push(w);
                    self.on_stack[w] = true;
                    self.call.push(w);
                    continue;
                }
                self.call.pop();
                if let Some(&p) = self.call.last() {
                    self.low[p] = self.low[p].min(self.low[v]);
                }
                if self.low[v] == self.index[v] {
                    while let Some(x) = self.stack.pop() {
                        self.on_stack[x] = false;
                        self.comp[x] = ncomp;
                        if x == v {
                            break;
                        }
                    }
                    ncomp += 1;
                }
            }
        }
        // Tarjan emits a component after every component reachable from it: reverse the order
        // so that edges go from earlier to later blocks (block upper triangular).
        self.count.clear();
        self.count.resize(ncomp + 1, 0);
        for &c in &self.comp[..n] {
            self.count[ncomp - c] += 1;
        }
        starts.clear();
        let mut acc = 0;
        for k in 0..ncomp {
            starts.push(acc);
            let c = self.count[k + 1];
            self.count[k + 1] = acc;
            acc += c;
        }
        starts.push(n);
        perm.resize(n, 0);
        for v in 0..n {
            let b = ncomp - 1 - self.comp[v];
            perm[self.count[b + 1]] = v;
            self.count[b + 1] += 1;
        }
        ncomp
    }
}
