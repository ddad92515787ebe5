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
//! Soft shadows draw their disc points from the Owen-scrambled Sobol sequence
//! too, so the report's early exit, which looks only at the first 15 or 40
//! rays, sees points spread over the whole disc rather than one corner of it.

use crate::geometry::lanes::{LANES, Lane};
use crate::geometry::math::{sin_cos_within_quarter_pi, sin_cos_within_quarter_pi_lanes};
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
fn mix64(mut z: u64) -> u64 {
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
fn unit_from_u32(bits: u32) -> f64 {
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

/// [`sobol_dimension_1`] with its bits reversed, as Owen scrambling takes
/// it (from a table for the first [`SOBOL_TABLE_SIZE`] points).
#[inline(always)]
fn sobol_dimension_1_reversed(index: u32) -> u32 {
    match SOBOL_DIMENSION_1_REVERSED_TABLE.get(index as usize) {
        Some(&value) => value,
        None => sobol_dimension_1_by_bits(index).reverse_bits(),
    }
}

static SOBOL_DIMENSION_1_REVERSED_TABLE: [u32; SOBOL_TABLE_SIZE] = {
    let mut table = [0u32; SOBOL_TABLE_SIZE];
    let mut index = 0;
    while index < SOBOL_TABLE_SIZE {
        table[index] = sobol_dimension_1_by_bits(index as u32).reverse_bits();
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

    /// [`concentric_disc`] of points `first .. first + DISC_POINT_BATCH`:
    /// the soft-shadow disc points, made four at a time in vector lanes
    /// (the scrambles, the disc map and the conversions all in AVX2
    /// registers) where the CPU has AVX2, one at a time otherwise. The same
    /// bits either way.
    #[inline(always)]
    pub fn disc_point_batch(&self, first: u32) -> [DVec2; DISC_POINT_BATCH] {
        #[cfg(target_arch = "x86_64")]
        if crate::cpu_features::has_avx2_and_fma() {
            // SAFETY: the CPU has AVX2 and FMA.
            let (x, y) = unsafe { disc_point_batch_avx2(self, first) };
            return std::array::from_fn(|lane| DVec2::new(x[lane], y[lane]));
        }
        std::array::from_fn(|lane| concentric_disc(self.point(first.wrapping_add(lane as u32))))
    }

    /// [`OwenScrambledSobol::disc_point_batch`] of `batches` batches
    /// (at most [`DISC_POINTS_PER_CHUNK`] points) from point `first` on,
    /// made in one loop: the batches do not wait on each other, so the
    /// CPU overlaps one's chain of multiplications (the sine and cosine
    /// polynomials) with the next one's, which batch after batch between
    /// shadow rays it could not. The same bits.
    #[inline(always)]
    pub fn disc_point_chunk(&self, first: u32, batches: usize) -> DiscPointChunk {
        debug_assert!(batches * DISC_POINT_BATCH <= DISC_POINTS_PER_CHUNK);
        #[cfg(target_arch = "x86_64")]
        if crate::cpu_features::has_avx2_and_fma() {
            // SAFETY: the CPU has AVX2 and FMA.
            return unsafe { disc_point_chunk_avx2(self, first, batches) };
        }
        let mut chunk = DiscPointChunk::default();
        for index in 0..batches * DISC_POINT_BATCH {
            let point = concentric_disc(self.point(first.wrapping_add(index as u32)));
            (chunk.x[index], chunk.y[index]) = (point.x, point.y);
        }
        chunk
    }
}

/// Points a [`DiscPointChunk`] holds.
pub const DISC_POINTS_PER_CHUNK: usize = 4 * DISC_POINT_BATCH;

/// Disc points made together ([`OwenScrambledSobol::disc_point_chunk`]):
/// point `i` is `(x[i], y[i])`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DiscPointChunk {
    pub x: [f64; DISC_POINTS_PER_CHUNK],
    pub y: [f64; DISC_POINTS_PER_CHUNK],
}

/// Area-preserving map from the unit square to the unit disc (Shirley and
/// Chiu's concentric mapping): strata of the square stay compact on the disc.
#[inline(always)]
pub fn concentric_disc(u: DVec2) -> DVec2 {
    let offset = u * 2.0 - DVec2::ONE;
    if offset == DVec2::ZERO {
        return DVec2::ZERO;
    }
    // The angle is pi/4 (y/x) in the left and right quarters, and pi/2 -
    // pi/4 (x/y) in the others, whose cosine and sine are the sine and
    // cosine of pi/4 (x/y): either way an angle within pi/4 of zero.
    if offset.x.abs() > offset.y.abs() {
        let (sine, cosine) = sin_cos_within_quarter_pi(std::f64::consts::FRAC_PI_4 * (offset.y / offset.x));
        DVec2::new(cosine, sine) * offset.x
    } else {
        let (sine, cosine) = sin_cos_within_quarter_pi(std::f64::consts::FRAC_PI_4 * (offset.x / offset.y));
        DVec2::new(sine, cosine) * offset.y
    }
}

/// [`concentric_disc`] of several points side by side ([`Lane`]): each
/// branch of the map is a select between values computed in every lane,
/// and the chosen values are those the branches compute, so each lane has
/// the bits of the scalar map (`batched_disc_points_are_the_bits_of_single_ones`).
#[inline(always)]
fn concentric_disc_lanes<T: Lane>(u_x: T, u_y: T) -> (T, T) {
    let (one, two, zero) = (u_x.constant(1.0), u_x.constant(2.0), u_x.constant(0.0));
    let offset_x = u_x * two - one;
    let offset_y = u_y * two - one;
    // The angle is pi/4 (y/x) in the left and right quarters, and pi/2 -
    // pi/4 (x/y) in the others, whose cosine and sine are the sine and
    // cosine of pi/4 (x/y): either way an angle within pi/4 of zero.
    let sideways = offset_x.abs().greater_than(offset_y.abs());
    let along = T::select(sideways, offset_x, offset_y);
    let across = T::select(sideways, offset_y, offset_x);
    // At the centre the ratio is 0/0, NaN until the last select puts the
    // centre there. (Selecting a finite ratio first would let the compiler
    // turn the select into a branch around the division.)
    let centre = T::both(offset_x.equal(zero), offset_y.equal(zero));
    let angle = u_x.constant(std::f64::consts::FRAC_PI_4) * (across / along);
    let (sine, cosine) = sin_cos_within_quarter_pi_lanes(angle);
    let x = T::select(sideways, cosine, sine) * along;
    let y = T::select(sideways, sine, cosine) * along;
    (T::select(centre, zero, x), T::select(centre, zero, y))
}

/// Points a soft shadow's disc pattern makes at a time.
pub const DISC_POINT_BATCH: usize = LANES;

/// [`concentric_disc_lanes`] in AVX registers, for the tests of the lanes
/// on their own. Callers must have checked that the CPU has AVX2 and FMA.
#[cfg(all(test, target_arch = "x86_64"))]
#[target_feature(enable = "avx2,fma")]
unsafe fn concentric_disc_lanes_avx2(
    u_x: [f64; DISC_POINT_BATCH],
    u_y: [f64; DISC_POINT_BATCH],
) -> ([f64; DISC_POINT_BATCH], [f64; DISC_POINT_BATCH]) {
    use crate::geometry::lanes::avx::F64x4Avx;
    // SAFETY: the caller checked the CPU.
    let (x, y) = concentric_disc_lanes(unsafe { F64x4Avx::load(u_x) }, unsafe { F64x4Avx::load(u_y) });
    (x.to_array(), y.to_array())
}

/// [`OwenScrambledSobol::disc_point_batch`] in AVX2 registers: the eight
/// 32-bit Sobol values of four points (both dimensions) are scrambled in
/// one register, turned into fractions, and mapped to the disc by
/// [`concentric_disc_lanes`] in AVX lanes. Compiled for AVX2 and FMA; the
/// optimiser keeps it a function of its own (one call per four points,
/// from either build of the pixel loop). Callers must have checked that
/// the CPU has both.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn disc_point_batch_avx2(
    sequence: &OwenScrambledSobol,
    first: u32,
) -> ([f64; DISC_POINT_BATCH], [f64; DISC_POINT_BATCH]) {
    // SAFETY: the caller checked the CPU.
    let (x, y) = unsafe { disc_point_lanes_avx2(sequence, first) };
    (x.to_array(), y.to_array())
}

/// [`OwenScrambledSobol::disc_point_chunk`] in AVX2 registers: `batches`
/// of [`disc_point_batch_avx2`]'s work in one loop. Callers must have
/// checked that the CPU has AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline(never)]
unsafe fn disc_point_chunk_avx2(sequence: &OwenScrambledSobol, first: u32, batches: usize) -> DiscPointChunk {
    let mut chunk = DiscPointChunk::default();
    for batch in 0..batches.min(DISC_POINTS_PER_CHUNK / DISC_POINT_BATCH) {
        let start = batch * DISC_POINT_BATCH;
        // SAFETY: the caller checked the CPU.
        let (x, y) = unsafe { disc_point_lanes_avx2(sequence, first.wrapping_add(start as u32)) };
        chunk.x[start..start + DISC_POINT_BATCH].copy_from_slice(&x.to_array());
        chunk.y[start..start + DISC_POINT_BATCH].copy_from_slice(&y.to_array());
    }
    chunk
}

/// The work of [`disc_point_batch_avx2`], as lanes: inlined into the
/// AVX2 functions that call it (not compiled for AVX2 on its own).
///
/// # Safety
/// The CPU must have AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn disc_point_lanes_avx2(
    sequence: &OwenScrambledSobol,
    first: u32,
) -> (
    crate::geometry::lanes::avx::F64x4Avx,
    crate::geometry::lanes::avx::F64x4Avx,
) {
    use crate::geometry::lanes::avx::F64x4Avx;
    use std::arch::x86_64::*;
    let index = |lane: u32| first.wrapping_add(lane);
    // Lanes 0-3: dimension 0 of the four points; lanes 4-7: dimension 1;
    // both with their bits reversed, as the scramble takes them (dimension
    // 0 is the index reversed, so reversed it is the index).
    let reversed_values = [
        index(0),
        index(1),
        index(2),
        index(3),
        sobol_dimension_1_reversed(index(0)),
        sobol_dimension_1_reversed(index(1)),
        sobol_dimension_1_reversed(index(2)),
        sobol_dimension_1_reversed(index(3)),
    ];
    let (seed_x, seed_y) = (sequence.seed_x as i32, sequence.seed_y as i32);
    // SAFETY: the caller checked the CPU; the loads read 8 u32s.
    let scrambled = unsafe {
        // owen_scramble: the Laine-Karras hash of the reversed value,
        // reversed back.
        let mut x = _mm256_loadu_si256(reversed_values.as_ptr().cast());
        x = _mm256_add_epi32(
            x,
            _mm256_setr_epi32(seed_x, seed_x, seed_x, seed_x, seed_y, seed_y, seed_y, seed_y),
        );
        for factor in LAINE_KARRAS_FACTORS {
            x = _mm256_xor_si256(x, _mm256_mullo_epi32(x, _mm256_set1_epi32(factor as i32)));
        }
        reverse_bits_avx2(x)
    };
    // SAFETY: as above.
    let (u_x, u_y) = unsafe {
        (
            F64x4Avx::from_register(fraction_avx2(_mm256_castsi256_si128(scrambled))),
            F64x4Avx::from_register(fraction_avx2(_mm256_extracti128_si256::<1>(scrambled))),
        )
    };
    concentric_disc_lanes(u_x, u_y)
}

/// Bit reversal of each 32-bit lane: bytes reversed in each lane, and the
/// bits of each byte reversed by two nibble tables. (Inlined into AVX2
/// functions.)
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn reverse_bits_avx2(v: std::arch::x86_64::__m256i) -> std::arch::x86_64::__m256i {
    use std::arch::x86_64::*;
    // SAFETY: the caller checked the CPU; the intrinsics compute on
    // registers.
    unsafe {
        let byte_order = _mm256_setr_epi8(
            3, 2, 1, 0, 7, 6, 5, 4, 11, 10, 9, 8, 15, 14, 13, 12, 3, 2, 1, 0, 7, 6, 5, 4, 11, 10, 9, 8, 15,
            14, 13, 12,
        );
        // Nibble n reversed, in the low and in the high nibble.
        let low_reversed = _mm256_setr_epi8(
            0x0, 0x8, 0x4, 0xc, 0x2, 0xa, 0x6, 0xe, 0x1, 0x9, 0x5, 0xd, 0x3, 0xb, 0x7, 0xf, 0x0, 0x8, 0x4,
            0xc, 0x2, 0xa, 0x6, 0xe, 0x1, 0x9, 0x5, 0xd, 0x3, 0xb, 0x7, 0xf,
        );
        let high_reversed = _mm256_slli_epi16::<4>(low_reversed);
        let nibble = _mm256_set1_epi8(0x0f);
        let swapped = _mm256_shuffle_epi8(v, byte_order);
        let low = _mm256_and_si256(swapped, nibble);
        let high = _mm256_and_si256(_mm256_srli_epi16::<4>(swapped), nibble);
        _mm256_or_si256(
            _mm256_shuffle_epi8(high_reversed, low),
            _mm256_shuffle_epi8(low_reversed, high),
        )
    }
}

/// `unit_from_u32` of four 32-bit lanes exactly: u32 -> f64 (through i32
/// with the top bit flipped, plus 2^31), times 2^-32. (Inlined into AVX2
/// functions.)
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn fraction_avx2(half: std::arch::x86_64::__m128i) -> std::arch::x86_64::__m256d {
    use std::arch::x86_64::*;
    // SAFETY: the caller checked the CPU; the intrinsics compute on
    // registers.
    unsafe {
        let signed = _mm_xor_si128(half, _mm_set1_epi32(i32::MIN));
        let value = _mm256_add_pd(_mm256_cvtepi32_pd(signed), _mm256_set1_pd(2_147_483_648.0));
        _mm256_mul_pd(value, _mm256_set1_pd(1.0 / 4_294_967_296.0))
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

    /// Points of the unit square that exercise every branch of the
    /// concentric map: the centre, the diagonals, the edges, and Owen-
    /// scrambled Sobol points.
    fn square_points() -> Vec<DVec2> {
        let mut points = vec![
            DVec2::splat(0.5),
            DVec2::ZERO,
            DVec2::new(1.0, 0.5),
            DVec2::new(0.5, 0.0),
            DVec2::new(0.75, 0.75),
            DVec2::new(0.25, 0.75),
            DVec2::new(0.5, 0.9),
            DVec2::new(0.1, 0.5),
        ];
        for scramble in [0u32, 1, 0xdead_beef] {
            points.extend((0..64).map(|index| OwenScrambledSobol::new(scramble).point(index)));
        }
        points
    }

    #[test]
    fn batched_disc_points_are_the_bits_of_single_ones() {
        for chunk in square_points().chunks_exact(DISC_POINT_BATCH) {
            let u: [DVec2; DISC_POINT_BATCH] = chunk.try_into().expect("a chunk of the batch size");
            let single = u.map(concentric_disc);
            for lane in 0..DISC_POINT_BATCH {
                // The lane form on one number, against the branching map.
                let (x, y) = concentric_disc_lanes(u[lane].x, u[lane].y);
                assert_eq!(x.to_bits(), single[lane].x.to_bits(), "{:?}", u[lane]);
                assert_eq!(y.to_bits(), single[lane].y.to_bits(), "{:?}", u[lane]);
            }
            #[cfg(target_arch = "x86_64")]
            if crate::cpu_features::has_avx2_and_fma() {
                // SAFETY: the features were detected just above.
                let (x, y) = unsafe { concentric_disc_lanes_avx2(u.map(|p| p.x), u.map(|p| p.y)) };
                for lane in 0..DISC_POINT_BATCH {
                    assert_eq!(x[lane].to_bits(), single[lane].x.to_bits(), "{:?}", u[lane]);
                    assert_eq!(y[lane].to_bits(), single[lane].y.to_bits(), "{:?}", u[lane]);
                }
            }
        }
        assert_eq!(concentric_disc(DVec2::splat(0.5)), DVec2::ZERO);
    }

    #[test]
    fn batched_sobol_points_are_the_bits_of_single_ones() {
        for scramble in [0u32, 7, u32::MAX] {
            let sequence = OwenScrambledSobol::new(scramble);
            for first in [0u32, 4, 100, 1020, 1022, u32::MAX - 2] {
                // Whichever form this CPU takes (AVX2 registers, or one
                // point at a time).
                let disc = sequence.disc_point_batch(first);
                for (lane, point) in disc.iter().enumerate() {
                    let single = concentric_disc(sequence.point(first.wrapping_add(lane as u32)));
                    assert_eq!(point.x.to_bits(), single.x.to_bits());
                    assert_eq!(point.y.to_bits(), single.y.to_bits());
                }
            }
        }
    }

    #[test]
    fn disc_point_chunks_are_the_bits_of_single_points() {
        for scramble in [0u32, 7, u32::MAX] {
            let sequence = OwenScrambledSobol::new(scramble);
            for first in [0u32, 16, 48, 1016, u32::MAX - 14] {
                for batches in 1..=DISC_POINTS_PER_CHUNK / DISC_POINT_BATCH {
                    // Whichever form this CPU takes.
                    let chunk = sequence.disc_point_chunk(first, batches);
                    for index in 0..DISC_POINTS_PER_CHUNK {
                        let (x, y) = (chunk.x[index], chunk.y[index]);
                        if index >= batches * DISC_POINT_BATCH {
                            assert_eq!((x, y), (0.0, 0.0), "made past the batches asked for");
                            continue;
                        }
                        let single = concentric_disc(sequence.point(first.wrapping_add(index as u32)));
                        assert_eq!(
                            (x.to_bits(), y.to_bits()),
                            (single.x.to_bits(), single.y.to_bits())
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn concentric_map_stays_in_the_disc_and_keeps_area() {
        let n = 64;
        let mut inner = 0;
        for i in 0..n * n {
            let u = DVec2::new(
                (f64::from(i % n) + 0.5) / f64::from(n),
                (f64::from(i / n) + 0.5) / f64::from(n),
            );
            let p = concentric_disc(u);
            assert!(p.length() <= 1.0 + 1e-12);
            if p.length() < 0.5f64.sqrt() {
                inner += 1;
            }
        }
        // Half the area lies within radius sqrt(1/2).
        let fraction = f64::from(inner) / f64::from(n * n);
        assert!((fraction - 0.5).abs() < 0.02, "{fraction}");
    }
}
