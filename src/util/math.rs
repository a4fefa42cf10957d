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

#[inline]
pub fn tanh(x: f64) -> f64 {
    libm::tanh(x)
}

#[cfg(test)]
mod tests {
    use super::*;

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
