//! Extended state observers: the fixed-time ESO (33) and a linear ESO.
//!
//! Both estimate, per axis `j`, the velocity `x_j` and the lumped disturbance
//! of `xdot_j = f_j + u_j + d_j`, where the controller supplies its model
//! term `f_j` (fuzzy estimate or nominal drift) and the input `u_j`:
//!
//! ```text
//! FXESO (33):  xt = x - xhat
//!   xhat' = f + u + dhat + k4 sig^mu1(xt) + h4 sig^nu1(xt)
//!   dhat' = kd sig^mu2(xt) + hd sig^nu2(xt) + wd tanh(xt)
//! linear ESO (docs/model.md §7):
//!   xhat' = f + u + dhat + beta1 xt
//!   dhat' = beta2 xt
//! ```

use crate::ParameterError;
use crate::error::require_non_negative;
use crate::real::Real;

/// An ESO for one scalar channel `xdot = f + u + d`.
pub trait ExtendedStateObserver {
    /// `(xhat', dhat')` for the estimation error `xt = x - xhat`, the model
    /// term `f`, the input `u` and the current estimate `dhat`.
    fn derivative<R: Real>(&self, xtilde: R, model: R, input: R, dhat: R) -> (R, R);
    /// [`ExtendedStateObserver::derivative`] for the three axes at once,
    /// each axis equal to its own call (an observer may compute them in
    /// lanes; the default calls `derivative` per axis).
    #[inline]
    fn derivative3<R: Real>(
        &self,
        xtilde: [R; 3],
        model: [R; 3],
        input: [R; 3],
        dhat: [R; 3],
    ) -> [(R, R); 3] {
        core::array::from_fn(|i| self.derivative(xtilde[i], model[i], input[i], dhat[i]))
    }
    /// Checks the observer's gains.
    fn validate(&self) -> Result<(), ParameterError>;
    /// Its table's key inside a controller's table: `observer.fxeso`,
    /// `observer.linear` (default `observer`).
    fn table_key(&self) -> &'static str {
        "observer"
    }
}

/// The fixed-time extended state observer. Paper: Eq. (33), gains of Table 1.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct Fxeso {
    /// `k4`: gain on `sig^mu1`, 1/s (10).
    pub k_x: f64,
    /// `h4`: gain on `sig^nu1` (10).
    pub h_x: f64,
    /// `kd`: gain on `sig^mu2` (150).
    pub k_d: f64,
    /// `hd`: gain on `sig^nu2` (150).
    pub h_d: f64,
    /// `wd` (`omega_d`): gain on `tanh`, must exceed the bound of `ddot` (10).
    pub w_d: f64,
    /// `mu1` in (0, 1) (0.8).
    pub mu1: f64,
    /// `mu2 = 2 mu1 - 1` (0.6).
    pub mu2: f64,
    /// `nu1 > 1` (1.2).
    pub nu1: f64,
    /// `nu2 = 2 nu1 - 1` (1.4).
    pub nu2: f64,
}

impl Default for Fxeso {
    /// Table 1's gains.
    fn default() -> Self {
        Fxeso {
            k_x: 10.0,
            h_x: 10.0,
            k_d: 150.0,
            h_d: 150.0,
            w_d: 10.0,
            mu1: 0.8,
            mu2: 0.6,
            nu1: 1.2,
            nu2: 1.4,
        }
    }
}

/// Tolerance for the relations `mu2 = 2 mu1 - 1`, `nu2 = 2 nu1 - 1`.
const RELATION_TOLERANCE: f64 = 1e-9;

/// True if `second = 2 first - 1` to rounding (a few ulp), so that
/// `a^second = (a^first)^2 / a` is the same number to rounding.
#[inline]
fn related(second: f64, first: f64) -> bool {
    libm::fabs(second - (2.0 * first - 1.0)) <= 4.0 * f64::EPSILON
}

impl Fxeso {
    /// (33) for `N` independent estimation errors at once: the logarithms and
    /// exponentials run on lanes with libm's bits ([`crate::lane_math`]), so
    /// each lane equals the one-axis [`ExtendedStateObserver::derivative`]
    /// (which is this with `N = 1`).
    #[inline]
    pub fn derivative_lanes<R: Real, const N: usize>(
        &self,
        xt: [R; N],
        model: [R; N],
        input: [R; N],
        dhat: [R; N],
    ) -> [(R, R); N] {
        // One logarithm serves the four signed powers of |xt|. With the
        // relations of Lemma 5 (mu2 = 2 mu1 - 1, nu2 = 2 nu1 - 1, to rounding)
        // |xt|^mu2 = (|xt|^mu1)^2 / |xt|, and with mu1 + nu1 = 2 one
        // exponential gives both first powers: one exponential instead of four.
        // A lane with xt = 0 computes with |xt| = 1 and is set to 0 below.
        let zero = R::zero();
        let a: [R; N] = core::array::from_fn(|i| {
            if xt[i] == zero {
                R::one()
            } else {
                xt[i].fabs()
            }
        });
        let l = R::ln_lanes(a);
        // The paper's mu1 = 0.8, nu1 = 1.2 are 1 -+ delta: a^(1 -+ delta) = a / r, a r
        // with r = a^delta, one exponential for both.
        let delta = self.nu1 - 1.0;
        let (a_mu1, a_nu1): ([R; N], [R; N]) =
            if libm::fabs((1.0 - self.mu1) - delta) <= 4.0 * f64::EPSILON {
                let delta = R::of(delta);
                let r = R::exp_lanes(l.map(|l| delta * l));
                (
                    core::array::from_fn(|i| a[i] / r[i]),
                    core::array::from_fn(|i| a[i] * r[i]),
                )
            } else {
                let (mu1, nu1) = (R::of(self.mu1), R::of(self.nu1));
                (
                    R::exp_lanes(l.map(|l| mu1 * l)),
                    R::exp_lanes(l.map(|l| nu1 * l)),
                )
            };
        let a_mu2: [R; N] = if related(self.mu2, self.mu1) {
            core::array::from_fn(|i| a_mu1[i].square_over(a[i]))
        } else {
            let mu2 = R::of(self.mu2);
            R::exp_lanes(l.map(|l| mu2 * l))
        };
        let a_nu2: [R; N] = if related(self.nu2, self.nu1) {
            core::array::from_fn(|i| a_nu1[i].square_over(a[i]))
        } else {
            let nu2 = R::of(self.nu2);
            R::exp_lanes(l.map(|l| nu2 * l))
        };
        let tanh = R::tanh_lanes(xt);
        let (k_x, h_x) = (R::of(self.k_x), R::of(self.h_x));
        let (k_d, h_d, w_d) = (R::of(self.k_d), R::of(self.h_d), R::of(self.w_d));
        core::array::from_fn(|i| {
            let (p_mu1, p_nu1, p_mu2, p_nu2) = if xt[i] == zero {
                (zero, zero, zero, zero)
            } else {
                let s = crate::math::sign(xt[i]);
                (s * a_mu1[i], s * a_nu1[i], s * a_mu2[i], s * a_nu2[i])
            };
            (
                model[i] + input[i] + dhat[i] + k_x * p_mu1 + h_x * p_nu1, // (33)
                k_d * p_mu2 + h_d * p_nu2 + w_d * tanh[i],                 // (33)
            )
        })
    }
}

impl ExtendedStateObserver for Fxeso {
    #[inline]
    fn derivative<R: Real>(&self, xt: R, model: R, input: R, dhat: R) -> (R, R) {
        self.derivative_lanes([xt], [model], [input], [dhat])[0]
    }

    #[inline]
    fn derivative3<R: Real>(
        &self,
        xt: [R; 3],
        model: [R; 3],
        input: [R; 3],
        dhat: [R; 3],
    ) -> [(R, R); 3] {
        self.derivative_lanes(xt, model, input, dhat)
    }

    fn table_key(&self) -> &'static str {
        "observer.fxeso"
    }

    fn validate(&self) -> Result<(), ParameterError> {
        for (name, v) in [
            ("k_x", self.k_x),
            ("k_d", self.k_d),
            ("h_x", self.h_x),
            ("h_d", self.h_d),
        ] {
            if !v.is_finite() {
                return Err(ParameterError::NotFinite { name });
            }
        }
        // P1 = [[-k4, 1], [-kd, 0]] has characteristic polynomial s^2 + k4 s + kd:
        // Hurwitz iff k4 > 0 and kd > 0. Likewise P2 with h4, hd. The errors
        // name the fields (`k_x` for k4, `k_d` for kd, ...).
        if !(self.k_x > 0.0 && self.k_d > 0.0) {
            return Err(ParameterError::NotHurwitz {
                matrix: "P1",
                gains: ("k_x", "k_d"),
                values: (self.k_x, self.k_d),
            });
        }
        if !(self.h_x > 0.0 && self.h_d > 0.0) {
            return Err(ParameterError::NotHurwitz {
                matrix: "P2",
                gains: ("h_x", "h_d"),
                values: (self.h_x, self.h_d),
            });
        }
        require_non_negative("w_d", self.w_d)?;
        for (name, v) in [("mu1", self.mu1), ("mu2", self.mu2)] {
            if !(v > 0.0 && v < 1.0) {
                return Err(ParameterError::ExponentRange { name, value: v });
            }
        }
        for (name, v) in [("nu1", self.nu1), ("nu2", self.nu2)] {
            if !(v > 1.0 && v.is_finite()) {
                return Err(ParameterError::ExponentRange { name, value: v });
            }
        }
        if libm::fabs(self.mu2 - (2.0 * self.mu1 - 1.0)) > RELATION_TOLERANCE {
            return Err(ParameterError::ExponentRelation {
                name: "mu2",
                value: self.mu2,
                required: 2.0 * self.mu1 - 1.0,
            });
        }
        if libm::fabs(self.nu2 - (2.0 * self.nu1 - 1.0)) > RELATION_TOLERANCE {
            return Err(ParameterError::ExponentRelation {
                name: "nu2",
                value: self.nu2,
                required: 2.0 * self.nu1 - 1.0,
            });
        }
        Ok(())
    }
}

/// A linear ESO with gains `beta1 = 2 w0`, `beta2 = w0^2` (docs/model.md §7).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct LinearEso {
    /// `beta1`, 1/s (20 in the paper's STSMC).
    pub beta1: f64,
    /// `beta2`, 1/s^2 (100 in the paper's STSMC).
    pub beta2: f64,
}

impl LinearEso {
    /// The STSMC observer of the paper: `beta1 = 20`, `beta2 = 100` (`w0 = 10`).
    pub const PAPER: LinearEso = LinearEso {
        beta1: 20.0,
        beta2: 100.0,
    };

    /// Gains from an observer bandwidth `w0` (rad/s): `beta1 = 2 w0`, `beta2 = w0^2`.
    pub fn from_bandwidth(w0: f64) -> Self {
        LinearEso {
            beta1: 2.0 * w0,
            beta2: w0 * w0,
        }
    }
}

impl ExtendedStateObserver for LinearEso {
    #[inline]
    fn derivative<R: Real>(&self, xt: R, model: R, input: R, dhat: R) -> (R, R) {
        (
            model + input + dhat + R::of(self.beta1) * xt,
            R::of(self.beta2) * xt,
        )
    }

    fn table_key(&self) -> &'static str {
        "observer.linear"
    }

    fn validate(&self) -> Result<(), ParameterError> {
        // [[-beta1, 1], [-beta2, 0]] is Hurwitz iff both gains are positive.
        if !(self.beta1.is_finite() && self.beta2.is_finite()) {
            return Err(ParameterError::NotFinite {
                name: if self.beta1.is_finite() {
                    "beta2"
                } else {
                    "beta1"
                },
            });
        }
        if !(self.beta1 > 0.0 && self.beta2 > 0.0) {
            return Err(ParameterError::NotHurwitz {
                matrix: "linear ESO",
                gains: ("beta1", "beta2"),
                values: (self.beta1, self.beta2),
            });
        }
        Ok(())
    }
}

/// Either observer, chosen by configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub enum Observer {
    /// [`Fxeso`]; `[....observer.fxeso]` in a scenario file.
    #[cfg_attr(feature = "serde", serde(rename = "fxeso"))]
    FixedTime(Fxeso),
    /// [`LinearEso`]; `[....observer.linear]` in a scenario file.
    #[cfg_attr(feature = "serde", serde(rename = "linear"))]
    Linear(LinearEso),
}

impl ExtendedStateObserver for Observer {
    #[inline]
    fn derivative<R: Real>(&self, xt: R, model: R, input: R, dhat: R) -> (R, R) {
        match self {
            Observer::FixedTime(o) => o.derivative(xt, model, input, dhat),
            Observer::Linear(o) => o.derivative(xt, model, input, dhat),
        }
    }

    #[inline]
    fn derivative3<R: Real>(
        &self,
        xt: [R; 3],
        model: [R; 3],
        input: [R; 3],
        dhat: [R; 3],
    ) -> [(R, R); 3] {
        match self {
            Observer::FixedTime(o) => o.derivative3(xt, model, input, dhat),
            Observer::Linear(o) => o.derivative3(xt, model, input, dhat),
        }
    }

    fn validate(&self) -> Result<(), ParameterError> {
        match self {
            Observer::FixedTime(o) => o.validate(),
            Observer::Linear(o) => o.validate(),
        }
    }

    fn table_key(&self) -> &'static str {
        match self {
            Observer::FixedTime(o) => o.table_key(),
            Observer::Linear(o) => o.table_key(),
        }
    }
}

/// Which input the observer is fed (docs/model.md §5 and §7).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields, rename_all = "snake_case")
)]
pub enum ObserverInput {
    /// The torque the wheels received after saturation, mapped back:
    /// `taubar_applied = R J M^-1 tau_sat` (project default).
    #[default]
    Applied,
    /// The controller's own command `taubar`, before saturation.
    Command,
}

/// Which velocity the control law (31) reads (`law_velocity`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields, rename_all = "snake_case")
)]
pub enum LawVelocity {
    /// The measured velocity, as in the paper (default).
    #[default]
    Measured,
    /// The observer's estimate `xhat` (33): the measured velocity filtered
    /// through the model and the observer's gains, so velocity noise does
    /// not reach the law at once (docs/model.md §13).
    Observer,
}

impl LawVelocity {
    /// True for the default, the measured velocity (a table leaves it out).
    pub fn is_measured(&self) -> bool {
        *self == LawVelocity::Measured
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn f32_fractional_powers_are_close_to_f64_down_to_zero() {
        // (33)'s sig^mu1, sig^nu1, sig^mu2, sig^nu2 in f32 through one log and
        // one exp: within 1e-5 relative of the f64 observer on the same
        // inputs from 1e-30 to 1e3, and exactly 0 at 0.
        let o = Fxeso::default();
        let mut x = 1e-30_f64;
        while x < 1e3 {
            for xt in [x, -x] {
                let single = o.derivative(xt as f32, 0.0, 0.0, 0.0);
                let double = o.derivative(xt as f32 as f64, 0.0, 0.0, 0.0);
                for (s, d) in [(single.0, double.0), (single.1, double.1)] {
                    assert!(
                        (s as f64 - d).abs() <= 1e-5 * d.abs() + 1e-37,
                        "{xt}: {s} vs {d}"
                    );
                }
            }
            x *= 3.1;
        }
        assert_eq!(o.derivative(0.0_f32, 0.0, 0.0, 0.0), (0.0, 0.0));
    }

    /// Open-loop estimate of `d(t) = 2 + 0.5 sin(3 t)` on `xdot = u + d`.
    fn estimate_error(observer: &impl ExtendedStateObserver) -> f64 {
        let d = |t: f64| 2.0 + 0.5 * libm::sin(3.0 * t);
        let u = |t: f64| libm::cos(t);
        let (mut x, mut xhat, mut dhat) = (0.0f64, 0.0f64, 0.0f64);
        let h = 1e-4;
        let mut worst: f64 = 0.0;
        for k in 0..100_000 {
            let t = k as f64 * h;
            // RK4 on (x, xhat, dhat) jointly.
            let f = |t: f64, s: [f64; 3]| {
                let (dx, dd) = observer.derivative(s[0] - s[1], 0.0, u(t), s[2]);
                [u(t) + d(t), dx, dd]
            };
            let s = [x, xhat, dhat];
            let k1 = f(t, s);
            let add = |s: [f64; 3], k: [f64; 3], a: f64| {
                [s[0] + a * k[0], s[1] + a * k[1], s[2] + a * k[2]]
            };
            let k2 = f(t + h / 2.0, add(s, k1, h / 2.0));
            let k3 = f(t + h / 2.0, add(s, k2, h / 2.0));
            let k4 = f(t + h, add(s, k3, h));
            x += h / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]);
            xhat += h / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]);
            dhat += h / 6.0 * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]);
            if t > 5.0 {
                worst = worst.max((dhat - d(t + h)).abs());
            }
        }
        worst
    }

    #[test]
    fn fxeso_estimates_constant_plus_sinusoid() {
        let e = estimate_error(&Fxeso::default());
        assert!(e < 0.05, "FXESO worst error {e}");
    }

    /// Steady-state error amplitude of a linear ESO on `0.5 sin(3 t)`:
    /// `dhat/d = beta2 / (s^2 + beta1 s + beta2)`, so the error is `0.5 |1 - H(3j)|`.
    fn linear_eso_theory(o: &LinearEso) -> f64 {
        let w: f64 = 3.0;
        let (re, im) = (o.beta2 - w * w, o.beta1 * w);
        0.5 * libm::sqrt(w.powi(4) + im * im) / libm::sqrt(re * re + im * im)
    }

    #[test]
    fn linear_eso_estimates_constant_plus_sinusoid() {
        // The constant part is estimated exactly; the sinusoid with the
        // analytic gain and phase lag of the second-order ESO.
        for o in [LinearEso::PAPER, LinearEso::from_bandwidth(50.0)] {
            let e = estimate_error(&o);
            let theory = linear_eso_theory(&o);
            assert!((e - theory).abs() < 0.02 * theory, "{o:?}: {e} vs {theory}");
        }
    }

    #[test]
    fn squared_power_shortcut_equals_the_direct_powers() {
        let o = Fxeso::default();
        for xt in [-3.7, -1e-6, 2e-9, 0.01, 0.7, 1.0, 12.5, 1e5] {
            let (dx, dd) = o.derivative(xt, 0.3, -0.2, 0.1);
            let p = |e: f64| crate::math::sign(xt) * libm::pow(libm::fabs(xt), e);
            let want_dx = 0.3 - 0.2 + 0.1 + o.k_x * p(o.mu1) + o.h_x * p(o.nu1);
            let want_dd = o.k_d * p(o.mu2) + o.h_d * p(o.nu2) + o.w_d * libm::tanh(xt);
            assert!(
                (dx - want_dx).abs() <= 1e-13 * want_dx.abs().max(1.0),
                "{xt}: {dx} vs {want_dx}"
            );
            assert!(
                (dd - want_dd).abs() <= 1e-13 * want_dd.abs().max(1.0),
                "{xt}: {dd} vs {want_dd}"
            );
        }
    }

    #[test]
    fn three_axes_at_once_equal_each_axis_alone_bit_for_bit() {
        let unrelated = Fxeso {
            mu1: 0.7,
            mu2: 0.45,
            nu1: 1.5,
            nu2: 1.9,
            ..Fxeso::default()
        };
        let values = [
            -3.7, -1e-6, 0.0, 2e-9, 0.01, 0.7, 1.0, 12.5, 1e5, -0.0, 5e-310,
        ];
        for o in [Fxeso::default(), unrelated] {
            for (k, &a) in values.iter().enumerate() {
                let xt = [
                    a,
                    values[(k + 3) % values.len()],
                    values[(k + 7) % values.len()],
                ];
                let lanes =
                    o.derivative3(xt, [0.3_f64, -1.0, 2.0], [-0.2, 0.5, 0.0], [0.1, 0.0, -4.0]);
                for i in 0..3 {
                    let alone = o.derivative(
                        xt[i],
                        [0.3, -1.0, 2.0][i],
                        [-0.2, 0.5, 0.0][i],
                        [0.1, 0.0, -4.0][i],
                    );
                    assert_eq!(lanes[i].0.to_bits(), alone.0.to_bits(), "{xt:?} axis {i}");
                    assert_eq!(lanes[i].1.to_bits(), alone.1.to_bits(), "{xt:?} axis {i}");
                }
            }
        }
    }

    #[test]
    fn validation_catches_bad_gains() {
        assert!(Fxeso::default().validate().is_ok());
        let o = Fxeso {
            k_d: -1.0,
            ..Fxeso::default()
        };
        assert_eq!(
            o.validate(),
            Err(ParameterError::NotHurwitz {
                matrix: "P1",
                gains: ("k_x", "k_d"),
                values: (10.0, -1.0)
            })
        );
        let o = Fxeso {
            h_x: 0.0,
            ..Fxeso::default()
        };
        assert_eq!(
            o.validate(),
            Err(ParameterError::NotHurwitz {
                matrix: "P2",
                gains: ("h_x", "h_d"),
                values: (0.0, 150.0)
            })
        );
        let o = Fxeso {
            mu2: 0.5,
            ..Fxeso::default()
        };
        assert!(matches!(
            o.validate(),
            Err(ParameterError::ExponentRelation { name: "mu2", .. })
        ));
        let o = Fxeso {
            nu1: 0.9,
            ..Fxeso::default()
        };
        assert!(matches!(
            o.validate(),
            Err(ParameterError::ExponentRange { name: "nu1", .. })
        ));
        assert!(
            LinearEso {
                beta1: 0.0,
                beta2: 1.0
            }
            .validate()
            .is_err()
        );
    }
}
