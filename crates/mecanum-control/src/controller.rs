//! The controller interface: a controller is a dynamic system.
//!
//! A controller has an internal state (a caller-owned `[f64]` of length
//! [`Controller::state_dimension`]), an output map giving its command from
//! `(t, state, reference, measurement)`, and a state derivative. The runner can
//! integrate plant and controller jointly (RK4, "continuous") or advance the
//! controller with forward Euler at a sample rate ("sampled") with one
//! implementation of each controller.

use nalgebra::Vector3;

use crate::real::Real;
use crate::{ControlError, ReferenceSample};

/// What the controller measures: pose `q = (x, y, theta)` and velocity `qdot`
/// in the world frame (m, m, rad; m/s, m/s, rad/s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement<R: Real = f64> {
    /// `q = (x1, x2, x3)`.
    pub pose: Vector3<R>,
    /// `qdot = (x4, x5, x6)`.
    pub velocity: Vector3<R>,
}

impl<R: Real> Measurement<R> {
    /// The same measurement in another float type (rounded to nearest).
    pub fn cast<S: Real>(&self) -> Measurement<S> {
        Measurement {
            pose: self.pose.map(|v| S::of(v.to_f64())),
            velocity: self.velocity.map(|v| S::of(v.to_f64())),
        }
    }

    /// Fails if any entry is NaN or infinite.
    pub fn check_finite(&self) -> Result<(), ControlError> {
        // Without branches or an iterator chain: six tests, one branch
        // (the chain's `try_fold` stays a call where this is not inlined).
        let mut finite = true;
        for i in 0..3 {
            finite &= self.pose[i].is_finite() & self.velocity[i].is_finite();
        }
        if finite {
            Ok(())
        } else {
            Err(ControlError::NonFinite {
                what: "measurement",
            })
        }
    }
}

/// What one entry of a controller's state vector is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StateEntry {
    /// What the quantity is, e.g. `"xhat (observer velocity, axis)"`.
    pub name: &'static str,
    /// Which one of its kind.
    pub index: StateIndex,
}

/// The index of a [`StateEntry`] within its kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StateIndex {
    /// An axis: 0 = x, 1 = y, 2 = theta.
    Axis(usize),
    /// A fuzzy rule.
    Rule(usize),
    /// Any other index.
    Entry(usize),
}

impl core::fmt::Display for StateEntry {
    /// `xhat (observer velocity, axis) y`, `thetahat_4 (x fuzzy weight, rule) 17`.
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self.index {
            StateIndex::Axis(i) => write!(
                f,
                "{} {}",
                self.name,
                crate::error::AXIS_NAMES.get(i).copied().unwrap_or("?")
            ),
            StateIndex::Rule(i) | StateIndex::Entry(i) => write!(f, "{} {i}", self.name),
        }
    }
}

/// The result of one output evaluation, kept for the state derivative.
///
/// A small value type (`Copy`): the sampled-data runner holds the latest one
/// between samples (zero-order hold).
pub trait ControlEvaluation<R: Real = f64>: Copy {
    /// The 3-D command `taubar = (taubar_4, taubar_5, taubar_6)` of the design
    /// model (18), m/s^2 and rad/s^2. The runner maps it to wheel torques by (17).
    fn command(&self) -> Vector3<R>;
    /// The observer's disturbance estimate `dhat`.
    fn disturbance_estimate(&self) -> Vector3<R>;
    /// The funnel the controller enforced at this evaluation, beside the one
    /// prescribed, if it can widen its funnel ([`crate::FxafcGs`]). `None`
    /// (the default) for controllers whose funnel, if any, is the prescribed one.
    fn funnel(&self) -> Option<FunnelSample<R>> {
        None
    }
    /// The command split into the terms of the control law, which add up
    /// to [`ControlEvaluation::command`]: for analyses of where a signal
    /// goes (the noise gains of `mecanum check`). The default is the whole
    /// command as one term.
    fn terms(&self) -> crate::CommandTerms {
        crate::CommandTerms::whole(self.command().map(R::to_f64))
    }
}

/// The prescribed funnel `eta_i(t)` and the funnel `rho_i(t) >= eta_i(t)` a
/// controller actually enforced, per axis (m, m, rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FunnelSample<R: Real = f64> {
    /// `eta_i(t)`, the prescribed funnel (8).
    pub prescribed: Vector3<R>,
    /// `rho_i(t)`, the funnel enforced (`|e_i| < rho_i`).
    pub actual: Vector3<R>,
}

/// A trajectory-tracking controller as a dynamic system.
pub trait Controller<R: Real = f64> {
    /// Output data reused by [`Controller::state_derivative`].
    type Evaluation: ControlEvaluation<R>;

    /// Length of the controller's state vector.
    fn state_dimension(&self) -> usize;

    /// What state entry `index` is, for error messages: e.g. the y-axis
    /// disturbance estimate is `StateEntry { name: "dhat (observer
    /// disturbance, axis)", index: StateIndex::Axis(1) }`.
    fn state_entry(&self, index: usize) -> StateEntry {
        StateEntry {
            name: "state",
            index: StateIndex::Entry(index),
        }
    }

    /// Writes the initial state for a run starting at `t0`.
    fn initialize(
        &self,
        t0: f64,
        reference: &ReferenceSample<R>,
        measurement: &Measurement<R>,
        state: &mut [R],
    ) -> Result<(), ControlError>;

    /// The output map: command and cached intermediates at `(t, state)`.
    fn evaluate(
        &self,
        t: f64,
        state: &[R],
        reference: &ReferenceSample<R>,
        measurement: &Measurement<R>,
    ) -> Result<Self::Evaluation, ControlError>;

    /// The state derivative, given the evaluation at the same `(t, state)` and
    /// the input the wheels actually received mapped back to the design model
    /// (`taubar_applied = R J M^-1 tau_sat`).
    fn state_derivative(
        &self,
        t: f64,
        state: &[R],
        evaluation: &Self::Evaluation,
        measurement: &Measurement<R>,
        applied_input: &Vector3<R>,
        state_derivative: &mut [R],
    );
}

/// A borrowed controller is a controller (the simulator's sampled-data
/// runner holds its controller by reference in a
/// [`crate::sampled::SampledController`]).
impl<R: Real, T: Controller<R> + ?Sized> Controller<R> for &T {
    type Evaluation = T::Evaluation;

    #[inline]
    fn state_dimension(&self) -> usize {
        (**self).state_dimension()
    }

    fn state_entry(&self, index: usize) -> StateEntry {
        (**self).state_entry(index)
    }

    #[inline]
    fn initialize(
        &self,
        t0: f64,
        reference: &ReferenceSample<R>,
        measurement: &Measurement<R>,
        state: &mut [R],
    ) -> Result<(), ControlError> {
        (**self).initialize(t0, reference, measurement, state)
    }

    #[inline]
    fn evaluate(
        &self,
        t: f64,
        state: &[R],
        reference: &ReferenceSample<R>,
        measurement: &Measurement<R>,
    ) -> Result<Self::Evaluation, ControlError> {
        (**self).evaluate(t, state, reference, measurement)
    }

    #[inline]
    fn state_derivative(
        &self,
        t: f64,
        state: &[R],
        evaluation: &Self::Evaluation,
        measurement: &Measurement<R>,
        applied_input: &Vector3<R>,
        state_derivative: &mut [R],
    ) {
        (**self).state_derivative(
            t,
            state,
            evaluation,
            measurement,
            applied_input,
            state_derivative,
        )
    }
}

/// The [`Configurable::Single`] of a controller written for `f64` alone: a
/// type without values, so no `f32` twin can be asked of it.
#[derive(Clone, Copy, Debug)]
pub enum NoSingle {}

impl ControlEvaluation<f32> for NoSingle {
    fn command(&self) -> Vector3<f32> {
        match *self {}
    }
    fn disturbance_estimate(&self) -> Vector3<f32> {
        match *self {}
    }
}

impl Controller<f32> for NoSingle {
    type Evaluation = NoSingle;
    fn state_dimension(&self) -> usize {
        match *self {}
    }
    fn initialize(
        &self,
        _: f64,
        _: &ReferenceSample<f32>,
        _: &Measurement<f32>,
        _: &mut [f32],
    ) -> Result<(), ControlError> {
        match *self {}
    }
    fn evaluate(
        &self,
        _: f64,
        _: &[f32],
        _: &ReferenceSample<f32>,
        _: &Measurement<f32>,
    ) -> Result<NoSingle, ControlError> {
        match *self {}
    }
    fn state_derivative(
        &self,
        _: f64,
        _: &[f32],
        _: &NoSingle,
        _: &Measurement<f32>,
        _: &Vector3<f32>,
        _: &mut [f32],
    ) {
        match *self {}
    }
}

/// An evaluation in `R` seen in `f64`: what a simulator in `f64` records
/// of a controller computing in `f32` (every `f32` value is exact in `f64`).
#[derive(Clone, Copy, Debug)]
pub struct WideEvaluation<E, R>(pub E, core::marker::PhantomData<R>);

impl<E, R> WideEvaluation<E, R> {
    /// Wraps `evaluation`.
    pub fn new(evaluation: E) -> Self {
        WideEvaluation(evaluation, core::marker::PhantomData)
    }
}

impl<R: Real, E: ControlEvaluation<R>> ControlEvaluation for WideEvaluation<E, R> {
    #[inline]
    fn command(&self) -> Vector3<f64> {
        self.0.command().map(R::to_f64)
    }
    #[inline]
    fn disturbance_estimate(&self) -> Vector3<f64> {
        self.0.disturbance_estimate().map(R::to_f64)
    }
    #[inline]
    fn funnel(&self) -> Option<FunnelSample> {
        self.0.funnel().map(|f| FunnelSample {
            prescribed: f.prescribed.map(R::to_f64),
            actual: f.actual.map(R::to_f64),
        })
    }
    fn terms(&self) -> crate::CommandTerms {
        self.0.terms()
    }
}

/// A controller built from one parameter table: the table a scenario file
/// names `[controllers.<name>]` (with the `serde` feature, the table's type
/// derives `Deserialize`), and the one place its parameters are checked.
///
/// The controller registry ([`crate::for_each_controller`]) names a type
/// implementing this trait for each controller a scenario can run.
pub trait Configurable: Controller + Sized {
    /// The parameter table.
    type Parameters: Clone + core::fmt::Debug + PartialEq;
    /// The same controller computing in `f32` ([`crate::real`]), or
    /// [`NoSingle`] for a controller written for `f64` alone.
    type Single: Controller<f32>;

    /// Builds the controller on the nominal robot `model`, checking every
    /// parameter; an error names the part of the table at fault.
    fn from_parameters(
        parameters: &Self::Parameters,
        model: &crate::RobotModel,
    ) -> Result<Self, crate::error::LocatedParameterError>;

    /// The same controller computing in `f32`, its parameters as checked
    /// (default none: a controller written for `f64` alone).
    fn single(&self) -> Option<Self::Single> {
        None
    }

    /// What the table asks the controller to compute in (`precision`;
    /// default `f64`, for a table without the key).
    fn precision(parameters: &Self::Parameters) -> crate::real::Precision {
        let _ = parameters;
        crate::real::Precision::F64
    }

    /// The prescribed funnel (8) the table asks for, if the controller has
    /// one (default none): the funnel that scores every controller of a scenario.
    fn prescribed_funnel(parameters: &Self::Parameters) -> Option<crate::PrescribedPerformance> {
        let _ = parameters;
        None
    }
}

/// The controller's state equation at one sample, with the measurement and
/// the evaluation held: what forward Euler advances over `Ts` in a
/// sampled-data loop (the simulator's, and the C ABI's step).
pub struct HeldController<'a, C: Controller<R>, R: Real = f64> {
    /// The controller.
    pub controller: &'a C,
    /// Its evaluation at the sample.
    pub evaluation: &'a C::Evaluation,
    /// The measurement it evaluated.
    pub measurement: &'a Measurement<R>,
    /// `taubar_applied` of the command sent at the sample.
    pub applied_input: &'a Vector3<R>,
}

impl<R: Real, C: Controller<R>> crate::integrate::OdeSystem<R> for HeldController<'_, C, R> {
    type Error = core::convert::Infallible;

    #[inline]
    fn derivative(
        &mut self,
        t: f64,
        x: &[R],
        dx: &mut [R],
    ) -> Result<(), core::convert::Infallible> {
        self.controller.state_derivative(
            t,
            x,
            self.evaluation,
            self.measurement,
            self.applied_input,
            dx,
        );
        Ok(())
    }
}
