//! STSMC: the observer-based super-twisting sliding-mode baseline (the paper's
//! reference \[40\]), as reconstructed in docs/model.md §7.
//!
//! The paper prints only the gains (`K1 = 2, K2 = 0.1, lambda = 2, beta1 = 20,
//! beta2 = 100`); the law below is the project's reconstruction on the design
//! model (18) with the nominal drift `F0(theta) qdot` evaluated with `D0`:
//!
//! ```text
//! s_i      = edot_i + lambda e_i,     edot_i = x_j - xdot_id
//! taubar_j = xddot_id - lambda edot_i - (F0(theta) qdot)_i - dhat_j
//!            - K1 sig^(1/2)(s_i) + nu_i,          nu_i' = -K2 sign(s_i)
//! linear ESO: xhat_j' = (F0 qdot)_i + taubar_j + dhat_j + beta1 (x_j - xhat_j)
//!             dhat_j' = beta2 (x_j - xhat_j)
//! ```
//!
//! State layout: `[nu (3) | xhat (3) | dhat (3)]`, `nu(0) = 0`, `sign(0) = 0`.

use nalgebra::{Vector3, Vector4};

use crate::controller::{
    Configurable, ControlEvaluation, Controller, Measurement, StateEntry, StateIndex,
};
use crate::error::{LocatedParameterError, require_positive};
use crate::math::sign;
use crate::observer::{ExtendedStateObserver, LinearEso, Observer, ObserverInput};
use crate::real::Real;
use crate::{ControlError, ParameterError, ReferenceSample, RobotModel};

/// STSMC gains (Table 1).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
// `repr(C)`: the C ABI (`mecanum-ffi`) passes this type as it is.
#[repr(C)]
pub struct StsmcGains {
    /// `K1`: gain of `sig^(1/2)(s)` (2).
    pub k1: f64,
    /// `K2`: gain of the integrated `sign(s)` (0.1).
    pub k2: f64,
    /// `lambda`: slope of the sliding surface, 1/s (2).
    pub lambda: f64,
}

impl StsmcGains {
    /// Table 1's STSMC gains.
    pub const PAPER: StsmcGains = StsmcGains {
        k1: 2.0,
        k2: 0.1,
        lambda: 2.0,
    };

    /// Checks `K1 > 0`, `K2 >= 0`, `lambda > 0`.
    pub fn validate(&self) -> Result<(), ParameterError> {
        require_positive("k1", self.k1)?;
        crate::error::require_non_negative("k2", self.k2)?;
        require_positive("lambda", self.lambda)
    }
}

/// The parameter table of STSMC: everything [`Stsmc::new`] takes besides
/// the robot model (the scenario's `[robot]`), as a scenario file's
/// `[controllers.stsmc]` writes it. See `docs/model.md`, "STSMC".
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct StsmcParameters {
    /// The gains.
    pub gains: StsmcGains,
    /// `D0`: the friction STSMC assumes per wheel, N m s/rad.
    pub nominal_friction: [f64; 4],
    /// The observer (the paper's: linear, `beta = 20, 100`).
    pub observer: Observer,
    /// Which input the observer is fed (default `applied`).
    #[cfg_attr(feature = "serde", serde(default))]
    pub observer_input: ObserverInput,
    /// A complementary pose filter in place of the measured pose
    /// ([`crate::PoseFilter`]; default none).
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub pose_filter: Option<crate::PoseFilter>,
    /// Which velocity the law reads: the measured one (default) or the
    /// observer's estimate `xhat`.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "crate::LawVelocity::is_measured")
    )]
    pub law_velocity: crate::LawVelocity,
    /// What the controller computes in: `"f64"` (default) or `"f32"`, as a
    /// microcontroller's FPU would ([`crate::real::Precision`]; needs a
    /// `[sampling]` table).
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "crate::real::Precision::is_default")
    )]
    pub precision: crate::real::Precision,
}

impl Configurable for Stsmc {
    type Parameters = StsmcParameters;
    type Single = Stsmc<Observer, f32>;

    fn from_parameters(
        p: &StsmcParameters,
        model: &RobotModel,
    ) -> Result<Self, LocatedParameterError> {
        let stsmc = Stsmc::new(
            p.gains,
            p.observer,
            p.observer_input,
            *model,
            Vector4::from(p.nominal_friction),
        )?;
        Ok(Stsmc {
            inputs: crate::LawInputs::new(p.pose_filter, p.law_velocity)?,
            ..stsmc
        })
    }

    fn single(&self) -> Option<Self::Single> {
        Some(self.with_precision())
    }

    fn precision(p: &StsmcParameters) -> crate::real::Precision {
        p.precision
    }
}

/// The STSMC baseline with its ESO, computing in `R` ([`Real`]; its
/// nominal model in `R` too, [`Stsmc::with_precision`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stsmc<O: ExtendedStateObserver = Observer, R: Real = f64> {
    gains: StsmcGains,
    observer: O,
    observer_input: ObserverInput,
    model: RobotModel<R>,
    nominal_friction: Vector4<R>,
    inputs: crate::LawInputs,
}

/// The paper's nominal friction for STSMC, `D0 = diag(0.3, 0.4, 0.35, 0.45)`
/// (the printed "diag([0, 3, 0.4, 0.35, 0, 45])" is a typo, docs/model.md §7).
pub const PAPER_NOMINAL_FRICTION: [f64; 4] = [0.3, 0.4, 0.35, 0.45];

/// The evaluation of STSMC at one `(t, state)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StsmcEvaluation<R: Real = f64> {
    /// `taubar`.
    pub command: Vector3<R>,
    /// `dhat`.
    pub disturbance_estimate: Vector3<R>,
    /// The sliding variable `s`.
    pub sliding: Vector3<R>,
    /// The nominal drift `F0(theta) qdot`.
    pub nominal_drift: Vector3<R>,
    /// `xddot_id - lambda edot_i`, the feedforward and the surface's slope.
    pub feedforward: Vector3<R>,
    /// `K1 sig^(1/2)(s_i)`, the super-twisting's proportional part.
    pub twisting: Vector3<R>,
    /// `nu_i`, its integral.
    pub integral: Vector3<R>,
}

impl<R: Real> ControlEvaluation<R> for StsmcEvaluation<R> {
    fn command(&self) -> Vector3<R> {
        self.command
    }
    fn disturbance_estimate(&self) -> Vector3<R> {
        self.disturbance_estimate
    }
    /// The five terms of the law: `taubar = (xddot_d - lambda edot) -
    /// F0 qdot - dhat - K1 sig^(1/2)(s) + nu`.
    fn terms(&self) -> crate::CommandTerms {
        let wide = |v: Vector3<R>| v.map(R::to_f64);
        crate::CommandTerms::new(&[
            ("feedforward xddot_d - lambda edot", wide(self.feedforward)),
            ("nominal drift -F0 qdot", -wide(self.nominal_drift)),
            ("observer -dhat", -wide(self.disturbance_estimate)),
            ("super-twisting -K1 sig^(1/2)(s)", -wide(self.twisting)),
            ("integral nu", wide(self.integral)),
        ])
    }
}

const NU: usize = 0;
const XHAT: usize = 3;
const DHAT: usize = 6;

impl Stsmc<Observer> {
    /// The paper's STSMC: Table 1 gains, linear ESO (20, 100), `D0` nominal.
    pub fn paper(model: RobotModel) -> Self {
        Stsmc::new(
            StsmcGains::PAPER,
            Observer::Linear(LinearEso::PAPER),
            ObserverInput::Applied,
            model,
            Vector4::from(PAPER_NOMINAL_FRICTION),
        )
        .expect("paper gains are valid")
    }
}

impl<O: ExtendedStateObserver> Stsmc<O> {
    /// Builds the controller on the nominal `model` and friction `D0`.
    pub fn new(
        gains: StsmcGains,
        observer: O,
        observer_input: ObserverInput,
        model: RobotModel,
        nominal_friction: Vector4<f64>,
    ) -> Result<Self, LocatedParameterError> {
        gains.validate().map_err(|e| e.within("gains"))?;
        for d in nominal_friction.iter() {
            crate::error::require_non_negative("nominal_friction", *d)?;
        }
        observer
            .validate()
            .map_err(|e| e.within(observer.table_key()))?;
        Ok(Stsmc {
            gains,
            observer,
            observer_input,
            model,
            nominal_friction,
            inputs: crate::LawInputs::RAW,
        })
    }
}

impl<O: ExtendedStateObserver, R: Real> Stsmc<O, R> {
    /// The same controller computing in `S`, its nominal model and friction
    /// rounded to `S` once.
    pub fn with_precision<S: Real>(self) -> Stsmc<O, S> {
        Stsmc {
            gains: self.gains,
            observer: self.observer,
            observer_input: self.observer_input,
            model: self.model.cast(),
            nominal_friction: self.nominal_friction.map(|v| S::of(v.to_f64())),
            inputs: self.inputs,
        }
    }

    /// The offset of the law inputs' states (after `[nu | xhat | dhat]`).
    const INPUTS: usize = 9;

    /// The measurement the law sees ([`crate::LawInputs::seen`]).
    #[inline]
    fn seen(&self, state: &[R], measurement: &Measurement<R>) -> Measurement<R> {
        self.inputs
            .seen(&state[Self::INPUTS..], &state[XHAT..XHAT + 3], measurement)
    }

    /// The gains.
    pub fn gains(&self) -> &StsmcGains {
        &self.gains
    }
}

impl<O: ExtendedStateObserver, R: Real> Controller<R> for Stsmc<O, R> {
    type Evaluation = StsmcEvaluation<R>;

    fn state_dimension(&self) -> usize {
        Self::INPUTS + self.inputs.states()
    }

    fn state_entry(&self, index: usize) -> StateEntry {
        let (name, axis) = match index {
            i if i < XHAT => ("nu (super-twisting integral, axis)", i - NU),
            i if i < DHAT => ("xhat (observer velocity, axis)", i - XHAT),
            i if i < Self::INPUTS => ("dhat (observer disturbance, axis)", i - DHAT),
            i => (self.inputs.state_name(), i - Self::INPUTS),
        };
        StateEntry {
            name,
            index: StateIndex::Axis(axis),
        }
    }

    fn initialize(
        &self,
        _t0: f64,
        _reference: &ReferenceSample<R>,
        measurement: &Measurement<R>,
        state: &mut [R],
    ) -> Result<(), ControlError> {
        measurement.check_finite()?;
        state.fill(R::zero()); // nu(0) = 0, dhat(0) = 0
        for i in 0..3 {
            state[XHAT + i] = measurement.velocity[i];
        }
        self.inputs
            .initialize(measurement, &mut state[Self::INPUTS..]);
        Ok(())
    }

    #[inline]
    fn evaluate(
        &self,
        _t: f64,
        state: &[R],
        reference: &ReferenceSample<R>,
        measurement: &Measurement<R>,
    ) -> Result<StsmcEvaluation<R>, ControlError> {
        measurement.check_finite()?;
        let measurement = &self.seen(state, measurement);
        let g = &self.gains;
        let e = measurement.pose - reference.pose;
        let edot = measurement.velocity - reference.velocity;
        let drift = self.model.drift(
            measurement.pose.z,
            &self.nominal_friction,
            &measurement.velocity,
        );
        let mut command = Vector3::zeros();
        let mut sliding = Vector3::zeros();
        let mut dhat = Vector3::zeros();
        let (mut feedforward, mut twisting, mut integral) =
            (Vector3::zeros(), Vector3::zeros(), Vector3::zeros());
        let (lambda, k1) = (R::of(g.lambda), R::of(g.k1));
        for i in 0..3 {
            let s = edot[i] + lambda * e[i];
            sliding[i] = s;
            dhat[i] = state[DHAT + i];
            feedforward[i] = reference.acceleration[i] - lambda * edot[i];
            twisting[i] = k1 * sign(s) * s.fabs().sqrt();
            integral[i] = state[NU + i];
            command[i] = feedforward[i] - drift[i] - dhat[i] - twisting[i] + integral[i];
        }
        if !command.iter().all(|c| c.is_finite()) {
            return Err(ControlError::NonFinite {
                what: "STSMC command",
            });
        }
        Ok(StsmcEvaluation {
            command,
            disturbance_estimate: dhat,
            sliding,
            nominal_drift: drift,
            feedforward,
            twisting,
            integral,
        })
    }

    #[inline]
    fn state_derivative(
        &self,
        _t: f64,
        state: &[R],
        ev: &StsmcEvaluation<R>,
        measurement: &Measurement<R>,
        applied_input: &Vector3<R>,
        dstate: &mut [R],
    ) {
        let input = match self.observer_input {
            ObserverInput::Applied => *applied_input,
            ObserverInput::Command => ev.command,
        };
        let observed = self.observer.derivative3(
            core::array::from_fn(|i| measurement.velocity[i] - state[XHAT + i]),
            ev.nominal_drift.into(),
            input.into(),
            core::array::from_fn(|i| state[DHAT + i]),
        );
        let k2 = R::of(self.gains.k2);
        for i in 0..3 {
            dstate[NU + i] = -k2 * sign(ev.sliding[i]);
            (dstate[XHAT + i], dstate[DHAT + i]) = observed[i];
        }
        self.inputs.derivative(
            &state[Self::INPUTS..],
            &state[XHAT..XHAT + 3],
            measurement,
            &mut dstate[Self::INPUTS..],
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Lemniscate, Reference, RobotParameters};

    #[test]
    fn on_the_reference_with_exact_drift_the_command_is_feedforward() {
        let model = RobotModel::new(RobotParameters::default()).unwrap();
        let c = Stsmc::paper(model);
        let r = Lemniscate::default().sample(3.0);
        let m = Measurement {
            pose: r.pose,
            velocity: r.velocity,
        };
        let mut s = [0.0; 9];
        c.initialize(3.0, &r, &m, &mut s).unwrap();
        let ev = c.evaluate(3.0, &s, &r, &m).unwrap();
        let drift = model.drift(
            r.pose.z,
            &Vector4::from(PAPER_NOMINAL_FRICTION),
            &r.velocity,
        );
        assert!((ev.command - (r.acceleration - drift)).norm() < 1e-12);
        let mut ds = [1.0; 9];
        c.state_derivative(3.0, &s, &ev, &m, &ev.command, &mut ds);
        assert_eq!(&ds[0..3], &[0.0, 0.0, 0.0]); // sign(0) = 0
    }
}
