//! What the CPU offers the hot loops: the plant's right-hand side and the interlock's checks
//! have an AVX2 build (no FMA, so the results are those of the baseline build) chosen at run
//! time with [`avx2_detected`].

/// Whether this CPU runs the AVX2 builds (always `false` off x86-64).
pub(crate) fn avx2_detected() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}
