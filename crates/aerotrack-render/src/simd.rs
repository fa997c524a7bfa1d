//! Which build of the renderer's per-pixel passes runs: the baseline x86-64 one, or the same
//! code compiled with AVX2 enabled. Both compute every pixel with the same arithmetic in the
//! same order: the passes are written without intrinsics and without fused multiply-adds
//! (Rust never contracts `a * b + c`, and FMA is not among the enabled features), and the
//! compiler vectorises only what it can vectorise exactly (elementwise operations; no
//! reassociation of a sum). So the build changes the speed, never a bit: the AVX2 build
//! mostly saves the register copies that the baseline's two-operand instructions need and
//! runs the row passes (blur, Gaussian) eight floats at a time.
//!
//! The build is the widest this CPU has, unless the environment variable
//! [`LEVEL_VARIABLE`] (`AEROTRACK_SIMD`, the same variable the network kernels read) is
//! `baseline`. Any other value leaves the widest build: the project's command-line tools
//! check the variable's value and report a bad one before any work
//! (`aerotrack_cli::cli::parse_args`).

use std::sync::OnceLock;

/// The environment variable that forces the baseline build (`AEROTRACK_SIMD=baseline`).
pub const LEVEL_VARIABLE: &str = "AEROTRACK_SIMD";

/// A build of the per-pixel passes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum SimdBuild {
    /// Baseline x86-64 (SSE2), and every other architecture.
    Baseline,
    /// The same code compiled with AVX2 enabled (x86-64 CPUs that have it).
    Avx2,
}

impl SimdBuild {
    /// The widest build this CPU can run.
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            static HAS: OnceLock<bool> = OnceLock::new();
            if *HAS.get_or_init(|| std::arch::is_x86_feature_detected!("avx2")) {
                return SimdBuild::Avx2;
            }
        }
        SimdBuild::Baseline
    }

    /// The build a new [`crate::Renderer`] runs: the baseline when [`LEVEL_VARIABLE`] says
    /// `baseline`, else [`SimdBuild::detect`]. Read once per process.
    pub fn active() -> Self {
        static ACTIVE: OnceLock<SimdBuild> = OnceLock::new();
        *ACTIVE.get_or_init(|| {
            let forced = std::env::var(LEVEL_VARIABLE).ok();
            if forced.as_deref().map(str::trim) == Some("baseline") {
                SimdBuild::Baseline
            } else {
                SimdBuild::detect()
            }
        })
    }

    /// The build's name, as [`LEVEL_VARIABLE`] spells the level (`baseline`, `avx2`).
    pub fn name(self) -> &'static str {
        match self {
            SimdBuild::Baseline => "baseline",
            SimdBuild::Avx2 => "avx2",
        }
    }

    /// The builds this CPU can run, narrowest first.
    pub fn available() -> Vec<SimdBuild> {
        let top = SimdBuild::detect();
        [SimdBuild::Baseline, SimdBuild::Avx2]
            .into_iter()
            .filter(|b| *b <= top)
            .collect()
    }
}

/// `fn $name(build: SimdBuild, args…)`: runs `$body` compiled for AVX2 when `build` is
/// [`SimdBuild::Avx2`], and the same body compiled for the baseline otherwise. The body's
/// callees marked `#[inline]` are inlined into each build.
macro_rules! multiversion {
    ($(#[$meta:meta])* fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $body:block) => {
        $(#[$meta])*
        fn $name(build: $crate::simd::SimdBuild, $($arg: $ty),*) {
            #[inline(always)]
            fn body($($arg: $ty),*) $body
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2")]
            fn avx2($($arg: $ty),*) {
                body($($arg),*)
            }
            match build {
                #[cfg(target_arch = "x86_64")]
                $crate::simd::SimdBuild::Avx2 => {
                    // SAFETY: a `SimdBuild::Avx2` exists only where `SimdBuild::detect`
                    // found AVX2 on this CPU (`Renderer::set_simd` refuses it otherwise).
                    #[allow(unsafe_code)]
                    unsafe {
                        avx2($($arg),*)
                    }
                }
                _ => body($($arg),*),
            }
        }
    };
}
pub(crate) use multiversion;
