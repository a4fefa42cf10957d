//! The transcendental functions of the core, from one implementation on every target.
//!
//! `f64::sin` and friends call the platform's C library natively (glibc here) and a Rust port
//! of musl's in the wasm build; the two differ in the last bit now and then, and a policy that
//! steers by `tanh` of a `sin` then drives a slightly different line in the browser. Every
//! function the simulation, the params, the reward and the policies use goes through here,
//! to the `libm` crate on both targets, so the same seed gives the same trajectory bit for bit
//! natively and in the browser. (`sqrt`, `abs`, `rem_euclid`, `floor`, multiplication by a
//! constant such as `to_radians` are exact IEEE operations already.)
//!
//! ```
//! use reward_studio::util::math;
//! let (s, c) = math::sin_cos(0.5);
//! assert_eq!((s, c), (math::sin(0.5), math::cos(0.5)));
//! assert!((s - 0.479425538604203).abs() < 1e-15);
//! assert_eq!(math::atan2(1.0, 1.0), std::f64::consts::FRAC_PI_4);
//! ```

#[inline]
pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}

#[inline]
pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}

#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

#[inline]
pub fn tan(x: f64) -> f64 {
    libm::tan(x)
}

#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    libm::atan2(y, x)
}

#[inline]
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}

#[inline]
pub fn ln(x: f64) -> f64 {
    libm::log(x)
}

/// The hyperbolic tangent from IEEE `+ − × ÷` and bit operations alone: no branch and no call,
/// so a loop over a layer's units vectorises (SSE2 natively, `simd128` in the browser) and
/// gives the same bits on every target. Within 2.3 × 10⁻¹⁶ and 5 ulp of `libm::tanh` (itself
/// within 1 ulp of the exact value; a sweep of ±20: `tanh_is_within_its_stated_error` below);
/// in a loop about 4 × as fast as libm's natively with SSE2 and 7 × with AVX2 (2.6 ns an
/// element); odd, ±1 past |x| ≈ 19, NaN for NaN.
///
/// `tanh a = (e²ᵃ − 1) / (e²ᵃ + 1)` for `a = |x|`, with `e²ᵃ − 1 = 2ᵏ q + (2ᵏ − 1)` where
/// `2a = k ln 2 + r`, `|r| ≤ ln 2 / 2`, `k` found by rounding through 1.5 × 2⁵² (Cody and
/// Waite's two-part ln 2), and `q = eʳ − 1` by its Taylor series to r¹³ (the next term is
/// below 10⁻¹⁷ of `q`) in Estrin's order. For small `a` (`k = 0`) the numerator is `q` itself, so the relative
/// error stays at a few ulp down to the subnormals.
///
/// ```
/// use reward_studio::util::math;
/// assert_eq!(math::tanh(0.0), 0.0);
/// assert!((math::tanh(0.5) - 0.46211715726000974).abs() < 1e-16);
/// assert_eq!(math::tanh(-30.0), -1.0);
/// assert!(math::tanh(f64::NAN).is_nan());
/// ```
#[inline(always)]
pub fn tanh(x: f64) -> f64 {
    const LOG2_E: f64 = std::f64::consts::LOG2_E;
    // ln 2 in two parts (fdlibm's): the high one has its last 32 bits zero, so k × LN2_HI is
    // exact for the k here.
    const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
    const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
    const ROUND: f64 = 6_755_399_441_055_744.0;
    const SIGN: u64 = 1 << 63;
    /// 1/1!, 1/2!, … 1/13!.
    const INVERSE_FACTORIALS: [f64; 13] = [
        1.0,
        1.0 / 2.0,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5_040.0,
        1.0 / 40_320.0,
        1.0 / 362_880.0,
        1.0 / 3_628_800.0,
        1.0 / 39_916_800.0,
        1.0 / 479_001_600.0,
        1.0 / 6_227_020_800.0,
    ];
    // tanh 20 is 1 in f64; a NaN stays NaN through the comparison and the arithmetic.
    let a = f64::from_bits(x.to_bits() & !SIGN);
    let a = if a > 20.0 { 20.0 } else { a };
    let y = 2.0 * a;
    let rounded = y * LOG2_E + ROUND;
    let k = rounded - ROUND;
    let r = (y - k * LN2_HI) - k * LN2_LO;
    // eʳ − 1 = r (1/1! + r/2! + … + r¹²/13!), by Estrin's scheme (pairs, then pairs of
    // pairs: four multiply-add deep instead of Horner's twelve, so a vector of them pipelines).
    let c = &INVERSE_FACTORIALS;
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    let pairs = [
        c[0] + c[1] * r,
        c[2] + c[3] * r,
        c[4] + c[5] * r,
        c[6] + c[7] * r,
        c[8] + c[9] * r,
        c[10] + c[11] * r,
    ];
    let quads = [
        pairs[0] + pairs[1] * r2,
        pairs[2] + pairs[3] * r2,
        pairs[4] + pairs[5] * r2,
    ];
    let low = quads[0] + quads[1] * r4;
    let high = quads[2] + c[12] * r4;
    let q = (low + high * r8) * r;
    // 2ᵏ from the rounded sum's low bits (0 ≤ k ≤ 58).
    let scale = f64::from_bits(rounded.to_bits().wrapping_add(1023) << 52);
    let numerator = scale * q + (scale - 1.0);
    let t = numerator / (numerator + 2.0);
    f64::from_bits(t.to_bits() | (x.to_bits() & SIGN))
}

/// [`tanh`] in single precision, for the trainer's network (DeepRacer's networks train in
/// float32 too): the same form from IEEE `+ − × ÷` and bit operations alone, so the same bits
/// on every target, and eight lanes an AVX2 instruction (four in `simd128`) instead of four.
/// Within 9 × 10⁻⁸ and 4 ulp of the exact value, 3 or 4 only below |x| ≈ 0.12, where the
/// polynomial's roundings add up (`tanh_f32_is_within_its_stated_error` below: a sweep of ±12
/// against `libm::tanh` in double precision); odd, ±1 past |x| ≈ 9, NaN for NaN.
///
/// As [`tanh`]: `2a = k ln 2 + r` (fdlibm's two-part ln 2 for `expf`), `eʳ − 1` by its Taylor
/// series to r⁷ (the next term is below 2 × 10⁻⁸ of it), `tanh a = N / (N + 2)` with
/// `N = 2ᵏ (eʳ − 1) + (2ᵏ − 1)`.
///
/// ```
/// use reward_studio::util::math;
/// assert_eq!(math::tanh_f32(0.0), 0.0);
/// assert!((math::tanh_f32(0.5) - 0.46211716).abs() < 1e-7);
/// assert_eq!(math::tanh_f32(-30.0), -1.0);
/// assert!(math::tanh_f32(f32::NAN).is_nan());
/// ```
#[inline(always)]
pub fn tanh_f32(x: f32) -> f32 {
    const LOG2_E: f32 = std::f32::consts::LOG2_E;
    // ln 2 in two parts: the high one has its last 12 bits zero, so k × LN2_HI is exact for
    // the k here (k ≤ 26).
    const LN2_HI: f32 = f32::from_bits(0x3f31_7180);
    const LN2_LO: f32 = f32::from_bits(0x3717_f7d1);
    const ROUND: f32 = 12_582_912.0;
    const SIGN: u32 = 1 << 31;
    // tanh 9 is 1 in f32 (1 − 3 × 10⁻⁸); a NaN stays NaN through the comparison.
    let a = f32::from_bits(x.to_bits() & !SIGN);
    let a = if a > 9.0 { 9.0 } else { a };
    let y = 2.0 * a;
    let rounded = y * LOG2_E + ROUND;
    let k = rounded - ROUND;
    let r = (y - k * LN2_HI) - k * LN2_LO;
    // eʳ − 1 = r (1 + r/2! + … + r⁶/7!), by Estrin's scheme.
    let r2 = r * r;
    let r4 = r2 * r2;
    let pairs = [
        1.0 + r * (1.0 / 2.0),
        (1.0 / 6.0) + r * (1.0 / 24.0),
        (1.0 / 120.0) + r * (1.0 / 720.0),
    ];
    let low = pairs[0] + pairs[1] * r2;
    let high = pairs[2] + (1.0 / 5_040.0) * r2;
    let q = (low + high * r4) * r;
    // 2ᵏ from the rounded sum's low bits (0 ≤ k ≤ 26).
    let scale = f32::from_bits(rounded.to_bits().wrapping_add(127) << 23);
    let numerator = scale * q + (scale - 1.0);
    let t = numerator / (numerator + 2.0);
    f32::from_bits(t.to_bits() | (x.to_bits() & SIGN))
}

/// `x.rem_euclid(period)` without its `fmod` where that is exact anyway: for `|x| < |period|`
/// `fmod` returns `x` itself, so only the sign fix-up is left. The same bits as `rem_euclid`
/// for every input (−0, NaN and infinities included); an arc length along a closed line, or a
/// heading after one step, is mostly within a period already.
///
/// ```
/// use reward_studio::util::math::rem_euclid;
/// assert_eq!(rem_euclid(2.5, 10.0), 2.5);
/// assert_eq!(rem_euclid(12.5, 10.0), 2.5);
/// assert_eq!(rem_euclid(-7.5, 10.0), 2.5);
/// ```
#[inline]
pub fn rem_euclid(x: f64, period: f64) -> f64 {
    let remainder = if x.abs() < period.abs() {
        x
    } else {
        x % period
    };
    if remainder < 0.0 {
        remainder + period.abs()
    } else {
        remainder
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The stated bounds of [`tanh`], against libm's (within 1 ulp of the exact value) on a
    /// dense grid over ±20 and at the edges: 2.3e-16 absolute and 5 ulp of libm's, bit-exact
    /// oddness, ±0, ±∞, NaN.
    #[test]
    fn tanh_is_within_its_stated_error() {
        let mut worst_abs = 0.0f64;
        let mut worst_ulps = 0u64;
        let ulps = |a: f64, b: f64| (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs();
        let n = 400_000;
        for i in 0..=n {
            let x = -20.0 + 40.0 * i as f64 / n as f64;
            for x in [x, x * 1e-3, x * 1e-6, x * 1e-12] {
                let (ours, exact) = (tanh(x), libm::tanh(x));
                worst_abs = worst_abs.max((ours - exact).abs());
                if exact != 0.0 {
                    worst_ulps = worst_ulps.max(ulps(ours, exact));
                }
                assert_eq!(tanh(-x).to_bits(), (-ours).to_bits(), "odd at {x}");
            }
        }
        assert!(worst_abs <= 2.3e-16, "{worst_abs:e}");
        assert!(worst_ulps <= 5, "{worst_ulps} ulp");
        assert_eq!(tanh(0.0).to_bits(), 0.0f64.to_bits());
        assert_eq!(tanh(-0.0).to_bits(), (-0.0f64).to_bits());
        assert_eq!((tanh(f64::INFINITY), tanh(f64::NEG_INFINITY)), (1.0, -1.0));
        assert_eq!((tanh(19.5), tanh(1e300)), (1.0, 1.0));
        assert!(tanh(f64::NAN).is_nan());
        assert_eq!(tanh(5e-324), 5e-324);
    }

    /// The stated bounds of [`tanh_f32`], against the exact value (libm's double precision,
    /// within 1 ulp of it) on a dense grid over ±12 and at the edges: 9e-8 absolute and
    /// 4 ulp of the exact value rounded to f32, bit-exact oddness, ±0, ±∞, NaN.
    #[test]
    fn tanh_f32_is_within_its_stated_error() {
        let mut worst_abs = 0.0f64;
        let mut worst_ulps = 0u32;
        let ulps = |a: f32, b: f32| (a.to_bits() as i32 - b.to_bits() as i32).unsigned_abs();
        let n = 1_200_000;
        for i in 0..=n {
            let x = -12.0 + 24.0 * i as f64 / n as f64;
            for x in [x, x * 1e-3, x * 1e-6, x * 1e-20] {
                let x = x as f32;
                let exact = libm::tanh(f64::from(x));
                let ours = tanh_f32(x);
                worst_abs = worst_abs.max((f64::from(ours) - exact).abs());
                if exact != 0.0 {
                    worst_ulps = worst_ulps.max(ulps(ours, exact as f32));
                }
                assert_eq!(tanh_f32(-x).to_bits(), (-ours).to_bits(), "odd at {x}");
            }
        }
        assert!(worst_abs <= 9e-8, "{worst_abs:e}");
        assert!(worst_ulps <= 4, "{worst_ulps} ulp");
        assert_eq!(tanh_f32(0.0).to_bits(), 0.0f32.to_bits());
        assert_eq!(tanh_f32(-0.0).to_bits(), (-0.0f32).to_bits());
        assert_eq!(
            (tanh_f32(f32::INFINITY), tanh_f32(f32::NEG_INFINITY)),
            (1.0, -1.0)
        );
        assert_eq!((tanh_f32(9.02), tanh_f32(1e30)), (1.0, 1.0));
        assert!(tanh_f32(f32::NAN).is_nan());
        assert_eq!(tanh_f32(1e-45), 1e-45);
    }

    /// The shortcut gives `rem_euclid`'s bits: in range, at its ends and their neighbours, past
    /// them by many periods, for ±0, NaN and infinities, and with odd periods.
    #[test]
    fn rem_euclid_gives_the_bits_of_f64_rem_euclid() {
        let periods = [
            17.709159380834848,
            1.0,
            0.25,
            1e-300,
            1e300,
            0.0,
            -3.0,
            f64::INFINITY,
            f64::NAN,
        ];
        let next = |x: f64| f64::from_bits(x.to_bits() + 1);
        for period in periods {
            let mut xs = vec![
                0.0,
                -0.0,
                f64::NAN,
                f64::INFINITY,
                f64::NEG_INFINITY,
                1e-310,
            ];
            xs.extend([
                period,
                -period,
                next(period),
                2.0 * period,
                period * 0.999_999_999,
            ]);
            xs.extend((-2000..2000).map(|k| f64::from(k) * 0.013_7 * period.abs().min(1e6)));
            xs.extend((0..200).map(|k| f64::from(k) * 1e5 - 1e7));
            for x in xs {
                assert_eq!(
                    rem_euclid(x, period).to_bits(),
                    x.rem_euclid(period).to_bits(),
                    "{x} mod {period}"
                );
            }
        }
    }

    /// `sin_cos` is `(sin, cos)` to the bit (libm's sincos runs the same kernels on the same
    /// reduced argument), so code may take one call for the two: the edges of its small-angle
    /// branches, multiples of π/4 and a spread of magnitudes up to 1e6.
    #[test]
    fn sin_cos_is_sin_and_cos_bit_for_bit() {
        let mut xs = vec![0.0, -0.0, 1e-300, 2f64.powi(-27), 2f64.powi(-26)];
        // π/4 and the next double: the two sides of the branch without argument reduction.
        let quarter = std::f64::consts::FRAC_PI_4;
        xs.extend([quarter, f64::from_bits(quarter.to_bits() + 1), -quarter]);
        xs.extend((-400..=400).map(|k| f64::from(k) * quarter));
        let mut x = 1e-9;
        while x < 1e6 {
            xs.extend([x, -x, x * (1.0 + 1e-12)]);
            x *= 1.0137;
        }
        for x in xs {
            let (s, c) = sin_cos(x);
            assert_eq!(
                (s.to_bits(), c.to_bits()),
                (sin(x).to_bits(), cos(x).to_bits()),
                "{x}"
            );
        }
    }
}
