//! Deterministic sample patterns for pixels and light discs.
//!
//! Every random number is a pure function of (scene seed, pixel x, pixel y,
//! sample index, dimension), computed by a counter-based hash. Nothing
//! depends on thread scheduling, on which pixels a thread renders before, or
//! on the version of an external RNG crate, so an image is the same bytes for
//! any thread count and any crop of it.
//!
//! Two pixel samplers:
//! - [`SamplerKind::Stratified`], the report's: a k x k grid of cells with one
//!   jittered sample in each (for a non-square count N, "N-rooks": N rows and
//!   N columns, one sample in each row and each column, columns shuffled).
//! - [`SamplerKind::Sobol`]: the first two Sobol dimensions, a (0,2)-sequence,
//!   with hash-based Owen scrambling (Burley 2020). Every power-of-two prefix
//!   is a (0,m,2)-net, so any prefix of the samples is well spread.
//!
//! Soft shadows draw their disc points from the (unscrambled) Sobol sequence
//! too, read in the disc's area and angle coordinates and rotated per query
//! (`integrator::disc_pattern`), so the report's early exit, which looks
//! only at the first 15 or 40 rays, sees points spread over the whole disc
//! rather than one corner of it.

use glam::DVec2;

/// How pixel sample positions are chosen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SamplerKind {
    /// Jittered k x k strata (N-rooks for a non-square count).
    #[default]
    Stratified,
    /// Owen-scrambled Sobol (0,2)-sequence.
    Sobol,
}

impl SamplerKind {
    pub fn name(self) -> &'static str {
        match self {
            SamplerKind::Stratified => "stratified",
            SamplerKind::Sobol => "sobol",
        }
    }
}

/// Identifies one pixel sample; the root of all its random numbers.
///
/// The hash of a dimension chains the seed, the pixel, the sample and the
/// dimension through one mixer each; the key keeps the chain's prefixes
/// (the pixel's and the sample's), so that each of the many dimensions a
/// sample draws (pixel position, every soft shadow) costs one mixer, not
/// four. The values are those of the full chain.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SampleKey {
    seed: u64,
    x: u32,
    y: u32,
    sample: u32,
    /// The chain's prefix through the seed and the pixel.
    pixel_hash: u64,
    /// The chain's prefix through the sample too.
    sample_hash: u64,
}

/// Dimensions 0 and 1 of a sample position the pixel sample; later
/// dimensions are handed out one per shading event.
pub const FIRST_SHADING_DIMENSION: u32 = 2;

/// A 64-bit finaliser with full avalanche (the SplitMix64 mixer).
pub(crate) fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl SampleKey {
    /// Sample `sample` of pixel `(x, y)` of a render with `seed`.
    pub fn new(seed: u64, x: u32, y: u32, sample: u32) -> SampleKey {
        let seed_hash = mix64(seed ^ 0x9e37_79b9_7f4a_7c15);
        let pixel_hash = mix64(seed_hash ^ (u64::from(x) | (u64::from(y) << 32)));
        SampleKey {
            seed,
            x,
            y,
            sample,
            pixel_hash,
            sample_hash: mix64(pixel_hash ^ u64::from(sample)),
        }
    }

    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The pixel's column.
    pub fn x(&self) -> u32 {
        self.x
    }

    /// The pixel's row.
    pub fn y(&self) -> u32 {
        self.y
    }

    /// The sample's number in its pixel.
    pub fn sample(&self) -> u32 {
        self.sample
    }

    /// A 64-bit hash of this sample and `dimension`.
    #[inline]
    pub fn hash(&self, dimension: u32) -> u64 {
        mix64(self.sample_hash ^ u64::from(dimension).wrapping_mul(0xd6e8_feb8_6659_fd93))
    }

    /// A uniform number in [0, 1) for `dimension`.
    pub fn uniform(&self, dimension: u32) -> f64 {
        unit_from_bits(self.hash(dimension))
    }

    /// The same pixel at another sample index (the pixel's part of the
    /// hash chain reused).
    pub fn with_sample(&self, sample: u32) -> SampleKey {
        SampleKey {
            sample,
            sample_hash: mix64(self.pixel_hash ^ u64::from(sample)),
            ..*self
        }
    }
}

/// The top 53 bits of `bits` as a number in [0, 1).
fn unit_from_bits(bits: u64) -> f64 {
    // Through `i64`: the 53-bit value converts exactly either way, and the
    // signed conversion is one instruction on x86-64 (the unsigned one,
    // before AVX-512, a branchy sequence).
    ((bits >> 11) as i64) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A 32-bit value as a number in [0, 1).
#[inline(always)]
pub(crate) fn unit_from_u32(bits: u32) -> f64 {
    f64::from(bits) * (1.0 / 4_294_967_296.0)
}

/// The position of sample `key.sample` of `count` inside its pixel, in
/// [0, 1)^2. A single sample sits at the pixel centre (no anti-aliasing).
#[inline(always)]
pub fn pixel_sample(kind: SamplerKind, key: &SampleKey, count: u32) -> DVec2 {
    PixelSamplePattern::new(kind, key, count).position(key)
}

/// The sample positions of one pixel, with what they share worked out
/// once for the pixel instead of once per sample: the grid's side (with
/// cells by shift and mask, and an exact scale, where it is a power of
/// two), the N-rooks shuffle seed or the Sobol scramble seed. A pixel of
/// 16 samples would otherwise take an integer square root and two integer
/// and two floating-point divisions per sample. [`PixelSamplePattern::position`]
/// gives the bits [`pixel_sample`] gives.
#[derive(Clone, Copy, Debug)]
pub struct PixelSamplePattern {
    count: u32,
    layout: PatternLayout,
}

#[derive(Clone, Copy, Debug)]
enum PatternLayout {
    /// One sample: the pixel centre.
    Centre,
    /// A `side` x `side` grid; `log2_side` when `side` is a power of two.
    Grid { side: u32, log2_side: Option<u32> },
    /// N-rooks with the pixel's column shuffle.
    Rooks { shuffle_seed: u32 },
    /// Owen-scrambled Sobol with the pixel's seed.
    Sobol { pixel_seed: u64 },
}

impl PixelSamplePattern {
    /// The pattern of `count` samples of `kind` for the pixel of `key` (any
    /// of its samples' keys: only the pixel's part of it is read).
    #[inline(always)]
    pub fn new(kind: SamplerKind, key: &SampleKey, count: u32) -> PixelSamplePattern {
        // `if`s and a function rather than closures: this runs in the
        // CPU-specific pixel loop, where a closure left out of line would
        // lack its features (docs/performance.md).
        let layout = if count <= 1 {
            PatternLayout::Centre
        } else {
            match kind {
                SamplerKind::Stratified => {
                    let side = integer_sqrt(count);
                    if side * side == count {
                        let log2_side = if side.is_power_of_two() {
                            Some(side.trailing_zeros())
                        } else {
                            None
                        };
                        PatternLayout::Grid { side, log2_side }
                    } else {
                        PatternLayout::Rooks {
                            shuffle_seed: pixel_seed(key) as u32,
                        }
                    }
                }
                SamplerKind::Sobol => PatternLayout::Sobol {
                    pixel_seed: pixel_seed(key),
                },
            }
        };
        PixelSamplePattern { count, layout }
    }

    /// The position of sample `key.sample` inside the pixel, in [0, 1)^2.
    #[inline(always)]
    pub fn position(&self, key: &SampleKey) -> DVec2 {
        match self.layout {
            PatternLayout::Centre => DVec2::splat(0.5),
            PatternLayout::Grid { side, log2_side } => {
                let jitter = DVec2::new(key.uniform(0), key.uniform(1));
                match log2_side {
                    // Dividing by a power of two is multiplying by its
                    // reciprocal, exactly: the same bits as below.
                    Some(log2) => {
                        let cell =
                            DVec2::new(f64::from(key.sample & (side - 1)), f64::from(key.sample >> log2));
                        (cell + jitter) * (1.0 / f64::from(side))
                    }
                    None => grid_position(key.sample, side, jitter),
                }
            }
            PatternLayout::Rooks { shuffle_seed } => {
                let jitter = DVec2::new(key.uniform(0), key.uniform(1));
                rooks_position(key.sample, self.count, shuffle_seed, jitter)
            }
            PatternLayout::Sobol { pixel_seed } => {
                let index = owen_scramble(key.sample, pixel_seed as u32);
                sobol_owen_2d(index, (pixel_seed >> 32) as u32)
            }
        }
    }
}

/// The seed a pixel's shuffle or scramble derives from (sample numbers
/// from `u32::MAX` down name seeds, see [`replicate_pixel_sample`]).
#[inline(always)]
fn pixel_seed(key: &SampleKey) -> u64 {
    key.with_sample(u32::MAX).hash(0)
}

/// Point `index` of a `side` x `side` jittered grid: its cell plus
/// `jitter`, scaled to [0, 1)^2.
#[inline(always)]
fn grid_position(index: u32, side: u32, jitter: DVec2) -> DVec2 {
    let cell = DVec2::new(f64::from(index % side), f64::from(index / side));
    (cell + jitter) / f64::from(side)
}

/// Point `index` of `count` N-rooks points: row `index`, its column from
/// the shuffle `shuffle_seed` selects, plus `jitter`, scaled to [0, 1)^2.
#[inline(always)]
fn rooks_position(index: u32, count: u32, shuffle_seed: u32, jitter: DVec2) -> DVec2 {
    let column = permute(index, count, shuffle_seed);
    DVec2::new(
        (f64::from(column) + jitter.x) / f64::from(count),
        (f64::from(index) + jitter.y) / f64::from(count),
    )
}

/// Which replicate a pixel sample belongs to, and its index inside it.
///
/// A pixel's samples can be split into `replicates` independently
/// randomised sets of equal size (see `docs/convergence.md`): sample
/// `s` is point `s / replicates` of replicate `s % replicates`. The
/// replicates interleave, so the first `k * replicates` samples are the
/// first `k` points of every replicate — what adaptive sampling adds pass
/// by pass.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ReplicateSample {
    pub replicate: u32,
    pub index: u32,
}

impl ReplicateSample {
    pub fn of_sample(sample: u32, replicates: u32) -> ReplicateSample {
        ReplicateSample {
            replicate: sample % replicates,
            index: sample / replicates,
        }
    }

    /// The pixel sample number (the [`SampleKey::sample`]) of this point.
    pub fn sample(self, replicates: u32) -> u32 {
        self.index * replicates + self.replicate
    }
}

/// The position inside its pixel of `key.sample` when the pixel's samples
/// are `replicates` (two or more) independent sets of `replicate_size`
/// points each. Every replicate has its own scramble (Sobol) or its own
/// column shuffle and jitter (stratified), so the replicate means are
/// independent and identically distributed: their spread estimates the
/// error of the pixel without bias.
///
/// The Sobol replicates are plain prefixes of their scrambled sequences,
/// so a replicate of `2^k` points extended to `2^(k+1)` keeps its first
/// points and every prefix of a power-of-two size is a (0,m,2)-net: the
/// adaptive passes only ever add points that keep the pattern.
pub fn replicate_pixel_sample(
    kind: SamplerKind,
    key: &SampleKey,
    replicates: u32,
    replicate_size: u32,
) -> DVec2 {
    let point = ReplicateSample::of_sample(key.sample, replicates);
    // Sample numbers from u32::MAX down name the per-replicate seeds; real
    // samples stay far below (at most 4096 per pixel, or the adaptive cap).
    let replicate_seed = key.with_sample(u32::MAX - point.replicate).hash(0);
    match kind {
        SamplerKind::Sobol => sobol_owen_2d(point.index, replicate_seed as u32),
        SamplerKind::Stratified => {
            let jitter = DVec2::new(key.uniform(0), key.uniform(1));
            let side = integer_sqrt(replicate_size);
            if side * side == replicate_size {
                grid_position(point.index, side, jitter)
            } else {
                rooks_position(point.index, replicate_size, replicate_seed as u32, jitter)
            }
        }
    }
}

/// The largest `r` with `r * r <= n`.
pub fn integer_sqrt(n: u32) -> u32 {
    let mut r = f64::from(n).sqrt() as u32;
    while r * r > n {
        r -= 1;
    }
    while (r + 1) * (r + 1) <= n {
        r += 1;
    }
    r
}

/// Element `index` of a pseudo-random permutation of `0..length` selected
/// by `seed` (Kensler, "Correlated Multi-Jittered Sampling", 2013): a
/// bijective hash on the next power of two, cycle-walked into range.
pub fn permute(index: u32, length: u32, seed: u32) -> u32 {
    debug_assert!(index < length);
    let mut mask = length.saturating_sub(1);
    mask |= mask >> 1;
    mask |= mask >> 2;
    mask |= mask >> 4;
    mask |= mask >> 8;
    mask |= mask >> 16;
    let mut i = index;
    loop {
        i ^= seed;
        i = i.wrapping_mul(0xe170_893d);
        i ^= seed >> 16;
        i ^= (i & mask) >> 4;
        i ^= seed >> 8;
        i = i.wrapping_mul(0x0929_eb3f);
        i ^= seed >> 23;
        i ^= (i & mask) >> 1;
        i = i.wrapping_mul(1 | seed >> 27);
        i = i.wrapping_mul(0x6935_fa69);
        i ^= (i & mask) >> 11;
        i = i.wrapping_mul(0x74dc_b303);
        i ^= (i & mask) >> 2;
        i = i.wrapping_mul(0x9e50_1cc3);
        i ^= (i & mask) >> 2;
        i = i.wrapping_mul(0xc860_a3df);
        i &= mask;
        i ^= i >> 5;
        if i < length {
            return i.wrapping_add(seed) % length;
        }
    }
}

/// Point `index` of the (unscrambled) 2-D Sobol sequence, both
/// dimensions as 32-bit fractions: the soft-shadow disc pattern's points
/// before its rotation (`integrator::disc_pattern`).
pub(crate) fn sobol_point_bits(index: u32) -> (u32, u32) {
    (sobol_dimension_0(index), sobol_dimension_1(index))
}

/// Sobol dimension 0 (van der Corput) as a 32-bit fraction.
#[inline(always)]
fn sobol_dimension_0(index: u32) -> u32 {
    index.reverse_bits()
}

/// Sobol dimension 1 as a 32-bit fraction: direction numbers
/// `v[0] = 2^31`, `v[i] = v[i-1] ^ (v[i-1] >> 1)`. The first
/// [`SOBOL_TABLE_SIZE`] values come from a table built at compile time (a
/// soft shadow asks for the same prefix at every shading point).
#[inline(always)]
fn sobol_dimension_1(index: u32) -> u32 {
    match SOBOL_DIMENSION_1_TABLE.get(index as usize) {
        Some(&value) => value,
        None => sobol_dimension_1_by_bits(index),
    }
}

const fn sobol_dimension_1_by_bits(mut index: u32) -> u32 {
    let mut result = 0u32;
    let mut direction = 1u32 << 31;
    while index != 0 {
        if index & 1 != 0 {
            result ^= direction;
        }
        index >>= 1;
        direction ^= direction >> 1;
    }
    result
}

/// Points of Sobol dimension 1 kept in [`SOBOL_DIMENSION_1_TABLE`]: every
/// count of shadow rays up to 1024, and the first 1024 samples of a pixel.
const SOBOL_TABLE_SIZE: usize = 1024;

static SOBOL_DIMENSION_1_TABLE: [u32; SOBOL_TABLE_SIZE] = {
    let mut table = [0u32; SOBOL_TABLE_SIZE];
    let mut index = 0;
    while index < SOBOL_TABLE_SIZE {
        table[index] = sobol_dimension_1_by_bits(index as u32);
        index += 1;
    }
    table
};

/// Laine-Karras style hash that is a nested uniform scramble when applied to
/// bit-reversed values.
#[inline(always)]
fn laine_karras_permutation(mut x: u32, seed: u32) -> u32 {
    x = x.wrapping_add(seed);
    for factor in LAINE_KARRAS_FACTORS {
        x ^= x.wrapping_mul(factor);
    }
    x
}

/// The multipliers of [`laine_karras_permutation`], in order.
const LAINE_KARRAS_FACTORS: [u32; 4] = [0x6c50_b47c, 0xb82f_1e52, 0xc7af_e638, 0x8d22_f6e6];

/// Owen scrambling of a 32-bit fraction (Burley, "Practical Hash-based Owen
/// Scrambling", JCGT 2020).
#[inline(always)]
pub fn owen_scramble(x: u32, seed: u32) -> u32 {
    laine_karras_permutation(x.reverse_bits(), seed).reverse_bits()
}

/// Point `index` of the Owen-scrambled 2-D Sobol sequence, in [0, 1)^2.
#[inline(always)]
pub fn sobol_owen_2d(index: u32, seed: u32) -> DVec2 {
    OwenScrambledSobol::new(seed).point(index)
}

/// One Owen scramble of the 2-D Sobol sequence: the per-dimension seeds
/// are mixed once, for all the points a query draws from it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OwenScrambledSobol {
    seed_x: u32,
    seed_y: u32,
}

impl OwenScrambledSobol {
    pub fn new(seed: u32) -> OwenScrambledSobol {
        OwenScrambledSobol {
            seed_x: mix64(u64::from(seed)) as u32,
            seed_y: (mix64(u64::from(seed) ^ 0x5851_f42d_4c95_7f2d) >> 32) as u32,
        }
    }

    /// Point `index`, in [0, 1)^2.
    #[inline(always)]
    pub fn point(&self, index: u32) -> DVec2 {
        DVec2::new(
            unit_from_u32(owen_scramble(sobol_dimension_0(index), self.seed_x)),
            unit_from_u32(owen_scramble(sobol_dimension_1(index), self.seed_y)),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(sample: u32) -> SampleKey {
        SampleKey::new(7, 12, 34, sample)
    }

    /// The per-sample arithmetic of the report's stratified sampler, as
    /// written before the pixel's share was worked out once: the pattern
    /// must give these bits, on the shift-and-scale path of power-of-two
    /// grids too.
    fn stratified_reference(key: &SampleKey, count: u32) -> DVec2 {
        let jitter = DVec2::new(key.uniform(0), key.uniform(1));
        let side = integer_sqrt(count);
        if side * side == count {
            let cell = DVec2::new(f64::from(key.sample % side), f64::from(key.sample / side));
            (cell + jitter) / f64::from(side)
        } else {
            let shuffle_seed = key.with_sample(u32::MAX).hash(0) as u32;
            let column = permute(key.sample, count, shuffle_seed);
            DVec2::new(
                (f64::from(column) + jitter.x) / f64::from(count),
                (f64::from(key.sample) + jitter.y) / f64::from(count),
            )
        }
    }

    #[test]
    fn pixel_pattern_gives_the_per_sample_formulas_bits() {
        for count in [2, 4, 5, 9, 16, 36, 64, 256, 4096] {
            for (x, y) in [(0, 0), (12, 34), (639, 479)] {
                let pixel = SampleKey::new(7, x, y, 0);
                let pattern = PixelSamplePattern::new(SamplerKind::Stratified, &pixel, count);
                for sample in 0..count {
                    let key = pixel.with_sample(sample);
                    let got = pattern.position(&key);
                    let want = stratified_reference(&key, count);
                    assert_eq!(got.x.to_bits(), want.x.to_bits(), "count {count} sample {sample}");
                    assert_eq!(got.y.to_bits(), want.y.to_bits(), "count {count} sample {sample}");
                }
            }
        }
        let key = key(3);
        assert_eq!(
            PixelSamplePattern::new(SamplerKind::Stratified, &key, 1).position(&key),
            DVec2::splat(0.5)
        );
    }

    #[test]
    fn each_stratum_holds_exactly_one_sample() {
        for side in [2u32, 4, 6, 8] {
            let count = side * side;
            let mut cells = vec![0u32; count as usize];
            for s in 0..count {
                let p = pixel_sample(SamplerKind::Stratified, &key(s), count);
                assert!(p.x >= 0.0 && p.x < 1.0 && p.y >= 0.0 && p.y < 1.0);
                let cell = (p.y * f64::from(side)) as u32 * side + (p.x * f64::from(side)) as u32;
                cells[cell as usize] += 1;
            }
            assert!(cells.iter().all(|&c| c == 1), "side {side}: {cells:?}");
        }
    }

    #[test]
    fn non_square_count_puts_one_sample_in_each_row_and_column() {
        let count = 10;
        let mut rows = vec![0; 10];
        let mut columns = vec![0; 10];
        for s in 0..count {
            let p = pixel_sample(SamplerKind::Stratified, &key(s), count);
            rows[(p.y * 10.0) as usize] += 1;
            columns[(p.x * 10.0) as usize] += 1;
        }
        assert!(rows.iter().all(|&c| c == 1), "{rows:?}");
        assert!(columns.iter().all(|&c| c == 1), "{columns:?}");
    }

    #[test]
    fn permute_is_a_bijection_for_many_lengths() {
        for length in [1u32, 2, 3, 10, 17, 36, 100] {
            for seed in [0u32, 1, 0xdead_beef] {
                let mut seen = vec![false; length as usize];
                for i in 0..length {
                    let p = permute(i, length, seed);
                    assert!(!seen[p as usize], "length {length}: {p} twice");
                    seen[p as usize] = true;
                }
            }
        }
    }

    /// A (0,m,2)-net in base 2: every elementary interval of area 2^-m
    /// (2^a by 2^(m-a) cells, for every a) holds exactly one point.
    fn assert_is_zero_m_two_net(points: &[DVec2]) {
        let m = points.len().trailing_zeros();
        assert_eq!(1usize << m, points.len());
        for a in 0..=m {
            let (columns, rows) = (1usize << a, 1usize << (m - a));
            let mut counts = vec![0u32; points.len()];
            for p in points {
                assert!(p.x >= 0.0 && p.x < 1.0 && p.y >= 0.0 && p.y < 1.0, "{p}");
                let cell = (p.y * rows as f64) as usize * columns + (p.x * columns as f64) as usize;
                counts[cell] += 1;
            }
            assert!(
                counts.iter().all(|&c| c == 1),
                "{columns}x{rows} intervals: {counts:?}"
            );
        }
    }

    #[test]
    fn scrambled_sobol_prefixes_are_nets() {
        for seed in [0u32, 12345, 0xffff_ffff] {
            for m in [2u32, 4, 6] {
                let points: Vec<DVec2> = (0..1u32 << m).map(|i| sobol_owen_2d(i, seed)).collect();
                assert_is_zero_m_two_net(&points);
            }
        }
    }

    #[test]
    fn sobol_pixel_samples_form_a_net_after_the_index_shuffle() {
        let points: Vec<DVec2> = (0..16)
            .map(|s| pixel_sample(SamplerKind::Sobol, &key(s), 16))
            .collect();
        assert_is_zero_m_two_net(&points);
    }

    #[test]
    fn every_sobol_replicate_prefix_is_a_net_of_its_own() {
        let replicates = 8;
        for m in [2u32, 3, 5] {
            for replicate in 0..replicates {
                let points: Vec<DVec2> = (0..1u32 << m)
                    .map(|index| {
                        let sample = ReplicateSample { replicate, index }.sample(replicates);
                        replicate_pixel_sample(SamplerKind::Sobol, &key(sample), replicates, 1 << m)
                    })
                    .collect();
                assert_is_zero_m_two_net(&points);
            }
        }
    }

    #[test]
    fn stratified_replicates_each_fill_every_stratum() {
        let (replicates, size) = (4u32, 9u32);
        for replicate in 0..replicates {
            let mut cells = [0u32; 9];
            for index in 0..size {
                let sample = ReplicateSample { replicate, index }.sample(replicates);
                let p = replicate_pixel_sample(SamplerKind::Stratified, &key(sample), replicates, size);
                cells[(p.y * 3.0) as usize * 3 + (p.x * 3.0) as usize] += 1;
            }
            assert_eq!(cells, [1; 9], "replicate {replicate}");
        }
    }

    #[test]
    fn replicates_are_scrambled_independently() {
        let first = replicate_pixel_sample(SamplerKind::Sobol, &key(0), 4, 4);
        let second = replicate_pixel_sample(SamplerKind::Sobol, &key(1), 4, 4);
        assert_ne!(first, second);
        assert_eq!(
            ReplicateSample::of_sample(13, 4),
            ReplicateSample {
                replicate: 1,
                index: 3
            }
        );
        assert_eq!(
            ReplicateSample {
                replicate: 1,
                index: 3
            }
            .sample(4),
            13
        );
    }

    #[test]
    fn hash_depends_on_every_part_of_the_key() {
        let base = key(3);
        let h = base.hash(5);
        assert_ne!(h, SampleKey::new(8, 12, 34, 3).hash(5));
        assert_ne!(h, SampleKey::new(7, 13, 34, 3).hash(5));
        assert_ne!(h, SampleKey::new(7, 12, 35, 3).hash(5));
        assert_ne!(h, key(4).hash(5));
        assert_ne!(h, base.hash(6));
        assert_eq!(h, key(3).hash(5));
    }

    /// The hash chain as it was computed before the key kept its
    /// prefixes: every image rendered since depends on these values.
    fn full_chain_hash(seed: u64, x: u32, y: u32, sample: u32, dimension: u32) -> u64 {
        let mut h = mix64(seed ^ 0x9e37_79b9_7f4a_7c15);
        h = mix64(h ^ (u64::from(x) | (u64::from(y) << 32)));
        h = mix64(h ^ u64::from(sample));
        mix64(h ^ u64::from(dimension).wrapping_mul(0xd6e8_feb8_6659_fd93))
    }

    #[test]
    fn cached_prefixes_give_the_full_chain_hash() {
        for (seed, x, y) in [(0, 0, 0), (7, 12, 34), (u64::MAX, u32::MAX, 5)] {
            let pixel = SampleKey::new(seed, x, y, 0);
            for sample in [0, 1, 15, 63, u32::MAX - 1, u32::MAX] {
                let key = pixel.with_sample(sample);
                assert_eq!(key, SampleKey::new(seed, x, y, sample));
                for dimension in [0, 1, 2, 40, u32::MAX] {
                    assert_eq!(
                        key.hash(dimension),
                        full_chain_hash(seed, x, y, sample, dimension)
                    );
                }
            }
        }
    }

    #[test]
    fn uniform_numbers_have_the_right_mean() {
        let n = 100_000;
        let mean: f64 = (0..n).map(|i| key(i).uniform(0)).sum::<f64>() / f64::from(n);
        // Standard error of the mean is 1/sqrt(12 n) ~ 0.0009; allow 5 sigma.
        assert!((mean - 0.5).abs() < 0.0046, "{mean}");
    }
}
