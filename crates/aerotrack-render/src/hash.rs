//! Counter-based random numbers: every draw of the renderer is a pure function of (seed,
//! tag, counters), so the scene and the sensor noise never move another random stream and
//! do not depend on the order in which threads reach a pixel.

/// SplitMix64's finaliser (Steele, Lea & Flood 2014): a bijection of u64 with good
/// avalanche.
#[inline]
pub(crate) fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The hash of a seed and three counters.
#[inline]
pub(crate) fn hash(seed: u64, a: u64, b: u64, c: u64) -> u64 {
    let h = mix(seed ^ a.wrapping_mul(0x9e37_79b9_7f4a_7c15));
    let h = mix(h ^ b.wrapping_mul(0xc2b2_ae3d_27d4_eb4f));
    mix(h ^ c.wrapping_mul(0x1656_67b1_9e37_79f9))
}

/// A uniform in [0, 1) from the top 53 bits of `h`.
#[inline]
pub(crate) fn unit(h: u64) -> f64 {
    (h >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Three standard normals, each approximated by the Irwin–Hall sum of four 10-bit uniforms
/// (forty bits of `h0`, then the last 24 of `h0` with 16 of `h1`, then 40 of `h1`), centred
/// and scaled to unit variance: bounded by ±2√3 (no tails, which a sensor's read noise
/// does not need) on a grid of 1/1024 of a uniform, finer than the quantiser's step.
#[inline]
pub(crate) fn normals3(h0: u64, h1: u64) -> [f32; 3] {
    const M40: u64 = (1 << 40) - 1;
    let fields = [h0 & M40, (h0 >> 40) | ((h1 & 0xffff) << 24), h1 >> 24];
    fields.map(|b| {
        let s = (b & 0x3ff) + ((b >> 10) & 0x3ff) + ((b >> 20) & 0x3ff) + ((b >> 30) & 0x3ff);
        // Each uniform is (k + 0.5)/1024; the sum has mean 2 and variance 4/12.
        ((s as f32 + 2.0) * (1.0 / 1024.0) - 2.0) * 1.732_050_8
    })
}

/// Tags that keep the renderer's draws apart.
pub(crate) mod tag {
    /// The scene's look: sun, palette, texture offsets.
    pub const LOOK: u64 = 0x4c4f_4f4b;
    /// The noise table of the ground texture.
    pub const TEXTURE: u64 = 0x5445_5854;
    /// The objects of a ground cell.
    pub const CELL: u64 = 0x4345_4c4c;
    /// Sensor noise.
    pub const NOISE: u64 = 0x4e4f_4953;
    /// The episode seed's render stream.
    pub const RENDER: u64 = 0x5245_4e44;
}
