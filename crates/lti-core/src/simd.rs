//! Runtime SIMD dispatch, shared by every kernel of the crate (the dense products of
//! [`crate::kernels`], the Hessenberg/QR sweeps of the Schur factorization, the Bartels–Stewart
//! back-substitution).
//!
//! The crate is compiled for baseline x86-64 (SSE2), but the kernels are 2-3x faster with
//! 256-bit vectors and fused multiply-adds. A kernel body is written once, generic over a
//! [`pulp::Simd`] token `S` ([`Kernel::run`]); [`dispatch`] runs it as `pulp::x86::V3` (AVX2 +
//! FMA) inside `pulp`'s `#[target_feature]` trampoline when the CPU has those features, which
//! keeps the crate free of `unsafe`, and as `pulp::Scalar` otherwise. Only these two tokens
//! are ever used. Bodies that only need fused multiply-adds take the token's type and use
//! [`madd`] (the compiler vectorizes them); bodies that need explicit vectors (the Schur
//! sweeps) use the token's vector operations as well.

/// A kernel body compiled for a given instruction set: `S` is `pulp::Scalar` (plain
/// arithmetic) or `pulp::x86::V3` (AVX2 + FMA, only ever instantiated inside an FMA-enabled
/// context). Every callee of `run` should be `#[inline(always)]` so that it is compiled
/// inside that context too.
pub(crate) trait Kernel {
    type Output;
    fn run<S: pulp::Simd>(self, simd: S) -> Self::Output;
}

#[cfg(target_arch = "x86_64")]
struct V3Call<K>(pulp::x86::V3, K);

#[cfg(target_arch = "x86_64")]
impl<K: Kernel> pulp::NullaryFnOnce for V3Call<K> {
    type Output = K::Output;
    #[inline(always)]
    fn call(self) -> K::Output {
        self.1.run(self.0)
    }
}

/// Runs `k` with AVX2 + FMA when the CPU has them, else with baseline arithmetic.
#[inline(always)]
pub(crate) fn dispatch<K: Kernel>(k: K) -> K::Output {
    #[cfg(target_arch = "x86_64")]
    if let Some(simd) = pulp::x86::V3::try_new() {
        return simd.vectorize(V3Call(simd, k));
    }
    k.run(pulp::Scalar)
}

/// `a·b + c` in the kernels: fused (one rounding, one instruction) in the AVX2+FMA
/// instantiation, a plain multiply and add in the scalar one (`f64::mul_add` without hardware
/// FMA is a slow libm call).
#[inline(always)]
pub(crate) fn madd<S: pulp::Simd>(a: f64, b: f64, c: f64) -> f64 {
    if S::IS_SCALAR {
        a * b + c
    } else {
        a.mul_add(b, c)
    }
}
