//! Prescribed performance: the funnel (8) and the error transformation (20)-(21).
//!
//! ```text
//! eta(t)  = (eta0 - eta_inf) exp(-a_eta t) + eta_inf                (8)
//! z       = e / eta,   must stay in (-1, 1)
//! v       = 0.5 ln((1 + z) / (1 - z)) = atanh z                     (20)
//! sigma   = 1 / ((1 - z^2) eta)                                     (21)
//! ```

use crate::error::{ControlError, ParameterError, require_positive};
use crate::real::Real;

/// A symmetric exponential funnel `|e(t)| < eta(t)`. Paper: Eq. (8).
///
/// ```
/// use mecanum_control::PrescribedPerformance;
/// let f = PrescribedPerformance::PAPER;
/// assert_eq!(f.bound(0.0).0, 100.0);
/// assert!((f.bound(100.0).0 - 0.01).abs() < 1e-12);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
// `repr(C)`: the C ABI (`mecanum-ffi`) passes this type as it is.
#[repr(C)]
pub struct PrescribedPerformance {
    /// `eta0`: initial bound (m or rad), 100 in the paper.
    pub eta0: f64,
    /// `eta_inf`: final bound (m or rad), 0.01 in the paper.
    pub eta_inf: f64,
    /// `a_eta`: decay rate, 1/s, 1 in the paper.
    pub decay_rate: f64,
}

/// The transformed error of one axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TransformedError<R = f64> {
    /// `z = e / eta`, in `(-1, 1)`.
    pub normalised: R,
    /// `v = atanh z`. Paper: Eq. (20).
    pub transformed: R,
    /// `sigma = dv/de = 1 / ((1 - z^2) eta)`. Paper: Eq. (21).
    pub sensitivity: R,
}

impl PrescribedPerformance {
    /// The paper's funnel: `eta = (100 - 0.01) e^{-t} + 0.01`.
    pub const PAPER: PrescribedPerformance = PrescribedPerformance {
        eta0: 100.0,
        eta_inf: 0.01,
        decay_rate: 1.0,
    };

    /// Checks `eta0 > eta_inf > 0` and `a_eta > 0`.
    pub fn validate(&self) -> Result<(), ParameterError> {
        require_positive("eta_inf", self.eta_inf)?;
        require_positive("eta0", self.eta0)?;
        require_positive("decay_rate", self.decay_rate)?;
        if self.eta0 <= self.eta_inf {
            return Err(ParameterError::FunnelOrder {
                eta0: self.eta0,
                eta_inf: self.eta_inf,
            });
        }
        Ok(())
    }

    /// `(eta(t), etadot(t))`. Paper: Eq. (8).
    #[inline]
    pub fn bound(&self, t: f64) -> (f64, f64) {
        self.bound_in(t)
    }

    /// [`PrescribedPerformance::bound`] computed in `R`: the exponent
    /// `-a_eta t` is formed in `f64` (time keeps its resolution) and rounded
    /// once; for `f64` it is the same arithmetic. Paper: Eq. (8).
    #[inline]
    pub fn bound_in<R: Real>(&self, t: f64) -> (R, R) {
        let decay = R::of(self.eta0 - self.eta_inf) * R::of(-self.decay_rate * t).exp();
        (decay + R::of(self.eta_inf), -R::of(self.decay_rate) * decay) // (8)
    }

    /// Transforms an error `e` against the bound `eta`; `axis` names it in the error.
    /// Paper: Eqs. (20), (21).
    #[inline]
    pub fn transform<R: Real>(
        e: R,
        eta: R,
        axis: usize,
    ) -> Result<TransformedError<R>, ControlError> {
        Self::transform_axes([e], [eta])
            .map_err(|error| match error {
                ControlError::FunnelViolated { z, .. } => ControlError::FunnelViolated { axis, z },
                other => other,
            })
            .map(|[t]| t)
    }

    /// [`PrescribedPerformance::transform`] for `N` axes at once (axis `i`
    /// is lane `i`, and the first axis outside its funnel is the error);
    /// the `atanh` runs on lanes with libm's bits ([`crate::lane_math`]).
    /// Paper: Eqs. (20), (21).
    #[inline]
    pub fn transform_axes<R: Real, const N: usize>(
        e: [R; N],
        eta: [R; N],
    ) -> Result<[TransformedError<R>; N], ControlError> {
        let z: [R; N] = core::array::from_fn(|i| e[i] / eta[i]);
        let one = R::one();
        for (axis, &z) in z.iter().enumerate() {
            if !(z > -one && z < one) {
                if z.is_nan() {
                    return Err(ControlError::NonFinite {
                        what: "tracking error",
                    });
                }
                return Err(ControlError::FunnelViolated {
                    axis,
                    z: z.to_f64(),
                });
            }
        }
        let transformed = R::atanh_lanes(z); // (20)
        Ok(core::array::from_fn(|i| TransformedError {
            normalised: z[i],
            transformed: transformed[i],
            sensitivity: one / (z[i].one_minus_square() * eta[i]), // (21)
        }))
    }

    /// The error that a transformed value `v` stands for: `e = eta tanh v`.
    pub fn inverse(v: f64, eta: f64) -> f64 {
        eta * libm::tanh(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The relative error, in units of f32's epsilon, of an f32 value
    /// against the exact value of the same f32 arguments (computed in f64).
    fn f32_ulps(got: f32, exact: f64) -> f64 {
        (got as f64 - exact).abs() / (exact.abs() * f32::EPSILON as f64)
    }

    #[test]
    fn f32_transform_keeps_its_accuracy_up_to_the_funnel_s_boundary() {
        // z = 1 - k 2^-24: the last 2^20 f32 values below 1, where 1 - z^2
        // cancels. atanh and the sensitivity (21) stay within 2 ulp of the
        // exact values of the same z; the naive 1 - z z would not.
        let eta = 0.01_f32;
        let (mut worst_v, mut worst_sigma, mut worst_naive) = (0.0_f64, 0.0_f64, 0.0_f64);
        let mut k = 1_u32;
        while k < 1 << 20 {
            let z = 1.0 - k as f32 * 2f32.powi(-24);
            let t = PrescribedPerformance::transform(z * eta, eta, 0).unwrap();
            let zz = (z * eta / eta) as f64; // the z the transform saw
            worst_v = worst_v.max(f32_ulps(t.transformed, libm::atanh(zz)));
            let sigma = 1.0 / ((1.0 - zz * zz) * eta as f64);
            worst_sigma = worst_sigma.max(f32_ulps(t.sensitivity, sigma));
            let naive = 1.0 / ((1.0 - (zz as f32) * (zz as f32)) * eta);
            worst_naive = worst_naive.max(f32_ulps(naive, sigma));
            k = k * 3 / 2 + 1;
        }
        assert!(worst_v <= 2.0, "atanh: {worst_v} ulp");
        assert!(worst_sigma <= 3.0, "sigma: {worst_sigma} ulp");
        assert!(
            worst_naive > 100.0,
            "the naive form should lose accuracy: {worst_naive} ulp"
        );
        // At the boundary itself the transform refuses, as in f64.
        assert!(PrescribedPerformance::transform(eta, eta, 1).is_err());
    }

    #[test]
    fn f32_funnel_is_finite_and_ends_at_eta_inf_for_any_time() {
        // (8) in f32: the exponent -a_eta t is formed in f64 and rounded once,
        // exp underflows to 0 past t = 104 s, and eta is then eta_inf
        // exactly: the 1/eta and etadot/eta terms of (24) stay bounded by
        // 1/eta_inf and a_eta.
        let f = PrescribedPerformance::PAPER;
        for t in [0.0, 1e-3, 1.0, 10.0, 50.0, 103.0, 104.0, 1e3, 1e6, 1e9] {
            let (eta, eta_dot) = f.bound_in::<f32>(t);
            let (eta64, eta_dot64) = f.bound(t);
            assert!(
                eta.is_finite() && eta >= 0.01 && eta_dot <= 0.0,
                "{t}: {eta}, {eta_dot}"
            );
            assert!(f32_ulps(eta, eta64) <= 2.0, "{t}: {eta} vs {eta64}");
            assert!(
                (eta_dot as f64 - eta_dot64).abs()
                    <= 2.0 * f32::EPSILON as f64 * eta64.max(1e-30) * 100.0
            );
            assert!((eta_dot / eta).abs() <= 1.0 + 1e-6);
        }
        assert_eq!(f.bound_in::<f32>(1e4), (0.01, 0.0));
    }

    #[test]
    fn axes_at_once_equal_each_axis_alone_and_name_the_first_violation() {
        let eta = [1.0, 0.37, 5.0];
        for k in 0..5000 {
            let e = [
                libm::sin(k as f64 * 0.013) * 0.999,
                libm::cos(k as f64 * 0.029) * 0.36,
                (k as f64 - 2500.0) * 1.9e-3,
            ];
            let together = PrescribedPerformance::transform_axes(e, eta).unwrap();
            for i in 0..3 {
                let alone = PrescribedPerformance::transform(e[i], eta[i], i).unwrap();
                assert_eq!(
                    together[i].transformed.to_bits(),
                    alone.transformed.to_bits()
                );
                assert_eq!(
                    together[i].sensitivity.to_bits(),
                    alone.sensitivity.to_bits()
                );
                assert_eq!(
                    together[i].transformed.to_bits(),
                    libm::atanh(e[i] / eta[i]).to_bits()
                );
            }
        }
        assert!(matches!(
            PrescribedPerformance::transform_axes([0.1, 2.0, -9.0], eta),
            Err(ControlError::FunnelViolated { axis: 1, .. })
        ));
        assert!(matches!(
            PrescribedPerformance::transform(2.0, 1.0, 2),
            Err(ControlError::FunnelViolated { axis: 2, z }) if z == 2.0
        ));
    }

    #[test]
    fn leaving_the_funnel_is_an_error() {
        assert!(matches!(
            PrescribedPerformance::transform(1.0, 1.0, 2),
            Err(ControlError::FunnelViolated { axis: 2, .. })
        ));
        assert!(PrescribedPerformance::transform(-2.0, 1.0, 0).is_err());
        assert!(PrescribedPerformance::transform(f64::NAN, 1.0, 0).is_err());
    }

    #[test]
    fn validation() {
        assert!(PrescribedPerformance::PAPER.validate().is_ok());
        let bad = PrescribedPerformance {
            eta0: 0.01,
            eta_inf: 0.01,
            decay_rate: 1.0,
        };
        assert!(matches!(
            bad.validate(),
            Err(ParameterError::FunnelOrder { .. })
        ));
        let bad = PrescribedPerformance {
            eta0: 1.0,
            eta_inf: 0.0,
            decay_rate: 1.0,
        };
        assert!(bad.validate().is_err());
    }

    #[test]
    fn bound_derivative_matches_finite_difference() {
        let f = PrescribedPerformance::PAPER;
        for t in [0.0, 0.5, 3.0, 10.0] {
            let h = 1e-6;
            let fd = (f.bound(t + h).0 - f.bound(t - h).0) / (2.0 * h);
            assert!((fd - f.bound(t).1).abs() < 1e-5 * fd.abs().max(1e-3));
        }
    }

    proptest! {
        #![proptest_config(crate::test_seed::seeded())]

        #[test]
        fn round_trip(z in -0.999..0.999f64, eta in 0.01..100.0f64) {
            let e = z * eta;
            let t = PrescribedPerformance::transform(e, eta, 0).unwrap();
            prop_assert!((PrescribedPerformance::inverse(t.transformed, eta) - e).abs() < 1e-9 * eta);
            // sigma is dv/de
            let h = 1e-7 * eta;
            if (e + h).abs() < 0.9999 * eta && (e - h).abs() < 0.9999 * eta {
                let a = PrescribedPerformance::transform(e + h, eta, 0).unwrap().transformed;
                let b = PrescribedPerformance::transform(e - h, eta, 0).unwrap().transformed;
                let fd = (a - b) / (2.0 * h);
                prop_assert!((fd - t.sensitivity).abs() < 1e-4 * t.sensitivity);
            }
        }
    }
}
