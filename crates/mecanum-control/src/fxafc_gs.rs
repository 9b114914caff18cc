//! FXAFC-GS: FXAFC-G that keeps a hard funnel under the torque limit.
//!
//! The paper's guarantee (the transformed error of (20) stays bounded, so
//! `|e_i| < eta_i(t)`) assumes the command (31) reaches the robot. With the
//! wheel torque limit it does not: a funnel that closes faster than the
//! limited torque can move the robot is left, and the run ends. FXAFC-GS is
//! FXAFC-G with three additions (docs/model.md §11), in the spirit of the
//! input-constrained funnel controllers (a boundary that widens only while
//! the drive saturates and returns to the prescribed shape when it does not)
//! and of the auxiliary anti-windup systems of backstepping under input
//! saturation:
//!
//! ```text
//! Delta    = taubar_applied - taubar          (0 unless a wheel saturates)
//! zeta_i'  = -c zeta_i + Delta_i                                       (S1)
//! (32) driven by e_j - zeta_j instead of e_j; (31) keeps e_j           (S2)
//! rho_i    = eta_i(t) + w_i+,   w+ = max(w, 0)                         (S3)
//! r(w)     = -l w+ - k sqrt(w+)            (finite-time return)        (S4)
//! rho_i    = max(rho_i, |e_i| / z_on)      while s > 1/2 (the hold)    (S5)
//! w_i'     = max(r(w_i), g (rho_i - eta_i - w_i+))  while the hold binds,
//!          = r(w_i) otherwise
//! s'       = c (1{saturated} - s)          (saturation memory)         (S6)
//! ```
//!
//! and (24) evaluated against `rho_i, rhodot_i = etadot_i + r(w_i)` in place
//! of `eta_i, etadot_i`.
//!
//! What it buys: while the drive has saturated recently (`s > 1/2`),
//! `|e_i| / rho_i <= z_on < 1` by construction, at every evaluation and
//! however little torque there is, and `w` follows the held funnel so that it
//! is still there when the memory lets go. Once the hold stops binding, the
//! funnel returns to the prescribed one by (S4), exactly and in finite time:
//! a widening `w` vanishes within `(2/l) ln(1 + l sqrt(w)/k)`. When the limit
//! never binds, `Delta = 0`, so `zeta = w = s = 0` for ever and FXAFC-GS
//! computes FXAFC-G's command bit for bit.
//!
//! State layout: `[FXAFC-G's state | zeta (3) | w (3) | s (1)]`.

use nalgebra::Vector3;

use crate::controller::{
    Configurable, ControlEvaluation, Controller, FunnelSample, Measurement, StateEntry, StateIndex,
};
use crate::error::{LocatedParameterError, require_positive};
use crate::fuzzy::FuzzyBasis;
use crate::fxafc::{FunnelBounds, Fxafc, FxafcEvaluation, FxafcGains, FxafcParameters};
use crate::observer::{ExtendedStateObserver, Fxeso, Observer, ObserverInput};
use crate::real::Real;
use crate::{ControlError, ParameterError, PrescribedPerformance, ReferenceSample};

/// The parameters of FXAFC-GS's saturation awareness, (S1)-(S6).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct SaturationAwareness {
    /// `z_on`: while the drive has saturated recently, the funnel is held
    /// at `|e_i| / z_on` at least (S5), in (0, 1) (0.8).
    pub activation: f64,
    /// `l`: linear rate of the funnel's return to the prescribed one (S4), 1/s (1).
    pub return_rate: f64,
    /// `k`: square-root gain of the return (S4), which makes it finite-time,
    /// (m or rad)^(1/2)/s (0.5).
    pub return_gain: f64,
    /// `c`: decay rate of the anti-windup state (S1) and of the saturation
    /// memory (S6), 1/s (10).
    pub compensation_rate: f64,
    /// `g`: rate at which the widening `w` follows the held funnel (S5), 1/s (100).
    pub hold_rate: f64,
}

impl SaturationAwareness {
    /// The project defaults (no paper prints them).
    pub const DEFAULT: SaturationAwareness = SaturationAwareness {
        activation: 0.8,
        return_rate: 1.0,
        return_gain: 0.5,
        compensation_rate: 10.0,
        hold_rate: 100.0,
    };

    /// Checks `0 < z_on < 1` and `l, k, c > 0`.
    pub fn validate(&self) -> Result<(), ParameterError> {
        if !(self.activation > 0.0 && self.activation < 1.0) {
            return Err(ParameterError::OutsideInterval {
                name: "activation",
                value: self.activation,
                low: 0.0,
                high: 1.0,
            });
        }
        require_positive("return_rate", self.return_rate)?;
        require_positive("return_gain", self.return_gain)?;
        require_positive("compensation_rate", self.compensation_rate)?;
        require_positive("hold_rate", self.hold_rate)
    }

    /// The return rate `r(w)` of (S4): 0 at and below `w = 0`.
    #[inline]
    pub fn return_rate_at<R: Real>(&self, w: R) -> R {
        if w > R::zero() {
            -R::of(self.return_rate) * w - R::of(self.return_gain) * w.sqrt()
        } else {
            R::zero()
        }
    }

    /// The longest time a widening `w` needs to vanish under (S4) alone:
    /// `(2/l) ln(1 + l sqrt(w)/k)` (with `u = sqrt(w)`, (S4) is
    /// `u' = -(l/2) u - k/2`).
    pub fn return_time(&self, w: f64) -> f64 {
        if w > 0.0 {
            2.0 / self.return_rate
                * libm::log1p(self.return_rate * libm::sqrt(w) / self.return_gain)
        } else {
            0.0
        }
    }
}

impl Default for SaturationAwareness {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// A relative difference between `taubar_applied` and `taubar` above which
/// the drive counts as saturated: far above the rounding of the round trip
/// `taubar -> tau (17) -> taubar_applied` (about 1e-15), far below any
/// torque clipped at a real limit.
const SATURATION_TOLERANCE: f64 = 1e-9;

/// FXAFC-GS: FXAFC-G with an anti-windup state and a funnel that widens
/// only while the drive saturates (module docs, docs/model.md §11).
///
/// ```
/// use mecanum_control::{Controller, FxafcGs, Lemniscate, Measurement, Reference};
/// use mecanum_control::nalgebra::Vector3;
///
/// let c = FxafcGs::paper();
/// let mut state = vec![0.0; c.state_dimension()];
/// let m = Measurement { pose: Vector3::zeros(), velocity: Vector3::zeros() };
/// let r = Lemniscate::default().sample(0.0);
/// c.initialize(0.0, &r, &m, &mut state).unwrap();
/// let ev = c.evaluate(0.0, &state, &r, &m).unwrap();
/// // Nothing has saturated yet: the funnel enforced is the prescribed one.
/// assert_eq!(ev.funnel.actual, ev.funnel.prescribed);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FxafcGs<O: ExtendedStateObserver = Observer, R: Real = f64> {
    inner: Fxafc<O, R>,
    awareness: SaturationAwareness,
}

/// The evaluation of FXAFC-GS at one `(t, state)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FxafcGsEvaluation<R: Real = f64> {
    /// FXAFC-G's evaluation against the widened funnel, with the compensated
    /// velocity error (S2).
    pub inner: FxafcEvaluation<R>,
    /// `eta_i(t)` and `rho_i(t)`.
    pub funnel: FunnelSample<R>,
    /// `etadot_i(t)`.
    pub prescribed_rate: Vector3<R>,
    /// `z_i = e_i / rho_i`.
    pub normalised_error: Vector3<R>,
    /// `r(w_i)` of (S4).
    pub return_rate: Vector3<R>,
    /// True if the saturation memory is on (`s > 1/2`): the funnel is held
    /// at `|e_i| / z_on` at least.
    pub holding: bool,
}

impl<R: Real> ControlEvaluation<R> for FxafcGsEvaluation<R> {
    #[inline]
    fn command(&self) -> Vector3<R> {
        self.inner.command
    }
    #[inline]
    fn disturbance_estimate(&self) -> Vector3<R> {
        self.inner.disturbance_estimate
    }
    #[inline]
    fn funnel(&self) -> Option<FunnelSample<R>> {
        Some(self.funnel)
    }
    fn terms(&self) -> crate::CommandTerms {
        self.inner.terms()
    }
}

impl FxafcGs<Observer> {
    /// FXAFC-GS with the paper's FXAFC-G (Table 1 gains, the paper's funnel,
    /// FXESO, 81 rules) and the default [`SaturationAwareness`].
    pub fn paper() -> Self {
        FxafcGs::new(
            FxafcGains::PAPER_FXAFC_G,
            [PrescribedPerformance::PAPER; 3],
            FuzzyBasis::default(),
            Observer::FixedTime(Fxeso::default()),
            ObserverInput::Applied,
            SaturationAwareness::DEFAULT,
        )
        .expect("paper gains are valid")
    }
}

impl Configurable for FxafcGs {
    type Parameters = FxafcParameters;
    type Single = FxafcGs<Observer, f32>;

    /// The FXAFC-G of the table with its `saturation` awareness (default
    /// [`SaturationAwareness::DEFAULT`]); the `funnel` is required.
    fn from_parameters(
        p: &FxafcParameters,
        _model: &crate::RobotModel,
    ) -> Result<Self, LocatedParameterError> {
        let Some(funnel) = p.funnel else {
            return Err(ParameterError::TableRule {
                name: "funnel",
                message: "FXAFC-GS needs a `funnel` table: the funnel it keeps",
            }
            .into());
        };
        let gs = FxafcGs::new(
            p.gains,
            [funnel; 3],
            p.fuzzy.unwrap_or_default(),
            p.observer,
            p.observer_input,
            p.saturation.unwrap_or_default(),
        )?;
        Ok(FxafcGs {
            inner: gs
                .inner
                .with_law_inputs(crate::LawInputs::new(p.pose_filter, p.law_velocity)?),
            ..gs
        })
    }

    fn single(&self) -> Option<Self::Single> {
        Some(self.with_precision())
    }

    fn precision(p: &FxafcParameters) -> crate::real::Precision {
        p.precision
    }

    fn prescribed_funnel(p: &FxafcParameters) -> Option<PrescribedPerformance> {
        p.funnel
    }
}

impl<O: ExtendedStateObserver> FxafcGs<O> {
    /// Builds the controller; checks every parameter and returns the first problem.
    pub fn new(
        gains: FxafcGains,
        funnel: [PrescribedPerformance; 3],
        basis: FuzzyBasis,
        observer: O,
        observer_input: ObserverInput,
        awareness: SaturationAwareness,
    ) -> Result<Self, LocatedParameterError> {
        awareness.validate().map_err(|e| e.within("saturation"))?;
        Ok(FxafcGs {
            inner: Fxafc::new(gains, Some(funnel), basis, observer, observer_input)?,
            awareness,
        })
    }
}

impl<O: ExtendedStateObserver, R: Real> FxafcGs<O, R> {
    /// The same controller computing in `S` ([`Fxafc::with_precision`]).
    pub fn with_precision<S: Real>(self) -> FxafcGs<O, S> {
        FxafcGs {
            inner: self.inner.with_precision(),
            awareness: self.awareness,
        }
    }

    /// The FXAFC-G inside.
    pub fn inner(&self) -> &Fxafc<O, R> {
        &self.inner
    }

    /// The saturation-awareness parameters.
    pub fn awareness(&self) -> &SaturationAwareness {
        &self.awareness
    }

    /// Offset of `zeta` in the state.
    fn zeta_offset(&self) -> usize {
        self.inner.state_dimension()
    }

    /// Offset of `w` in the state.
    fn widening_offset(&self) -> usize {
        self.inner.state_dimension() + 3
    }

    /// Offset of the saturation memory `s` in the state.
    fn memory_offset(&self) -> usize {
        self.inner.state_dimension() + 6
    }
}

impl<O: ExtendedStateObserver, R: Real> Controller<R> for FxafcGs<O, R> {
    type Evaluation = FxafcGsEvaluation<R>;

    fn state_dimension(&self) -> usize {
        self.inner.state_dimension() + 7
    }

    fn state_entry(&self, index: usize) -> StateEntry {
        let (zeta, widening) = (self.zeta_offset(), self.widening_offset());
        match index {
            i if i < zeta => self.inner.state_entry(i),
            i if i < widening => StateEntry {
                name: "zeta (anti-windup state, axis)",
                index: StateIndex::Axis(i - zeta),
            },
            i if i < self.memory_offset() => StateEntry {
                name: "w (funnel widening, axis)",
                index: StateIndex::Axis(i - widening),
            },
            i => StateEntry {
                name: "s (saturation memory)",
                index: StateIndex::Entry(i - self.memory_offset()),
            },
        }
    }

    fn initialize(
        &self,
        t0: f64,
        reference: &ReferenceSample<R>,
        measurement: &Measurement<R>,
        state: &mut [R],
    ) -> Result<(), ControlError> {
        let n = self.inner.state_dimension();
        self.inner
            .initialize(t0, reference, measurement, &mut state[..n])?;
        state[n..].fill(R::zero()); // zeta(0) = 0, w(0) = 0: the prescribed funnel
        Ok(())
    }

    #[inline]
    fn evaluate(
        &self,
        t: f64,
        state: &[R],
        reference: &ReferenceSample<R>,
        measurement: &Measurement<R>,
    ) -> Result<FxafcGsEvaluation<R>, ControlError> {
        let prescribed = self
            .inner
            .prescribed_bounds(t)
            .expect("FxafcGs::new gives the inner controller a funnel");
        let (zo, wo) = (self.zeta_offset(), self.widening_offset());
        let holding = state[self.memory_offset()] > R::of(0.5);
        // The error the law sees (the pose filter's, if it has one).
        let e = self.inner.seen(&state[..zo], measurement).pose - reference.pose;
        let mut bounds: FunnelBounds<R> = [(R::zero(), R::zero()); 3];
        let activation = R::of(self.awareness.activation);
        let mut funnel = FunnelSample {
            prescribed: Vector3::zeros(),
            actual: Vector3::zeros(),
        };
        let (mut prescribed_rate, mut return_rate) = (Vector3::zeros(), Vector3::zeros());
        for i in 0..3 {
            let (eta, eta_dot) = prescribed[i];
            let w = state[wo + i].max(R::zero());
            return_rate[i] = self.awareness.return_rate_at(w);
            let mut rho = eta + w; // (S3)
            if holding {
                rho = rho.max(e[i].fabs() / activation); // (S5)
            }
            bounds[i] = (rho, eta_dot + return_rate[i]); // (S4)
            funnel.prescribed[i] = eta;
            funnel.actual[i] = bounds[i].0;
            prescribed_rate[i] = eta_dot;
        }
        let zeta = Vector3::new(state[zo], state[zo + 1], state[zo + 2]);
        let inner = self.inner.evaluate_with(
            &state[..zo],
            reference,
            measurement,
            Some(&bounds),
            &zeta, // (S2)
        )?;
        Ok(FxafcGsEvaluation {
            inner,
            funnel,
            prescribed_rate,
            normalised_error: e.component_div(&funnel.actual),
            return_rate,
            holding,
        })
    }

    #[inline]
    fn state_derivative(
        &self,
        t: f64,
        state: &[R],
        ev: &FxafcGsEvaluation<R>,
        measurement: &Measurement<R>,
        applied_input: &Vector3<R>,
        dstate: &mut [R],
    ) {
        let (zo, wo) = (self.zeta_offset(), self.widening_offset());
        self.inner.state_derivative(
            t,
            &state[..zo],
            &ev.inner,
            measurement,
            applied_input,
            &mut dstate[..zo],
        );
        let command = ev.inner.command;
        let excess = applied_input - command;
        // In f32 the round trip through the input map (17) differs from the
        // command by a few ulp: the tolerance is at least 1000 ulp.
        let tolerance = R::of(SATURATION_TOLERANCE).max(R::of(1e3) * R::EPSILON);
        let one = R::one();
        let saturated = (0..3).any(|i| excess[i].fabs() > tolerance * (one + command[i].fabs()));
        let a = &self.awareness;
        let (compensation_rate, hold_rate) = (R::of(a.compensation_rate), R::of(a.hold_rate));
        let mo = self.memory_offset();
        let indicator = if saturated { one } else { R::zero() };
        dstate[mo] = compensation_rate * (indicator - state[mo]); // (S6)
        for i in 0..3 {
            let delta = if saturated { excess[i] } else { R::zero() };
            dstate[zo + i] = -compensation_rate * state[zo + i] + delta; // (S1)
            let mut rate = ev.return_rate[i]; // (S4)
            let w = state[wo + i].max(R::zero());
            let held = ev.funnel.actual[i] - ev.funnel.prescribed[i];
            if ev.holding && held > w {
                // (S5): w follows the held funnel, so that it is still there
                // when the memory lets go.
                rate = rate.max(hold_rate * (held - w));
            }
            dstate[wo + i] = rate;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Lemniscate, Reference};

    fn at_rest() -> Measurement {
        Measurement {
            pose: Vector3::zeros(),
            velocity: Vector3::zeros(),
        }
    }

    /// FXAFC-G's state, then zeta (3), w (3), s (1).
    const N: usize = 252 + 7;
    const ZETA: usize = 252;
    const W: usize = 255;
    const S: usize = 258;

    #[test]
    fn unsaturated_it_is_fxafc_g_bit_for_bit() {
        let gs = FxafcGs::paper();
        let g = Fxafc::paper_fxafc_g();
        assert_eq!(gs.state_dimension(), N);
        let r = Lemniscate::default().sample(0.3);
        let m = Measurement {
            pose: Vector3::new(0.1, -0.2, 0.05),
            velocity: Vector3::new(0.3, 0.1, -0.2),
        };
        let n = g.state_dimension();
        let mut sg = [0.0; 252];
        let mut sgs = [0.0; N];
        g.initialize(0.3, &r, &m, &mut sg).unwrap();
        gs.initialize(0.3, &r, &m, &mut sgs).unwrap();
        assert_eq!(&sg[..], &sgs[..n]);
        let eg = g.evaluate(0.3, &sg, &r, &m).unwrap();
        let egs = gs.evaluate(0.3, &sgs, &r, &m).unwrap();
        assert_eq!(eg, egs.inner);
        let (mut dg, mut dgs) = ([0.0; 252], [0.0; N]);
        g.state_derivative(0.3, &sg, &eg, &m, &eg.command, &mut dg);
        gs.state_derivative(0.3, &sgs, &egs, &m, &egs.inner.command, &mut dgs);
        assert_eq!(&dg[..], &dgs[..n]);
        assert!(dgs[n..].iter().all(|&d| d == 0.0));
        assert_eq!(egs.funnel.actual, egs.funnel.prescribed);
        // The round trip through (17) rounds, far below the tolerance.
        let rounded = egs.inner.command * (1.0 + 1e-14);
        gs.state_derivative(0.3, &sgs, &egs, &m, &rounded, &mut dgs);
        assert!(dgs[n..].iter().all(|&d| d == 0.0));
    }

    #[test]
    fn saturation_switches_the_memory_on_and_the_memory_holds_the_funnel() {
        let gs = FxafcGs::paper();
        let t = 5.0;
        let r = Lemniscate::default().sample(t);
        let eta = PrescribedPerformance::PAPER.bound(t).0;
        // Axis y at |e| = 0.9 eta: beyond z_on = 0.8 of the prescribed funnel.
        let m = Measurement {
            pose: r.pose + Vector3::new(0.0, 0.9 * eta, 0.0),
            velocity: r.velocity,
        };
        let mut s = [0.0; N];
        gs.initialize(0.0, &Lemniscate::default().sample(0.0), &at_rest(), &mut s)
            .unwrap();
        let ev = gs.evaluate(t, &s, &r, &m).unwrap();
        assert!(!ev.holding);
        assert_eq!(ev.funnel.actual, ev.funnel.prescribed);
        // A clipped command: (S1) integrates the excess, (S6) the indicator.
        let clipped = ev.inner.command * 0.5;
        let mut ds = [0.0; N];
        gs.state_derivative(t, &s, &ev, &m, &clipped, &mut ds);
        assert_eq!(ds[ZETA + 1], clipped[1] - ev.inner.command[1]);
        assert_eq!(ds[S], SaturationAwareness::DEFAULT.compensation_rate);
        assert!(ds[W..W + 3].iter().all(|&d| d == 0.0), "no hold yet");
        // With the memory on, the funnel is held at |e| / z_on at least and
        // w follows it.
        s[S] = 1.0;
        let ev = gs.evaluate(t, &s, &r, &m).unwrap();
        assert!(ev.holding);
        let held = 0.9 * eta / 0.8;
        assert!((ev.funnel.actual[1] - held).abs() < 1e-12 * held);
        assert!((ev.normalised_error[1] - 0.8).abs() < 1e-12);
        assert_eq!(ev.funnel.actual[0], eta, "axis x is inside: not held");
        gs.state_derivative(t, &s, &ev, &m, &clipped, &mut ds);
        let g = SaturationAwareness::DEFAULT.hold_rate;
        assert!((ds[W + 1] - g * (held - eta)).abs() < 1e-9);
        assert_eq!(ds[W], 0.0);
    }

    #[test]
    fn the_widening_returns_exactly_within_its_bound() {
        let a = SaturationAwareness::DEFAULT;
        let w0 = 2.0;
        let bound = a.return_time(w0);
        let dt = 1e-4;
        let (mut w, mut t) = (w0, 0.0);
        while w > 0.0 {
            // RK4 of (S4) alone.
            let k1 = a.return_rate_at(w);
            let k2 = a.return_rate_at(w + 0.5 * dt * k1);
            let k3 = a.return_rate_at(w + 0.5 * dt * k2);
            let k4 = a.return_rate_at(w + dt * k3);
            w += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            t += dt;
        }
        assert!((t - bound).abs() < 2e-3, "returned at {t}, bound {bound}");
        assert_eq!(a.return_rate_at(w), 0.0);
    }

    #[test]
    fn bad_parameters_are_named() {
        let bad = SaturationAwareness {
            activation: 1.0,
            ..SaturationAwareness::DEFAULT
        };
        assert_eq!(bad.validate().unwrap_err().field(), Some("activation"));
        let bad = SaturationAwareness {
            return_gain: 0.0,
            ..SaturationAwareness::DEFAULT
        };
        assert_eq!(bad.validate().unwrap_err().field(), Some("return_gain"));
    }
}
