//! The fixed-order matrix product: every level's register tile and instructions give the
//! bits of the element-by-element definition, for every layout the ops use, across the
//! reduction blocks and the tiles' edges.

use aerotrack_kernels::SimdLevel;
use aerotrack_kernels::gemm::{KC, PackedB, Start, gemm_packed, reference, sgemm_at};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// A (m × k) or its transpose in memory, with its (row, column) strides.
fn operand(
    rng: &mut Pcg64Mcg,
    rows: usize,
    cols: usize,
    transposed: bool,
) -> (Vec<f32>, (usize, usize)) {
    let v: Vec<f32> = (0..rows * cols)
        .map(|_| rng.random_range(-1.0f32..1.0))
        .collect();
    let strides = if transposed { (1, rows) } else { (cols, 1) };
    (v, strides)
}

#[test]
fn every_level_gives_the_bits_of_the_definition() {
    let mut rng = Pcg64Mcg::seed_from_u64(7);
    // edges of every tile (4×8, 6×16, 8×32), k across the reduction block, and the ops'
    // shapes (a batch of rows through 9 → 128, the GRU's 128 → 384, a weight gradient)
    let shapes = [
        (1, 1, 1),
        (3, 5, 2),
        (7, 17, 9),
        (13, 33, KC + 3),
        (9, 128, 9),
        (16, 384, 128),
        (128, 128, 2 * KC + 40),
        (5, 3, 0),
    ];
    for (case, &(m, n, k)) in shapes.iter().enumerate() {
        // a start row longer than n: only its first n values count
        let row: Vec<f32> = (0..n + 2).map(|_| rng.random_range(-1.0f32..1.0)).collect();
        for (ta, tb, start) in [
            (false, false, Start::C),
            (true, false, Start::Zero),
            (false, true, Start::Zero),
            (true, true, Start::C),
            (false, false, Start::Row(&row)),
            (true, true, Start::Row(&row)),
        ] {
            let (a, a_s) = operand(&mut rng, m, k, ta);
            let (b, b_s) = operand(&mut rng, k, n, tb);
            // C with a row stride wider than n: the gap must stay untouched
            let c_rs = n + 3;
            let c0: Vec<f32> = (0..m * c_rs)
                .map(|_| rng.random_range(-1.0f32..1.0))
                .collect();
            let mut want = c0.clone();
            reference((m, n, k), &mut want, c_rs, start, &a, a_s, &b, b_s);
            for level in SimdLevel::ALL {
                let mut got = c0.clone();
                sgemm_at(level, (m, n, k), &mut got, c_rs, start, &a, a_s, &b, b_s);
                assert_eq!(
                    bits(&got),
                    bits(&want),
                    "case {case} {ta} {tb} {start:?} at {level}"
                );
            }
        }
    }
}

#[test]
fn a_packed_weight_serves_many_products() {
    let mut rng = Pcg64Mcg::seed_from_u64(8);
    let (k, n) = (40, 24);
    let (w, w_s) = operand(&mut rng, n, k, false);
    // B = Wᵀ, as the GRU's recurrent product reads it
    let packed = PackedB::new(k, n, &w, (w_s.1, w_s.0));
    assert_eq!((packed.k(), packed.n()), (k, n));
    for m in [1, 6, 11] {
        let (a, a_s) = operand(&mut rng, m, k, false);
        let mut got = vec![0.5f32; m * n];
        let mut want = got.clone();
        gemm_packed(m, &mut got, n, Start::C, &a, a_s, &packed);
        reference((m, n, k), &mut want, n, Start::C, &a, a_s, &w, (1, k));
        assert_eq!(bits(&got), bits(&want), "m {m}");
        // starting from a row gives the bits of copying it in and accumulating
        let bias: Vec<f32> = (0..n).map(|j| j as f32 * 0.25 - 2.0).collect();
        let mut from_row = vec![f32::NAN; m * n];
        gemm_packed(m, &mut from_row, n, Start::Row(&bias), &a, a_s, &packed);
        let mut copied: Vec<f32> = (0..m).flat_map(|_| bias.iter().copied()).collect();
        gemm_packed(m, &mut copied, n, Start::C, &a, a_s, &packed);
        assert_eq!(bits(&from_row), bits(&copied), "m {m}, from a row");
    }
}

#[test]
fn a_repacked_weight_is_the_weight_packed_for_the_other_tile() {
    let mut rng = Pcg64Mcg::seed_from_u64(9);
    // k across two reduction blocks, n across the panels' edges of every tile
    let (k, n) = (KC + 37, 45);
    let (w, w_s) = operand(&mut rng, n, k, false);
    for from in SimdLevel::ALL {
        let packed = PackedB::at_level(from, k, n, &w, (w_s.1, w_s.0));
        for to in SimdLevel::ALL {
            let direct = PackedB::at_level(to, k, n, &w, (w_s.1, w_s.0));
            assert_eq!(packed.repacked(to), direct, "{from} to {to}");
        }
    }
}

#[test]
fn a_forced_level_must_be_a_level_this_cpu_has() {
    use aerotrack_kernels::cpu::parse_forced;
    use std::ffi::OsStr;
    let avx2 = SimdLevel::Avx2;
    assert_eq!(parse_forced(None, avx2), Ok(None));
    assert_eq!(parse_forced(Some(OsStr::new(" ")), avx2), Ok(None));
    assert_eq!(
        parse_forced(Some(OsStr::new("baseline")), avx2),
        Ok(Some(SimdLevel::Baseline))
    );
    assert_eq!(parse_forced(Some(OsStr::new("avx2")), avx2), Ok(Some(avx2)));
    let wide = parse_forced(Some(OsStr::new("avx512")), avx2).unwrap_err();
    assert!(
        wide.contains("AEROTRACK_SIMD=avx512") && wide.contains("avx2"),
        "{wide}"
    );
    let bad = parse_forced(Some(OsStr::new("sse4")), avx2).unwrap_err();
    assert!(
        bad.contains("expected baseline, avx2 or avx512") && bad.contains("sse4"),
        "{bad}"
    );
    for level in SimdLevel::ALL {
        assert_eq!(SimdLevel::from_name(level.name()), Some(level));
    }
}
