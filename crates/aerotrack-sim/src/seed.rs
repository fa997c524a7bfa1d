//! Seed derivation: every random stream of a run comes from one root seed through named,
//! numbered sub-streams, so runs are reproducible and streams never overlap by accident.

/// The SplitMix64 finaliser: a bijective 64-bit mix with good avalanche.
#[inline]
pub fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of sub-stream `stream` of `root`.
#[inline]
pub fn derive_seed(root: u64, stream: u64) -> u64 {
    splitmix64(splitmix64(root) ^ splitmix64(stream.wrapping_add(0x5851_F42D_4C95_7F2D)))
}

/// A stable 64-bit hash of a name (FNV-1a), for name-keyed sub-streams.
pub fn name_hash(name: &str) -> u64 {
    let mut h = aerotrack_files::Fnv64::new();
    h.write(name.as_bytes());
    h.finish()
}

/// Named sub-streams of one episode seed.
pub(crate) mod stream {
    pub const INIT: u64 = 1;
    pub const VEHICLE: u64 = 2;
    pub const UAV: u64 = 3;
    pub const VIBRATION: u64 = 4;
    pub const SENSOR: u64 = 5;
}
