//! What the CPU can do, decided once per process.
//!
//! The default build targets baseline x86-64 (it must run on any node a
//! tile job lands on), so code that has a faster form for newer CPUs asks
//! here at run time: the pixel loop (`render::cpu`), the vector lanes of
//! soft-shadow disc points (`geometry::lanes`) and of the camera's ray
//! directions (`camera`), the linear scan's camera
//! rays four at a time and its shadow rays against four primitives at a
//! time (`accel::linear`), and the traversal of a triangle mesh
//! (`accel::mesh`). Both forms give the same bits.
//!
//! `RTX_BASELINE_CPU=1` in the environment makes every such choice take the
//! baseline form on any CPU (to compare the two; docs/performance.md).

/// Whether to take the AVX2 and FMA forms: the CPU has both, and
/// `RTX_BASELINE_CPU` is not set. Always false off x86-64.
#[inline]
pub fn has_avx2_and_fma() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        use std::sync::OnceLock;
        static DECISION: OnceLock<bool> = OnceLock::new();
        *DECISION.get_or_init(|| {
            std::env::var_os("RTX_BASELINE_CPU").is_none()
                && std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
        })
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}
