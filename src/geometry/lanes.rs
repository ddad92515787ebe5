//! Numbers side by side: code written once over [`Lane`] runs on one `f64`
//! or on four at a time.
//!
//! The camera makes a pixel's ray directions four at a time in these
//! lanes (`camera`), and the linear scan tests those rays, which leave
//! one point, four at a time (`accel::linear`). And a soft shadow
//! makes tens of disc points, each the same short chain of
//! arithmetic (a division, two polynomials, selects); written over
//! [`Lane`], the chain runs on one point as `f64`, or on four points per
//! instruction as [`avx::F64x4Avx`] (x86-64, one AVX register, for CPUs
//! that have AVX2 and FMA: [`crate::cpu_features`]). Plain arrays with
//! element-wise operators were tried as a portable four-lane type: the
//! optimiser did not turn them into vector instructions, and they ran
//! slower than one point at a time (docs/performance.md).
//!
//! Every lane gets exactly the IEEE operations of the scalar code (Rust
//! never contracts a multiply and an add into a fused one, and the AVX
//! comparisons are the ordered ones Rust's `>` and `==` are), so four
//! lanes give the bits of four scalar calls.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// `*value`, as one 8-byte load that the optimiser may not merge with its
/// neighbours'. Numbers gathered into lanes (or read as pairs) right after
/// they were stored one by one should be read so: a wider load that spans
/// several recent stores cannot take its bytes from the store buffer and
/// waits until they reach the cache, while an 8-byte load takes them from
/// whichever single store wrote them, however wide (docs/performance.md,
/// sixteenth round).
#[inline(always)]
pub fn read_number_alone(value: &f64) -> f64 {
    // SAFETY: a reference is valid and aligned for the read.
    unsafe { std::ptr::read_volatile(value) }
}

/// One `f64` or several side by side: arithmetic, constants, and lane-wise
/// comparisons and selects (no branches, so that a lane type can compute
/// every lane at once).
pub trait Lane:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self>
{
    /// One truth value per lane.
    type Mask: Copy;
    /// `value` in every lane. (A method of a value, not a constructor:
    /// lanes of the AVX type may only exist where the CPU has AVX.)
    fn constant(self, value: f64) -> Self;
    /// `|x|` per lane.
    fn abs(self) -> Self;
    /// The square root per lane, correctly rounded (as `f64::sqrt`).
    fn sqrt(self) -> Self;
    /// `self * factor + addend` per lane, rounded once (as `f64::mul_add`).
    fn mul_add(self, factor: Self, addend: Self) -> Self;
    /// `|self|` with the sign of `sign`, per lane (as `f64::copysign`).
    fn copysign(self, sign: Self) -> Self;
    /// Per lane, `self > other` (false where either is NaN).
    fn greater_than(self, other: Self) -> Self::Mask;
    /// Per lane, `self >= other` (false where either is NaN).
    fn at_least(self, other: Self) -> Self::Mask;
    /// Per lane, `self == other` (false where either is NaN).
    fn equal(self, other: Self) -> Self::Mask;
    /// Per lane, both masks true.
    fn both(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// Per lane, either mask true.
    fn either(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// Per lane, the mask false.
    fn not(mask: Self::Mask) -> Self::Mask;
    /// Per lane, `if mask { when_true } else { when_false }`.
    fn select(mask: Self::Mask, when_true: Self, when_false: Self) -> Self;
}

impl Lane for f64 {
    type Mask = bool;

    #[inline(always)]
    fn constant(self, value: f64) -> f64 {
        value
    }

    #[inline(always)]
    fn abs(self) -> f64 {
        f64::abs(self)
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }

    #[inline(always)]
    fn mul_add(self, factor: f64, addend: f64) -> f64 {
        f64::mul_add(self, factor, addend)
    }

    #[inline(always)]
    fn copysign(self, sign: f64) -> f64 {
        f64::copysign(self, sign)
    }

    #[inline(always)]
    fn greater_than(self, other: f64) -> bool {
        self > other
    }

    #[inline(always)]
    fn at_least(self, other: f64) -> bool {
        self >= other
    }

    #[inline(always)]
    fn equal(self, other: f64) -> bool {
        self == other
    }

    #[inline(always)]
    fn both(a: bool, b: bool) -> bool {
        a && b
    }

    #[inline(always)]
    fn either(a: bool, b: bool) -> bool {
        a || b
    }

    #[inline(always)]
    fn not(mask: bool) -> bool {
        !mask
    }

    #[inline(always)]
    fn select(mask: bool, when_true: f64, when_false: f64) -> f64 {
        if mask { when_true } else { when_false }
    }
}

/// Lanes of [`avx::F64x4Avx`].
pub const LANES: usize = 4;

/// Vectors side by side, one per lane: a packet's ray directions.
#[derive(Clone, Copy, Debug)]
pub struct VectorLanes<T: Lane> {
    pub x: T,
    pub y: T,
    pub z: T,
}

impl<T: Lane> VectorLanes<T> {
    /// `v.dot(lane)` per lane, as glam's `DVec3::dot` computes it.
    #[inline(always)]
    pub fn dot(&self, v: glam::DVec3) -> T {
        self.x.constant(v.x) * self.x + self.y.constant(v.y) * self.y + self.z.constant(v.z) * self.z
    }

    /// `map.transform_vector3(lane)` per lane, as glam computes it.
    #[inline(always)]
    pub fn transformed_by(&self, map: &glam::DAffine3) -> VectorLanes<T> {
        let (x_axis, y_axis, z_axis) = (map.matrix3.x_axis, map.matrix3.y_axis, map.matrix3.z_axis);
        let row = |i: usize| {
            self.x.constant(x_axis[i]) * self.x
                + self.y.constant(y_axis[i]) * self.y
                + self.z.constant(z_axis[i]) * self.z
        };
        VectorLanes {
            x: row(0),
            y: row(1),
            z: row(2),
        }
    }
}

/// Rays that leave one origin, one per lane (a pinhole camera's packet),
/// each counting hits in `(0, t_max)` of its lane.
#[derive(Clone, Copy, Debug)]
pub struct RaysFromOneOrigin<T: Lane> {
    pub origin: glam::DVec3,
    pub directions: VectorLanes<T>,
    pub t_max: T,
}

impl<T: Lane> RaysFromOneOrigin<T> {
    /// The same rays with the limits `t_max`.
    #[inline(always)]
    pub fn limited_to(&self, t_max: T) -> RaysFromOneOrigin<T> {
        RaysFromOneOrigin { t_max, ..*self }
    }

    /// The point at `t` of each lane's ray, as `Ray::at` computes it.
    #[inline(always)]
    pub fn at(&self, t: T) -> VectorLanes<T> {
        let (origin, d) = (self.origin, &self.directions);
        VectorLanes {
            x: t.constant(origin.x) + d.x * t,
            y: t.constant(origin.y) + d.y * t,
            z: t.constant(origin.z) + d.z * t,
        }
    }
}

/// Four lanes in one AVX register.
#[cfg(target_arch = "x86_64")]
pub mod avx {
    use std::arch::x86_64::{
        __m256d, _CMP_EQ_OQ, _CMP_GE_OQ, _CMP_GT_OQ, _mm256_add_epi64, _mm256_add_pd, _mm256_and_pd,
        _mm256_andnot_pd, _mm256_blendv_pd, _mm256_castpd_si256, _mm256_castsi256_pd, _mm256_cmp_pd,
        _mm256_div_pd, _mm256_fmadd_pd, _mm256_loadu_pd, _mm256_movemask_pd, _mm256_mul_pd, _mm256_or_pd,
        _mm256_set1_epi64x, _mm256_set1_pd, _mm256_sqrt_pd, _mm256_storeu_pd, _mm256_sub_pd, _mm256_xor_pd,
    };
    use std::ops::{Add, Div, Mul, Neg, Sub};

    use super::{LANES, Lane};

    /// Four `f64` lanes in an AVX register. A value exists only where the
    /// CPU has AVX2 and FMA: [`F64x4Avx::load`], the one way to make one
    /// from numbers, is `unsafe` with that as its contract, so every
    /// operation on a value may use the instructions. Use it inside
    /// functions compiled with `#[target_feature(enable = "avx2,fma")]`,
    /// where the operators inline to single instructions.
    #[derive(Clone, Copy, Debug)]
    pub struct F64x4Avx(__m256d);

    /// A lane-wise comparison's result: all ones or all zeros per lane.
    #[derive(Clone, Copy, Debug)]
    pub struct MaskAvx(__m256d);

    impl F64x4Avx {
        /// The four lanes `values`.
        ///
        /// # Safety
        /// The CPU must have AVX2 and FMA
        /// ([`crate::cpu_features::has_avx2_and_fma`]).
        #[inline(always)]
        pub unsafe fn load(values: [f64; LANES]) -> F64x4Avx {
            // SAFETY: the caller guarantees AVX; the read is of 4 f64s.
            F64x4Avx(unsafe { _mm256_loadu_pd(values.as_ptr()) })
        }

        /// The four lanes as numbers.
        #[inline(always)]
        pub fn to_array(self) -> [f64; LANES] {
            let mut values = [0.0; LANES];
            // SAFETY: a value exists only on a CPU with AVX (see `load`);
            // the write is of 4 f64s.
            unsafe { _mm256_storeu_pd(values.as_mut_ptr(), self.0) };
            values
        }
    }

    impl MaskAvx {
        /// The mask as bits, lane `i` in bit `i`.
        #[inline(always)]
        pub fn bits(self) -> u32 {
            // SAFETY: a mask exists only on a CPU with AVX (see
            // `F64x4Avx::load`).
            unsafe { _mm256_movemask_pd(self.0) as u32 }
        }

        /// Per lane, either mask true.
        #[inline(always)]
        pub fn or(self, other: MaskAvx) -> MaskAvx {
            // SAFETY: as for `bits`.
            MaskAvx(unsafe { _mm256_or_pd(self.0, other.0) })
        }
    }

    impl F64x4Avx {
        /// `f64::next_up` of each lane, for lanes that hold positive
        /// finite numbers (there it is the next bit pattern); other lanes
        /// get an unspecified value.
        #[inline(always)]
        pub fn next_up_of_positive_finite(self) -> F64x4Avx {
            // SAFETY: a value exists only on a CPU with AVX2 (see `load`).
            F64x4Avx(unsafe {
                _mm256_castsi256_pd(_mm256_add_epi64(
                    _mm256_castpd_si256(self.0),
                    _mm256_set1_epi64x(1),
                ))
            })
        }
    }

    // SAFETY (every `unsafe` block below): an `F64x4Avx` or `MaskAvx`
    // exists only on a CPU with AVX2 and FMA (see `F64x4Avx::load`), and
    // each intrinsic only computes on registers.
    macro_rules! lane_wise {
        ($trait:ident, $method:ident, $intrinsic:ident) => {
            impl $trait for F64x4Avx {
                type Output = F64x4Avx;
                #[inline(always)]
                fn $method(self, other: F64x4Avx) -> F64x4Avx {
                    F64x4Avx(unsafe { $intrinsic(self.0, other.0) })
                }
            }
        };
    }

    lane_wise!(Add, add, _mm256_add_pd);
    lane_wise!(Sub, sub, _mm256_sub_pd);
    lane_wise!(Mul, mul, _mm256_mul_pd);
    lane_wise!(Div, div, _mm256_div_pd);

    impl Neg for F64x4Avx {
        type Output = F64x4Avx;
        /// The sign bit flipped, as `-x` on an `f64` (not `0 - x`, which
        /// differs at zero).
        #[inline(always)]
        fn neg(self) -> F64x4Avx {
            F64x4Avx(unsafe { _mm256_xor_pd(self.0, _mm256_set1_pd(-0.0)) })
        }
    }

    impl Lane for F64x4Avx {
        type Mask = MaskAvx;

        #[inline(always)]
        fn constant(self, value: f64) -> F64x4Avx {
            F64x4Avx(unsafe { _mm256_set1_pd(value) })
        }

        #[inline(always)]
        fn abs(self) -> F64x4Avx {
            F64x4Avx(unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0) })
        }
        #[inline(always)]
        fn sqrt(self) -> F64x4Avx {
            F64x4Avx(unsafe { _mm256_sqrt_pd(self.0) })
        }

        #[inline(always)]
        fn mul_add(self, factor: F64x4Avx, addend: F64x4Avx) -> F64x4Avx {
            F64x4Avx(unsafe { _mm256_fmadd_pd(self.0, factor.0, addend.0) })
        }

        #[inline(always)]
        fn copysign(self, sign: F64x4Avx) -> F64x4Avx {
            // SAFETY: as for every operation here.
            F64x4Avx(unsafe {
                let sign_bit = _mm256_set1_pd(-0.0);
                _mm256_or_pd(
                    _mm256_andnot_pd(sign_bit, self.0),
                    _mm256_and_pd(sign_bit, sign.0),
                )
            })
        }

        #[inline(always)]
        fn greater_than(self, other: F64x4Avx) -> MaskAvx {
            MaskAvx(unsafe { _mm256_cmp_pd::<_CMP_GT_OQ>(self.0, other.0) })
        }

        #[inline(always)]
        fn at_least(self, other: F64x4Avx) -> MaskAvx {
            MaskAvx(unsafe { _mm256_cmp_pd::<_CMP_GE_OQ>(self.0, other.0) })
        }

        #[inline(always)]
        fn equal(self, other: F64x4Avx) -> MaskAvx {
            MaskAvx(unsafe { _mm256_cmp_pd::<_CMP_EQ_OQ>(self.0, other.0) })
        }

        #[inline(always)]
        fn both(a: MaskAvx, b: MaskAvx) -> MaskAvx {
            MaskAvx(unsafe { _mm256_and_pd(a.0, b.0) })
        }

        #[inline(always)]
        fn either(a: MaskAvx, b: MaskAvx) -> MaskAvx {
            a.or(b)
        }

        #[inline(always)]
        fn not(mask: MaskAvx) -> MaskAvx {
            MaskAvx(unsafe { _mm256_xor_pd(mask.0, _mm256_castsi256_pd(_mm256_set1_epi64x(-1))) })
        }

        #[inline(always)]
        fn select(mask: MaskAvx, when_true: F64x4Avx, when_false: F64x4Avx) -> F64x4Avx {
            F64x4Avx(unsafe { _mm256_blendv_pd(when_false.0, when_true.0, mask.0) })
        }
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;

    const A: [f64; LANES] = [1.0 / 3.0, -2.5e-300, 7.0e300, -0.0];
    const B: [f64; LANES] = [3.0, 1.0e-10, 1.0e10, 5.0];

    /// Every operation of a lane type, lane by lane, against `f64`'s.
    fn check_against_scalar<T: Lane>(lanes: impl Fn([f64; LANES]) -> T, numbers: impl Fn(T) -> [f64; LANES]) {
        let (a, b) = (lanes(A), lanes(B));
        let results = [
            numbers(a + b),
            numbers(a - b),
            numbers(a * b),
            numbers(a / b),
            numbers(a.abs()),
            numbers(a.abs().sqrt()),
            numbers(b.sqrt()),
            numbers(a.mul_add(b, b)),
            numbers(a.mul_add(a, -b)),
            numbers(-a),
            numbers(b.copysign(a)),
            numbers(a.copysign(b)),
            numbers(T::select(a.greater_than(b), a, b)),
            numbers(T::select(a.at_least(a * a.constant(1.0)), a, b)),
            numbers(T::select(b.at_least(a), a, b)),
            numbers(T::select(a.equal(a.constant(0.0)), a, b)),
            numbers(T::select(
                T::both(a.greater_than(b), b.greater_than(a.constant(1.0))),
                a,
                b,
            )),
            numbers(T::select(
                T::either(a.greater_than(b), b.greater_than(a.constant(4.0))),
                a,
                b,
            )),
            numbers(T::select(T::not(a.greater_than(b)), a, b)),
        ];
        for lane in 0..LANES {
            let (x, y) = (A[lane], B[lane]);
            let expected = [
                x + y,
                x - y,
                x * y,
                x / y,
                x.abs(),
                x.abs().sqrt(),
                y.sqrt(),
                x.mul_add(y, y),
                x.mul_add(x, -y),
                -x,
                y.copysign(x),
                x.copysign(y),
                f64::select(x.greater_than(y), x, y),
                f64::select(x >= x * 1.0, x, y),
                f64::select(y >= x, x, y),
                f64::select(x.equal(0.0), x, y),
                f64::select(f64::both(x > y, y > 1.0), x, y),
                f64::select(x > y || y > 4.0, x, y),
                f64::select(x <= y, x, y),
            ];
            for (result, expected) in results.iter().zip(expected) {
                assert_eq!(result[lane].to_bits(), expected.to_bits(), "lane {lane}");
            }
        }
    }

    #[test]
    fn avx_lanes_give_the_scalar_bits_in_every_lane() {
        if !crate::cpu_features::has_avx2_and_fma() {
            eprintln!("this CPU has no AVX2 and FMA: the AVX lanes are not used here");
            return;
        }
        // SAFETY: the features were detected above.
        check_against_scalar(
            |values| unsafe { avx::F64x4Avx::load(values) },
            avx::F64x4Avx::to_array,
        );
    }

    /// The AVX type's own operations: masks as bits and their union, and
    /// the next number up of positive finite lanes (the largest finite
    /// one's is infinity, as `f64::next_up` says).
    #[test]
    fn avx_masks_and_next_up_match_their_scalar_meaning() {
        if !crate::cpu_features::has_avx2_and_fma() {
            eprintln!("this CPU has no AVX2 and FMA: the AVX lanes are not used here");
            return;
        }
        // SAFETY: the features were detected above.
        let (a, b) = unsafe { (avx::F64x4Avx::load(A), avx::F64x4Avx::load(B)) };
        let expected = |mask: [bool; LANES]| {
            (0..LANES)
                .filter(|&lane| mask[lane])
                .map(|lane| 1 << lane)
                .sum::<u32>()
        };
        assert_eq!(
            a.greater_than(b).bits(),
            expected(std::array::from_fn(|lane| A[lane] > B[lane]))
        );
        assert_eq!(
            a.greater_than(b).or(a.equal(a.constant(-0.0))).bits(),
            expected(std::array::from_fn(|lane| A[lane] > B[lane] || A[lane] == 0.0))
        );
        let positive = [f64::MIN_POSITIVE * f64::EPSILON, 1.0, 1.0 / 3.0, f64::MAX];
        // SAFETY: as above.
        let next = unsafe { avx::F64x4Avx::load(positive) }
            .next_up_of_positive_finite()
            .to_array();
        for lane in 0..LANES {
            assert_eq!(
                next[lane].to_bits(),
                positive[lane].next_up().to_bits(),
                "lane {lane}"
            );
        }
    }
}
