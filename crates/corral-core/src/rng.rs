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

/// An index drawn with probability `weights[k] / total` among the positive weights, where
/// `total` is their sum; `None` when `total` is not positive. (OCP's SAMPLENODE and ILS's
/// choice of the object to push.)
pub fn weighted_index(weights: &[f64], total: f64, rng: &mut Rng) -> Option<usize> {
    use rand::Rng as _;
    if total <= 0.0 {
        return None;
    }
    let mut u = rng.random::<f64>() * total;
    for (k, w) in weights.iter().enumerate() {
        if *w > 0.0 {
            if u < *w {
                return Some(k);
            }
            u -= w;
        }
    }
    // rounding can leave u just above the last weight
    weights.iter().rposition(|w| *w > 0.0)
}
