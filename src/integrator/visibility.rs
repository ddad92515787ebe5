//! How much of a light a shading point sees: one hard shadow ray, or the
//! report's soft shadows with their early exit.
//!
//! Soft shadows aim `N` rays (10, 50 or 500) at points of a disc of the
//! light's radius, centred on the light and perpendicular to the
//! point-to-light direction; the unoccluded fraction scales the light's
//! diffuse and specular contribution. The points are the Sobol sequence read
//! in the disc's area and angle coordinates, rotated per query
//! ([`super::disc_pattern`]), so every prefix of the rays covers the whole
//! disc.
//!
//! The early exit stops after the first 15 rays if all were unoccluded (the
//! point is taken as fully lit) and after the first 40 if all were occluded
//! (fully dark). It saves most rays away from penumbrae at the price of a
//! bias inside them; `docs/convergence.md` measures both.

use glam::DVec2;

use super::disc_pattern::{DISC_POINT_BATCH, DISC_POINTS_PER_CHUNK, DiscPoints};

/// The end of the chunk of disc points an estimate makes from point
/// `first` on (a multiple of [`DISC_POINT_BATCH`]): at most
/// [`DISC_POINTS_PER_CHUNK`] points, none past the batch that holds the
/// estimate's last ray, and, with the early exit, none past the batch
/// that holds the ray after which the estimate may stop (the 15th, the
/// 40th). Points made that no ray uses are at most the rest of a batch.
pub fn disc_point_chunk_end(first: u32, ray_count: u32, early_exit: bool) -> u32 {
    let batch = DISC_POINT_BATCH as u32;
    let mut end = first
        .saturating_add(DISC_POINTS_PER_CHUNK as u32)
        .min(ray_count.next_multiple_of(batch));
    if early_exit {
        for stop in [EARLY_EXIT_LIT_AFTER, EARLY_EXIT_DARK_AFTER] {
            if first < stop {
                end = end.min(stop.next_multiple_of(batch));
            }
        }
    }
    end.max(first.saturating_add(batch))
}

/// Point `index` of the soft-shadow disc pattern with `scramble`.
pub fn disc_point(index: u32, scramble: u32) -> DVec2 {
    DiscPoints::new(scramble).point(index)
}

/// Rays after which an all-unoccluded start ends the estimate as lit.
pub const EARLY_EXIT_LIT_AFTER: u32 = 15;
/// Rays after which an all-occluded start ends the estimate as dark.
pub const EARLY_EXIT_DARK_AFTER: u32 = 40;

/// A visibility estimate and the rays it cost.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VisibilityEstimate {
    pub fraction: f64,
    pub rays_cast: u32,
}

impl VisibilityEstimate {
    /// Estimated variance of `fraction` treating the rays as independent:
    /// `p (1 - p) / (n - 1)`. The rays are stratified, so this is an upper
    /// bound; an early exit returns 0 or 1 and so reports none.
    pub fn variance(&self) -> f64 {
        if self.rays_cast < 2 {
            return 0.0;
        }
        self.fraction * (1.0 - self.fraction) / f64::from(self.rays_cast - 1)
    }
}

/// The shadow rays of one estimate: whether ray `index` is blocked. A
/// closure is one; the tracer passes a type whose method is
/// `#[inline(always)]`, since a closure's body is compiled on its own for
/// the baseline CPU unless the optimiser chooses to inline it (see
/// `render::cpu`).
pub trait ShadowRays {
    fn occluded(&mut self, index: u32) -> bool;

    /// How many of rays `first .. first + count` are blocked; the
    /// estimate asks for runs in order from ray 0, each after the rays
    /// before it. (A type that answers rays several at a time counts a
    /// run without a call per ray.)
    #[inline(always)]
    fn blocked_among(&mut self, first: u32, count: u32) -> u32 {
        let mut blocked = 0;
        for index in first..first + count {
            blocked += u32::from(self.occluded(index));
        }
        blocked
    }
}

impl<F: FnMut(u32) -> bool> ShadowRays for F {
    #[inline(always)]
    fn occluded(&mut self, index: u32) -> bool {
        self(index)
    }
}

/// Estimates visibility from up to `ray_count` shadow rays, `rays`
/// telling whether ray `i` is blocked. The rays are asked for in runs
/// between the points where the early exit may stop (after the 15th, the
/// 40th): the exit needs the count at those points only.
#[inline(always)]
pub fn estimate_visibility(
    ray_count: u32,
    early_exit: bool,
    mut rays: impl ShadowRays,
) -> VisibilityEstimate {
    let (mut cast, mut unoccluded) = (0u32, 0u32);
    // One call for every run (not one per run), so that a type's counting
    // is inlined into the tracer once.
    while cast < ray_count {
        let stop = [EARLY_EXIT_LIT_AFTER, EARLY_EXIT_DARK_AFTER]
            .into_iter()
            .find(|&stop| early_exit && stop > cast && stop < ray_count)
            .unwrap_or(ray_count);
        unoccluded += (stop - cast) - rays.blocked_among(cast, stop - cast);
        cast = stop;
        if cast == ray_count {
            break;
        }
        if cast == EARLY_EXIT_LIT_AFTER && unoccluded == cast {
            return VisibilityEstimate {
                fraction: 1.0,
                rays_cast: cast,
            };
        }
        if cast == EARLY_EXIT_DARK_AFTER && unoccluded == 0 {
            return VisibilityEstimate {
                fraction: 0.0,
                rays_cast: cast,
            };
        }
    }
    VisibilityEstimate {
        fraction: if ray_count == 0 {
            1.0
        } else {
            f64::from(unoccluded) / f64::from(ray_count)
        },
        rays_cast: ray_count,
    }
}

/// Independent disc-point sequences per adaptive visibility query.
pub const ADAPTIVE_SHADOW_REPLICATES: u32 = 4;
/// Fewest rays an adaptive query casts (4 points per replicate).
pub const MIN_ADAPTIVE_SHADOW_RAYS: u32 = 16;

/// The scramble of replicate `replicate` of a query scrambled by
/// `scramble` (replicate 0 keeps it).
pub fn replicate_scramble(scramble: u32, replicate: u32) -> u32 {
    if replicate == 0 {
        return scramble;
    }
    let mixed = (u64::from(scramble) | (u64::from(replicate) << 32)).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    (mixed >> 32) as u32
}

/// Visibility from [`ADAPTIVE_SHADOW_REPLICATES`] independently scrambled
/// disc-point sequences, interleaved, doubled until the estimate's
/// standard error is at most `target` (or `max_rays` are cast):
/// `occluded(replicate, index)` tells whether point `index` of
/// `replicate` is blocked. This replaces the report's early exit under a
/// noise target: where the first rays all agree (fully lit or fully
/// dark) it stops after [`MIN_ADAPTIVE_SHADOW_RAYS`], as the exit does
/// after 15 or 40, and in a penumbra it goes on exactly as long as the
/// pixel's target needs. Where the rays disagree but the replicate
/// fractions happen to coincide, a quantisation floor (steps of one ray,
/// as for pixels) keeps it from stopping on that coincidence.
#[inline(always)]
pub fn estimate_visibility_to_target(
    max_rays: u32,
    target: f64,
    mut occluded: impl FnMut(u32, u32) -> bool,
) -> VisibilityEstimate {
    let replicates = ADAPTIVE_SHADOW_REPLICATES;
    let most = (max_rays / replicates).max(MIN_ADAPTIVE_SHADOW_RAYS / replicates);
    let mut unoccluded = [0u32; ADAPTIVE_SHADOW_REPLICATES as usize];
    let (mut size, mut next) = (0u32, MIN_ADAPTIVE_SHADOW_RAYS / replicates);
    loop {
        for index in size..next {
            for replicate in 0..replicates {
                if !occluded(replicate, index) {
                    unoccluded[replicate as usize] += 1;
                }
            }
        }
        size = next;
        let fractions = unoccluded.map(|count| f64::from(count) / f64::from(size));
        let r = f64::from(replicates);
        let mean = fractions.iter().sum::<f64>() / r;
        let spread: f64 = fractions.iter().map(|f| (f - mean) * (f - mean)).sum();
        let variance = spread / (r * (r - 1.0));
        let total: u32 = unoccluded.iter().sum();
        let mixed = total > 0 && total < size * replicates;
        let floor = if mixed {
            1.0 / (f64::from(size) * f64::from(size) * 12.0 * r)
        } else {
            0.0
        };
        if variance.max(floor).sqrt() <= target || size >= most {
            return VisibilityEstimate {
                fraction: mean,
                rays_cast: size * replicates,
            };
        }
        next = (size * 2).min(most);
    }
}

/// The expected error of the early-exit estimate for independent rays that
/// each see the light with probability `v` (the closed form the tests check
/// the implementation against):
/// `v^15 (1 - v) (N - 15) / N - (1 - v)^40 v (N - 40) / N`.
pub fn early_exit_bias(v: f64, ray_count: u32) -> f64 {
    let n = f64::from(ray_count);
    let lit = f64::from(EARLY_EXIT_LIT_AFTER);
    let dark = f64::from(EARLY_EXIT_DARK_AFTER);
    let lit_term = if n > lit {
        v.powf(lit) * (1.0 - v) * (n - lit) / n
    } else {
        0.0
    };
    let dark_term = if n > dark {
        (1.0 - v).powf(dark) * v * (n - dark) / n
    } else {
        0.0
    };
    lit_term - dark_term
}

/// The distance from the centre of the unit disc of a chord that cuts off
/// `fraction` of its area (0 <= fraction <= 1/2), by bisection on the
/// segment area `(acos c - c sqrt(1 - c^2)) / pi`.
fn chord_distance_cutting(fraction: f64) -> f64 {
    let segment =
        |c: f64| (c.clamp(-1.0, 1.0).acos() - c * (1.0 - c * c).max(0.0).sqrt()) / std::f64::consts::PI;
    let (mut low, mut high) = (0.0, 1.0);
    for _ in 0..60 {
        let middle = 0.5 * (low + high);
        if segment(middle) > fraction {
            low = middle;
        } else {
            high = middle;
        }
    }
    0.5 * (low + high)
}

/// The early exit's bias for rtx's own disc points: the mean of the
/// early-exit estimate minus the true visibility `v`, for a straight
/// occluder edge across the light's disc (the common penumbra: a blocker
/// much larger than the light), averaged over `scrambles` rotations of
/// the pattern and as many edge directions. Independent rays have the closed form
/// [`early_exit_bias`]; the stratified points differ, because the first
/// 15 points of the rotated Sobol pattern cover the disc evenly, so a
/// blocked sliver is found more often than by 15 independent rays.
pub fn early_exit_bias_of_disc_points(v: f64, ray_count: u32, scrambles: u32) -> f64 {
    let blocked = 1.0 - v;
    // The edge cuts off the blocked part (or, above 1/2, leaves the lit one).
    let distance = if blocked <= 0.5 {
        chord_distance_cutting(blocked)
    } else {
        -chord_distance_cutting(1.0 - blocked)
    };
    let mut total = 0.0;
    for trial in 0..scrambles {
        let scramble = crate::sampling::SampleKey::new(0x00b1_a5ed, trial, 0, 0).hash(0) as u32;
        let angle = std::f64::consts::TAU * (f64::from(trial) + 0.5) / f64::from(scrambles);
        let normal = DVec2::new(angle.cos(), angle.sin());
        let estimate = estimate_visibility(ray_count, true, |index| {
            disc_point(index, scramble).dot(normal) > distance
        });
        total += estimate.fraction;
    }
    total / f64::from(scrambles) - v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_clear_stops_after_fifteen() {
        let e = estimate_visibility(50, true, |_| false);
        assert_eq!(
            e,
            VisibilityEstimate {
                fraction: 1.0,
                rays_cast: 15
            }
        );
    }

    #[test]
    fn all_blocked_stops_after_forty() {
        let e = estimate_visibility(500, true, |_| true);
        assert_eq!(
            e,
            VisibilityEstimate {
                fraction: 0.0,
                rays_cast: 40
            }
        );
    }

    #[test]
    fn without_early_exit_every_ray_is_cast() {
        let e = estimate_visibility(50, false, |_| false);
        assert_eq!(
            e,
            VisibilityEstimate {
                fraction: 1.0,
                rays_cast: 50
            }
        );
        let half = estimate_visibility(50, false, |i| i % 2 == 0);
        assert_eq!(half.fraction, 0.5);
    }

    /// The chunk ends an estimate meets, asking for rays in order.
    fn chunk_ends(ray_count: u32, early_exit: bool) -> Vec<u32> {
        let mut ends = vec![];
        let mut first = 0;
        while first < ray_count {
            let end = disc_point_chunk_end(first, ray_count, early_exit);
            assert!(end > first && end - first <= DISC_POINTS_PER_CHUNK as u32);
            assert_eq!(end % DISC_POINT_BATCH as u32, 0);
            ends.push(end);
            first = end;
        }
        ends
    }

    #[test]
    fn disc_point_chunks_stop_at_the_last_ray_and_at_the_early_exits() {
        // 50 rays: 52 points made, two of them for no ray.
        assert_eq!(chunk_ends(50, false), [16, 32, 48, 52]);
        // The exit after 15 needs 15 points, after 40 needs 40: no chunk
        // makes points past those batches before the estimate has decided.
        assert_eq!(chunk_ends(50, true), [16, 32, 40, 52]);
        assert_eq!(chunk_ends(500, true)[..4], [16, 32, 40, 56]);
        assert_eq!(chunk_ends(10, true), [12]);
        assert_eq!(chunk_ends(10, false), [12]);
        assert_eq!(*chunk_ends(500, false).last().unwrap(), 500);
    }

    /// The report's estimate as it reads: ray after ray, each exit
    /// checked after its ray.
    fn ray_by_ray_estimate(ray_count: u32, early_exit: bool, blocked: &[bool]) -> (f64, u32) {
        let mut unoccluded = 0;
        for cast in 1..=ray_count {
            unoccluded += u32::from(!blocked[cast as usize - 1]);
            let deciding = early_exit && cast < ray_count;
            if deciding && cast == EARLY_EXIT_LIT_AFTER && unoccluded == cast {
                return (1.0, cast);
            }
            if deciding && cast == EARLY_EXIT_DARK_AFTER && unoccluded == 0 {
                return (0.0, cast);
            }
        }
        let fraction = f64::from(unoccluded) / f64::from(ray_count.max(1));
        (if ray_count == 0 { 1.0 } else { fraction }, ray_count)
    }

    /// Rays blocked by a fixed pattern, recording the runs asked for.
    struct RecordedRuns {
        blocked: Vec<bool>,
        runs: Vec<(u32, u32)>,
    }

    impl ShadowRays for &mut RecordedRuns {
        fn occluded(&mut self, index: u32) -> bool {
            self.blocked[index as usize]
        }

        fn blocked_among(&mut self, first: u32, count: u32) -> u32 {
            self.runs.push((first, count));
            (first..first + count)
                .filter(|&index| self.blocked[index as usize])
                .count() as u32
        }
    }

    #[test]
    fn runs_of_rays_give_the_ray_by_ray_estimate_and_stop_at_the_exits() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        for case in 0..400u32 {
            let ray_count = [10, 15, 16, 40, 41, 50, 500][case as usize % 7];
            // Runs of all-clear, all-blocked and mixed starts.
            let blocked: Vec<bool> = (0..ray_count)
                .map(|index| {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    match case % 3 {
                        0 => index >= 15 && state.is_multiple_of(4),
                        1 => index >= 40 || !state.is_multiple_of(50),
                        _ => state.is_multiple_of(2),
                    }
                })
                .collect();
            for early_exit in [false, true] {
                let expected = ray_by_ray_estimate(ray_count, early_exit, &blocked);
                let mut recorded = RecordedRuns {
                    blocked: blocked.clone(),
                    runs: vec![],
                };
                let estimate = estimate_visibility(ray_count, early_exit, &mut recorded);
                assert_eq!((estimate.fraction, estimate.rays_cast), expected);
                // In order from ray 0, each run after the last, none past
                // the rays cast.
                let mut next = 0;
                for &(first, count) in &recorded.runs {
                    assert_eq!(first, next);
                    next += count;
                }
                assert_eq!(next, expected.1);
                if early_exit && ray_count == 50 {
                    assert_eq!(recorded.runs[0], (0, 15));
                }
            }
        }
    }

    #[test]
    fn variance_is_binomial_and_zero_for_uniform_outcomes() {
        let half = estimate_visibility(51, false, |i| i % 2 == 0);
        assert!((half.variance() - half.fraction * (1.0 - half.fraction) / 50.0).abs() < 1e-15);
        assert_eq!(estimate_visibility(50, true, |_| false).variance(), 0.0);
    }

    #[test]
    fn ten_rays_are_too_few_for_either_exit() {
        assert_eq!(estimate_visibility(10, true, |_| false).rays_cast, 10);
        assert_eq!(estimate_visibility(10, true, |_| true).rays_cast, 10);
    }

    #[test]
    fn mixed_start_runs_to_the_end() {
        let e = estimate_visibility(50, true, |i| i == 3);
        assert_eq!(e.rays_cast, 50);
        assert_eq!(e.fraction, 49.0 / 50.0);
    }

    #[test]
    fn disc_point_bias_is_unbiased_without_an_exit_and_below_the_independent_form_below_the_peak() {
        // Half the disc blocked: no start is all lit or all dark in
        // practice, so the estimate is the unbiased fraction.
        assert!(early_exit_bias_of_disc_points(0.5, 50, 4000).abs() < 2e-3);
        // At V = 0.9 the stratified points exit less often than
        // independent rays would (measured +0.0114 against +0.0144; at the
        // peak, V = 0.94, the two are alike: docs/convergence.md).
        let measured = early_exit_bias_of_disc_points(0.9, 50, 20_000);
        let independent = early_exit_bias(0.9, 50);
        assert!(
            measured > 0.005 && measured < independent - 0.002,
            "{measured} vs {independent}"
        );
    }

    #[test]
    fn adaptive_query_stops_early_where_rays_agree_and_goes_on_in_penumbra() {
        let lit = estimate_visibility_to_target(500, 0.01, |_, _| false);
        assert_eq!((lit.fraction, lit.rays_cast), (1.0, MIN_ADAPTIVE_SHADOW_RAYS));
        // A straight edge over a third of the disc, through rtx's points.
        let distance = chord_distance_cutting(1.0 / 3.0);
        let penumbra = estimate_visibility_to_target(512, 0.002, |replicate, index| {
            disc_point(index, replicate_scramble(0x1234_5678, replicate)).x > distance
        });
        assert!(penumbra.rays_cast > 64, "{penumbra:?}");
        assert!((penumbra.fraction - 2.0 / 3.0).abs() < 0.02, "{penumbra:?}");
        // No more than asked for.
        let capped = estimate_visibility_to_target(64, 0.0, |replicate, index| {
            disc_point(index, replicate_scramble(7, replicate)).x > distance
        });
        assert_eq!(capped.rays_cast, 64);
    }

    #[test]
    fn chord_cuts_the_asked_fraction() {
        for fraction in [0.01, 0.1, 0.3, 0.5] {
            let c = chord_distance_cutting(fraction);
            let area = (c.acos() - c * (1.0 - c * c).sqrt()) / std::f64::consts::PI;
            assert!((area - fraction).abs() < 1e-12, "{fraction}: {area}");
        }
    }

    #[test]
    fn bias_closed_form_peaks_near_fifteen_sixteenths_for_fifty_rays() {
        let (best_v, best) = (1..1000)
            .map(|i| f64::from(i) / 1000.0)
            .map(|v| (v, early_exit_bias(v, 50)))
            .fold((0.0, f64::MIN), |a, b| if b.1 > a.1 { b } else { a });
        assert!((best_v - 15.0 / 16.0).abs() < 0.002, "{best_v}");
        assert!((best - 0.0166).abs() < 0.0005, "{best}");
    }
}
