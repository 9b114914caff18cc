//! The float type a controller computes in: [`f64`], the default and what
//! every result of the simulator is computed in, or [`f32`], what a
//! microcontroller's FPU computes in one instruction (a Cortex-M4F has a
//! single-precision FPU only: there, every `f64` operation is a library call).
//!
//! The controllers, observers, the fuzzy basis, the funnel, the pose filter,
//! the robot model and the sampled controller are generic over `R:` [`Real`]
//! with `R = f64` by default, so `Fxafc` is `Fxafc<f64>`. A controller in
//! `f32` is built from the same parameter tables (which stay `f64`: they are
//! the scenario files' schema and the C ABI's structs) and its coefficients
//! are rounded to `f32` where they are used. Time stays `f64` everywhere, so
//! the clock never loses resolution; only products such as `a_eta t` are
//! rounded, after they are formed.
//!
//! Every `f64` function here is the one the code called before it was
//! generic (`libm`'s, and the lane and wide loops with libm's bits), so the
//! `f64` results are the same bit for bit. The `f32` functions are `libm`'s
//! single-precision ports of the same msun code (errors below 1 ulp), but for
//! `x^(5/3)` and `sin`/`cos`, whose libm versions compute in `f64` inside
//! ([`crate::elementary`]).
//! Two formulas differ between the types where `f32` would lose accuracy
//! ([`Real::one_minus_square`], [`Real::square_over`]); docs/model.md §16
//! gives what `f32` does to the funnel and the fractional powers.
//!
//! ```
//! use mecanum_control::real::Real;
//! assert_eq!(<f32 as Real>::of(0.1), 0.1_f32);
//! assert_eq!(Real::exp(0.5_f64), libm::exp(0.5));
//! assert_eq!(<f32 as Real>::NAME, "f32");
//! ```

use core::fmt::Debug;

use nalgebra::{ClosedAddAssign, ClosedDivAssign, ClosedMulAssign, ClosedSubAssign, Scalar};

/// What a controller computes in, as a scenario's `[controllers.<name>]`
/// `precision` names it: `"f64"` (the default) or `"f32"`, the controller
/// as a microcontroller's single-precision FPU runs it (the simulator then
/// runs it sampled, with the plant in `f64`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "lowercase")
)]
pub enum Precision {
    /// `f64` throughout (the default; every shipped result).
    #[default]
    F64,
    /// `f32` in the controller: its state, law, observer and input map (17).
    F32,
}

impl Precision {
    /// True for the default, `f64` (a table leaves it out).
    pub fn is_default(&self) -> bool {
        *self == Precision::F64
    }

    /// `"f64"` or `"f32"`.
    pub fn name(&self) -> &'static str {
        match self {
            Precision::F64 => <f64 as Real>::NAME,
            Precision::F32 => <f32 as Real>::NAME,
        }
    }
}

/// `values` as `f64`s if `R` is `f64` (the loops with a wide copy for
/// `f64` take it; `f32` runs the plain loop).
#[inline(always)]
pub(crate) fn as_f64<R: Real>(values: &[R]) -> Option<&[f64]> {
    if core::any::TypeId::of::<R>() == core::any::TypeId::of::<f64>() {
        // SAFETY: R is f64: the same type, so the same layout and values.
        Some(unsafe { core::slice::from_raw_parts(values.as_ptr().cast(), values.len()) })
    } else {
        None
    }
}

/// [`as_f64`] for a slice written to.
#[inline(always)]
pub(crate) fn as_f64_mut<R: Real>(values: &mut [R]) -> Option<&mut [f64]> {
    if core::any::TypeId::of::<R>() == core::any::TypeId::of::<f64>() {
        // SAFETY: R is f64, as above; the borrow is the caller's.
        Some(unsafe { core::slice::from_raw_parts_mut(values.as_mut_ptr().cast(), values.len()) })
    } else {
        None
    }
}

mod sealed {
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for f64 {}
}

/// `f32` or `f64`: the arithmetic and the elementary functions a
/// controller needs (sealed: only these two).
pub trait Real:
    Scalar
    + Copy
    + Default
    + PartialOrd
    + Debug
    + ClosedAddAssign
    + ClosedSubAssign
    + ClosedMulAssign
    + ClosedDivAssign
    + core::ops::Neg<Output = Self>
    + num_traits::Zero
    + num_traits::One
    + Send
    + Sync
    + sealed::Sealed
    + 'static
{
    /// The name in scenario files and messages: `"f64"` or `"f32"`.
    const NAME: &'static str;
    /// Positive infinity.
    const INFINITY: Self;
    /// The distance from 1 to the next value.
    const EPSILON: Self;
    /// `ln` of the largest finite value: `exp` overflows above it.
    const LN_MAX: f64;

    /// `x` rounded to this type (to nearest; the identity for `f64`).
    fn of(x: f64) -> Self;
    /// The value as an `f64` (exact).
    fn to_f64(self) -> f64;

    /// `|x|`.
    fn fabs(self) -> Self;
    /// `e^x`.
    fn exp(self) -> Self;
    /// `x^y`.
    fn pow(self, y: Self) -> Self;
    /// The square root.
    fn sqrt(self) -> Self;
    /// `(sin x, cos x)`.
    fn sincos(self) -> (Self, Self);
    /// The nearest integer, half away from zero.
    fn round(self) -> Self;
    /// The larger of two values; a NaN loses.
    fn max(self, other: Self) -> Self;
    /// The smaller of two values; a NaN loses.
    fn min(self, other: Self) -> Self;
    /// Whether the value is neither infinite nor NaN.
    fn is_finite(self) -> bool;
    /// Whether the value is NaN.
    fn is_nan(self) -> bool;

    /// `1 - z^2`, the funnel's `1 - z^2` of (21) near `|z| = 1`: `f64` keeps
    /// its historic `1 - z z`; `f32` takes `(1 - z)(1 + z)`, where `1 - z` is
    /// exact for `z` in `[1/2, 1]`, so the result keeps its relative accuracy
    /// (within 1 ulp; `1 - z z` in `f32` is off by up to 724 ulp, 9e-5, on
    /// the last 2^20 values below 1: docs/model.md §16).
    fn one_minus_square(self) -> Self;
    /// `x^2 / a`, the FXESO's `|xt|^mu2 = (|xt|^mu1)^2 / |xt|`: `f64` keeps
    /// its historic `x x / a`; `f32` takes `x (x / a)`, which does not
    /// underflow where the result is a normal number (`x x` does for
    /// `|xt| < 1e-24`, and `sig^mu2` would then be 0).
    fn square_over(self, a: Self) -> Self;
    /// `x^(5/3)`, sign-preserving ([`crate::elementary::pow_five_thirds`] for `f64`).
    fn pow_five_thirds(self) -> Self;
    /// `exp` on `N` values at once ([`crate::lane_math::exp_lanes`] for `f64`).
    fn exp_lanes<const N: usize>(x: [Self; N]) -> [Self; N];
    /// `log` on `N` values at once.
    fn ln_lanes<const N: usize>(x: [Self; N]) -> [Self; N];
    /// `tanh` on `N` values at once.
    fn tanh_lanes<const N: usize>(x: [Self; N]) -> [Self; N];
    /// `atanh` on `N` values at once.
    fn atanh_lanes<const N: usize>(x: [Self; N]) -> [Self; N];
}

/// The methods both types have under the same names, forwarded.
macro_rules! forwarded {
    ($t:ty) => {
        const INFINITY: $t = <$t>::INFINITY;
        const EPSILON: $t = <$t>::EPSILON;

        #[inline(always)]
        fn max(self, other: $t) -> $t {
            <$t>::max(self, other)
        }
        #[inline(always)]
        fn min(self, other: $t) -> $t {
            <$t>::min(self, other)
        }
        #[inline(always)]
        fn is_finite(self) -> bool {
            <$t>::is_finite(self)
        }
        #[inline(always)]
        fn is_nan(self) -> bool {
            <$t>::is_nan(self)
        }
    };
}

impl Real for f64 {
    const NAME: &'static str = "f64";
    const LN_MAX: f64 = 709.782712893384;
    forwarded!(f64);

    #[inline(always)]
    fn of(x: f64) -> f64 {
        x
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn fabs(self) -> f64 {
        libm::fabs(self)
    }
    #[inline(always)]
    fn exp(self) -> f64 {
        libm::exp(self)
    }
    #[inline(always)]
    fn pow(self, y: f64) -> f64 {
        libm::pow(self, y)
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        libm::sqrt(self)
    }
    #[inline(always)]
    fn sincos(self) -> (f64, f64) {
        libm::sincos(self)
    }
    #[inline(always)]
    fn round(self) -> f64 {
        libm::round(self)
    }
    #[inline(always)]
    fn one_minus_square(self) -> f64 {
        1.0 - self * self
    }
    #[inline(always)]
    fn square_over(self, a: f64) -> f64 {
        self * self / a
    }
    #[inline(always)]
    fn pow_five_thirds(self) -> f64 {
        crate::elementary::pow_five_thirds(self)
    }
    #[inline(always)]
    fn exp_lanes<const N: usize>(x: [f64; N]) -> [f64; N] {
        crate::lane_math::exp_lanes(x)
    }
    #[inline(always)]
    fn ln_lanes<const N: usize>(x: [f64; N]) -> [f64; N] {
        crate::lane_math::ln_lanes(x)
    }
    #[inline(always)]
    fn tanh_lanes<const N: usize>(x: [f64; N]) -> [f64; N] {
        crate::lane_math::tanh_lanes(x)
    }
    #[inline(always)]
    fn atanh_lanes<const N: usize>(x: [f64; N]) -> [f64; N] {
        crate::lane_math::atanh_lanes(x)
    }
}

impl Real for f32 {
    const NAME: &'static str = "f32";
    const LN_MAX: f64 = 88.72283905206835;
    forwarded!(f32);

    #[inline(always)]
    fn of(x: f64) -> f32 {
        x as f32
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }
    #[inline(always)]
    fn fabs(self) -> f32 {
        libm::fabsf(self)
    }
    #[inline(always)]
    fn exp(self) -> f32 {
        libm::expf(self)
    }
    #[inline(always)]
    fn pow(self, y: f32) -> f32 {
        libm::powf(self, y)
    }
    #[inline(always)]
    fn sqrt(self) -> f32 {
        libm::sqrtf(self)
    }
    #[inline(always)]
    fn sincos(self) -> (f32, f32) {
        crate::elementary::sincos_f32(self)
    }
    #[inline(always)]
    fn round(self) -> f32 {
        libm::roundf(self)
    }
    #[inline(always)]
    fn one_minus_square(self) -> f32 {
        (1.0 - self) * (1.0 + self)
    }
    #[inline(always)]
    fn square_over(self, a: f32) -> f32 {
        self * (self / a)
    }
    /// [`crate::elementary::pow_five_thirds_f32`]: the `f64` path's Newton steps
    /// in single precision (libm's `cbrtf` computes in `f64`: on an M4F,
    /// every step of it is a library call).
    #[inline(always)]
    fn pow_five_thirds(self) -> f32 {
        crate::elementary::pow_five_thirds_f32(self)
    }
    #[inline(always)]
    fn exp_lanes<const N: usize>(x: [f32; N]) -> [f32; N] {
        x.map(libm::expf)
    }
    #[inline(always)]
    fn ln_lanes<const N: usize>(x: [f32; N]) -> [f32; N] {
        x.map(libm::logf)
    }
    #[inline(always)]
    fn tanh_lanes<const N: usize>(x: [f32; N]) -> [f32; N] {
        x.map(libm::tanhf)
    }
    #[inline(always)]
    fn atanh_lanes<const N: usize>(x: [f32; N]) -> [f32; N] {
        x.map(libm::atanhf)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn f32_five_thirds_is_within_three_ulp_of_the_f64_power() {
        // Where x^(5/3) is a normal f32 (1e-20^(5/3) = 2e-34).
        let mut x = 1e-20_f32;
        while x < 1e20 {
            for v in [x, -x, x * 1.7] {
                let exact = crate::elementary::pow_five_thirds(v as f64);
                let got = Real::pow_five_thirds(v) as f64;
                let ulp = f32::EPSILON as f64 * exact.abs();
                assert!((got - exact).abs() <= 3.0 * ulp, "{v}: {got} vs {exact}");
            }
            x *= 3.7;
        }
        assert_eq!(Real::pow_five_thirds(0.0_f32), 0.0);
    }

    #[test]
    fn f64_functions_are_libm_s() {
        for i in -50..50 {
            let x = i as f64 * 0.0371;
            assert_eq!(Real::exp(x).to_bits(), libm::exp(x).to_bits());
            assert_eq!(
                Real::pow(x.abs(), 0.3).to_bits(),
                libm::pow(x.abs(), 0.3).to_bits()
            );
            assert_eq!(Real::sincos(x), libm::sincos(x));
            assert_eq!(<f64 as Real>::exp_lanes([x; 4]), [libm::exp(x); 4]);
        }
    }
}
