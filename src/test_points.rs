//! Deterministic test points for unit tests: one 64-bit linear congruential generator (Knuth's
//! MMIX constants), so tests that want many reproducible inputs without a random stream share
//! it instead of writing the step out each time. Test builds only.

/// The next state of the generator (and the value to draw bits from).
pub fn lcg_next(state: &mut u64) -> u64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    *state
}

/// A point in [0, 1) from the next state's top 53 bits.
pub fn lcg_unit(state: &mut u64) -> f64 {
    (lcg_next(state) >> 11) as f64 / (1u64 << 53) as f64
}
