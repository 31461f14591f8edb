//! A small deterministic generator, so generated test inputs are the same on
//! every run and machine without a dependency.

/// A 64-bit linear congruential generator (Knuth's MMIX constants). Not for
/// statistics: for test models and states that must not change between runs.
#[derive(Clone, Debug)]
pub struct Lcg(pub u64);

impl Lcg {
    /// Advances the state and returns it whole.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0
    }

    /// The top 31 bits of the next state: `0..2^31`.
    pub fn next_u31(&mut self) -> u32 {
        (self.next_u64() >> 33) as u32
    }

    /// The top 24 bits of the next state as an `f32` in `[0, 1)` (exact).
    pub fn unit(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// `[-1, 1)` from the top 31 bits of the next state.
    pub fn signed_unit(&mut self) -> f32 {
        self.next_u31() as f32 / (1u64 << 31) as f32 * 2.0 - 1.0
    }

    /// `[lo, hi)` from [`Lcg::unit`].
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.unit()
    }
}

#[cfg(test)]
mod tests {
    use super::Lcg;

    #[test]
    fn the_sequence_is_the_mmix_lcg() {
        let mut r = Lcg(0);
        assert_eq!(r.next_u64(), 1442695040888963407);
        assert_eq!(
            r.next_u64(),
            1442695040888963407u64
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407)
        );
    }

    #[test]
    fn outputs_stay_in_their_ranges() {
        let mut r = Lcg(7);
        for _ in 0..10_000 {
            assert!(r.next_u31() < 1 << 31);
            assert!((0.0..1.0).contains(&r.unit()));
            assert!((-1.0..1.0).contains(&r.signed_unit()));
            assert!((2.0..3.0).contains(&r.range(2.0, 3.0)));
        }
    }
}
