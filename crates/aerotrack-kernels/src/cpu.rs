//! Which SIMD build of a kernel runs. Every kernel computes the same arithmetic per element
//! in each build (exactly rounded fused multiply-adds where it writes them, reductions in
//! an order fixed by the algorithm, never by the vector width), so the level changes only
//! the speed, never a bit of the result.
//!
//! The level is the widest this CPU has, unless the environment variable
//! [`LEVEL_VARIABLE`] (`AEROTRACK_SIMD`) names a narrower one: `baseline`, `avx2` or
//! `avx512`. That is how one machine runs, and tests compare, every build it can execute.
//! A value that is not a level, or a level this CPU lacks, is reported by [`check_forced`]
//! (the binaries stop on it with exit code 2) and otherwise ignored: the kernels never run
//! instructions the CPU does not have.

use std::sync::OnceLock;

/// The environment variable that forces a level.
pub const LEVEL_VARIABLE: &str = "AEROTRACK_SIMD";

/// Whether the CPU has AVX2 and FMA (checked once).
pub fn avx2_fma() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        static HAS: OnceLock<bool> = OnceLock::new();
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
        static HAS: OnceLock<bool> = OnceLock::new();
        *HAS.get_or_init(|| std::arch::is_x86_feature_detected!("avx512f"))
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// A SIMD level of the x86-64 builds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum SimdLevel {
    /// The baseline target (SSE2; fused multiply-adds through libm's exactly rounded
    /// `fmaf`, which is slow).
    Baseline,
    /// AVX2 with FMA.
    Avx2,
    /// AVX-512F (with AVX2 and FMA).
    Avx512,
}

impl SimdLevel {
    /// Every level, narrowest first.
    pub const ALL: [SimdLevel; 3] = [SimdLevel::Baseline, SimdLevel::Avx2, SimdLevel::Avx512];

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

    /// The level the kernels run: the forced one when [`LEVEL_VARIABLE`] names a level this
    /// CPU has, else [`SimdLevel::detect`]. Read once per process.
    pub fn active() -> Self {
        static ACTIVE: OnceLock<SimdLevel> = OnceLock::new();
        *ACTIVE.get_or_init(|| match check_forced() {
            Ok(Some(level)) => level,
            _ => SimdLevel::detect(),
        })
    }

    /// The levels this CPU can run, narrowest first.
    pub fn available() -> Vec<SimdLevel> {
        let top = SimdLevel::detect();
        SimdLevel::ALL.into_iter().filter(|l| *l <= top).collect()
    }

    /// The name [`LEVEL_VARIABLE`] takes.
    pub fn name(self) -> &'static str {
        match self {
            SimdLevel::Baseline => "baseline",
            SimdLevel::Avx2 => "avx2",
            SimdLevel::Avx512 => "avx512",
        }
    }

    /// The level of a name (`baseline`, `avx2`, `avx512`).
    pub fn from_name(name: &str) -> Option<Self> {
        SimdLevel::ALL.into_iter().find(|l| l.name() == name)
    }
}

impl std::fmt::Display for SimdLevel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The level [`LEVEL_VARIABLE`] forces: `Ok(None)` when it is unset or empty, an error
/// naming the variable when its value is not a level or is a level this CPU lacks.
///
/// # Errors
/// A one-line message for the user.
pub fn check_forced() -> Result<Option<SimdLevel>, String> {
    parse_forced(
        std::env::var_os(LEVEL_VARIABLE).as_deref(),
        SimdLevel::detect(),
    )
}

/// [`check_forced`] for a value of the variable and the widest level of a CPU.
///
/// # Errors
/// A one-line message for the user.
pub fn parse_forced(
    value: Option<&std::ffi::OsStr>,
    top: SimdLevel,
) -> Result<Option<SimdLevel>, String> {
    let Some(value) = value else {
        return Ok(None);
    };
    let Some(value) = value.to_str().map(str::trim) else {
        return Err(format!(
            "{LEVEL_VARIABLE}: expected baseline, avx2 or avx512, got a value that is not UTF-8"
        ));
    };
    if value.is_empty() {
        return Ok(None);
    }
    let Some(level) = SimdLevel::from_name(value) else {
        let shown: String = value.chars().take(40).collect();
        return Err(format!(
            "{LEVEL_VARIABLE}: expected baseline, avx2 or avx512, got {shown:?}"
        ));
    };
    if level > top {
        return Err(format!(
            "{LEVEL_VARIABLE}={level}: this CPU has no {level} (its widest level is {top})"
        ));
    }
    Ok(Some(level))
}

/// Defines an elementwise kernel once and runs it compiled for AVX-512 or AVX2 when the
/// active level allows them, else for the baseline target. The arithmetic is the same in
/// every build (no fused multiply-add is written and the compiler adds none), only the
/// vector width changes.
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
            #[target_feature(enable = "avx512f,avx2,fma")]
            #[allow(clippy::too_many_arguments)]
            fn wide($($arg: $ty),*) {
                body($($arg),*)
            }
            #[cfg(target_arch = "x86_64")]
            match $crate::cpu::SimdLevel::active() {
                $crate::cpu::SimdLevel::Avx512 => {
                    // SAFETY: the active level is at most the detected one, so the CPU
                    // reported AVX-512F, AVX2 and FMA, all `wide` requires.
                    #[allow(unsafe_code)]
                    unsafe {
                        wide($($arg),*)
                    };
                    return;
                }
                $crate::cpu::SimdLevel::Avx2 => {
                    // SAFETY: the CPU reported AVX2 and FMA, all `fast` requires.
                    #[allow(unsafe_code)]
                    unsafe {
                        fast($($arg),*)
                    };
                    return;
                }
                $crate::cpu::SimdLevel::Baseline => {}
            }
            body($($arg),*)
        }
    };
}

pub(crate) use dispatched;
