//! A seeded PCG32 generator for the Monte Carlo ground truth and tests, and the counter-based
//! hash [`pcg4d`] that the shadow estimator draws from (the same numbers on the CPU and in WGSL).
//!
//! Written here (15 lines) rather than taken from `rand` because ltc-core depends on glam only and
//! the ground truth must give the same numbers for a seed forever, whatever `rand` does to its
//! streams between versions. Algorithm: O'Neill 2014, PCG-XSH-RR 64/32.

/// PCG-XSH-RR 64/32 (O'Neill 2014).
#[derive(Clone, Debug)]
pub struct Pcg32 {
    state: u64,
    inc: u64,
}

impl Pcg32 {
    const MUL: u64 = 6_364_136_223_846_793_005;

    /// A generator for `seed` on stream `stream` (different streams are independent).
    #[must_use]
    pub fn new(seed: u64, stream: u64) -> Self {
        let mut r = Self { state: 0, inc: (stream << 1) | 1 };
        r.next_u32();
        r.state = r.state.wrapping_add(seed);
        r.next_u32();
        r
    }

    /// The next 32 random bits.
    #[inline]
    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old.wrapping_mul(Self::MUL).wrapping_add(self.inc);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        xorshifted.rotate_right((old >> 59) as u32)
    }

    /// Uniform in `[0, 1)` with 53 random bits.
    #[inline]
    pub fn next_f64(&mut self) -> f64 {
        let hi = u64::from(self.next_u32()) << 21;
        let lo = u64::from(self.next_u32() >> 11);
        ((hi | lo) as f64) * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in `[0, 1)` with 24 random bits.
    #[inline]
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
    }
}

/// The `pcg4d` hash of Jarzynski & Olano, *Hash Functions for GPU Rendering* (JCGT 2020): four
/// 32-bit words in, four well-mixed words out, in 32-bit integer arithmetic only. A counter-based
/// generator: the numbers of sample `i` are `pcg4d([.., i, ..])`, so any sample can be drawn
/// without the ones before it, and a WGSL shader (no 64-bit integers) draws the same numbers:
/// twin `ltc_pcg4d` in ltc-wgsl's `shadow.wgsl`.
#[inline]
#[must_use]
pub fn pcg4d(v: [u32; 4]) -> [u32; 4] {
    let mut v = v.map(|x| x.wrapping_mul(1_664_525).wrapping_add(1_013_904_223));
    let mix = |v: &mut [u32; 4]| {
        v[0] = v[0].wrapping_add(v[1].wrapping_mul(v[3]));
        v[1] = v[1].wrapping_add(v[2].wrapping_mul(v[0]));
        v[2] = v[2].wrapping_add(v[0].wrapping_mul(v[1]));
        v[3] = v[3].wrapping_add(v[1].wrapping_mul(v[2]));
    };
    mix(&mut v);
    v = v.map(|x| x ^ (x >> 16));
    mix(&mut v);
    v
}

/// `x`'s top 24 bits as a uniform number in `[0, 1)` (exact in f32; twin `ltc_unit_float`).
#[inline]
#[must_use]
pub fn unit_f32(x: u32) -> f32 {
    (x >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_mean_and_range() {
        let mut r = Pcg32::new(42, 7);
        let n = 100_000;
        let mut sum = 0.0;
        for _ in 0..n {
            let x = r.next_f64();
            assert!((0.0..1.0).contains(&x));
            sum += x;
        }
        // Mean of U(0,1) has standard error 1/sqrt(12 n) ≈ 9e-4; 5 sigma.
        assert!((sum / n as f64 - 0.5).abs() < 5e-3);
    }

    #[test]
    fn streams_differ_and_seeds_repeat() {
        let a: Vec<u32> = (0..4)
            .map({
                let mut r = Pcg32::new(1, 1);
                move |_| r.next_u32()
            })
            .collect();
        let b: Vec<u32> = (0..4)
            .map({
                let mut r = Pcg32::new(1, 1);
                move |_| r.next_u32()
            })
            .collect();
        let c: Vec<u32> = (0..4)
            .map({
                let mut r = Pcg32::new(1, 2);
                move |_| r.next_u32()
            })
            .collect();
        assert_eq!(a, b);
        assert_ne!(a, c);
    }

    #[test]
    fn pcg4d_is_uniform_and_decorrelated_across_counters() {
        // Consecutive counters (the sample index) must give independent-looking numbers: the mean
        // of each output word's unit value and the correlation of neighbours.
        let n = 100_000u32;
        let (mut sum, mut cross) = ([0.0f64; 4], 0.0f64);
        let mut prev = 0.0f64;
        for i in 0..n {
            let h = pcg4d([7, 11, i, 0x5ad0_1a71]);
            let u = h.map(|x| f64::from(unit_f32(x)));
            for k in 0..4 {
                sum[k] += u[k];
            }
            cross += (u[0] - 0.5) * (prev - 0.5);
            prev = u[0];
        }
        // σ of the mean of n uniforms is 1/√(12 n) ≈ 9.1e-4; 5σ.
        for s in sum {
            assert!((s / f64::from(n) - 0.5).abs() < 4.6e-3, "{s}");
        }
        // σ of the lag-1 covariance is 1/(12 √n) ≈ 2.6e-4; 5σ.
        assert!((cross / f64::from(n)).abs() < 1.3e-3, "{cross}");
        // Every input word matters (a counter in any slot changes all four outputs).
        let base = pcg4d([1, 2, 3, 4]);
        for k in 0..4 {
            let mut v = [1, 2, 3, 4];
            v[k] += 1;
            let h = pcg4d(v);
            assert!((0..4).all(|j| h[j] != base[j]), "{k}: {h:?} {base:?}");
        }
    }
}
