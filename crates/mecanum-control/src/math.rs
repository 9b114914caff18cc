//! Small scalar helpers used across the controllers: `sig`, odd powers, saturation.
//!
//! All functions are `#[inline]`, branch-light and use [`libm`] so that std and
//! no_std builds give the same bits. They are generic over the float type
//! ([`Real`]); the `f64` results are the same as before they were.

use crate::real::Real;

pub use crate::elementary::{pow_five_thirds, pow_five_thirds_f32, sincos_f32};

/// Sign of `x` with `sign(0) = 0` (docs/model.md §7).
///
/// ```
/// use mecanum_control::math::sign;
/// assert_eq!(sign(-3.0), -1.0);
/// assert_eq!(sign(0.0), 0.0);
/// assert_eq!(sign(2.5), 1.0);
/// ```
#[inline]
pub fn sign<R: Real>(x: R) -> R {
    if x > R::zero() {
        R::one()
    } else if x < R::zero() {
        -R::one()
    } else {
        R::zero()
    }
}

/// `sig^p(s) = |s|^p sign(s)`, the signed power of the FXESO (33) and STSMC.
///
/// ```
/// use mecanum_control::math::sig;
/// assert!((sig(-4.0_f64, 0.5) + 2.0).abs() < 1e-15);
/// assert_eq!(sig(0.0, 0.8), 0.0);
/// ```
#[inline]
pub fn sig<R: Real>(s: R, p: R) -> R {
    if s == R::zero() {
        R::zero()
    } else {
        sign(s) * s.fabs().pow(p)
    }
}

/// A power `x^(n/d)` with `n`, `d` odd positive integers, `n > d`: the
/// sign-preserving `x^(2q-1)` of (24), (31) and (32).
///
/// Paper: "2q - 1 = q1/q2 ... q1 > q2 are odd numbers" below (24).
/// Because `n` and `d` are odd, `x^(n/d)` is real and odd for negative `x`:
/// `x^(n/d) = sign(x) |x|^(n/d)`. The paper's `5/3` uses a fast path
/// `x * cbrt(x)^2`.
///
/// ```
/// use mecanum_control::math::OddPower;
/// let p = OddPower::PAPER;
/// assert!((p.apply(8.0_f64) - 32.0).abs() < 1e-12);
/// assert!((p.apply(-8.0_f64) + 32.0).abs() < 1e-12);
/// ```
///
/// In a scenario file it is the pair `[q1, q2]`, e.g. `power = [5, 3]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(from = "[u32; 2]", into = "[u32; 2]")
)]
// `repr(C)`: the C ABI (`mecanum-ffi`) passes this type as it is.
#[repr(C)]
pub struct OddPower {
    /// Numerator `q1` (odd, > denominator).
    pub numerator: u32,
    /// Denominator `q2` (odd, >= 1).
    pub denominator: u32,
}

impl From<[u32; 2]> for OddPower {
    fn from([numerator, denominator]: [u32; 2]) -> Self {
        OddPower {
            numerator,
            denominator,
        }
    }
}

impl From<OddPower> for [u32; 2] {
    fn from(p: OddPower) -> Self {
        [p.numerator, p.denominator]
    }
}

impl OddPower {
    /// The paper's `2q - 1 = 5/3` (Table 1), i.e. `q = 4/3`.
    pub const PAPER: OddPower = OddPower {
        numerator: 5,
        denominator: 3,
    };

    /// The exponent `2q - 1` as a float.
    #[inline]
    pub fn exponent(&self) -> f64 {
        self.numerator as f64 / self.denominator as f64
    }

    /// `q` itself, `q = (exponent + 1) / 2`.
    pub fn q(&self) -> f64 {
        0.5 * (self.exponent() + 1.0)
    }

    /// Checks that both are odd and `numerator > denominator >= 1`.
    pub fn validate(&self) -> Result<(), crate::ParameterError> {
        if self.numerator % 2 == 1 && self.denominator % 2 == 1 && self.numerator > self.denominator
        {
            Ok(())
        } else {
            Err(crate::ParameterError::OddPower {
                numerator: self.numerator,
                denominator: self.denominator,
            })
        }
    }

    /// `sign(x) |x|^(n/d)`.
    #[inline]
    pub fn apply<R: Real>(&self, x: R) -> R {
        if self.numerator == 5 && self.denominator == 3 {
            x.pow_five_thirds()
        } else {
            sig(x, R::of(self.exponent()))
        }
    }
}

/// Clamps `x` to `[-limit, limit]`: per-wheel torque saturation.
#[inline]
pub fn saturate<R: Real>(x: R, limit: R) -> R {
    if x > limit {
        limit
    } else if x < -limit {
        -limit
    } else {
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pow_odd_is_odd_and_matches_powf() {
        for i in -200..=200 {
            let x = i as f64 * 0.173;
            let p = OddPower::PAPER.apply(x);
            assert_eq!(p, -OddPower::PAPER.apply(-x));
            let reference = sign(x) * libm::pow(x.abs(), 5.0 / 3.0);
            assert!((p - reference).abs() <= 1e-14 * reference.abs().max(1.0));
        }
        let seven_fifths = OddPower {
            numerator: 7,
            denominator: 5,
        };
        assert!((seven_fifths.apply(-32.0_f64) + 128.0).abs() < 1e-10);
    }

    #[test]
    fn odd_power_validation() {
        assert!(OddPower::PAPER.validate().is_ok());
        assert!(
            OddPower {
                numerator: 4,
                denominator: 3
            }
            .validate()
            .is_err()
        );
        assert!(
            OddPower {
                numerator: 3,
                denominator: 5
            }
            .validate()
            .is_err()
        );
        assert!(
            OddPower {
                numerator: 3,
                denominator: 3
            }
            .validate()
            .is_err()
        );
    }

    #[test]
    fn saturation_clamps() {
        assert_eq!(saturate(13.0, 12.0), 12.0);
        assert_eq!(saturate(-13.0, 12.0), -12.0);
        assert_eq!(saturate(1.5, 12.0), 1.5);
    }
}
