//! The soft-shadow disc pattern: where on a light's disc each ray of a
//! soft shadow aims.
//!
//! Every soft shadow aims at the first points of one point set: the 2-D
//! Sobol sequence read in the disc's area and angle coordinates. Sobol
//! point `i`, `(u_i, v_i)`, lies at radius `sqrt(u_i)` and angle
//! `2 pi v_i`. That map keeps area, so a prefix of `2^m` points (a
//! (0,m,2)-net in the square) puts one point in each of `2^m` equal-area
//! rings and in each of `2^m` equal sectors. Every prefix covers the whole
//! disc, including the first 15 and 40 rays after which the report's early
//! exit may stop.
//!
//! Each query moves the whole set by one Cranley-Patterson rotation in
//! those coordinates: `u` is shifted by a random amount modulo 1, and the
//! disc is turned by a random angle. Both keep area, so each point is
//! uniform on the disc and the estimate is unbiased. Each query's shift and
//! turn come from its scramble (one hash). The shifted set is still one
//! point per ring and one per sector, so it keeps its stratification.
//!
//! Why this pattern: a point's `u_i` and its direction `(cos, sin)(2 pi v_i)`
//! are the same in every query. They are worked out once, into a table
//! made the first time a soft shadow asks for it. A query's point is then a
//! shift, a square root and a 2-D rotation, four points per instruction in
//! AVX2 lanes. The pattern before it was Owen-scrambled Sobol points put
//! on the disc by the concentric map. It hashed and mapped every point of
//! every query (a division and two polynomials per point), which took about
//! 38% of a soft shadow's time (docs/performance.md, fifteenth round).
//!
//! The sines and cosines come from [`sin_cos_within_quarter_pi`], not the
//! platform's libm, so the table has the same bits on every machine.

use std::sync::LazyLock;

use glam::DVec2;

use crate::geometry::lanes::LANES;
use crate::geometry::lanes::Lane;
use crate::geometry::math::sin_cos_within_quarter_pi;
use crate::sampling::{mix64, sobol_point_bits, unit_from_u32};

/// Points a soft shadow's disc pattern makes at a time.
pub const DISC_POINT_BATCH: usize = LANES;

/// Points a [`DiscPointChunk`] holds.
pub const DISC_POINTS_PER_CHUNK: usize = 4 * DISC_POINT_BATCH;

/// Disc points made together ([`DiscPoints::point_chunk`]): point `i` is
/// `(x[i], y[i])`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DiscPointChunk {
    pub x: [f64; DISC_POINTS_PER_CHUNK],
    pub y: [f64; DISC_POINTS_PER_CHUNK],
}

/// Points the table holds: twice the report's most rays per soft shadow
/// (500). Points past it, which only larger ray counts reach (the
/// convergence analyses'), are worked out when asked for. They use the
/// same function, so they get the same bits.
const TABLED_DISC_POINTS: usize = 1024;

/// The pattern's points before any query's rotation: per point `u` (the
/// squared radius) and the unit direction, one array each, so that four
/// consecutive points load as one vector each.
struct UnrotatedPoints {
    area: [f64; TABLED_DISC_POINTS],
    cos: [f64; TABLED_DISC_POINTS],
    sin: [f64; TABLED_DISC_POINTS],
}

/// The table, made the first time a soft shadow is estimated (scenes
/// without soft shadows never make it).
static UNROTATED_POINTS: LazyLock<Box<UnrotatedPoints>> = LazyLock::new(|| {
    let mut points = Box::new(UnrotatedPoints {
        area: [0.0; TABLED_DISC_POINTS],
        cos: [0.0; TABLED_DISC_POINTS],
        sin: [0.0; TABLED_DISC_POINTS],
    });
    for index in 0..TABLED_DISC_POINTS {
        let (area, direction) = unrotated_point(index as u32);
        points.area[index] = area;
        points.cos[index] = direction.x;
        points.sin[index] = direction.y;
    }
    points
});

/// Point `index` before any rotation: its squared radius `u` and its unit
/// direction.
fn unrotated_point(index: u32) -> (f64, DVec2) {
    let (u, v) = sobol_point_bits(index);
    (unit_from_u32(u), unit_circle_point(unit_from_u32(v)))
}

/// The point `turns` of a full turn round the unit circle,
/// `(cos, sin)(2 pi turns)`, for `turns` in [0, 1). The angle is the
/// quadrant's middle plus an angle within pi/4 of it, whose sine and cosine
/// the disc pattern's polynomials give, turned by pi/4 and then by whole
/// quadrants (exact).
fn unit_circle_point(turns: f64) -> DVec2 {
    debug_assert!((0.0..1.0).contains(&turns));
    let quarters = turns * 4.0;
    // A truncation, not `floor` (a library call on baseline x86-64):
    // `quarters` is not negative.
    let quadrant = quarters as u32;
    let within = (quarters - f64::from(quadrant) - 0.5) * std::f64::consts::FRAC_PI_2;
    let (sine, cosine) = sin_cos_within_quarter_pi(within);
    let half = std::f64::consts::FRAC_1_SQRT_2;
    // (cos, sin)(pi/4 + within).
    let (x, y) = ((cosine - sine) * half, (cosine + sine) * half);
    match quadrant & 3 {
        0 => DVec2::new(x, y),
        1 => DVec2::new(-y, x),
        2 => DVec2::new(-x, -y),
        _ => DVec2::new(y, -x),
    }
}

/// Values `at .. at + DISC_POINT_BATCH` of a column of the table. (A
/// function, not a closure: a closure the optimiser left out of line
/// would not be compiled for the AVX2 function that uses it.)
#[inline(always)]
fn four_from(values: &[f64; TABLED_DISC_POINTS], at: usize) -> [f64; DISC_POINT_BATCH] {
    std::array::from_fn(|lane| values[at + lane])
}

/// The soft-shadow disc pattern as one query sees it: the pattern's points
/// shifted and turned by the query's rotation, on the unit disc.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiscPoints {
    /// The shift of every point's squared radius, in [0, 1).
    area_shift: f64,
    /// The unit vector the disc is turned to from the x axis.
    turn: DVec2,
}

impl DiscPoints {
    /// The pattern rotated by `scramble`'s shift and turn.
    pub fn new(scramble: u32) -> DiscPoints {
        let hash = mix64(u64::from(scramble) ^ 0x2545_f491_4f6c_dd1d);
        DiscPoints {
            area_shift: unit_from_u32((hash >> 32) as u32),
            turn: unit_circle_point(unit_from_u32(hash as u32)),
        }
    }

    /// Point `index` of the pattern.
    #[inline(always)]
    pub fn point(&self, index: u32) -> DVec2 {
        let table = &*UNROTATED_POINTS;
        let at = index as usize;
        let (area, direction) = match table.area.get(at) {
            Some(&area) => (area, DVec2::new(table.cos[at], table.sin[at])),
            None => unrotated_point(index),
        };
        let (x, y) = self.rotated(area, direction.x, direction.y);
        DVec2::new(x, y)
    }

    /// Points `first .. first + DISC_POINT_BATCH` of the pattern:
    /// [`DiscPoints::point`] of each, bit for bit (for tests).
    #[cfg(test)]
    pub fn point_batch(&self, first: u32) -> [DVec2; DISC_POINT_BATCH] {
        let chunk = self.point_chunk(first, 1);
        std::array::from_fn(|lane| DVec2::new(chunk.x[lane], chunk.y[lane]))
    }

    /// Points `first .. first + batches * DISC_POINT_BATCH` (at most
    /// [`DISC_POINTS_PER_CHUNK`]) of the pattern, made in one loop, four
    /// at a time in vector lanes where the CPU has AVX2:
    /// [`DiscPoints::point`] of each, bit for bit.
    #[inline(always)]
    pub fn point_chunk(&self, first: u32, batches: usize) -> DiscPointChunk {
        debug_assert!(batches * DISC_POINT_BATCH <= DISC_POINTS_PER_CHUNK);
        let count = batches.min(DISC_POINTS_PER_CHUNK / DISC_POINT_BATCH) * DISC_POINT_BATCH;
        let mut chunk = DiscPointChunk::default();
        let start = first as usize;
        if start + count > TABLED_DISC_POINTS {
            for index in 0..count {
                let point = self.point(first.wrapping_add(index as u32));
                (chunk.x[index], chunk.y[index]) = (point.x, point.y);
            }
            return chunk;
        }
        let table = &*UNROTATED_POINTS;
        #[cfg(target_arch = "x86_64")]
        if crate::cpu_features::has_avx2_and_fma() {
            // SAFETY: the CPU has AVX2 and FMA; the points are in the table.
            unsafe { self.tabled_chunk_avx2(table, start, count, &mut chunk) };
            return chunk;
        }
        for index in 0..count {
            let at = start + index;
            (chunk.x[index], chunk.y[index]) = self.rotated(table.area[at], table.cos[at], table.sin[at]);
        }
        chunk
    }

    /// [`DiscPoints::point_chunk`] of the tabled points `start ..
    /// start + count` in AVX2 registers, four at a time.
    ///
    /// # Safety
    /// The CPU must have AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    unsafe fn tabled_chunk_avx2(
        &self,
        table: &UnrotatedPoints,
        start: usize,
        count: usize,
        chunk: &mut DiscPointChunk,
    ) {
        use crate::geometry::lanes::avx::F64x4Avx;
        for batch in (0..count).step_by(DISC_POINT_BATCH) {
            let at = start + batch;
            // SAFETY: the caller checked the CPU.
            let (area, cos, sin) = unsafe {
                (
                    F64x4Avx::load(four_from(&table.area, at)),
                    F64x4Avx::load(four_from(&table.cos, at)),
                    F64x4Avx::load(four_from(&table.sin, at)),
                )
            };
            let (x, y) = self.rotated(area, cos, sin);
            chunk.x[batch..batch + DISC_POINT_BATCH].copy_from_slice(&x.to_array());
            chunk.y[batch..batch + DISC_POINT_BATCH].copy_from_slice(&y.to_array());
        }
    }

    /// The point of squared radius `area` in the unit direction `(cos,
    /// sin)`, per lane, after this query's shift and turn: the shifted
    /// area modulo 1 (the subtraction is exact), its square root, and the
    /// direction turned by `turn`.
    #[inline(always)]
    fn rotated<T: Lane>(&self, area: T, cos: T, sin: T) -> (T, T) {
        let one = area.constant(1.0);
        let shifted = area + area.constant(self.area_shift);
        let radius = T::select(shifted.at_least(one), shifted - one, shifted).sqrt();
        let (turn_cos, turn_sin) = (area.constant(self.turn.x), area.constant(self.turn.y));
        let x = radius * (cos * turn_cos - sin * turn_sin);
        let y = radius * (cos * turn_sin + sin * turn_cos);
        (x, y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_circle_points_have_the_angle_asked_for() {
        for step in 0..4096 {
            let turns = f64::from(step) / 4096.0 + 1.0 / 8192.0;
            let point = unit_circle_point(turns);
            let angle = std::f64::consts::TAU * turns;
            assert!((point.x - angle.cos()).abs() < 1e-15, "{turns}: {point}");
            assert!((point.y - angle.sin()).abs() < 1e-15, "{turns}: {point}");
        }
        assert!(unit_circle_point(0.0).y.abs() < 1e-16);
    }

    /// The tabled points and the ones worked out past the table are one
    /// function's: a chunk, a batch and a lone point agree bit for bit,
    /// on either side of the table's end and in the AVX2 lanes.
    #[test]
    fn chunks_batches_and_lone_points_are_the_same_bits() {
        for scramble in [0, 1, 0x1234_5678, u32::MAX] {
            let pattern = DiscPoints::new(scramble);
            for first in (0..TABLED_DISC_POINTS as u32 + 64).step_by(DISC_POINT_BATCH) {
                let batches = 1 + (first as usize / 4) % 4;
                let chunk = pattern.point_chunk(first, batches);
                let batch = pattern.point_batch(first);
                #[allow(clippy::needless_range_loop)]
                for index in 0..batches * DISC_POINT_BATCH {
                    let lone = pattern.point(first + index as u32);
                    assert_eq!(
                        (chunk.x[index].to_bits(), chunk.y[index].to_bits()),
                        (lone.x.to_bits(), lone.y.to_bits())
                    );
                    if let Some(&from_batch) = batch.get(index) {
                        assert_eq!(from_batch, lone);
                    }
                }
            }
        }
    }

    /// A prefix of `2^m` points of any query puts one point in each of
    /// `2^m` equal-area rings and one in each of `2^m` equal sectors: the
    /// shift and the turn keep the Sobol prefix's stratification.
    #[test]
    fn every_power_of_two_prefix_has_one_point_per_ring_and_per_sector() {
        for scramble in [3, 77, 0xdead_beef, 0x0bad_f00d] {
            let pattern = DiscPoints::new(scramble);
            let turn = pattern.turn.y.atan2(pattern.turn.x);
            for m in 1..=9 {
                let count = 1usize << m;
                let mut rings = vec![0; count];
                let mut sectors = vec![0; count];
                for index in 0..count as u32 {
                    let point = pattern.point(index);
                    assert!(point.length() <= 1.0 + 1e-15, "{point}");
                    // The ring from the shifted area, undone; the sector
                    // from the angle, unturned.
                    let area = (point.length_squared() - pattern.area_shift).rem_euclid(1.0);
                    let angle = (point.y.atan2(point.x) - turn).rem_euclid(std::f64::consts::TAU);
                    // Sobol's first 2^m values are exactly the multiples
                    // of 2^-m: round to the nearest after the rounding.
                    rings[((area * count as f64).round() as usize) % count] += 1;
                    sectors[((angle / std::f64::consts::TAU * count as f64).round() as usize) % count] += 1;
                }
                assert!(
                    rings.iter().all(|&n| n == 1),
                    "scramble {scramble}, 2^{m}: rings {rings:?}"
                );
                assert!(
                    sectors.iter().all(|&n| n == 1),
                    "scramble {scramble}, 2^{m}: sectors {sectors:?}"
                );
            }
        }
    }

    /// Over many queries each point is uniform on the disc: the fraction
    /// of rotated points in a half-plane and in the inner half of the
    /// area is one half, within the error of the count.
    #[test]
    fn each_point_is_uniform_over_queries() {
        let queries = 20_000u32;
        for index in [0u32, 1, 5, 14, 39, 499] {
            let (mut right, mut inner, mut above_diagonal) = (0u32, 0u32, 0u32);
            for query in 0..queries {
                let point = DiscPoints::new(query.wrapping_mul(0x9e37_79b9)).point(index);
                right += u32::from(point.x > 0.0);
                inner += u32::from(point.length_squared() < 0.5);
                above_diagonal += u32::from(point.y > point.x);
            }
            // Four standard errors of a fraction from 20,000 draws.
            let tolerance = 4.0 * (0.25 / f64::from(queries)).sqrt();
            for (name, count) in [("right", right), ("inner", inner), ("above", above_diagonal)] {
                let fraction = f64::from(count) / f64::from(queries);
                assert!(
                    (fraction - 0.5).abs() < tolerance,
                    "point {index}: {name} {fraction}"
                );
            }
        }
    }
}
