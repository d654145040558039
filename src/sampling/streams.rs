//! Per-run random streams. Every random number of a run is a pure function of
//! (study seed, stream key, run index): the key names what the numbers are for (a parameter's
//! config path, or a noise process), the run index picks a ChaCha stream. So tables are
//! identical for any thread count, any chunking and any sharding, and adding a parameter to
//! a study does not change the numbers any other parameter draws (common random numbers).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// 64-bit FNV-1a of a key: stable across platforms and Rust versions (unlike `DefaultHasher`).
fn fnv1a_64(key: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in key.as_bytes() {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// SplitMix64 finaliser: decorrelates nearby seeds.
fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The random stream of `key` in run `run` of a study seeded with `study_seed`.
pub fn stream_rng(study_seed: u64, key: &str, run: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(splitmix64(study_seed ^ fnv1a_64(key)));
    rng.set_stream(run);
    rng
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn streams_are_pure_functions_of_seed_key_and_run() {
        let a: f64 = stream_rng(7, "compass.h", 3).random();
        let b: f64 = stream_rng(7, "compass.h", 3).random();
        let c: f64 = stream_rng(7, "compass.h", 4).random();
        let d: f64 = stream_rng(7, "compass.k", 3).random();
        let e: f64 = stream_rng(8, "compass.h", 3).random();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_ne!(a, d);
        assert_ne!(a, e);
    }
}
