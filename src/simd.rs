//! Run-time detection of the vector instructions the fast paths use.

use std::sync::OnceLock;

/// Whether the CPU has AVX-512 (F, VL) with FMA and POPCNT, and `SPH_SCALAR=1`
/// is not set: the fast paths then use it, and results are the same either way
/// where a path promises it.
pub fn has_avx512() -> bool {
    static DETECTED: OnceLock<bool> = OnceLock::new();
    *DETECTED.get_or_init(|| {
        if std::env::var_os("SPH_SCALAR").is_some_and(|v| v == "1") {
            return false;
        }
        #[cfg(target_arch = "x86_64")]
        {
            std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx512vl")
                && std::arch::is_x86_feature_detected!("fma")
                && std::arch::is_x86_feature_detected!("popcnt")
        }
        #[cfg(not(target_arch = "x86_64"))]
        false
    })
}
