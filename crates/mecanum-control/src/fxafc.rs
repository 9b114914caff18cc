//! FXAFC-G and FXAFC: the fixed-time observer-based adaptive fuzzy controller,
//! with (FXAFC-G) or without (FXAFC) the prescribed-performance transform.
//!
//! Per axis `i = 1..3` (`x, y, theta`), `j = i + 3`:
//!
//! ```text
//! e_i      = x_i - x_id
//! alpha_i  = xdot_id + e_i etadot_i/eta_i - a_i v_i - b_i v_i^(2q-1)            (24)
//! psi alphabar_i' + alphabar_i = alpha_i,   alphabar_i(0) = alpha_i(0)          (30)
//! e_j      = x_j - alpha_i
//! taubar_j = -v_i sigma_i - thetahat_j^T xi - dhat_j + alphabar_i'
//!            - a_j e_j - b_j e_j^(2q-1)                                         (31)
//! thetahat_j' = lambda_f e_j xi - gamma_f thetahat_j - kappa_f thetahat_j^(2q-1) (32)
//! ```
//!
//! with `v_i`, `sigma_i` from (20)-(21) (FXAFC-G) or `v_i = e_i`, `sigma_i = 1`
//! (FXAFC, docs/model.md §6), and `dhat_j` from the observer (33).
//!
//! State layout: `[alphabar (3) | xhat (3) | dhat (3) | thetahat_4 (R) | thetahat_5 (R) | thetahat_6 (R)]`.
//! `gamma_f` and `kappa_f` are not printed in the paper (empty cells of
//! Table 1); the project default is 0.1 for both.

use nalgebra::Vector3;

use crate::controller::{
    Configurable, ControlEvaluation, Controller, Measurement, StateEntry, StateIndex,
};
use crate::error::{LocatedParameterError, require_non_negative, require_positive};
use crate::fuzzy::{BasisValues, FuzzyBasis};
use crate::math::OddPower;
use crate::observer::{ExtendedStateObserver, Fxeso, Observer, ObserverInput};
use crate::real::{Real, as_f64, as_f64_mut};
use crate::{ControlError, ParameterError, PrescribedPerformance, ReferenceSample};

/// Gains of FXAFC-G / FXAFC (Table 1).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
// `repr(C)`: the C ABI (`mecanum-ffi`) passes this type as it is.
#[repr(C)]
pub struct FxafcGains {
    /// `a_1..a_3`: linear gain of the virtual control (24), 1/s (2; 10 for FXAFC).
    pub a_position: [f64; 3],
    /// `b_1..b_3`: gain of the odd-power term of (24) (2; 10 for FXAFC).
    pub b_position: [f64; 3],
    /// `a_4..a_6`: linear gain of the control (31), 1/s (100).
    pub a_velocity: [f64; 3],
    /// `b_4..b_6`: gain of the odd-power term of (31) (100).
    pub b_velocity: [f64; 3],
    /// `lambda_f`: adaptation rate of (32) (100); 0 switches adaptation off.
    pub lambda_f: f64,
    /// `gamma_f`: linear leakage of (32). Not printed in the paper: project default 0.1.
    pub gamma_f: f64,
    /// `kappa_f`: odd-power leakage of (32). Not printed in the paper: project default 0.1.
    pub kappa_f: f64,
    /// `psi`: time constant of the command filter (30), s (0.02).
    pub psi: f64,
    /// `2q - 1` as a ratio of odd integers (5/3).
    pub power: OddPower,
}

impl FxafcGains {
    /// Table 1's FXAFC-G gains (`gamma_f = kappa_f = 0.1` are project defaults).
    pub const PAPER_FXAFC_G: FxafcGains = FxafcGains {
        a_position: [2.0; 3],
        b_position: [2.0; 3],
        a_velocity: [100.0; 3],
        b_velocity: [100.0; 3],
        lambda_f: 100.0,
        gamma_f: 0.1,
        kappa_f: 0.1,
        psi: 0.02,
        power: OddPower::PAPER,
    };

    /// Table 1's FXAFC gains: the "(10)" entries, `a_1..3 = b_1..3 = 10`.
    pub const PAPER_FXAFC: FxafcGains = FxafcGains {
        a_position: [10.0; 3],
        b_position: [10.0; 3],
        ..FxafcGains::PAPER_FXAFC_G
    };

    /// Checks every gain: `a > 0`, `b >= 0`, `lambda_f, gamma_f, kappa_f >= 0`, `psi > 0`, `2q - 1` odd ratio.
    pub fn validate(&self) -> Result<(), ParameterError> {
        for i in 0..3 {
            require_positive("a_position", self.a_position[i])?;
            require_non_negative("b_position", self.b_position[i])?;
            require_positive("a_velocity", self.a_velocity[i])?;
            require_non_negative("b_velocity", self.b_velocity[i])?;
        }
        require_non_negative("lambda_f", self.lambda_f)?;
        require_non_negative("gamma_f", self.gamma_f)?;
        require_non_negative("kappa_f", self.kappa_f)?;
        require_positive("psi", self.psi)?;
        self.power.validate()
    }
}

/// The parameter table of FXAFC-G, FXAFC and FXAFC-GS: everything
/// [`Fxafc::new`] (or [`crate::FxafcGs::new`]) takes, as a scenario file's
/// `[controllers.fxafc-g]` (`.fxafc`, `.fxafc-gs`) writes it. Paper: Eqs.
/// (24), (30)-(33), Table 1.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct FxafcParameters {
    /// The gains.
    pub gains: FxafcGains,
    /// The funnel (8), the same on the three axes; absent = no transform (FXAFC).
    #[cfg_attr(feature = "serde", serde(default))]
    pub funnel: Option<PrescribedPerformance>,
    /// The observer (the paper's: the FXESO (33)).
    pub observer: Observer,
    /// Which input the observer is fed (default `applied`).
    #[cfg_attr(feature = "serde", serde(default))]
    pub observer_input: ObserverInput,
    /// The fuzzy sets (default 3 per input at {-1, 0, 1}, spread 1: 81 rules).
    #[cfg_attr(feature = "serde", serde(default))]
    pub fuzzy: Option<FuzzyBasis>,
    /// A complementary pose filter in place of the measured pose
    /// ([`crate::PoseFilter`]; default none: the measured pose, as in the
    /// paper).
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub pose_filter: Option<crate::PoseFilter>,
    /// Which velocity the law (31) reads: the measured one (default, the
    /// paper's) or the observer's estimate `xhat`.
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
    /// FXAFC-GS only: its saturation awareness (default
    /// [`crate::SaturationAwareness::DEFAULT`]); refused by FXAFC-G and FXAFC.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub saturation: Option<crate::SaturationAwareness>,
}

impl Configurable for Fxafc {
    type Parameters = FxafcParameters;
    type Single = Fxafc<Observer, f32>;

    /// FXAFC-G (with a `funnel`) or FXAFC (without); a `saturation` table is refused.
    fn from_parameters(
        p: &FxafcParameters,
        _model: &crate::RobotModel,
    ) -> Result<Self, LocatedParameterError> {
        if p.saturation.is_some() {
            return Err(ParameterError::TableRule {
                name: "saturation",
                message: "only [controllers.fxafc-gs] takes a `saturation` table",
            }
            .into());
        }
        Fxafc::new(
            p.gains,
            p.funnel.map(|f| [f; 3]),
            p.fuzzy.unwrap_or_default(),
            p.observer,
            p.observer_input,
        )
        .and_then(|c| Ok(c.with_law_inputs(crate::LawInputs::new(p.pose_filter, p.law_velocity)?)))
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

/// FXAFC-G (with a funnel) or FXAFC (without). Paper: Eqs. (24), (30)-(33).
///
/// It computes in `R` ([`Real`]: `f64`, the default, or `f32`); its
/// parameters are `f64` whatever `R` is ([`Fxafc::with_precision`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fxafc<O: ExtendedStateObserver = Observer, R: Real = f64> {
    gains: FxafcGains,
    funnel: Option<[PrescribedPerformance; 3]>,
    basis: FuzzyBasis,
    observer: O,
    observer_input: ObserverInput,
    rules: usize,
    inputs: crate::LawInputs,
    precision: core::marker::PhantomData<R>,
}

/// Offsets into the FXAFC state vector.
const FILTER: usize = 0;
const XHAT: usize = 3;
const DHAT: usize = 6;
const WEIGHTS: usize = 9;

/// The evaluation of FXAFC at one `(t, state)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FxafcEvaluation<R: Real = f64> {
    /// `taubar` (31).
    pub command: Vector3<R>,
    /// `dhat` from the observer state.
    pub disturbance_estimate: Vector3<R>,
    /// `e_1..e_3`.
    pub tracking_error: Vector3<R>,
    /// `e_4..e_6 = x_j - alpha_i`, less FXAFC-GS's anti-windup state if
    /// any: the error that drives the adaptation (32).
    pub velocity_error: Vector3<R>,
    /// `alpha_1..alpha_3` (24).
    pub virtual_control: Vector3<R>,
    /// `alphabar'` = `(alpha - alphabar) / psi` (30).
    pub filter_rate: Vector3<R>,
    /// `thetahat_j^T xi`, the fuzzy estimate of `f_j`.
    pub fuzzy_estimate: Vector3<R>,
    /// `v_i sigma_i` of (31): the transformed error (20) times its
    /// sensitivity (21) for FXAFC-G, `e_i` for FXAFC.
    pub transform_term: Vector3<R>,
    /// `a_j e_j + b_j e_j^(2q-1)` of (31), the velocity loop.
    pub velocity_loop: Vector3<R>,
    /// `xi` in factored form.
    pub basis: BasisValues<R>,
}

impl<R: Real> ControlEvaluation<R> for FxafcEvaluation<R> {
    fn command(&self) -> Vector3<R> {
        self.command
    }
    fn disturbance_estimate(&self) -> Vector3<R> {
        self.disturbance_estimate
    }
    /// The five terms of (31): `taubar = -v sigma - thetahat^T xi - dhat +
    /// alphabar' - (a_j e_j + b_j e_j^(2q-1))`.
    fn terms(&self) -> crate::CommandTerms {
        let wide = |v: Vector3<R>| v.map(R::to_f64);
        crate::CommandTerms::new(&[
            (
                "funnel transform -v sigma (20)-(21)",
                -wide(self.transform_term),
            ),
            ("command filter alphabar' (30)", wide(self.filter_rate)),
            (
                "velocity loop -a e_j - b e_j^(2q-1)",
                -wide(self.velocity_loop),
            ),
            ("fuzzy estimate -thetahat^T xi", -wide(self.fuzzy_estimate)),
            ("observer -dhat (33)", -wide(self.disturbance_estimate)),
        ])
    }
}

impl Fxafc<Observer> {
    /// The paper's FXAFC-G: Table 1 gains, funnel `(100 - 0.01) e^{-t} + 0.01`, FXESO, 81 rules.
    pub fn paper_fxafc_g() -> Self {
        Fxafc::new(
            FxafcGains::PAPER_FXAFC_G,
            Some([PrescribedPerformance::PAPER; 3]),
            FuzzyBasis::default(),
            Observer::FixedTime(Fxeso::default()),
            ObserverInput::Applied,
        )
        .expect("paper gains are valid")
    }

    /// The paper's FXAFC: as FXAFC-G without the transform, `a_1..3 = b_1..3 = 10`.
    pub fn paper_fxafc() -> Self {
        Fxafc::new(
            FxafcGains::PAPER_FXAFC,
            None,
            FuzzyBasis::default(),
            Observer::FixedTime(Fxeso::default()),
            ObserverInput::Applied,
        )
        .expect("paper gains are valid")
    }
}

impl<O: ExtendedStateObserver> Fxafc<O> {
    /// Builds the controller; `funnel = None` gives FXAFC. Checks every
    /// parameter (the checks of docs/model.md §5) and returns the first
    /// problem with the part of the table it is in (`gains`, `funnel`,
    /// `observer.fxeso`). It computes in `f64`: [`Fxafc::with_precision`]
    /// gives the same controller in `f32`.
    pub fn new(
        gains: FxafcGains,
        funnel: Option<[PrescribedPerformance; 3]>,
        basis: FuzzyBasis,
        observer: O,
        observer_input: ObserverInput,
    ) -> Result<Self, LocatedParameterError> {
        gains.validate().map_err(|e| e.within("gains"))?;
        if let Some(f) = &funnel {
            for axis in f {
                axis.validate().map_err(|e| e.within("funnel"))?;
            }
        }
        observer
            .validate()
            .map_err(|e| e.within(observer.table_key()))?;
        Ok(Fxafc {
            gains,
            funnel,
            basis,
            observer,
            observer_input,
            rules: basis.rule_count(),
            inputs: crate::LawInputs::RAW,
            precision: core::marker::PhantomData,
        })
    }
}

impl<O: ExtendedStateObserver, R: Real> Fxafc<O, R> {
    /// The same controller computing in `S` (its parameters, checked once,
    /// stay as they are; each is rounded to `S` where the law uses it).
    ///
    /// ```
    /// use mecanum_control::Fxafc;
    /// let single = Fxafc::paper_fxafc_g().with_precision::<f32>();
    /// assert_eq!(single.rule_count(), 81);
    /// ```
    pub fn with_precision<S: Real>(self) -> Fxafc<O, S> {
        Fxafc {
            gains: self.gains,
            funnel: self.funnel,
            basis: self.basis,
            observer: self.observer,
            observer_input: self.observer_input,
            rules: self.rules,
            inputs: self.inputs,
            precision: core::marker::PhantomData,
        }
    }

    /// The same controller reading `inputs` in place of the raw
    /// measurements. The pose filter's three states follow the fuzzy
    /// weights; the rest of the layout is unchanged.
    pub fn with_law_inputs(self, inputs: crate::LawInputs) -> Self {
        Fxafc { inputs, ..self }
    }

    /// The offset of the law inputs' states.
    fn inputs_offset(&self) -> usize {
        WEIGHTS + 3 * self.rules
    }

    /// The measurement the law sees ([`crate::LawInputs::seen`]).
    #[inline]
    pub(crate) fn seen(&self, state: &[R], measurement: &Measurement<R>) -> Measurement<R> {
        self.inputs.seen(
            &state[self.inputs_offset()..],
            &state[XHAT..XHAT + 3],
            measurement,
        )
    }

    /// The gains.
    pub fn gains(&self) -> &FxafcGains {
        &self.gains
    }

    /// The funnels, if the transform is on (FXAFC-G).
    pub fn funnel(&self) -> Option<&[PrescribedPerformance; 3]> {
        self.funnel.as_ref()
    }

    /// The fuzzy basis.
    pub fn basis(&self) -> &FuzzyBasis {
        &self.basis
    }

    /// Number of fuzzy rules `R` per axis.
    pub fn rule_count(&self) -> usize {
        self.rules
    }

    /// The adaptive weights `thetahat_j` (axis 0..3) inside a state vector.
    pub fn weights<'a>(&self, state: &'a [R], axis: usize) -> &'a [R] {
        &state[WEIGHTS + axis * self.rules..WEIGHTS + (axis + 1) * self.rules]
    }

    /// The prescribed funnel's `(eta_i(t), etadot_i(t))` per axis (8), if
    /// the transform is on. The three funnels are usually equal: (8) is
    /// evaluated once per distinct funnel.
    #[inline]
    pub fn prescribed_bounds(&self, t: f64) -> Option<FunnelBounds<R>> {
        let f = self.funnel.as_ref()?;
        let mut bounds = [(R::zero(), R::zero()); 3];
        for i in 0..3 {
            bounds[i] = if i > 0 && f[i] == f[i - 1] {
                bounds[i - 1]
            } else {
                f[i].bound_in(t)
            };
        }
        Some(bounds)
    }

    /// The virtual control `alpha` (24) and the transformed error terms
    /// `(v sigma)` against the funnel `bounds` (none: FXAFC's plain feedback).
    #[inline]
    fn virtual_control(
        &self,
        e: &Vector3<R>,
        reference: &ReferenceSample<R>,
        bounds: Option<&FunnelBounds<R>>,
    ) -> Result<(Vector3<R>, Vector3<R>), ControlError> {
        let g = &self.gains;
        let a_position = g.a_position.map(R::of);
        let b_position = g.b_position.map(R::of);
        let mut alpha = Vector3::zeros();
        let mut v_sigma = Vector3::zeros();
        let transformed = match bounds {
            Some(bounds) => Some(PrescribedPerformance::transform_axes(
                (*e).into(),
                bounds.map(|(eta, _)| eta),
            )?),
            None => None,
        };
        for i in 0..3 {
            match (bounds, &transformed) {
                (Some(bounds), Some(transformed)) => {
                    let (eta, eta_dot) = bounds[i];
                    let tr = transformed[i];
                    let v = tr.transformed;
                    alpha[i] = reference.velocity[i] + e[i] * eta_dot / eta
                        - a_position[i] * v
                        - b_position[i] * g.power.apply(v); // (24)
                    v_sigma[i] = v * tr.sensitivity;
                }
                _ => {
                    alpha[i] = reference.velocity[i]
                        - a_position[i] * e[i]
                        - b_position[i] * g.power.apply(e[i]);
                    v_sigma[i] = e[i];
                }
            }
        }
        Ok((alpha, v_sigma))
    }

    /// The output map (24), (30), (31) against the funnel `bounds` (the
    /// prescribed one for FXAFC-G, none for FXAFC, a widened one for
    /// [`crate::FxafcGs`]). The velocity error that drives the adaptation
    /// (32) is `e_j - compensation_j` (FXAFC-GS's anti-windup state; zero
    /// for FXAFC-G and FXAFC, which leaves every bit of the result
    /// unchanged); (31) uses `e_j` itself. `state` is this
    /// controller's state (the first [`Controller::state_dimension`] entries).
    #[inline]
    pub fn evaluate_with(
        &self,
        state: &[R],
        reference: &ReferenceSample<R>,
        measurement: &Measurement<R>,
        bounds: Option<&FunnelBounds<R>>,
        compensation: &Vector3<R>,
    ) -> Result<FxafcEvaluation<R>, ControlError> {
        measurement.check_finite()?;
        let measurement = &self.seen(state, measurement);
        let g = &self.gains;
        let e = measurement.pose - reference.pose;
        let (alpha, v_sigma) = self.virtual_control(&e, reference, bounds)?;
        let v = &measurement.velocity;
        let basis = self.basis.evaluate(&[measurement.pose.z, v.x, v.y, v.z]);
        let r = self.rules;
        let w = &state[WEIGHTS..WEIGHTS + 3 * r];
        let dots = basis.dot3(&w[..r], &w[r..2 * r], &w[2 * r..]);
        let mut command = Vector3::zeros();
        let mut velocity_error = Vector3::zeros();
        let mut filter_rate = Vector3::zeros();
        let mut fuzzy_estimate = Vector3::zeros();
        let mut dhat = Vector3::zeros();
        let mut velocity_loop = Vector3::zeros();
        let psi = R::of(g.psi);
        let (a_velocity, b_velocity) = (g.a_velocity.map(R::of), g.b_velocity.map(R::of));
        for i in 0..3 {
            filter_rate[i] = (alpha[i] - state[FILTER + i]) / psi; // (30)
            let ej = v[i] - alpha[i];
            velocity_error[i] = ej - compensation[i];
            fuzzy_estimate[i] = dots[i];
            dhat[i] = state[DHAT + i];
            let (linear, power) = (a_velocity[i] * ej, b_velocity[i] * g.power.apply(ej));
            command[i] =
                -v_sigma[i] - fuzzy_estimate[i] - dhat[i] + filter_rate[i] - linear - power; // (31)
            velocity_loop[i] = linear + power;
        }
        if !command.iter().all(|c| c.is_finite()) {
            return Err(ControlError::NonFinite {
                what: "FXAFC command (31)",
            });
        }
        Ok(FxafcEvaluation {
            command,
            disturbance_estimate: dhat,
            tracking_error: e,
            velocity_error,
            virtual_control: alpha,
            filter_rate,
            fuzzy_estimate,
            transform_term: v_sigma,
            velocity_loop,
            basis,
        })
    }
}

/// `(rho_i, rhodot_i)` per axis: the funnel (24) and (20)-(21) use.
pub type FunnelBounds<R = f64> = [(R, R); 3];

impl<O: ExtendedStateObserver, R: Real> Controller<R> for Fxafc<O, R> {
    type Evaluation = FxafcEvaluation<R>;

    fn state_dimension(&self) -> usize {
        WEIGHTS + 3 * self.rules + self.inputs.states()
    }

    fn state_entry(&self, index: usize) -> StateEntry {
        let axis = |name, i| StateEntry {
            name,
            index: StateIndex::Axis(i),
        };
        match index {
            i if i < XHAT => axis("alphabar (command filter, axis)", i - FILTER),
            i if i < DHAT => axis("xhat (observer velocity, axis)", i - XHAT),
            i if i < WEIGHTS => axis("dhat (observer disturbance, axis)", i - DHAT),
            i if i >= self.inputs_offset() => {
                axis(self.inputs.state_name(), i - self.inputs_offset())
            }
            i => StateEntry {
                name: match (i - WEIGHTS) / self.rules {
                    0 => "thetahat_4 (x fuzzy weight, rule)",
                    1 => "thetahat_5 (y fuzzy weight, rule)",
                    _ => "thetahat_6 (theta fuzzy weight, rule)",
                },
                index: StateIndex::Rule((i - WEIGHTS) % self.rules),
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
        measurement.check_finite()?;
        let e = measurement.pose - reference.pose;
        if let Some(f) = &self.funnel {
            for (i, axis) in f.iter().enumerate() {
                let eta = axis.bound_in::<R>(t0).0;
                if !(e[i].fabs() < eta) {
                    return Err(ControlError::FunnelViolated {
                        axis: i,
                        z: (e[i] / eta).to_f64(),
                    });
                }
            }
        }
        let bounds = self.prescribed_bounds(t0);
        let (alpha, _) = self.virtual_control(&e, reference, bounds.as_ref())?;
        state.fill(R::zero()); // thetahat(0) = 0, dhat(0) = 0
        for i in 0..3 {
            state[FILTER + i] = alpha[i]; // alphabar(0) = alpha(0)
            state[XHAT + i] = measurement.velocity[i]; // xhat(0) = measured velocity
        }
        let at = self.inputs_offset();
        self.inputs.initialize(measurement, &mut state[at..]);
        Ok(())
    }

    #[inline]
    fn evaluate(
        &self,
        t: f64,
        state: &[R],
        reference: &ReferenceSample<R>,
        measurement: &Measurement<R>,
    ) -> Result<FxafcEvaluation<R>, ControlError> {
        let bounds = self.prescribed_bounds(t);
        self.evaluate_with(
            state,
            reference,
            measurement,
            bounds.as_ref(),
            &Vector3::zeros(),
        )
    }

    #[inline]
    fn state_derivative(
        &self,
        _t: f64,
        state: &[R],
        ev: &FxafcEvaluation<R>,
        measurement: &Measurement<R>,
        applied_input: &Vector3<R>,
        dstate: &mut [R],
    ) {
        let g = &self.gains;
        let at = self.inputs_offset();
        self.inputs.derivative(
            &state[at..],
            &state[XHAT..XHAT + 3],
            measurement,
            &mut dstate[at..],
        );
        let input = match self.observer_input {
            ObserverInput::Applied => *applied_input,
            ObserverInput::Command => ev.command,
        };
        // (33), the three axes at once.
        let observed = self.observer.derivative3(
            core::array::from_fn(|i| measurement.velocity[i] - state[XHAT + i]),
            ev.fuzzy_estimate.into(),
            input.into(),
            core::array::from_fn(|i| state[DHAT + i]),
        );
        for i in 0..3 {
            dstate[FILTER + i] = ev.filter_rate[i]; // (30)
            (dstate[XHAT + i], dstate[DHAT + i]) = observed[i];
        }
        let r = self.rules;
        let weights = &state[WEIGHTS..WEIGHTS + 3 * r];
        let rates = &mut dstate[WEIGHTS..WEIGHTS + 3 * r];
        let gain = ev.velocity_error * R::of(g.lambda_f);
        let (gamma_f, kappa_f) = (R::of(g.gamma_f), R::of(g.kappa_f));
        // (32) in one pass per axis over contiguous memory (vectorises).
        let expanded = ev.basis.with_expanded(|xi| {
            for j in 0..3 {
                let w = &weights[j * r..(j + 1) * r];
                let d = &mut rates[j * r..(j + 1) * r];
                weight_rates_in(w, d, xi, gain[j], gamma_f, kappa_f, g.power);
            }
        });
        if expanded.is_none() {
            // (32), leakage part, then the adaptation part rule by rule.
            for (d, &w) in rates.iter_mut().zip(weights) {
                *d = -gamma_f * w - kappa_f * g.power.apply(w);
            }
            let (d4, rest) = rates.split_at_mut(r);
            let (d5, d6) = rest.split_at_mut(r);
            ev.basis.for_each(|k, xi| {
                d4[k] += gain[0] * xi;
                d5[k] += gain[1] * xi;
                d6[k] += gain[2] * xi;
            });
        }
    }
}

/// [`weight_rates`] (the wide copies) for `f64`, the plain loop for `f32`.
#[inline(always)]
fn weight_rates_in<R: Real>(
    weights: &[R],
    rates: &mut [R],
    xi: &[R],
    gain: R,
    gamma: R,
    kappa: R,
    power: OddPower,
) {
    if let (Some(w), Some(x)) = (as_f64(weights), as_f64(xi)) {
        if let Some(r) = as_f64_mut(rates) {
            let (gain, gamma, kappa) = (gain.to_f64(), gamma.to_f64(), kappa.to_f64());
            return weight_rates(w, r, x, gain, gamma, kappa, power);
        }
    }
    weight_rates_portable(weights, rates, xi, gain, gamma, kappa, power)
}

crate::wide_loops::multiversion!(
    /// `thetahat' = -gamma thetahat - kappa thetahat^(2q-1) + lambda_f e xi`
    /// (32) for one axis, in the widest vectors the CPU has
    /// ([`crate::wide_loops`]; every copy gives the same bits).
    fn weight_rates(
        weights: &[f64],
        rates: &mut [f64],
        xi: &[f64],
        gain: f64,
        gamma: f64,
        kappa: f64,
        power: OddPower,
    ) = weight_rates_portable
);

/// The loop of [`weight_rates`]; the 5/3 test is hoisted out of it so the
/// body has no branch.
#[inline(always)]
fn weight_rates_portable<R: Real>(
    weights: &[R],
    rates: &mut [R],
    xi: &[R],
    gain: R,
    gamma: R,
    kappa: R,
    power: OddPower,
) {
    let n = weights.len();
    let (rates, xi) = (&mut rates[..n], &xi[..n]);
    if power == OddPower::PAPER {
        let rate = |w: R, xi: R| (-gamma * w - kappa * w.pow_five_thirds()) + gain * xi;
        // Blocks of 8 (one 512-bit vector), the last block overlapping the
        // one before it instead of a scalar tail: each rate is a function of
        // its own weight only, so the overlap writes the same bits again.
        const BLOCK: usize = 8;
        if n < BLOCK {
            for k in 0..n {
                rates[k] = rate(weights[k], xi[k]);
            }
            return;
        }
        let mut start = 0;
        loop {
            let (w, x) = (&weights[start..start + BLOCK], &xi[start..start + BLOCK]);
            let out = &mut rates[start..start + BLOCK];
            for l in 0..BLOCK {
                out[l] = rate(w[l], x[l]);
            }
            if start + BLOCK == n {
                break;
            }
            start = (start + BLOCK).min(n - BLOCK);
        }
    } else {
        for k in 0..n {
            let w = weights[k];
            rates[k] = (-gamma * w - kappa * power.apply(w)) + gain * xi[k];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Lemniscate;
    use crate::Reference;

    fn measurement() -> Measurement {
        Measurement {
            pose: Vector3::zeros(),
            velocity: Vector3::zeros(),
        }
    }

    #[test]
    fn initial_state_follows_the_paper() {
        let c = Fxafc::paper_fxafc_g();
        assert_eq!(c.state_dimension(), 9 + 3 * 81);
        let r = Lemniscate::default().sample(0.0);
        let mut s = [1.0; 9 + 243];
        c.initialize(0.0, &r, &measurement(), &mut s).unwrap();
        let ev = c.evaluate(0.0, &s, &r, &measurement()).unwrap();
        for i in 0..3 {
            assert_eq!(s[FILTER + i], ev.virtual_control[i]);
            assert_eq!(ev.filter_rate[i], 0.0);
        }
        assert!(s[3..].iter().all(|&v| v == 0.0));
        // e1(0) = -5 and the funnel's own rate dominate alpha_1(0).
        assert!(ev.virtual_control[0] > 4.9);
    }

    #[test]
    fn infeasible_start_is_refused() {
        let mut funnel = [PrescribedPerformance::PAPER; 3];
        funnel[0].eta0 = 4.0; // |e1(0)| = 5 >= 4
        let c = Fxafc::new(
            FxafcGains::PAPER_FXAFC_G,
            Some(funnel),
            FuzzyBasis::default(),
            Observer::FixedTime(Fxeso::default()),
            ObserverInput::Applied,
        )
        .unwrap();
        let r = Lemniscate::default().sample(0.0);
        let mut s = [0.0; 252];
        assert!(matches!(
            c.initialize(0.0, &r, &measurement(), &mut s),
            Err(ControlError::FunnelViolated { axis: 0, .. })
        ));
    }

    #[test]
    fn without_transform_velocity_target_is_plain_feedback() {
        let c = Fxafc::paper_fxafc();
        let r = Lemniscate::default().sample(0.0);
        let mut s = [0.0; 252];
        c.initialize(0.0, &r, &measurement(), &mut s).unwrap();
        let ev = c.evaluate(0.0, &s, &r, &measurement()).unwrap();
        let e = -5.0f64;
        let expected = -10.0 * e - 10.0 * (-(5.0f64.powf(5.0 / 3.0)));
        assert!((ev.virtual_control[0] - expected).abs() < 1e-9);
    }

    #[test]
    fn blocked_weight_rates_equal_the_formula_for_every_length() {
        let weights: [f64; 243] =
            core::array::from_fn(|k| libm::cos(k as f64 * 0.53) * 10f64.powi((k % 5) as i32 - 2));
        let xi: [f64; 243] = core::array::from_fn(|k| libm::sin(k as f64 * 0.17).abs() / 81.0);
        for n in [0, 1, 7, 8, 9, 15, 16, 17, 81, 243] {
            let mut rates = [f64::NAN; 243];
            weight_rates_portable(
                &weights[..n],
                &mut rates[..n],
                &xi[..n],
                -2.5,
                0.1,
                0.1,
                OddPower::PAPER,
            );
            for k in 0..n {
                let w = weights[k];
                let direct = (-0.1 * w - 0.1 * crate::math::pow_five_thirds(w)) + -2.5 * xi[k];
                assert_eq!(rates[k].to_bits(), direct.to_bits(), "n = {n}, k = {k}");
            }
            assert!(
                rates[n..].iter().all(|r| r.is_nan()),
                "n = {n}: wrote past the end"
            );
        }
    }

    #[test]
    fn dispatched_weight_rates_are_bit_identical_to_the_portable_loop() {
        let n = 243;
        let weights: [f64; 243] =
            core::array::from_fn(|k| libm::sin(k as f64 * 0.37) * 10f64.powi((k % 7) as i32 - 3));
        let xi: [f64; 243] = core::array::from_fn(|k| libm::cos(k as f64 * 0.11).abs() / 81.0);
        for power in [
            OddPower::PAPER,
            OddPower {
                numerator: 7,
                denominator: 5,
            },
        ] {
            let (mut fast, mut plain) = ([0.0; 243], [0.0; 243]);
            weight_rates(&weights, &mut fast, &xi, 3.5, 0.1, 0.1, power);
            weight_rates_portable(&weights, &mut plain, &xi, 3.5, 0.1, 0.1, power);
            for k in 0..n {
                assert_eq!(fast[k].to_bits(), plain[k].to_bits(), "{k}");
            }
        }
    }

    #[test]
    fn adaptation_drives_weights_along_xi() {
        let c = Fxafc::paper_fxafc_g();
        let r = Lemniscate::default().sample(0.0);
        let mut s = [0.0; 252];
        c.initialize(0.0, &r, &measurement(), &mut s).unwrap();
        let ev = c.evaluate(0.0, &s, &r, &measurement()).unwrap();
        let mut ds = [0.0; 252];
        c.state_derivative(0.0, &s, &ev, &measurement(), &ev.command, &mut ds);
        let mut xi = [0.0; 81];
        ev.basis.write_to(&mut xi);
        for k in 0..81 {
            assert!((ds[WEIGHTS + k] - 100.0 * ev.velocity_error[0] * xi[k]).abs() < 1e-12);
        }
    }
}
