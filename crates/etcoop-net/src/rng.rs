//! Seeded pseudo-random number generator: xoshiro256++ seeded through SplitMix64.
//!
//! Model: the 256-bit state `s = [s0, s1, s2, s3]` advances by Blackman and Vigna's
//! xoshiro256++ step; the output is `rotl(s0 + s3, 23) + s0` (wrapping arithmetic).
//! [`Rng::new`] fills the state with four consecutive outputs of SplitMix64 started at `seed`
//! (the seeding the xoshiro authors recommend), so any `u64` seed, including 0, is valid.
//!
//! Derived draws (all deterministic functions of the state):
//! - [`Rng::uniform`]: the top 53 bits of one output, `(x >> 11) * 2^-53`, in `[0, 1)`;
//! - [`Rng::below`]: Lemire's multiply-shift with rejection, exactly unbiased on `0..n`;
//! - [`Rng::normal`]: Box–Muller on two uniforms; the second variate of each pair is cached
//!   and returned by the next call (so a clone reproduces the same sequence);
//! - [`Rng::exponential`]: inversion, `-ln(1 - u) / rate`;
//! - [`Rng::fork`]: an independent substream seeded by SplitMix64-mixing this generator's
//!   seed with a stream number; it does not depend on (nor advance) the current state, so
//!   adding draws to one stream never changes another.
//!
//! References: D. Blackman, S. Vigna, "Scrambled linear pseudorandom number generators",
//! ACM TOMS 47(4), 2021 (reference code `xoshiro256plusplus.c`, `splitmix64.c`);
//! D. Lemire, "Fast random integer generation in an interval", ACM TOMACS 29(1), 2019;
//! G. E. P. Box, M. E. Muller, Ann. Math. Statist. 29(2), 1958.

/// One SplitMix64 step: advances `state` by the golden-ratio increment and returns the mix.
pub fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// xoshiro256++ generator with the helpers the simulators need.
///
/// `Clone` copies the whole state: a clone produces exactly the same sequence.
#[derive(Clone, Debug, PartialEq)]
pub struct Rng {
    s: [u64; 4],
    seed: u64,
    spare_normal: Option<f64>,
}

impl Rng {
    /// Generator seeded from `seed` via four SplitMix64 outputs.
    pub fn new(seed: u64) -> Self {
        let mut sm = seed;
        let s = [
            splitmix64(&mut sm),
            splitmix64(&mut sm),
            splitmix64(&mut sm),
            splitmix64(&mut sm),
        ];
        Self {
            s,
            seed,
            spare_normal: None,
        }
    }

    /// Generator with an explicit state (for reference-vector tests). The state must not be
    /// all zero; an all-zero state is replaced by the state of `Rng::new(0)`.
    pub fn from_state(s: [u64; 4]) -> Self {
        if s == [0; 4] {
            return Self::new(0);
        }
        Self {
            s,
            seed: s[0] ^ s[1].rotate_left(16) ^ s[2].rotate_left(32) ^ s[3].rotate_left(48),
            spare_normal: None,
        }
    }

    /// The seed this generator (or substream) was created from.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Next 64 raw bits (one xoshiro256++ step).
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform draw in `[0, 1)` with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// `true` with probability `p` (`p <= 0` never, `p >= 1` always; one draw either way).
    pub fn bernoulli(&mut self, p: f64) -> bool {
        self.uniform() < p
    }

    /// Standard normal draw (mean 0, variance 1) by Box–Muller.
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare_normal.take() {
            return z;
        }
        // u1 in (0, 1] so that ln(u1) is finite.
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        let r = (-2.0 * u1.ln()).sqrt();
        let theta = std::f64::consts::TAU * u2;
        self.spare_normal = Some(r * theta.sin());
        r * theta.cos()
    }

    /// Exponential draw with rate `rate` (1/s); mean `1/rate`. Returns `+inf` for `rate <= 0`.
    pub fn exponential(&mut self, rate: f64) -> f64 {
        let u = self.uniform();
        if rate <= 0.0 {
            return f64::INFINITY;
        }
        -(1.0 - u).ln() / rate
    }

    /// Unbiased integer in `0..n` (Lemire's method). Returns 0 for `n == 0`.
    pub fn below(&mut self, n: u64) -> u64 {
        if n == 0 {
            return 0;
        }
        let mut m = (self.next_u64() as u128) * (n as u128);
        let mut low = m as u64;
        if low < n {
            let threshold = n.wrapping_neg() % n;
            while low < threshold {
                m = (self.next_u64() as u128) * (n as u128);
                low = m as u64;
            }
        }
        (m >> 64) as u64
    }

    /// Independent substream number `stream`: a new generator seeded with
    /// `splitmix64(seed ^ splitmix64(stream))`. Independent of the current state.
    pub fn fork(&self, stream: u64) -> Rng {
        let mut st = stream;
        let mixed_stream = splitmix64(&mut st);
        let mut sd = self.seed ^ mixed_stream;
        Rng::new(splitmix64(&mut sd))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference outputs of Vigna's `xoshiro256plusplus.c` from state [1, 2, 3, 4].
    #[test]
    fn xoshiro256pp_reference_vector() {
        let mut rng = Rng::from_state([1, 2, 3, 4]);
        let expected: [u64; 10] = [
            41943041,
            58720359,
            3588806011781223,
            3591011842654386,
            9228616714210784205,
            9973669472204895162,
            14011001112246962877,
            12406186145184390807,
            15849039046786891736,
            10450023813501588000,
        ];
        for e in expected {
            assert_eq!(rng.next_u64(), e);
        }
    }

    /// First output by hand: rotl(1 + 4, 23) + 1 = 5 * 2^23 + 1.
    #[test]
    fn first_output_by_hand() {
        let mut rng = Rng::from_state([1, 2, 3, 4]);
        assert_eq!(rng.next_u64(), 5 * (1 << 23) + 1);
    }

    /// Reference outputs of Vigna's `splitmix64.c` from state 0.
    #[test]
    fn splitmix64_reference_vector() {
        let mut s = 0u64;
        assert_eq!(splitmix64(&mut s), 0xE220_A839_7B1D_CDAF);
        assert_eq!(splitmix64(&mut s), 0x6E78_9E6A_A1B9_65F4);
        assert_eq!(splitmix64(&mut s), 0x06C4_5D18_8009_454F);
    }

    #[test]
    fn determinism_and_clone() {
        let mut a = Rng::new(42);
        let mut b = Rng::new(42);
        for _ in 0..1000 {
            assert_eq!(a.next_u64(), b.next_u64());
        }
        let _ = a.normal();
        let mut c = a.clone();
        for _ in 0..100 {
            assert_eq!(a.normal().to_bits(), c.normal().to_bits());
        }
        assert_ne!(Rng::new(1).next_u64(), Rng::new(2).next_u64());
    }

    #[test]
    fn fork_is_state_independent_and_distinct() {
        let mut a = Rng::new(7);
        let f0 = a.fork(3);
        for _ in 0..10 {
            a.next_u64();
        }
        assert_eq!(a.fork(3), f0);
        let mut x = a.fork(3);
        let mut y = a.fork(4);
        assert_ne!(x.next_u64(), y.next_u64());
        assert_ne!(Rng::new(7).fork(0).next_u64(), Rng::new(7).next_u64());
    }

    #[test]
    fn uniform_range_and_moments() {
        let mut r = Rng::new(1);
        let n = 200_000;
        let mut sum = 0.0;
        for _ in 0..n {
            let u = r.uniform();
            assert!((0.0..1.0).contains(&u));
            sum += u;
        }
        let mean = sum / n as f64;
        // sigma of the mean = sqrt(1/12 / n) = 6.45e-4; 4 sigma = 2.6e-3
        assert!((mean - 0.5).abs() < 2.6e-3, "mean {mean}");
    }

    #[test]
    fn below_is_in_range_and_unbiased() {
        let mut r = Rng::new(9);
        let n = 7u64;
        let draws = 700_000;
        let mut counts = [0u64; 7];
        for _ in 0..draws {
            let k = r.below(n);
            assert!(k < n);
            counts[k as usize] += 1;
        }
        // each count ~ Binomial(700000, 1/7): mean 1e5, sigma = sqrt(1e5 * 6/7) = 292.8
        for c in counts {
            assert!((c as f64 - 1e5).abs() < 4.0 * 292.8, "{counts:?}");
        }
        assert_eq!(r.below(1), 0);
        assert_eq!(r.below(0), 0);
    }

    #[test]
    fn normal_and_exponential_moments() {
        let mut r = Rng::new(5);
        let n = 200_000;
        let (mut s1, mut s2, mut e1) = (0.0, 0.0, 0.0);
        for _ in 0..n {
            let z = r.normal();
            s1 += z;
            s2 += z * z;
            e1 += r.exponential(4.0);
        }
        let nf = n as f64;
        // 4 sigma bounds: mean 4/sqrt(n) = 8.9e-3; variance 4*sqrt(2/n) = 1.26e-2;
        // exponential mean (sd 0.25) 4*0.25/sqrt(n) = 2.2e-3
        assert!((s1 / nf).abs() < 8.9e-3);
        assert!((s2 / nf - 1.0).abs() < 1.26e-2);
        assert!((e1 / nf - 0.25).abs() < 2.2e-3);
    }

    #[test]
    fn bernoulli_edges() {
        let mut r = Rng::new(3);
        for _ in 0..1000 {
            assert!(!r.bernoulli(0.0));
            assert!(r.bernoulli(1.0));
        }
    }
}
