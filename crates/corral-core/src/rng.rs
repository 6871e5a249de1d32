//! Seeded random streams. All randomness in corral comes from here: the same seed gives the
//! same task, the same plan and the same execution.

use rand::SeedableRng;
pub use rand_chacha::ChaCha8Rng as Rng;

/// Independent purposes that draw random numbers from the same user seed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u64)]
pub enum Stream {
    /// Initial poses of `[[generate]]` objects.
    TaskGeneration = 1,
    /// Planner sampling.
    Planner = 2,
    /// Execution-world randomisation (friction, mass).
    WorldParameters = 3,
    /// Observation noise.
    Observation = 4,
}

/// A ChaCha8 generator for `(seed, stream)`; `sub` separates e.g. planning cycles.
pub fn stream_with(seed: u64, s: Stream, sub: u64) -> Rng {
    let mut r = Rng::seed_from_u64(seed ^ 0x9E37_79B9_7F4A_7C15u64.wrapping_mul(s as u64));
    r.set_stream((s as u64) << 32 | (sub & 0xFFFF_FFFF));
    r
}

/// A ChaCha8 generator for `(seed, stream)`.
pub fn stream(seed: u64, s: Stream) -> Rng {
    stream_with(seed, s, 0)
}
