//! `sin` and `cos` of a joint angle for the FK hot loop: one branch-free path for every angle
//! a joint takes.
//!
//! The system `sin_cos` picks among several code paths by the size of the argument; with the
//! joint angles of a random-restart IK solve (anywhere in `[-2 pi, 2 pi]` plus offsets) that
//! choice is an unpredictable branch per joint, and FK then spends a quarter of its time
//! there. Here the argument is reduced by multiples of `pi/2` (Cody-Waite, `pi/2` split in
//! three parts so that `x - n pi/2` is exact to far below a rounding of the result for
//! `|x| < 1e5`), and `sin` / `cos` of the remainder in `[-pi/4, pi/4]` are the classic
//! minimax polynomials of degree 13 and 14 (the coefficients of fdlibm's kernels, errors below
//! one unit in the last place), combined by the quadrant without branching. Larger arguments
//! (no joint turns fifteen thousand times) go to the system function.

// The constants keep the digits they are published with (more than an f64 holds; the compiler
// rounds them to the nearest f64, which is the intended value).
#![allow(clippy::excessive_precision)]

/// Below this magnitude the reduction is exact enough; above it the system function is used.
const REDUCTION_LIMIT: f64 = 1e5;
/// `2 / pi`.
const TWO_OVER_PI: f64 = std::f64::consts::FRAC_2_PI;
/// `1.5 * 2^52`: adding and subtracting it rounds to the nearest integer, and the low bits of
/// the sum are that integer modulo 4 (for `|v| < 2^51`).
const ROUND_SHIFT: f64 = 6_755_399_441_055_744.0;
/// `pi / 2` in three parts: the first two have 33 significant bits, so their products with
/// `n < 2^20` are exact.
const PIO2_HI: f64 = 1.570_796_326_734_125_614_17;
const PIO2_MID: f64 = 6.077_100_506_303_965_976_60e-11;
const PIO2_LO: f64 = 2.022_266_248_795_950_631_54e-21;

/// `sin(r) - r = r^3 (S1 + r^2 (S2 + ...))` on `[-pi/4, pi/4]`.
const S1: f64 = -1.666_666_666_666_663_243_48e-01;
const S2: f64 = 8.333_333_333_322_489_461_24e-03;
const S3: f64 = -1.984_126_982_985_794_931_34e-04;
const S4: f64 = 2.755_731_370_707_006_767_89e-06;
const S5: f64 = -2.505_076_025_340_686_341_95e-08;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;
/// `cos(r) - (1 - r^2/2) = r^4 (C1 + r^2 (C2 + ...))` on `[-pi/4, pi/4]`.
const C1: f64 = 4.166_666_666_666_660_190_37e-02;
const C2: f64 = -1.388_888_888_887_410_957_49e-03;
const C3: f64 = 2.480_158_728_947_672_941_78e-05;
const C4: f64 = -2.755_731_435_139_066_330_35e-07;
const C5: f64 = 2.087_572_321_298_174_827_90e-09;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

/// `(sin x, cos x)` for a finite `x` (see the module docs); non-finite and very large
/// arguments are passed to [`f64::sin_cos`].
#[inline(always)]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    // NaN fails the comparison and goes to the system function as well.
    if x.abs() >= REDUCTION_LIMIT || x.is_nan() {
        return x.sin_cos();
    }
    reduced_sin_cos(x)
}

/// [`sin_cos`] of two arguments, lane by lane: the same operations, so bitwise the same
/// results, in a form the compiler executes two lanes to an instruction (FK takes the joints'
/// sines and cosines in pairs).
#[inline(always)]
pub(crate) fn sin_cos2(x: [f64; 2]) -> ([f64; 2], [f64; 2]) {
    // NaN fails the comparison as well.
    if !(x[0].abs() < REDUCTION_LIMIT && x[1].abs() < REDUCTION_LIMIT) {
        let ((s0, c0), (s1, c1)) = (sin_cos(x[0]), sin_cos(x[1]));
        return ([s0, s1], [c0, c1]);
    }
    let ((s0, c0), (s1, c1)) = (reduced_sin_cos(x[0]), reduced_sin_cos(x[1]));
    ([s0, s1], [c0, c1])
}

/// `(sin x, cos x)` for `|x| < REDUCTION_LIMIT`: the reduction and the kernels of the module
/// docs.
#[inline(always)]
fn reduced_sin_cos(x: f64) -> (f64, f64) {
    let shifted = x * TWO_OVER_PI + ROUND_SHIFT;
    let n = shifted - ROUND_SHIFT;
    let quadrant = shifted.to_bits() & 3;
    let r = ((x - n * PIO2_HI) - n * PIO2_MID) - n * PIO2_LO;
    let z = r * r;
    // sin(r)
    let tail = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
    let sin_r = r + z * r * (S1 + z * tail);
    // cos(r), with 1 - z/2 split so that its rounding error is recovered.
    let w = z * z;
    let poly = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let half = 0.5 * z;
    let head = 1.0 - half;
    let cos_r = head + (((1.0 - head) - half) + z * poly);
    // Quadrant k: (sin, cos)(x) = (s, c), (c, -s), (-s, -c), (-c, s) for k = 0..3.
    let swap = 0_u64.wrapping_sub(quadrant & 1); // all ones for odd k
    let (sb, cb) = (sin_r.to_bits(), cos_r.to_bits());
    let s = (sb & !swap) | (cb & swap);
    let c = (cb & !swap) | (sb & swap);
    let sin_sign = (quadrant & 2) << 62;
    let cos_sign = ((quadrant + 1) & 2) << 62;
    (f64::from_bits(s ^ sin_sign), f64::from_bits(c ^ cos_sign))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in units in the last place of `expected` (at least one subnormal step).
    fn ulps(got: f64, expected: f64) -> f64 {
        let ulp = (expected.abs() * f64::EPSILON).max(f64::MIN_POSITIVE);
        (got - expected).abs() / ulp
    }

    #[test]
    fn agrees_with_the_system_functions_to_rounding() {
        let mut worst_abs = 0.0_f64;
        let mut worst_ulps = 0.0_f64;
        let mut x = -40.0_f64;
        while x < 40.0 {
            let (s, c) = sin_cos(x);
            let (es, ec) = x.sin_cos();
            worst_abs = worst_abs.max((s - es).abs()).max((c - ec).abs());
            // Relative error where the value is not tiny (near a zero the absolute error is
            // what matters, and it is bounded above).
            if es.abs() > 1e-3 {
                worst_ulps = worst_ulps.max(ulps(s, es));
            }
            if ec.abs() > 1e-3 {
                worst_ulps = worst_ulps.max(ulps(c, ec));
            }
            x += 0.000_731_3;
        }
        assert!(worst_abs <= 2.5e-16, "worst absolute error {worst_abs:e}");
        assert!(worst_ulps <= 2.0, "worst error {worst_ulps} ulp");
    }

    #[test]
    fn exact_at_the_quadrant_boundaries_and_zero() {
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        for k in -8..=8 {
            let x = k as f64 * std::f64::consts::FRAC_PI_2;
            let (s, c) = sin_cos(x);
            let (es, ec) = x.sin_cos();
            assert!(
                (s - es).abs() <= 1e-16 && (c - ec).abs() <= 1e-16,
                "k = {k}"
            );
            // Just beside the boundary, where the reduction cancels most digits.
            for d in [1e-9, -1e-9, 1e-15, -1e-15] {
                let (s, c) = sin_cos(x + d);
                let (es, ec) = (x + d).sin_cos();
                assert!(
                    (s - es).abs() <= 2e-16 && (c - ec).abs() <= 2e-16,
                    "k = {k}, d = {d}"
                );
            }
        }
        let (s, c) = sin_cos(-0.0);
        assert!(s == 0.0 && c == 1.0);
    }

    #[test]
    fn large_and_non_finite_arguments_use_the_system_function() {
        for x in [1e5, -3e7, 1e300] {
            assert_eq!(sin_cos(x), x.sin_cos());
        }
        let (s, c) = sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
        let (s, c) = sin_cos(f64::INFINITY);
        assert!(s.is_nan() && c.is_nan());
    }

    #[test]
    fn pairs_are_bitwise_the_single_function() {
        let mut x = -40.0_f64;
        while x < 40.0 {
            for pair in [[x, -0.37 * x], [x, 1e6], [f64::NAN, x]] {
                let (s, c) = sin_cos2(pair);
                for k in 0..2 {
                    let (es, ec) = sin_cos(pair[k]);
                    assert_eq!(s[k].to_bits(), es.to_bits(), "sin {pair:?}");
                    assert_eq!(c[k].to_bits(), ec.to_bits(), "cos {pair:?}");
                }
            }
            x += 0.013_7;
        }
    }

    #[test]
    fn pythagoras_holds_to_rounding() {
        let mut x = -7.0_f64;
        while x < 7.0 {
            let (s, c) = sin_cos(x);
            assert!((s * s + c * c - 1.0).abs() <= 4.5e-16, "x = {x}");
            x += 0.0123;
        }
    }
}
