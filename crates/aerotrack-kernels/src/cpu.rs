//! Which SIMD build of a kernel this CPU runs. Every kernel computes the same arithmetic
//! per element in each build (exactly rounded fused multiply-adds where it writes them, no
//! reassociation), so the level changes only the speed, never a bit of the result.

/// Whether the CPU has AVX2 and FMA (checked once).
pub fn avx2_fma() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        static HAS: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
        *HAS.get_or_init(|| {
            std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
        })
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Whether the CPU has AVX-512F (checked once).
pub fn avx512() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        static HAS: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
        *HAS.get_or_init(|| std::arch::is_x86_feature_detected!("avx512f"))
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// A SIMD level of the x86-64 builds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum SimdLevel {
    /// The baseline target (SSE2).
    Baseline,
    /// AVX2 with FMA.
    Avx2,
    /// AVX-512F (with AVX2 and FMA).
    Avx512,
}

impl SimdLevel {
    /// The widest level this CPU has.
    pub fn detect() -> Self {
        if avx2_fma() {
            if avx512() {
                SimdLevel::Avx512
            } else {
                SimdLevel::Avx2
            }
        } else {
            SimdLevel::Baseline
        }
    }
}

/// Defines an elementwise kernel once and runs it compiled for AVX-512 or AVX2 when the
/// CPU has them (the widest first), else for the baseline target. The arithmetic is the
/// same in every build (no fused multiply-add is written and the compiler adds none), only
/// the vector width changes.
macro_rules! dispatched {
    ($(#[$m:meta])* fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $body:block) => {
        $(#[$m])*
        #[allow(clippy::too_many_arguments)]
        fn $name($($arg: $ty),*) {
            #[inline(always)]
            #[allow(clippy::too_many_arguments)]
            fn body($($arg: $ty),*) $body
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2,fma")]
            #[allow(clippy::too_many_arguments)]
            fn fast($($arg: $ty),*) {
                body($($arg),*)
            }
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx512f")]
            #[allow(clippy::too_many_arguments)]
            fn wide($($arg: $ty),*) {
                body($($arg),*)
            }
            #[cfg(target_arch = "x86_64")]
            if $crate::cpu::avx512() {
                // SAFETY: the CPU reported AVX-512F, which is all `wide` requires.
                #[allow(unsafe_code)]
                unsafe {
                    wide($($arg),*)
                };
                return;
            }
            #[cfg(target_arch = "x86_64")]
            if $crate::cpu::avx2_fma() {
                // SAFETY: the CPU reported AVX2 and FMA, which is all `fast` requires.
                #[allow(unsafe_code)]
                unsafe {
                    fast($($arg),*)
                };
                return;
            }
            body($($arg),*)
        }
    };
}

pub(crate) use dispatched;
