//! Which vector unit the hot kernels run on.
//!
//! The release binary is built for baseline x86-64 (SSE2), so that it runs on every machine;
//! the kernels that bound the evaluator ([`Tiles::run`](crate::model::field::expansion::Tiles::run),
//! [`segment_times`](crate::evaluation::cpu::segment_times), the sums of
//! [`SplineTable::sample`](crate::model::spline::SplineTable::sample)) also carry a build of
//! themselves for AVX2, chosen here at run time. Both builds do the same IEEE operations in the same
//! order (AVX2 without FMA, which would fuse and round differently), so the choice changes
//! the speed and never a bit of the result.

/// Whether the processor has AVX2 (the standard library caches the answer).
pub fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    return std::arch::is_x86_feature_detected!("avx2");
    #[cfg(not(target_arch = "x86_64"))]
    false
}
