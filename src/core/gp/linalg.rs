//! The Cholesky factor of a correlation matrix, on nalgebra for small matrices and on faer
//! (blocked, SIMD) for large ones. Matrices cross this boundary as column-major `Vec<f64>`.
//!
//! Measured on the 2-core development machine (docs/BENCHMARKS.md): faer's factor-and-inverse
//! is several times faster than nalgebra's from a few hundred points on, while below
//! [`FAER_FROM`] points nalgebra's unblocked code has less overhead per call.

use nalgebra::{Cholesky, DMatrix, Dyn};

/// Matrices of at least this many rows are factored by faer.
pub const FAER_FROM: usize = 64;

/// A Cholesky factor `R = L Lᵀ`.
#[derive(Debug, Clone)]
pub enum Factor {
    /// nalgebra's unblocked factor.
    Small(Cholesky<f64, Dyn>),
    /// faer's blocked factor.
    Large(faer::linalg::solvers::Llt<f64>),
}

/// Runs a block compiled for the widest vector instructions this machine has, detected at run
/// time (AVX2 on most x86-64 machines) by pulp, the SIMD layer faer is built on, so that the
/// plain loops in it and in the `#[inline(always)]` helpers it calls (such as
/// [`super::kernel::exp`] and [`super::Kernel::corr_of_squared_in_place`]) use four lanes
/// instead of two. The results are the same bits as without: Rust never fuses a multiply and
/// an add by itself, and the arithmetic and square roots are correctly rounded at any width.
///
/// `vectorised!(<'a> (name: Type = value, ...) -> Output { body })`: the captures are listed
/// with their types (`'a` their lifetime), because the block becomes the `#[inline(always)]`
/// method of a small struct. A closure would not do: one called from each of pulp's
/// variants is too large to inline and so is compiled once, for two lanes.
macro_rules! vectorised {
    (<$lt:lifetime> ($($name:ident: $ty:ty = $val:expr),* $(,)?) -> $ret:ty $body:block) => {{
        struct Op<$lt> {
            $($name: $ty,)*
            _life: ::std::marker::PhantomData<&$lt ()>,
        }
        impl<$lt> ::pulp::WithSimd for Op<$lt> {
            type Output = $ret;
            #[inline(always)]
            fn with_simd<S: ::pulp::Simd>(self, _: S) -> $ret {
                let Op { $($name,)* .. } = self;
                $body
            }
        }
        ::pulp::Arch::new().dispatch(Op {
            $($name: $val,)*
            _life: ::std::marker::PhantomData,
        })
    }};
}
pub(crate) use vectorised;

/// `Σ c_k f(x_k)` in four interleaved partial sums, so that the additions do not wait on each
/// other (one running sum is one chain of dependent additions, about 4 cycles each) and the
/// loop vectorises. Differs from the sequential sum by round-off only.
#[inline(always)]
pub fn weighted_sum<T: Copy>(c: &[f64], x: &[T], f: impl Fn(T) -> f64) -> f64 {
    let mut acc = [0.0; 4];
    let (cc, xc) = (c.chunks_exact(4), x.chunks_exact(4));
    let tail: f64 = cc
        .remainder()
        .iter()
        .zip(xc.remainder())
        .map(|(c, x)| c * f(*x))
        .sum();
    for (c, x) in cc.zip(xc) {
        for q in 0..4 {
            acc[q] += c[q] * f(x[q]);
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// `Σ a_k b_k` ([`weighted_sum`]'s partial sums).
#[inline(always)]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    weighted_sum(a, b, |v| v)
}

/// Copies the lower triangle of the column-major `m × m` matrix `a` onto its upper triangle,
/// in square tiles small enough that a tile's reads and writes stay in the L1 cache.
pub fn mirror_lower(a: &mut [f64], m: usize) {
    const TILE: usize = 32;
    for jb in (0..m).step_by(TILE) {
        for ib in (jb..m).step_by(TILE) {
            for j in jb..(jb + TILE).min(m) {
                for i in ib.max(j + 1)..(ib + TILE).min(m) {
                    a[j + i * m] = a[i + j * m];
                }
            }
        }
    }
}

/// `y += a x` (as long as `y`) in blocks of four: one vector operation per block on AVX2.
/// The columns of small factors are a few tens long, and a loop the compiler vectorises on its
/// own takes sixteen at a time, leaving such columns to its one-by-one remainder.
#[inline(always)]
fn axpy(y: &mut [f64], a: f64, x: &[f64]) {
    let x = &x[..y.len()];
    let (yh, yt) = y.as_chunks_mut::<4>();
    let (xh, xt) = x.as_chunks::<4>();
    for (yv, xv) in yh.iter_mut().zip(xh) {
        *yv = [
            yv[0] + a * xv[0],
            yv[1] + a * xv[1],
            yv[2] + a * xv[2],
            yv[3] + a * xv[3],
        ];
    }
    for (yv, xv) in yt.iter_mut().zip(xt) {
        *yv += a * xv;
    }
}

/// [`dot`] with whole-number weights `w` (a resample's multiplicities): `Σ a_k w_k`.
#[inline(always)]
pub fn dot_counts(a: &[f64], w: &[u16]) -> f64 {
    weighted_sum(a, w, f64::from)
}

impl Factor {
    /// Factors the symmetric positive definite `n×n` matrix `a` (column-major, both triangles
    /// filled), choosing the library by size; `None` if it is not positive definite.
    pub fn new(a: Vec<f64>, n: usize) -> Option<Self> {
        if n >= FAER_FROM {
            Self::new_faer(&a, n)
        } else {
            Self::new_nalgebra(a, n)
        }
    }

    /// Factors with nalgebra whatever the size.
    pub fn new_nalgebra(a: Vec<f64>, n: usize) -> Option<Self> {
        Cholesky::new(DMatrix::from_vec(n, n, a)).map(Factor::Small)
    }

    /// Factors with faer whatever the size.
    pub fn new_faer(a: &[f64], n: usize) -> Option<Self> {
        faer::MatRef::from_column_major_slice(a, n, n)
            .llt(faer::Side::Lower)
            .ok()
            .map(Factor::Large)
    }

    /// Order of the matrix.
    pub fn n(&self) -> usize {
        match self {
            Factor::Small(c) => c.l_dirty().nrows(),
            Factor::Large(c) => c.L().nrows(),
        }
    }

    /// `log det R`.
    pub fn log_det(&self) -> f64 {
        let n = self.n();
        2.0 * match self {
            Factor::Small(c) => c.l_dirty().diagonal().iter().map(|d| d.ln()).sum::<f64>(),
            Factor::Large(c) => (0..n).map(|i| c.L()[(i, i)].ln()).sum::<f64>(),
        }
    }

    /// `R⁻¹ B` for an `n×m` column-major `B`, in place.
    pub fn solve_in_place(&self, b: &mut [f64], m: usize) {
        let n = self.n();
        match self {
            Factor::Small(c) => {
                let mut bm = DMatrix::from_column_slice(n, m, b);
                c.solve_mut(&mut bm);
                b.copy_from_slice(bm.as_slice());
            }
            Factor::Large(c) => {
                use faer::linalg::solvers::Solve;
                c.solve_in_place(faer::MatMut::from_column_major_slice_mut(b, n, m));
            }
        }
    }

    /// `R⁻¹ b` for one vector.
    pub fn solve(&self, b: &[f64]) -> Vec<f64> {
        let mut out = b.to_vec();
        self.solve_in_place(&mut out, 1);
        out
    }

    /// `L⁻¹ B` for an `n×m` column-major `B`, in place (one triangular solve: half the work of
    /// [`Factor::solve_in_place`], enough for quadratic forms `bᵀR⁻¹b = |L⁻¹b|²`).
    pub fn lower_solve_in_place(&self, b: &mut [f64], m: usize) {
        let n = self.n();
        match self {
            Factor::Small(c) => {
                let mut bm = DMatrix::from_column_slice(n, m, b);
                c.l_dirty().solve_lower_triangular_mut(&mut bm);
                b.copy_from_slice(bm.as_slice());
            }
            Factor::Large(c) => {
                faer::linalg::triangular_solve::solve_lower_triangular_in_place(
                    c.L(),
                    faer::MatMut::from_column_major_slice_mut(b, n, m),
                    faer::Par::Seq,
                );
            }
        }
    }

    /// `L B` for an `n×m` column-major `B` (correlated draws from independent normals).
    pub fn lower_mul(&self, b: &[f64], m: usize) -> Vec<f64> {
        let n = self.n();
        match self {
            Factor::Small(c) => (c.l() * DMatrix::from_column_slice(n, m, b))
                .as_slice()
                .to_vec(),
            Factor::Large(c) => {
                vectorised!(<'a> (c: &'a faer::linalg::solvers::Llt<f64> = c, b: &'a [f64] = b, n: usize = n, m: usize = m) -> Vec<f64> {
                    // The product by columns of L here, not faer's matrix product: that product
                    // (gemm's AVX-512 kernels) returns with the vector registers' upper halves
                    // in use, after which every libm `exp` of the process ran about 15x slower
                    // until some other faer routine cleared them (measured on this machine's
                    // Xeon, docs/BENCHMARKS.md, 2026-12-17 night). Column k of L, in L1, is
                    // added to every output column in turn.
                    let l = c.L();
                    let mut out = vec![0.0; n * m];
                    let mut col = Vec::with_capacity(n);
                    for k in 0..n {
                        col.clear();
                        col.extend((k..n).map(|i| l[(i, k)]));
                        for j in 0..m {
                            let z = b[k + j * n];
                            if z != 0.0 {
                                for (o, v) in out[j * n + k..(j + 1) * n].iter_mut().zip(&col) {
                                    *o += v * z;
                                }
                            }
                        }
                    }
                    out
                })
            }
        }
    }

    /// `R⁻¹` as [`Factor::inverse`], with nalgebra's factor computed as LAPACK's `potri` does
    /// it: the triangle `M = L⁻¹`, then `R⁻¹ = Mᵀ M` (the lower triangle, mirrored). That is
    /// `n³/3` multiply-adds where nalgebra's `inverse`, two triangular solves against the
    /// identity, takes `n³`. Both steps are sums of scaled columns into one column (no
    /// horizontal sums, no chain from one row's result to the next), which vectorise. faer's
    /// factor uses faer's inverse, which works the same way, blocked.
    pub fn inverse_by_triangles(&self) -> Vec<f64> {
        let Factor::Small(c) = self else {
            return self.inverse();
        };
        let l = c.l_dirty();
        let n = l.nrows();
        vectorised!(<'a> (l: &'a [f64] = l.as_slice(), n: usize = n) -> Vec<f64> {
            // U = Mᵀ (upper triangular), column by column: row k of L M = I reads
            // U[.., k] = (e_k - Σ_{m<k} L_km U[.., m]) / L_kk, and U[.., m] is zero below m.
            let mut u = vec![0.0; n * n];
            for k in 0..n {
                let (done, rest) = u.split_at_mut(k * n);
                let col = &mut rest[..k + 1];
                for m in 0..k {
                    let f = l[k + m * n];
                    axpy(&mut col[..m + 1], -f, &done[m * n..m * n + m + 1]);
                }
                col[k] = 1.0;
                let inv = 1.0 / l[k + k * n];
                for x in col.iter_mut() {
                    *x *= inv;
                }
            }
            // (U Uᵀ)_ij = Σ_{k ≥ max(i, j)} U_ik U_jk: column j's rows i ≥ j gather
            // U_jk U[j..=k, k] over k ≥ j.
            let mut out = vec![0.0; n * n];
            for j in 0..n {
                let col = &mut out[j * n..(j + 1) * n];
                for k in j..n {
                    let f = u[j + k * n];
                    axpy(&mut col[j..k + 1], f, &u[k * n + j..k * n + k + 1]);
                }
            }
            for j in 0..n {
                for i in 0..j {
                    out[i + j * n] = out[j + i * n];
                }
            }
            out
        })
    }

    /// `R⁻¹`, column-major, both triangles.
    pub fn inverse(&self) -> Vec<f64> {
        match self {
            Factor::Small(c) => c.inverse().as_slice().to_vec(),
            Factor::Large(c) => {
                use faer::linalg::solvers::DenseSolveCore;
                let inv = c.inverse();
                let n = inv.nrows();
                let mut out = Vec::with_capacity(n * n);
                for j in 0..n {
                    out.extend_from_slice(inv.col_as_slice(j));
                }
                out
            }
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn mirror_lower_makes_the_matrix_symmetric_and_keeps_the_lower_triangle() {
        // Sizes below, at and across the tile of 32.
        for m in [1, 5, 31, 32, 33, 70] {
            let lower = |i: usize, j: usize| (i * 1000 + j) as f64;
            let mut a = vec![f64::NAN; m * m];
            for j in 0..m {
                for i in j..m {
                    a[i + j * m] = lower(i, j);
                }
            }
            mirror_lower(&mut a, m);
            for j in 0..m {
                for i in 0..m {
                    let (r, c) = if i >= j { (i, j) } else { (j, i) };
                    assert_eq!(a[i + j * m], lower(r, c), "m = {m}, ({i}, {j})");
                }
            }
        }
    }

    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The interleaved sum equals the sequential one to round-off, for every length (the
        /// tail included): any summation order of the same products is within
        /// `(n - 1) u Σ|a_k b_k|` of the exact sum, `u = 2⁻⁵³` (Higham, "Accuracy and
        /// Stability of Numerical Algorithms", 2nd ed., (3.5)), so two orders are within twice
        /// that of each other.
        #[test]
        fn the_interleaved_dot_is_the_sum_to_round_off(
            ab in proptest::collection::vec((-1e3f64..1e3, -1e3f64..1e3), 0..70)
        ) {
            let (a, b): (Vec<f64>, Vec<f64>) = ab.into_iter().unzip();
            let seq: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
            let abs: f64 = a.iter().zip(&b).map(|(x, y)| (x * y).abs()).sum();
            let bound = 2.0 * a.len().saturating_sub(1) as f64 * (f64::EPSILON / 2.0) * abs;
            prop_assert!((dot(&a, &b) - seq).abs() <= bound, "{} vs {seq}", dot(&a, &b));
        }
    }

    fn spd(n: usize) -> Vec<f64> {
        // A Matern-like correlation of points on a line plus a small nugget: positive definite.
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                let r = (i as f64 - j as f64).abs() / n as f64 * 4.0;
                a[i + j * n] = (-r).exp() * (1.0 + r) + if i == j { 1e-6 } else { 0.0 };
            }
        }
        a
    }

    #[test]
    fn nalgebra_and_faer_agree() {
        for n in [5, 70] {
            let a = spd(n);
            let (s, l) = (
                Factor::new_nalgebra(a.clone(), n).unwrap(),
                Factor::new_faer(&a, n).unwrap(),
            );
            assert!((s.log_det() - l.log_det()).abs() < 1e-9 * (1.0 + s.log_det().abs()));
            let b: Vec<f64> = (0..2 * n).map(|i| (i as f64 * 0.37).sin()).collect();
            for f in [Factor::solve_in_place, Factor::lower_solve_in_place] {
                let (mut x, mut y) = (b.clone(), b.clone());
                f(&s, &mut x, 2);
                f(&l, &mut y, 2);
                let scale = x.iter().fold(1.0f64, |m, v| m.max(v.abs()));
                assert!(x.iter().zip(&y).all(|(p, q)| (p - q).abs() < 1e-8 * scale));
            }
            // L B: the same product from either factor, and L Lᵀ rebuilds the matrix.
            let (ps, pl) = (s.lower_mul(&b, 2), l.lower_mul(&b, 2));
            let scale = ps.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            assert!(
                ps.iter()
                    .zip(&pl)
                    .all(|(p, q)| (p - q).abs() < 1e-12 * scale)
            );
            let mut eye = vec![0.0; n * n];
            for i in 0..n {
                eye[i + i * n] = 1.0;
            }
            let lower = l.lower_mul(&eye, n);
            for i in 0..n {
                for j in 0..n {
                    let llt: f64 = (0..n).map(|k| lower[i + k * n] * lower[j + k * n]).sum();
                    assert!((llt - a[i + j * n]).abs() < 1e-12, "{n}: ({i}, {j})");
                }
            }
            // The inverse by triangles: nalgebra's to the bound the two factors' inverses are
            // held to below, and R R⁻¹ = I (the same bound: both are cond(R) ε).
            let it = s.inverse_by_triangles();
            let scale_t = it.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            assert!(
                it.iter()
                    .zip(&s.inverse())
                    .all(|(p, q)| (p - q).abs() < 1e-8 * scale_t)
            );
            for i in 0..n {
                for j in 0..n {
                    let ri: f64 = (0..n).map(|k| a[i + k * n] * it[k + j * n]).sum();
                    let want = if i == j { 1.0 } else { 0.0 };
                    assert!((ri - want).abs() < 1e-8, "{n}: (R R⁻¹)({i}, {j}) = {ri}");
                }
            }
            assert_eq!(l.inverse_by_triangles(), l.inverse());
            let (is, il) = (s.inverse(), l.inverse());
            let scale = is.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            assert!(
                is.iter()
                    .zip(&il)
                    .all(|(p, q)| (p - q).abs() < 1e-8 * scale)
            );
        }
        let mut bad = spd(4);
        bad[0] = -1.0;
        assert!(Factor::new_nalgebra(bad.clone(), 4).is_none());
        assert!(Factor::new_faer(&bad, 4).is_none());
    }
}
