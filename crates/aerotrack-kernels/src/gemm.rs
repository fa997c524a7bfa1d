//! Matrix products in a fixed order: every element of C = [C +] A·B is one chain of
//! exactly rounded fused multiply-adds over the reduction index in ascending order, started
//! from its initial value (C's own, or zero). Vectors run across the outputs only, never
//! across the reduction, so the SIMD level, the register tile, the cache blocking and the
//! thread give the same bits: a chain cut into blocks of [`KC`] and resumed from the value
//! stored in C is the same chain, since a stored `f32` is the rounded value itself.
//!
//! The layout is the usual one of small dense kernels (the BLIS scheme): B is packed into
//! panels of `NR` columns (`kc × NR`, contiguous), A into strips of `MR` rows, and a
//! register tile of `MR × NR` accumulators runs down the reduction. The tile is the only
//! thing the level changes: 4 × 8 on the baseline target, 6 × 16 with AVX2 (12 of its 16
//! registers), 8 × 32 with AVX-512 (16 of 32, written out by hand: the compiler leaves the
//! generic loops rolled at that size and runs them from memory, 14× slower).
//!
//! A weight that several products share (the GRU's recurrent matrix, used at every step)
//! is packed once into a [`PackedB`].

use std::cell::RefCell;

use crate::cpu::SimdLevel;

/// The reduction block: a chain of more terms is stored and resumed every `KC` terms, so
/// that the packed panels stay in the cache.
pub const KC: usize = 256;

/// Rows and columns of the register tile at a level.
pub const fn tile(level: SimdLevel) -> (usize, usize) {
    match level {
        SimdLevel::Baseline => (4, 8),
        SimdLevel::Avx2 => (6, 16),
        SimdLevel::Avx512 => (8, 32),
    }
}

/// A matrix B (k × n) packed for the products of one level: for each block of [`KC`]
/// reduction indices, its panels of `NR` columns one after the other, each `kc × NR`
/// row-major with the last panel's missing columns zero.
#[derive(Clone, Debug)]
pub struct PackedB {
    k: usize,
    n: usize,
    /// Whose register tile it is packed for.
    tile: SimdLevel,
    /// The widest instructions it runs with: the tile's level, narrowed to the CPU's.
    exec: SimdLevel,
    data: Vec<f32>,
}

impl PackedB {
    /// Packs B (k × n) given by its row and column strides, for the active level.
    ///
    /// Panics if a stride reaches outside `b` (a programming error of the caller).
    pub fn new(k: usize, n: usize, b: &[f32], strides: (usize, usize)) -> Self {
        Self::at_level(SimdLevel::active(), k, n, b, strides)
    }

    /// [`PackedB::new`] for the register tile of `level`, run with the widest instructions
    /// the CPU has up to `level`: a level the CPU lacks still runs its tile shape, in
    /// narrower instructions, so that one machine can test every level's blocking.
    pub fn at_level(
        level: SimdLevel,
        k: usize,
        n: usize,
        b: &[f32],
        (b_rs, b_cs): (usize, usize),
    ) -> Self {
        let exec = level.min(SimdLevel::detect());
        if k > 0 && n > 0 {
            assert!(
                (k - 1) * b_rs + (n - 1) * b_cs < b.len(),
                "gemm: B out of bounds"
            );
        }
        let nr = tile(level).1;
        let panels = n.div_ceil(nr);
        let mut data = vec![0.0f32; k * panels * nr];
        let mut at = 0;
        let mut p0 = 0;
        while p0 < k {
            let kc = KC.min(k - p0);
            for jp in 0..panels {
                let j0 = jp * nr;
                let w = nr.min(n - j0);
                let panel = &mut data[at..at + kc * nr];
                if b_cs == 1 {
                    // B's rows are contiguous: copy row pieces
                    for p in 0..kc {
                        let base = (p0 + p) * b_rs + j0;
                        panel[p * nr..p * nr + w].copy_from_slice(&b[base..base + w]);
                    }
                } else {
                    // B is a transpose (a layer's weight read as Wᵀ): read each of its
                    // columns contiguously, write it down the panel
                    for jj in 0..w {
                        let base = p0 * b_rs + (j0 + jj) * b_cs;
                        for p in 0..kc {
                            panel[p * nr + jj] = b[base + p * b_rs];
                        }
                    }
                }
                at += kc * nr;
            }
            p0 += kc;
        }
        Self {
            k,
            n,
            tile: level,
            exec,
            data,
        }
    }

    /// Its reduction length k.
    pub fn k(&self) -> usize {
        self.k
    }

    /// Its columns n.
    pub fn n(&self) -> usize {
        self.n
    }
}

thread_local! {
    /// This thread's strip of packed A rows, reused between calls.
    static STRIP: RefCell<Vec<f32>> = const { RefCell::new(Vec::new()) };
}

/// C (m × n, row stride `c_rs`, unit column stride) = [C +] A·B with A (m × k) given by its
/// row and column strides and B packed; `accumulate` false starts every chain from zero.
///
/// Panics if a stride reaches outside its slice (a programming error of the caller).
pub fn gemm_packed(
    m: usize,
    c: &mut [f32],
    c_rs: usize,
    accumulate: bool,
    a: &[f32],
    a_strides: (usize, usize),
    b: &PackedB,
) {
    let (n, k) = (b.n, b.k);
    if m == 0 || n == 0 {
        return;
    }
    assert!(
        c_rs >= n && (m - 1) * c_rs + n <= c.len(),
        "gemm: C out of bounds"
    );
    if k == 0 {
        if !accumulate {
            for row in c.chunks_mut(c_rs).take(m) {
                row[..n].fill(0.0);
            }
        }
        return;
    }
    let (a_rs, a_cs) = a_strides;
    assert!(
        (m - 1) * a_rs + (k - 1) * a_cs < a.len(),
        "gemm: A out of bounds"
    );
    let job = Job {
        m,
        c,
        c_rs,
        accumulate,
        a,
        a_strides,
        b,
    };
    STRIP.with(|s| {
        let mut strip = s.borrow_mut();
        match (b.tile, b.exec) {
            (SimdLevel::Baseline, _) => run::<4, 8>(job, &mut strip),
            (SimdLevel::Avx2, SimdLevel::Baseline) => run::<6, 16>(job, &mut strip),
            (SimdLevel::Avx512, SimdLevel::Baseline) => run::<8, 32>(job, &mut strip),
            #[cfg(target_arch = "x86_64")]
            (SimdLevel::Avx2, _) => {
                // SAFETY: `exec` never exceeds `SimdLevel::detect`, and it is not the
                // baseline here, so the CPU reported AVX2 and FMA, all `avx2_6x16` requires.
                #[allow(unsafe_code)]
                unsafe {
                    avx2_6x16(job, &mut strip)
                }
            }
            #[cfg(target_arch = "x86_64")]
            (SimdLevel::Avx512, SimdLevel::Avx2) => {
                // SAFETY: as above, the CPU reported AVX2 and FMA.
                #[allow(unsafe_code)]
                unsafe {
                    avx2_8x32(job, &mut strip)
                }
            }
            #[cfg(target_arch = "x86_64")]
            (SimdLevel::Avx512, SimdLevel::Avx512) => {
                // SAFETY: the CPU reported AVX-512F, AVX2 and FMA, all `avx512_8x32`
                // requires.
                #[allow(unsafe_code)]
                unsafe {
                    avx512_8x32(job, &mut strip)
                }
            }
            #[cfg(not(target_arch = "x86_64"))]
            (SimdLevel::Avx2, _) => run::<6, 16>(job, &mut strip),
            #[cfg(not(target_arch = "x86_64"))]
            (SimdLevel::Avx512, _) => run::<8, 32>(job, &mut strip),
        }
    });
}

/// C (m × n, row stride `c_rs`, unit column stride) = [C +] A·B, with A (m × k) and B
/// (k × n) given by their row and column strides, on this thread, at the active level.
///
/// Panics if a stride would reach outside its slice (a programming error of the caller).
#[allow(clippy::too_many_arguments)] // a BLAS signature
pub fn sgemm(
    (m, n, k): (usize, usize, usize),
    c: &mut [f32],
    c_rs: usize,
    accumulate: bool,
    a: &[f32],
    a_strides: (usize, usize),
    b: &[f32],
    b_strides: (usize, usize),
) {
    sgemm_at(
        SimdLevel::active(),
        (m, n, k),
        c,
        c_rs,
        accumulate,
        a,
        a_strides,
        b,
        b_strides,
    );
}

/// [`sgemm`] with the register tile of `level` (see [`PackedB::at_level`]): the same bits
/// at every level.
#[allow(clippy::too_many_arguments)]
pub fn sgemm_at(
    level: SimdLevel,
    (m, n, k): (usize, usize, usize),
    c: &mut [f32],
    c_rs: usize,
    accumulate: bool,
    a: &[f32],
    a_strides: (usize, usize),
    b: &[f32],
    b_strides: (usize, usize),
) {
    if m == 0 || n == 0 {
        return;
    }
    let packed = PackedB::at_level(level, k, n, b, b_strides);
    gemm_packed(m, c, c_rs, accumulate, a, a_strides, &packed);
}

/// One product's operands.
struct Job<'a> {
    m: usize,
    c: &'a mut [f32],
    c_rs: usize,
    accumulate: bool,
    a: &'a [f32],
    a_strides: (usize, usize),
    b: &'a PackedB,
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn avx2_6x16(job: Job<'_>, strip: &mut Vec<f32>) {
    run::<6, 16>(job, strip)
}

/// AVX-512's tile in AVX2 instructions (for testing that tile on a CPU without AVX-512).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn avx2_8x32(job: Job<'_>, strip: &mut Vec<f32>) {
    run::<8, 32>(job, strip)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
fn avx512_8x32(job: Job<'_>, strip: &mut Vec<f32>) {
    run::<8, 32>(job, strip)
}

/// The blocked product with an `MR × NR` register tile.
#[inline(always)]
fn run<const MR: usize, const NR: usize>(job: Job<'_>, strip: &mut Vec<f32>) {
    let Job {
        m,
        c,
        c_rs,
        accumulate,
        a,
        a_strides: (a_rs, a_cs),
        b,
    } = job;
    let (n, k) = (b.n, b.k);
    let panels = n.div_ceil(NR);
    strip.clear();
    strip.resize(KC * MR, 0.0);
    let mut p0 = 0;
    let mut block = 0;
    while p0 < k {
        let kc = KC.min(k - p0);
        let from_c = accumulate || p0 > 0;
        let packed = &b.data[block..block + kc * panels * NR];
        let mut i0 = 0;
        while i0 < m {
            let mr = MR.min(m - i0);
            // the strip: kc steps of MR values, rows past the last zero
            for p in 0..kc {
                let col = (p0 + p) * a_cs;
                let dst = &mut strip[p * MR..(p + 1) * MR];
                for (r, d) in dst.iter_mut().enumerate() {
                    *d = if r < mr {
                        a[(i0 + r) * a_rs + col]
                    } else {
                        0.0
                    };
                }
            }
            for jp in 0..panels {
                let j0 = jp * NR;
                let nr = NR.min(n - j0);
                let panel = &packed[jp * kc * NR..(jp + 1) * kc * NR];
                tile_kernel::<MR, NR>(
                    kc,
                    &strip[..kc * MR],
                    panel,
                    &mut c[i0 * c_rs + j0..],
                    c_rs,
                    (mr, nr),
                    from_c,
                );
            }
            i0 += MR;
        }
        block += kc * panels * NR;
        p0 += kc;
    }
}

/// One `MR × NR` tile of C, of which the top-left `mr × nr` are real: its accumulators
/// start from C (`from_c`) or zero and take `kc` fused multiply-adds each, in order. A
/// whole tile runs in place; an edge tile runs on a local copy, so that the accumulators
/// always have constant extents and stay in registers.
#[inline(always)]
fn tile_kernel<const MR: usize, const NR: usize>(
    kc: usize,
    strip: &[f32],
    panel: &[f32],
    c: &mut [f32],
    c_rs: usize,
    (mr, nr): (usize, usize),
    from_c: bool,
) {
    if mr == MR && nr == NR {
        full_tile::<MR, NR>(kc, strip, panel, c, c_rs, from_c);
        return;
    }
    let mut local = [[0.0f32; NR]; MR];
    if from_c {
        for (r, row) in local.iter_mut().enumerate().take(mr) {
            row[..nr].copy_from_slice(&c[r * c_rs..r * c_rs + nr]);
        }
    }
    full_tile::<MR, NR>(kc, strip, panel, local.as_flattened_mut(), NR, true);
    for (r, row) in local.iter().enumerate().take(mr) {
        c[r * c_rs..r * c_rs + nr].copy_from_slice(&row[..nr]);
    }
}

/// A whole `MR × NR` tile at the top left of `c` (row stride `c_rs`).
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn full_tile<const MR: usize, const NR: usize>(
    kc: usize,
    strip: &[f32],
    panel: &[f32],
    c: &mut [f32],
    c_rs: usize,
    from_c: bool,
) {
    if MR == 8 && NR == 32 {
        full_tile_8x32(kc, strip, panel, c, c_rs, from_c);
        return;
    }
    let mut acc = [[0.0f32; NR]; MR];
    if from_c {
        for r in 0..MR {
            let row: &[f32; NR] = c[r * c_rs..r * c_rs + NR]
                .try_into()
                .expect("a tile row is NR wide");
            acc[r] = *row;
        }
    }
    for p in 0..kc {
        let bv: &[f32; NR] = panel[p * NR..(p + 1) * NR]
            .try_into()
            .expect("a panel row is NR wide");
        let av: &[f32; MR] = strip[p * MR..(p + 1) * MR]
            .try_into()
            .expect("a strip step is MR wide");
        for r in 0..MR {
            let x = av[r];
            for j in 0..NR {
                acc[r][j] = x.mul_add(bv[j], acc[r][j]);
            }
        }
    }
    for r in 0..MR {
        c[r * c_rs..r * c_rs + NR].copy_from_slice(&acc[r]);
    }
}

/// `acc[j] += x·b[j]` for one vector of 16, as fused multiply-adds.
#[inline(always)]
fn fma16(acc: &mut [f32; 16], x: f32, b: &[f32; 16]) {
    for j in 0..16 {
        acc[j] = x.mul_add(b[j], acc[j]);
    }
}

/// AVX-512's 8 × 32 tile written out: sixteen accumulators of 16, each touched by a
/// constant index, so that the compiler keeps all of them in registers (the generic loops
/// of [`full_tile`] at this size are left rolled and run from memory).
#[inline(always)]
fn full_tile_8x32(
    kc: usize,
    strip: &[f32],
    panel: &[f32],
    c: &mut [f32],
    c_rs: usize,
    from_c: bool,
) {
    let mut acc = [[[0.0f32; 16]; 2]; 8];
    if from_c {
        for (r, row) in acc.iter_mut().enumerate() {
            for (v, a) in row.iter_mut().enumerate() {
                let at = r * c_rs + 16 * v;
                *a = c[at..at + 16].try_into().expect("16 values");
            }
        }
    }
    macro_rules! rows {
        ($av:ident, $b0:ident, $b1:ident; $($r:literal)*) => {
            $(
                fma16(&mut acc[$r][0], $av[$r], $b0);
                fma16(&mut acc[$r][1], $av[$r], $b1);
            )*
        };
    }
    for p in 0..kc {
        let av: &[f32; 8] = strip[p * 8..p * 8 + 8].try_into().expect("8 values");
        let b0: &[f32; 16] = panel[p * 32..p * 32 + 16].try_into().expect("16 values");
        let b1: &[f32; 16] = panel[p * 32 + 16..p * 32 + 32]
            .try_into()
            .expect("16 values");
        rows!(av, b0, b1; 0 1 2 3 4 5 6 7);
    }
    for (r, row) in acc.iter().enumerate() {
        for (v, a) in row.iter().enumerate() {
            let at = r * c_rs + 16 * v;
            c[at..at + 16].copy_from_slice(a);
        }
    }
}

/// The definition the kernels implement, one element at a time: C[i][j] = fma chain of
/// A[i][p]·B[p][j] for p = 0, 1, …, from C[i][j] (`accumulate`) or zero. For tests.
#[allow(clippy::too_many_arguments)]
pub fn reference(
    (m, n, k): (usize, usize, usize),
    c: &mut [f32],
    c_rs: usize,
    accumulate: bool,
    a: &[f32],
    (a_rs, a_cs): (usize, usize),
    b: &[f32],
    (b_rs, b_cs): (usize, usize),
) {
    for i in 0..m {
        for j in 0..n {
            let mut s = if accumulate { c[i * c_rs + j] } else { 0.0 };
            for p in 0..k {
                s = a[i * a_rs + p * a_cs].mul_add(b[p * b_rs + j * b_cs], s);
            }
            c[i * c_rs + j] = s;
        }
    }
}
