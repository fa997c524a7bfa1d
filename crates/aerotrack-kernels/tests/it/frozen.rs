//! The frozen forward's contract: a batch gives bitwise the results of one sample at a
//! time, whatever its size, and bad weights are errors.

use aerotrack_kernels::SimdLevel;
use aerotrack_kernels::frozen::{FrozenNet, NetShape, Scratch};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

fn random_net(shape: NetShape, seed: u64) -> FrozenNet {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let values: Vec<Vec<f32>> = shape
        .parameter_specs()
        .iter()
        .map(|(_, dims)| {
            let n: usize = dims.iter().product();
            (0..n).map(|_| rng.random_range(-0.3f32..0.3)).collect()
        })
        .collect();
    FrozenNet::from_values(shape, &values).unwrap()
}

/// Widths that exercise every panel (64, 16, 8, 1) and both row blocks (4 and 1), and
/// batches on either side of `PRODUCT_ROWS` (from which the layers run as matrix products,
/// with edge tiles in both directions).
#[test]
fn a_batch_gives_the_bits_of_one_sample_at_a_time() {
    assert_eq!(
        aerotrack_kernels::frozen::PRODUCT_ROWS,
        8,
        "the batches below straddle it"
    );
    for (hidden, out, batch) in [
        (8, 1, 3),
        (24, 20, 9),
        (128, 20, 7),
        (72, 3, 5),
        (128, 20, 8),
        (40, 1, 19),
        (128, 20, 64),
    ] {
        let shape = NetShape {
            input: 5,
            hidden,
            out,
        };
        let net = random_net(shape, hidden as u64);
        let mut rng = Pcg64Mcg::seed_from_u64(99);
        let obs: Vec<[f32; 5]> = (0..batch)
            .map(|_| std::array::from_fn(|_| rng.random_range(-1.0f32..1.0)))
            .collect();
        let h0: Vec<f32> = (0..batch * hidden)
            .map(|_| rng.random_range(-0.5f32..0.5))
            .collect();
        let (mut hb, mut yb) = (h0.clone(), vec![0.0f32; batch * out]);
        let mut sb = Scratch::with_batch(hidden, batch);
        net.step_batch(&obs, &mut hb, &mut sb, &mut yb);
        let mut s1 = Scratch::new(hidden);
        for (i, o) in obs.iter().enumerate() {
            let mut h = h0[i * hidden..(i + 1) * hidden].to_vec();
            let mut y = vec![0.0f32; out];
            net.step(o, &mut h, &mut s1, &mut y);
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(
                bits(&y),
                bits(&yb[i * out..(i + 1) * out]),
                "h {hidden} row {i}"
            );
            assert_eq!(bits(&h), bits(&hb[i * hidden..(i + 1) * hidden]));
        }
        assert!(yb.iter().all(|v| v.is_finite() && *v != 0.0));
    }
}

/// Every level's blocking and instructions (a level this CPU lacks runs its blocking in
/// narrower instructions) give the same bits.
#[test]
fn every_level_gives_the_same_bits() {
    let shape = NetShape {
        input: 9,
        hidden: 72,
        out: 21,
    };
    let net = random_net(shape, 5);
    let batch = 6;
    let wide = 21;
    let mut rng = Pcg64Mcg::seed_from_u64(6);
    let x: Vec<f32> = (0..wide * 9)
        .map(|_| rng.random_range(-1.0f32..1.0))
        .collect();
    // a batch below PRODUCT_ROWS (row updates) and one above it (matrix products)
    let run = |net: &FrozenNet, rows: usize| {
        let (mut h, mut y) = (vec![0.1f32; rows * 72], vec![0.0f32; rows * 21]);
        let mut s = Scratch::with_batch(72, rows);
        for _ in 0..3 {
            net.step_rows(&x[..rows * 9], &mut h, &mut s, &mut y);
        }
        let mut all: Vec<u32> = h.iter().map(|v| v.to_bits()).collect();
        all.extend(y.iter().map(|v| v.to_bits()));
        all
    };
    for rows in [batch, wide] {
        let want = run(&net, rows);
        for level in SimdLevel::ALL {
            assert_eq!(
                run(&net.clone().at_level(level), rows),
                want,
                "{rows} rows at {level}"
            );
        }
    }
    // the first rows of the wide batch are the small batch's rows
    let (small, large) = (run(&net, batch), run(&net, wide));
    assert_eq!(small[..batch * 72], large[..batch * 72]);
}

/// A sequence run in blocks gives bitwise one step at a time: every output, the state
/// before every step and the final state, at every level, in blocks below and above
/// `PRODUCT_ROWS` and with a last block shorter than the others.
#[test]
fn a_sequence_gives_the_bits_of_one_step_at_a_time() {
    let shape = NetShape {
        input: 9,
        hidden: 72,
        out: 21,
    };
    let net = random_net(shape, 8);
    let steps = 45;
    let mut rng = Pcg64Mcg::seed_from_u64(12);
    let x: Vec<f32> = (0..steps * 9)
        .map(|_| rng.random_range(-1.0f32..1.0))
        .collect();
    let h0: Vec<f32> = (0..72).map(|_| rng.random_range(-0.5f32..0.5)).collect();
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let (mut h, mut want_y, mut want_states) = (h0.clone(), Vec::new(), Vec::new());
    let mut s1 = Scratch::new(72);
    for t in 0..steps {
        want_states.push(bits(&h));
        let mut y = vec![0.0f32; 21];
        net.step_rows(&x[t * 9..(t + 1) * 9], &mut h, &mut s1, &mut y);
        want_y.extend(bits(&y));
    }
    let want_h = bits(&h);
    for level in SimdLevel::ALL {
        let net = net.clone().at_level(level);
        for block in [1, 5, 8, 16, 64] {
            let mut s = Scratch::with_batch(72, block);
            let (mut h, mut y) = (h0.clone(), vec![0.0f32; steps * 21]);
            let mut states = Vec::new();
            net.sequence(&x, &mut h, &mut s, &mut y, &mut |t, h| {
                assert_eq!(t, states.len());
                states.push(bits(h));
            });
            assert_eq!(bits(&y), want_y, "{level}, blocks of {block}");
            assert_eq!(states, want_states, "{level}, blocks of {block}");
            assert_eq!(bits(&h), want_h, "{level}, blocks of {block}");
        }
    }
}

#[test]
fn weights_of_the_wrong_size_are_errors() {
    let shape = NetShape {
        input: 5,
        hidden: 8,
        out: 2,
    };
    let mut values: Vec<Vec<f32>> = shape
        .parameter_specs()
        .iter()
        .map(|(_, dims)| vec![0.0; dims.iter().product()])
        .collect();
    assert!(
        FrozenNet::from_values(shape, &values[..9]).is_err(),
        "9 tensors"
    );
    values[4].pop();
    let e = FrozenNet::from_values(shape, &values).unwrap_err();
    assert!(e.to_string().contains("gru.weight_ih"), "{e}");
}
