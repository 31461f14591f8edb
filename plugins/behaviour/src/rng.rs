//! A small seeded generator and the distributions idle life draws from.
//! SplitMix64 is exact integer arithmetic, so a seed gives the same numbers
//! on every platform and in wasm32.

/// SplitMix64 (Steele, Lea and Flood 2014): reproducible, fast, enough for
/// blinks and glances.
#[derive(Clone, Debug)]
pub(crate) struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator for `seed`, one independent stream per `stream`, so that
    /// turning one part of idle life off leaves the others' draws unchanged.
    pub(crate) fn new(seed: u64, stream: u64) -> SplitMix64 {
        let mut g = SplitMix64(seed ^ stream.wrapping_mul(0xD1B5_4A32_D192_ED03));
        g.next();
        g
    }

    pub(crate) fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub(crate) fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Standard normal (Box-Muller).
    pub(crate) fn normal(&mut self) -> f64 {
        let u = 1.0 - self.unit(); // (0, 1]: ln is finite
        let v = self.unit();
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }

    /// A log-normal draw with the given mean and shape `sigma` (of the
    /// underlying normal), redrawn until it lies in `[min, max]` (at most 64
    /// times, then clamped, so the bound always holds and the loop ends).
    pub(crate) fn lognormal_in(&mut self, mean: f64, sigma: f64, min: f64, max: f64) -> f64 {
        let mu = mean.ln() - sigma * sigma / 2.0;
        let mut x = (mu + sigma * self.normal()).exp();
        for _ in 0..64 {
            if (min..=max).contains(&x) {
                return x;
            }
            x = (mu + sigma * self.normal()).exp();
        }
        x.clamp(min, max)
    }
}

/// Smoothstep on [0, 1]: zero slope at both ends, as muscles start and stop.
pub(crate) fn ease(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}
