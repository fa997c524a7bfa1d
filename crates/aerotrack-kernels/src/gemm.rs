//! Matrix products in a fixed order: every element of C = [C +] A·B is one chain of
//! exactly rounded fused multiply-adds over the reduction index in ascending order, started
//! from its initial value ([`Start`]: C's own, zero, or a row such as a bias). Vectors run across the outputs only, never
//! across the reduction, so the SIMD level, the register tile, the cache blocking and the
//! thread give the same bits: a chain cut into blocks of [`KC`] and resumed from the value
//! stored in C is the same chain, since a stored `f32` is the rounded value itself.
//!
//! The layout is the usual one of small dense kernels (the BLIS scheme): B is packed into
//! panels of `NR` columns (`kc × NR`, contiguous), A into strips of `MR` rows (or read in
//! place when A is stored transposed, its `MR` values of a step then being consecutive),
//! and a register tile of `MR × NR` accumulators runs down the reduction. Transposed
//! operands are packed by 8 × 8 block transposes. The tile is the only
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

/// Where the chain of fused multiply-adds of each element of C starts.
#[derive(Clone, Copy, Debug)]
pub enum Start<'a> {
    /// From zero: C = A·B.
    Zero,
    /// From C's own value: C += A·B.
    C,
    /// Every row of C from this row of (at least) n values, e.g. a bias: C = 1·rowᵀ + A·B,
    /// the same bits as copying the row into C first and accumulating, without the copy.
    Row(&'a [f32]),
}

impl<'a> Start<'a> {
    /// The start of the columns from `j0` on.
    #[inline(always)]
    fn at_column(self, j0: usize) -> Start<'a> {
        match self {
            Start::Row(r) => Start::Row(&r[j0..]),
            other => other,
        }
    }

    /// Where a tile's initial values are read, and their row stride: C's rows, the start
    /// row for every row (stride 0), or nothing (zero).
    #[inline(always)]
    fn source<'s>(self, c: &'s [f32], c_rs: usize) -> Option<(&'s [f32], usize)>
    where
        'a: 's,
    {
        match self {
            Start::Zero => None,
            Start::C => Some((c, c_rs)),
            Start::Row(r) => Some((r, 0)),
        }
    }
}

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
#[derive(Clone, Debug, PartialEq)]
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
        strides: (usize, usize),
    ) -> Self {
        Self::pack(level, k, n, b, strides, Vec::new())
    }

    /// [`PackedB::at_level`] into `data`'s allocation (its content is replaced).
    fn pack(
        level: SimdLevel,
        k: usize,
        n: usize,
        b: &[f32],
        (b_rs, b_cs): (usize, usize),
        mut data: Vec<f32>,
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
        // every value is written below (the last panel's missing columns as zeros), so a
        // reused allocation is not cleared first
        let len = k * panels * nr;
        if data.len() < len {
            data.resize(len, 0.0);
        }
        data.truncate(len);
        let job = PackJob {
            k,
            n,
            nr,
            b,
            strides: (b_rs, b_cs),
        };
        match exec {
            SimdLevel::Baseline => fill_panels(&job, &mut data),
            #[cfg(target_arch = "x86_64")]
            _ => {
                // SAFETY: `exec` never exceeds `SimdLevel::detect` and is not the baseline
                // here, so the CPU reported AVX2 and FMA, all `fill_panels_avx2` requires.
                #[allow(unsafe_code)]
                unsafe {
                    fill_panels_avx2(&job, &mut data)
                }
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => fill_panels(&job, &mut data),
        }
        Self {
            k,
            n,
            tile: level,
            exec,
            data,
        }
    }

    /// The same B packed for the register tile of `level` (see [`PackedB::at_level`]).
    pub fn repacked(&self, level: SimdLevel) -> Self {
        let (k, n) = (self.k, self.n);
        let nr = tile(self.tile).1;
        let panels = n.div_ceil(nr);
        // B row-major again: block by block, panel by panel, row by row
        let mut b = vec![0.0f32; k * n];
        let mut block = 0;
        let mut p0 = 0;
        while p0 < k {
            let kc = KC.min(k - p0);
            for jp in 0..panels {
                let j0 = jp * nr;
                let w = nr.min(n - j0);
                let panel = &self.data[block + jp * kc * nr..][..kc * nr];
                for p in 0..kc {
                    b[(p0 + p) * n + j0..][..w].copy_from_slice(&panel[p * nr..p * nr + w]);
                }
            }
            block += kc * panels * nr;
            p0 += kc;
        }
        Self::at_level(level, k, n, &b, (n, 1))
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

/// What [`fill_panels`] copies: B (k × n) with its strides, into panels of `nr` columns.
struct PackJob<'a> {
    k: usize,
    n: usize,
    nr: usize,
    b: &'a [f32],
    strides: (usize, usize),
}

/// [`fill_panels`] with the 8 × 8 transposes in AVX shuffles.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn fill_panels_avx2(job: &PackJob<'_>, data: &mut [f32]) {
    fill_panels_with(job, data, |src, s_rs, dst, d_rs| {
        transpose8_avx(src, s_rs, dst, d_rs)
    })
}

/// [`fill_panels_with`] with the 8 × 8 transposes one value at a time.
fn fill_panels(job: &PackJob<'_>, data: &mut [f32]) {
    fill_panels_with(job, data, transpose8)
}

/// The 8 × 8 block at the start of `src` (rows `s_rs` apart) written transposed to the
/// start of `dst` (rows `d_rs` apart).
fn transpose8(src: &[f32], s_rs: usize, dst: &mut [f32], d_rs: usize) {
    let mut t = [[0.0f32; 8]; 8];
    for (c, tc) in t.iter_mut().enumerate() {
        *tc = src[c * s_rs..c * s_rs + 8].try_into().expect("8 values");
    }
    for q in 0..8 {
        for (c, tc) in t.iter().enumerate() {
            dst[q * d_rs + c] = tc[q];
        }
    }
}

/// [`transpose8`] in AVX: eight loads, 24 shuffles, eight stores.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn transpose8_avx(src: &[f32], s_rs: usize, dst: &mut [f32], d_rs: usize) {
    use std::arch::x86_64::{
        __m256, _mm256_loadu_ps, _mm256_permute2f128_ps, _mm256_shuffle_ps, _mm256_storeu_ps,
        _mm256_unpackhi_ps, _mm256_unpacklo_ps,
    };
    assert!(
        src.len() >= 7 * s_rs + 8 && dst.len() >= 7 * d_rs + 8,
        "gemm: a transposed block out of bounds"
    );
    // SAFETY: row r reads src[r·s_rs .. r·s_rs + 8], inside `src` by the assertion above.
    #[allow(unsafe_code)]
    let r: [__m256; 8] =
        std::array::from_fn(|i| unsafe { _mm256_loadu_ps(src.as_ptr().add(i * s_rs)) });
    // pairs of rows interleaved, then quadruples, then the 128-bit halves swapped: out[q]
    // holds column q of the block
    let t0 = _mm256_unpacklo_ps(r[0], r[1]);
    let t1 = _mm256_unpackhi_ps(r[0], r[1]);
    let t2 = _mm256_unpacklo_ps(r[2], r[3]);
    let t3 = _mm256_unpackhi_ps(r[2], r[3]);
    let t4 = _mm256_unpacklo_ps(r[4], r[5]);
    let t5 = _mm256_unpackhi_ps(r[4], r[5]);
    let t6 = _mm256_unpacklo_ps(r[6], r[7]);
    let t7 = _mm256_unpackhi_ps(r[6], r[7]);
    let u0 = _mm256_shuffle_ps::<0x44>(t0, t2);
    let u1 = _mm256_shuffle_ps::<0xEE>(t0, t2);
    let u2 = _mm256_shuffle_ps::<0x44>(t1, t3);
    let u3 = _mm256_shuffle_ps::<0xEE>(t1, t3);
    let u4 = _mm256_shuffle_ps::<0x44>(t4, t6);
    let u5 = _mm256_shuffle_ps::<0xEE>(t4, t6);
    let u6 = _mm256_shuffle_ps::<0x44>(t5, t7);
    let u7 = _mm256_shuffle_ps::<0xEE>(t5, t7);
    let out = [
        _mm256_permute2f128_ps::<0x20>(u0, u4),
        _mm256_permute2f128_ps::<0x20>(u1, u5),
        _mm256_permute2f128_ps::<0x20>(u2, u6),
        _mm256_permute2f128_ps::<0x20>(u3, u7),
        _mm256_permute2f128_ps::<0x31>(u0, u4),
        _mm256_permute2f128_ps::<0x31>(u1, u5),
        _mm256_permute2f128_ps::<0x31>(u2, u6),
        _mm256_permute2f128_ps::<0x31>(u3, u7),
    ];
    for (q, v) in out.iter().enumerate() {
        // SAFETY: row q writes dst[q·d_rs .. q·d_rs + 8], inside `dst` by the assertion.
        #[allow(unsafe_code)]
        unsafe {
            _mm256_storeu_ps(dst.as_mut_ptr().add(q * d_rs), *v)
        };
    }
}

/// Copies B into the panels (the layout of [`PackedB`]), writing every value of `data`:
/// the last panel's missing columns are zeros. Whole 8 × 8 blocks of a transposed B go
/// through `block`. Packing only copies values, so it changes no bit; its
/// loop order is chosen for speed alone.
#[inline(always)]
fn fill_panels_with(
    job: &PackJob<'_>,
    data: &mut [f32],
    block: impl Fn(&[f32], usize, &mut [f32], usize),
) {
    let PackJob {
        k,
        n,
        nr,
        b,
        strides: (b_rs, b_cs),
    } = *job;
    let panels = n.div_ceil(nr);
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
                // B is a transpose (a layer's weight read as Wᵀ): its columns are the
                // weight's rows. Whole 8 × 8 blocks are read as eight row pieces and
                // written transposed; the edges go one value at a time.
                let whole = b_rs == 1;
                let mut jj = 0;
                while jj < w {
                    let cols = 8.min(w - jj);
                    let mut p = 0;
                    while p < kc {
                        let rows = 8.min(kc - p);
                        if whole && cols == 8 && rows == 8 {
                            let s = p0 + p + (j0 + jj) * b_cs;
                            block(&b[s..], b_cs, &mut panel[p * nr + jj..], nr);
                        } else {
                            for c in 0..cols {
                                let base = (p0 + p) * b_rs + (j0 + jj + c) * b_cs;
                                for q in 0..rows {
                                    panel[(p + q) * nr + jj + c] = b[base + q * b_rs];
                                }
                            }
                        }
                        p += rows;
                    }
                    jj += cols;
                }
            }
            if w < nr {
                for row in panel.chunks_exact_mut(nr) {
                    row[w..].fill(0.0);
                }
            }
            at += kc * nr;
        }
        p0 += kc;
    }
}

thread_local! {
    /// This thread's buffer for the panels of a one-off product ([`sgemm_at`]), reused
    /// between calls.
    static PACK: RefCell<Vec<f32>> = const { RefCell::new(Vec::new()) };
}

thread_local! {
    /// This thread's strip of packed A rows, reused between calls.
    static STRIP: RefCell<Vec<f32>> = const { RefCell::new(Vec::new()) };
}

/// C (m × n, row stride `c_rs`, unit column stride) = `start` + A·B with A (m × k) given
/// by its row and column strides and B packed.
///
/// Panics if a stride reaches outside its slice, or a start row is shorter than n (a
/// programming error of the caller).
pub fn gemm_packed(
    m: usize,
    c: &mut [f32],
    c_rs: usize,
    start: Start<'_>,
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
    if let Start::Row(r) = start {
        assert!(r.len() >= n, "gemm: the start row is shorter than C's rows");
    }
    if k == 0 {
        for row in c.chunks_mut(c_rs).take(m) {
            match start {
                Start::Zero => row[..n].fill(0.0),
                Start::C => {}
                Start::Row(r) => row[..n].copy_from_slice(&r[..n]),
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
        start,
        a,
        a_strides,
        b,
    };
    STRIP.with(|s| {
        let mut strip = s.borrow_mut();
        match (b.tile, b.exec) {
            (SimdLevel::Baseline, _) => run::<4, 8>(job, &mut strip, transpose8),
            (SimdLevel::Avx2, SimdLevel::Baseline) => run::<6, 16>(job, &mut strip, transpose8),
            (SimdLevel::Avx512, SimdLevel::Baseline) => run::<8, 32>(job, &mut strip, transpose8),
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
            (SimdLevel::Avx2, _) => run::<6, 16>(job, &mut strip, transpose8),
            #[cfg(not(target_arch = "x86_64"))]
            (SimdLevel::Avx512, _) => run::<8, 32>(job, &mut strip, transpose8),
        }
    });
}

/// C (m × n, row stride `c_rs`, unit column stride) = `start` + A·B, with A (m × k) and B
/// (k × n) given by their row and column strides, on this thread, at the active level.
///
/// Panics if a stride would reach outside its slice (a programming error of the caller).
#[allow(clippy::too_many_arguments)] // a BLAS signature
pub fn sgemm(
    (m, n, k): (usize, usize, usize),
    c: &mut [f32],
    c_rs: usize,
    start: Start<'_>,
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
        start,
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
    start: Start<'_>,
    a: &[f32],
    a_strides: (usize, usize),
    b: &[f32],
    b_strides: (usize, usize),
) {
    if m == 0 || n == 0 {
        return;
    }
    let buffer = PACK.with(|p| std::mem::take(&mut *p.borrow_mut()));
    let packed = PackedB::pack(level, k, n, b, b_strides, buffer);
    gemm_packed(m, c, c_rs, start, a, a_strides, &packed);
    PACK.with(|p| *p.borrow_mut() = packed.data);
}

/// One product's operands.
struct Job<'a> {
    m: usize,
    c: &'a mut [f32],
    c_rs: usize,
    start: Start<'a>,
    a: &'a [f32],
    a_strides: (usize, usize),
    b: &'a PackedB,
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn avx2_6x16(job: Job<'_>, strip: &mut Vec<f32>) {
    run::<6, 16>(job, strip, |s, s_rs, d, d_rs| {
        transpose8_avx(s, s_rs, d, d_rs)
    })
}

/// AVX-512's tile in AVX2 instructions (for testing that tile on a CPU without AVX-512).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn avx2_8x32(job: Job<'_>, strip: &mut Vec<f32>) {
    run::<8, 32>(job, strip, |s, s_rs, d, d_rs| {
        transpose8_avx(s, s_rs, d, d_rs)
    })
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
fn avx512_8x32(job: Job<'_>, strip: &mut Vec<f32>) {
    run::<8, 32>(job, strip, |s, s_rs, d, d_rs| {
        transpose8_avx(s, s_rs, d, d_rs)
    })
}

/// The blocked product with an `MR × NR` register tile.
#[inline(always)]
fn run<const MR: usize, const NR: usize>(
    job: Job<'_>,
    strip: &mut Vec<f32>,
    transpose: impl Fn(&[f32], usize, &mut [f32], usize),
) {
    let Job {
        m,
        c,
        c_rs,
        start,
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
        // a chain cut at a block resumes from the value stored in C
        let from = if p0 == 0 { start } else { Start::C };
        let packed = &b.data[block..block + kc * panels * NR];
        let mut i0 = 0;
        while i0 < m {
            let mr = MR.min(m - i0);
            let src = if mr == MR && a_rs == 1 {
                // A stored transposed: its MR values of each step are already consecutive
                Strided {
                    data: &a[i0 + p0 * a_cs..],
                    stride: a_cs,
                }
            } else {
                pack_strip::<MR>(a, (a_rs, a_cs), (i0, mr), (p0, kc), strip, &transpose);
                Strided {
                    data: &strip[..kc * MR],
                    stride: MR,
                }
            };
            strip_panels::<MR, NR>(&src, kc, packed, panels, n, c, c_rs, i0, mr, from);
            i0 += MR;
        }
        block += kc * panels * NR;
        p0 += kc;
    }
}

/// Packs rows i0 … i0 + mr − 1 of A, reduction indices p0 … p0 + kc − 1, into `strip`: kc
/// steps of `MR` values, the rows past the last zero. A whole strip of a row-major A is a
/// transpose of MR row pieces (8 × 8 blocks through `transpose` at the 8-row tile).
#[inline(always)]
fn pack_strip<const MR: usize>(
    a: &[f32],
    (a_rs, a_cs): (usize, usize),
    (i0, mr): (usize, usize),
    (p0, kc): (usize, usize),
    strip: &mut [f32],
    transpose: &impl Fn(&[f32], usize, &mut [f32], usize),
) {
    if mr == MR && a_cs == 1 {
        if MR == 8 {
            let whole = kc - kc % 8;
            for p in (0..whole).step_by(8) {
                transpose(&a[i0 * a_rs + p0 + p..], a_rs, &mut strip[p * 8..], 8);
            }
            for p in whole..kc {
                for r in 0..MR {
                    strip[p * MR + r] = a[(i0 + r) * a_rs + p0 + p];
                }
            }
        } else {
            for r in 0..MR {
                let row = &a[(i0 + r) * a_rs + p0..(i0 + r) * a_rs + p0 + kc];
                for (p, v) in row.iter().enumerate() {
                    strip[p * MR + r] = *v;
                }
            }
        }
        return;
    }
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
}

/// Where a tile reads A: `MR` consecutive values every `stride`, one group per reduction
/// step. A packed strip has stride `MR`; A stored transposed is read in place at its
/// column stride.
struct Strided<'a> {
    data: &'a [f32],
    stride: usize,
}

impl Strided<'_> {
    /// The `MR` values of step `p` (rows i0 … i0 + MR − 1 of A at one reduction index).
    #[inline(always)]
    fn step<const MR: usize>(&self, p: usize) -> [f32; MR] {
        let at = p * self.stride;
        self.data[at..at + MR].try_into().expect("MR values")
    }
}

/// One strip of A (rows i0 …, `mr` of them real) against every panel of one block.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn strip_panels<const MR: usize, const NR: usize>(
    a: &Strided<'_>,
    kc: usize,
    packed: &[f32],
    panels: usize,
    n: usize,
    c: &mut [f32],
    c_rs: usize,
    i0: usize,
    mr: usize,
    start: Start<'_>,
) {
    for jp in 0..panels {
        let j0 = jp * NR;
        let nr = NR.min(n - j0);
        let panel = &packed[jp * kc * NR..(jp + 1) * kc * NR];
        tile_kernel::<MR, NR>(
            kc,
            a,
            panel,
            &mut c[i0 * c_rs + j0..],
            c_rs,
            (mr, nr),
            start.at_column(j0),
        );
    }
}

/// One `MR × NR` tile of C, of which the top-left `mr × nr` are real: its accumulators
/// start as `start` says and take `kc` fused multiply-adds each, in order. A
/// whole tile runs in place; an edge tile runs on a local copy, so that the accumulators
/// always have constant extents and stay in registers.
#[inline(always)]
fn tile_kernel<const MR: usize, const NR: usize>(
    kc: usize,
    strip: &Strided<'_>,
    panel: &[f32],
    c: &mut [f32],
    c_rs: usize,
    (mr, nr): (usize, usize),
    start: Start<'_>,
) {
    if mr == MR && nr == NR {
        full_tile::<MR, NR>(kc, strip, panel, c, c_rs, start);
        return;
    }
    let mut local = [[0.0f32; NR]; MR];
    for (r, row) in local.iter_mut().enumerate().take(mr) {
        match start {
            Start::Zero => {}
            Start::C => row[..nr].copy_from_slice(&c[r * c_rs..r * c_rs + nr]),
            Start::Row(b) => row[..nr].copy_from_slice(&b[..nr]),
        }
    }
    full_tile::<MR, NR>(kc, strip, panel, local.as_flattened_mut(), NR, Start::C);
    for (r, row) in local.iter().enumerate().take(mr) {
        c[r * c_rs..r * c_rs + nr].copy_from_slice(&row[..nr]);
    }
}

/// A whole `MR × NR` tile at the top left of `c` (row stride `c_rs`).
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn full_tile<const MR: usize, const NR: usize>(
    kc: usize,
    strip: &Strided<'_>,
    panel: &[f32],
    c: &mut [f32],
    c_rs: usize,
    start: Start<'_>,
) {
    if MR == 8 && NR == 32 {
        full_tile_8x32(kc, strip, panel, c, c_rs, start);
        return;
    }
    let mut acc = [[0.0f32; NR]; MR];
    // one loop for both starts that read values, a row of C or the start row repeated
    // (row stride 0), so that the accumulators stay in registers
    if let Some((src, rs)) = start.source(c, c_rs) {
        for r in 0..MR {
            let row: &[f32; NR] = src[r * rs..r * rs + NR]
                .try_into()
                .expect("a tile row is NR wide");
            acc[r] = *row;
        }
    }
    for p in 0..kc {
        let bv: &[f32; NR] = panel[p * NR..(p + 1) * NR]
            .try_into()
            .expect("a panel row is NR wide");
        let av = strip.step::<MR>(p);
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
    strip: &Strided<'_>,
    panel: &[f32],
    c: &mut [f32],
    c_rs: usize,
    start: Start<'_>,
) {
    let mut acc = [[[0.0f32; 16]; 2]; 8];
    if let Some((src, rs)) = start.source(c, c_rs) {
        for (r, row) in acc.iter_mut().enumerate() {
            for (v, a) in row.iter_mut().enumerate() {
                let at = r * rs + 16 * v;
                *a = src[at..at + 16].try_into().expect("16 values");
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
        let av = strip.step::<8>(p);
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

/// The definition the kernels implement, one element at a time: `C[i][j]` = the fma chain
/// of `A[i][p]·B[p][j]` for p = 0, 1, …, from `start` (`C[i][j]`, zero or `row[j]`). For
/// tests.
#[allow(clippy::too_many_arguments)]
pub fn reference(
    (m, n, k): (usize, usize, usize),
    c: &mut [f32],
    c_rs: usize,
    start: Start<'_>,
    a: &[f32],
    (a_rs, a_cs): (usize, usize),
    b: &[f32],
    (b_rs, b_cs): (usize, usize),
) {
    for i in 0..m {
        for j in 0..n {
            let mut s = match start {
                Start::Zero => 0.0,
                Start::C => c[i * c_rs + j],
                Start::Row(r) => r[j],
            };
            for p in 0..k {
                s = a[i * a_rs + p * a_cs].mul_add(b[p * b_rs + j * b_cs], s);
            }
            c[i * c_rs + j] = s;
        }
    }
}
