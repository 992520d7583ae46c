//! Sub-seeds: every random stream comes from one `u64` seed through a documented SplitMix64
//! mix of (seed, stream name, index), so that episode i of a setting is the same scene for
//! every policy, every thread count and every vectorised layout.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// One step of SplitMix64 (Steele, Lea & Flood 2014): a bijective 64-bit mixer.
pub fn splitmix64(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

/// The seed of stream `name`, item `index`: `splitmix64(splitmix64(seed ^ fnv1a(name)) ^ index)`.
pub fn sub_seed(seed: u64, name: &str, index: u64) -> u64 {
    // FNV-1a of the stream name: stable across platforms and Rust versions.
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in name.bytes() {
        h = (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3);
    }
    splitmix64(splitmix64(seed ^ h) ^ index)
}

/// The portable generator of stream `name`, item `index`.
pub fn stream_rng(seed: u64, name: &str, index: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(sub_seed(seed, name, index))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_values_and_independence() {
        // SplitMix64's reference output for state 0 (first value of the generator).
        assert_eq!(splitmix64(0), 0xe220_a839_7b1d_cdaf);
        assert_ne!(sub_seed(0, "scene", 0), sub_seed(0, "scene", 1));
        assert_ne!(sub_seed(0, "scene", 0), sub_seed(0, "noise", 0));
        assert_eq!(sub_seed(7, "scene", 3), sub_seed(7, "scene", 3));
    }
}
