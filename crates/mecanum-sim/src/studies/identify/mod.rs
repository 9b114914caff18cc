//! `identify`: the dynamic model's parameters fitted to a robot's logs
//! (docs/model.md §15).
//!
//! The equations of motion are linear in the mass, the yaw inertia, the
//! wheel inertia and each wheel's viscous friction ([`equations`]). Every
//! log is smoothed and differentiated by one kernel and its derivatives
//! ([`smoother`]) whose window is the one, of a few, that gives the most
//! precise estimates (or the one given); the rows are
//! fitted by weighted least squares with a covariance that allows for
//! correlated residuals ([`least_squares`]). What a log can determine is
//! said, not guessed: poses alone give the effective inertias
//! `m + 4 I_M/r^2` and `Iz + 4 I_M L^2/r^2` (the wheel inertia is then the
//! base scenario's); wheel speeds separate `I_M` where the log excites the
//! null-space mode `[1, 1, -1, -1]`, and a parameter the log does not
//! determine is an error that names it and what would. The fitted model's
//! motion is predicted from the logs' torques against the base scenario's
//! ([`prediction`]).

pub mod equations;
pub mod least_squares;
pub mod output_error;
pub mod parameter;
pub mod prediction;
pub mod smoother;

use mecanum_control::RobotParameters;
use mecanum_control::nalgebra::Vector4;
use serde::Serialize;

use crate::files::motion_log::MotionLog;
use crate::simulation::friction::ViscousFriction;
use crate::simulation::plant::PlantKind;
use equations::{Balance, ChassisModel, Row, Smoothed, rows, smooth};
use parameter::{Bound, COUNT, Parameter, Prior};
use prediction::{PredictionError, predict};
use smoother::{MIN_WINDOW, Smoother};

/// The windows tried when none is given, s.
pub const WINDOW_CANDIDATES: [f64; 5] = [0.02, 0.05, 0.1, 0.2, 0.5];

/// The fewest samples a log needs: this many filter windows.
pub const WINDOWS_PER_LOG: usize = 8;

/// The widest 95 % interval, relative to its value, of a parameter the log
/// determines.
pub const DETERMINED_HALF_WIDTH: f64 = 0.5;

/// The wheels' null-space mode, unit length: it spins the wheels without
/// moving the chassis (docs/model.md §2).
pub const NULL_SPACE_MODE: [f64; 4] = [0.5, 0.5, -0.5, -0.5];

/// How the friction is fitted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FrictionForm {
    /// One constant `D_i` per wheel (amplitudes 0).
    #[default]
    Constant,
    /// `D_i(t) = base_i + amplitude_i sin(frequency_i t + phase_i)` with the
    /// base scenario's frequencies and phases, the log's time being the
    /// scenario's.
    Varying,
}

/// What a fit may change.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct IdentifyOptions {
    /// Parameters held: at the value given, or the base scenario's.
    pub fixed: Vec<(Parameter, Option<f64>)>,
    /// Bounds a fitted value must lie in (besides the physical ones).
    pub bounds: Vec<(Parameter, Bound)>,
    /// What is known of parameters before the log, combined with it.
    pub priors: Vec<(Parameter, Prior)>,
    /// The friction's form.
    pub friction: FrictionForm,
    /// The filter's window, s (none: chosen from [`WINDOW_CANDIDATES`]).
    pub window: Option<f64>,
    /// The prediction segments, s (none: 2 s).
    pub segment: Option<f64>,
    /// The balance to fit (none: the wheels' where every log has wheel
    /// speeds, else the chassis').
    pub balance: Option<Balance>,
    /// The base scenario's plant, whose equations are fitted
    /// ([`ChassisModel::of`]).
    pub plant: PlantKind,
    /// Skip the output-error refinement of a fit to poses.
    pub no_refine: bool,
}

impl IdentifyOptions {
    /// The prior given for `parameter`, if one was.
    pub fn prior(&self, parameter: Parameter) -> Option<Prior> {
        self.priors
            .iter()
            .find(|(q, _)| *q == parameter)
            .map(|(_, prior)| *prior)
    }
}

/// The output-error refinement of a fit to poses ([`output_error`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Refinement {
    /// The least-squares values it started from, free parameters only.
    pub least_squares: Vec<(Parameter, f64)>,
    /// The pose residual (m, `theta` as `L theta`), RMS, at the start.
    pub rms_before: f64,
    /// The same at the end.
    pub rms_after: f64,
    /// Iterations taken.
    pub iterations: usize,
}

/// A log or an option `identify` cannot use.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum IdentifyError {
    /// Fewer samples than the filter and the fit need.
    #[error(
        "{file}: {samples} samples are too few: a {window} s filter window needs at least {needed} (log a longer motion, or give a shorter --window)"
    )]
    TooFewSamples {
        /// The log.
        file: String,
        /// Its samples.
        samples: usize,
        /// Samples needed.
        needed: usize,
        /// The shortest window tried, s.
        window: f64,
    },
    /// The samples are not evenly spaced.
    #[error(
        "{file}: the samples are not evenly spaced: data row {row} comes {step} s after the one before, the log's step being {mean} s; resample the log to one rate"
    )]
    Uneven {
        /// The log.
        file: String,
        /// The first row off the grid (1-based data row).
        row: usize,
        /// Its step, s.
        step: f64,
        /// The log's typical (median) step, s.
        mean: f64,
    },
    /// No torque changes.
    #[error(
        "{file}: every wheel's torque is constant ({torques:?} N m): a constant torque excites no inertia; log a varied motion (`mecanum excite` writes one)"
    )]
    ConstantTorque {
        /// The log.
        file: String,
        /// The torque.
        torques: [f64; 4],
    },
    /// A free parameter the logs do not determine.
    #[error("{parameter}: the logs do not determine it: {why}")]
    Undetermined {
        /// The parameter.
        parameter: Parameter,
        /// Why, and what would determine it.
        why: String,
    },
    /// A fitted value outside a bound.
    #[error(
        "{parameter}: the least-squares fit, {value} {unit} (95 % interval +-{half_width}), is outside {origin} {bound}; widen the bound, or fix the parameter with --fix"
    )]
    OutsideBound {
        /// The parameter.
        parameter: Parameter,
        /// The fitted value.
        value: f64,
        /// Its unit.
        unit: &'static str,
        /// Its 95 % half-width.
        half_width: f64,
        /// The bound.
        bound: Bound,
        /// `--bound` or "its physical range".
        origin: &'static str,
    },
    /// A fixed value outside the parameter's physical range.
    #[error("--fix {parameter}={value}: outside its physical range {bound}")]
    BadFixed {
        /// The parameter.
        parameter: Parameter,
        /// The value.
        value: f64,
        /// The range.
        bound: Bound,
    },
    /// A prior that cannot be used.
    #[error("--prior {parameter}={prior}: {why}")]
    BadPrior {
        /// The parameter.
        parameter: Parameter,
        /// The prior.
        prior: Prior,
        /// Why not.
        why: String,
    },
    /// No log given.
    #[error("no log to identify from")]
    NoLog,
    /// The wheels' balance asked for, a log without wheel speeds.
    #[error(
        "{file}: --balance wheels needs wheel speeds (columns w1..w4, or the topic /mecanum/wheel_speed), and this log has none"
    )]
    NoWheelSpeeds {
        /// The log.
        file: String,
    },
}

/// One parameter's result.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Estimate {
    /// Which.
    pub parameter: Parameter,
    /// Its unit.
    pub unit: &'static str,
    /// The identified value.
    pub value: f64,
    /// The 95 % half-width (`1.96 sigma`); none for a held parameter.
    pub half_width: Option<f64>,
    /// The base scenario's value.
    pub base: f64,
    /// Whether it was held, and why.
    pub held: Option<String>,
    /// The prior the log was combined with, if one was given.
    pub prior: Option<Prior>,
}

/// A derived value with its 95 % half-width.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Derived {
    /// The identified value.
    pub value: f64,
    /// Its 95 % half-width.
    pub half_width: f64,
    /// The base scenario's value.
    pub base: f64,
}

/// The inertias the chassis moves with, which poses alone determine.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct EffectiveInertias {
    /// `m + 4 I_M / r^2`, kg.
    pub translation: Derived,
    /// `Iz + 4 I_M L^2 / r^2`, kg m^2.
    pub rotation: Derived,
}

/// One window tried.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct WindowCandidate {
    /// Its span, s.
    pub span: f64,
    /// The share of the weighted torques it leaves unexplained.
    pub unexplained: f64,
    /// The geometric mean of the relative 95 % half-widths of what the
    /// equations see (the effective inertias, a free `I_M`, each friction).
    pub imprecision: f64,
    /// The largest share of a filtered derivative's variance that is the
    /// log's own noise (estimated from its second differences): noise on a
    /// regressor biases least squares towards zero by about this share.
    pub noise_share: f64,
}

/// The filter's window.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WindowChoice {
    /// The span used, s.
    pub span: f64,
    /// Whether it was given (`--window`) rather than chosen.
    pub given: bool,
    /// Every window tried.
    pub candidates: Vec<WindowCandidate>,
}

/// How much a log moved the robot: what its parameters are seen through.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LogExcitation {
    /// The log.
    pub file: String,
    /// Its samples.
    pub samples: usize,
    /// Its step, s.
    pub step: f64,
    /// Its duration, s.
    pub duration: f64,
    /// The largest speed, m/s.
    pub peak_speed: f64,
    /// The largest turn rate, rad/s.
    pub peak_turn_rate: f64,
    /// The heading's range, rad.
    pub heading_range: f64,
    /// The null-space mode's share of the wheel accelerations (RMS), if
    /// wheel speeds were logged.
    pub null_space_share: Option<f64>,
    /// Each wheel's torque, RMS, N m.
    pub torque_rms: [f64; 4],
}

/// One equation group's residual.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GroupResidual {
    /// The group (`x`, `wheel 1`, ...).
    pub group: String,
    /// Its unit.
    pub unit: &'static str,
    /// The residual, RMS.
    pub rms: f64,
    /// The torque side, RMS.
    pub torque_rms: f64,
}

/// The base and the identified model's pose errors over prediction segments.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PredictionErrors {
    /// The segments' length, s.
    pub segment: f64,
    /// The base scenario's model.
    pub base: PredictionError,
    /// The identified model.
    pub identified: PredictionError,
}

/// What `identify` found (`identify.json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Identification {
    /// The balance fitted.
    pub balance: Balance,
    /// The model of the chassis' balance (the prediction after a fit of the
    /// wheels' balance is the wheel-space one).
    pub model: ChassisModel,
    /// The friction's form.
    pub friction_form: FrictionForm,
    /// The filter's window.
    pub window: WindowChoice,
    /// Every parameter.
    pub estimates: Vec<Estimate>,
    /// The effective inertias.
    pub effective: EffectiveInertias,
    /// The residual of each equation group.
    pub residuals: Vec<GroupResidual>,
    /// The share of the weighted torques left unexplained.
    pub unexplained: f64,
    /// The scaled normal matrix's smallest over largest singular value.
    pub conditioning: f64,
    /// Each log's excitation.
    pub logs: Vec<LogExcitation>,
    /// The pose errors of the base and the identified model.
    pub prediction: PredictionErrors,
    /// The output-error refinement, if one was made.
    pub refinement: Option<Refinement>,
    /// What was assumed or left out, one sentence each.
    pub notes: Vec<String>,
    /// The identified robot (the base scenario's geometry).
    pub robot: RobotParameters,
    /// The identified friction.
    pub friction: ViscousFriction,
}

/// One log's measured and predicted motion, for the figure.
#[derive(Clone, Debug, PartialEq)]
pub struct PredictedMotion {
    /// The log.
    pub file: String,
    /// Times, s.
    pub t: Vec<f64>,
    /// The smoothed measured poses.
    pub measured: Vec<[f64; 3]>,
    /// The base scenario's prediction.
    pub base: Vec<[f64; 3]>,
    /// The identified model's prediction.
    pub identified: Vec<[f64; 3]>,
}

/// Fits the model of `robot` and `friction` (the base scenario's) to `logs`.
pub fn identify(
    logs: &[MotionLog],
    robot: &RobotParameters,
    friction: &ViscousFriction,
    options: &IdentifyOptions,
) -> Result<(Identification, Vec<PredictedMotion>), IdentifyError> {
    identify_holding(logs, robot, friction, options, &[])
}

/// [`identify`] with the inertias `unseparated` held at the base
/// scenario's values, each with why: a fit outside an inertia's physical
/// range by less than its interval, which the log therefore does not
/// separate from the others (on MuJoCo's wheels `Iz` is 0.06 % of the
/// turning inertia, and its interval 30 times `Iz`), is held and the fit
/// made again, and the notes say so. A fit outside by more than its
/// interval is an error ([`IdentifyError::OutsideBound`]): the model does
/// not fit the log.
fn identify_holding(
    logs: &[MotionLog],
    robot: &RobotParameters,
    friction: &ViscousFriction,
    options: &IdentifyOptions,
    unseparated: &[(Parameter, String)],
) -> Result<(Identification, Vec<PredictedMotion>), IdentifyError> {
    if logs.is_empty() {
        return Err(IdentifyError::NoLog);
    }
    let steps: Vec<f64> = logs.iter().map(check_log).collect::<Result<_, _>>()?;
    let mut notes = Vec::new();
    let chassis = ChassisModel::of(options.plant);
    let balance = if let Some(balance) = options.balance {
        if balance == Balance::Wheels {
            if let Some(log) = logs.iter().find(|l| l.wheel_speeds.is_none()) {
                return Err(IdentifyError::NoWheelSpeeds {
                    file: log.file.clone(),
                });
            }
        }
        balance
    } else if logs.iter().all(|l| l.wheel_speeds.is_some()) {
        Balance::Wheels
    } else {
        if logs.iter().any(|l| l.wheel_speeds.is_some()) {
            notes.push(
                "some logs have no wheel speeds: the chassis' balance is fitted to every log's poses"
                    .into(),
            );
        }
        Balance::Chassis
    };
    // What is held.
    let mut fixed = [0.0; COUNT];
    let mut held: Vec<Option<String>> = vec![None; COUNT];
    for p in Parameter::ALL {
        fixed[p.index()] = p.value_in(robot, friction);
    }
    if options.friction == FrictionForm::Constant {
        for i in 0..4 {
            fixed[Parameter::FrictionAmplitude(i).index()] = 0.0;
            held[Parameter::FrictionAmplitude(i).index()] = Some("constant friction".into());
        }
        if friction.amplitude.iter().any(|&a| a != 0.0) {
            notes.push("the base scenario's friction varies in time; it is fitted as constant (--friction varying fits its amplitudes)".into());
        }
    }
    if balance == Balance::Chassis {
        let p = Parameter::WheelInertia.index();
        held[p] = Some(
            "poses alone determine the effective inertias, not I_M: the base scenario's".into(),
        );
        notes.push("without wheel speeds the chassis' motion determines m + 4 I_M/r^2 and Iz + 4 I_M L^2/r^2; I_M is the base scenario's, and m and Iz follow from it".into());
    }
    for &(p, value) in &options.fixed {
        let value = value.unwrap_or(fixed[p.index()]);
        let bound = p.physical_bound();
        if !bound.holds(value) {
            return Err(IdentifyError::BadFixed {
                parameter: p,
                value,
                bound,
            });
        }
        fixed[p.index()] = value;
        held[p.index()] = Some(format!("held at {value} {} (--fix)", p.unit()));
    }
    for (p, why) in unseparated {
        held[p.index()] = Some(format!(
            "the log does not separate it: the base scenario's {} {}",
            fixed[p.index()],
            p.unit()
        ));
        notes.push(why.clone());
    }
    check_priors(&options.priors, &held)?;
    let free: Vec<usize> = (0..COUNT).filter(|&p| held[p].is_none()).collect();
    // The window: given, or the one whose estimates are the most precise
    // and the least biased by the log's noise.
    // The filter keeps the equations whatever its window (`smoother`), so a
    // wider window biases nothing; it removes noise, and the motion's
    // faster parts with it, and the precision says which matters more.
    let spans: Vec<f64> = match options.window {
        Some(w) => vec![w],
        None => WINDOW_CANDIDATES.to_vec(),
    };
    let mut tried = Vec::new();
    let mut best: Option<(f64, least_squares::WeightedFit, Vec<Smoothed>, f64)> = None;
    let mut shortest_needed = None;
    for &span in &spans {
        let filters: Vec<Smoother> = steps
            .iter()
            .map(|&h| Smoother::new(((span / h) / 2.0).round() as usize, h))
            .collect();
        let short = logs
            .iter()
            .zip(&filters)
            .find(|(l, f)| l.len() < WINDOWS_PER_LOG * f.samples());
        if let Some((log, filter)) = short {
            shortest_needed.get_or_insert((log, WINDOWS_PER_LOG * filter.samples(), span));
            continue;
        }
        let smoothed: Vec<Smoothed> = logs
            .iter()
            .zip(&filters)
            .map(|(l, f)| smooth(l, f))
            .collect();
        let (all_rows, block) = build_rows(&smoothed, &filters, balance, chassis, robot, friction);
        let fit = least_squares::fit(&all_rows, balance.groups().len(), &free, &fixed, block);
        let imprecision = imprecision(&fit, &free, robot);
        let noise_share = logs
            .iter()
            .zip(&filters)
            .zip(&smoothed)
            .map(|((l, f), s)| noise_share(l, f, s, balance))
            .fold(0.0_f64, f64::max);
        tried.push(WindowCandidate {
            span: filters[0].span(),
            unexplained: fit.unexplained,
            imprecision,
            noise_share,
        });
        // The window whose estimates are the most precise and the least
        // biased by noise on the regressors, both relative errors.
        let score = imprecision + noise_share;
        if best.as_ref().is_none_or(|(_, _, _, b)| score < *b) {
            best = Some((filters[0].span(), fit, smoothed, score));
        }
    }
    let Some((span, mut fit, smoothed, _)) = best else {
        let (log, needed, window) = shortest_needed.expect("a window was tried");
        return Err(IdentifyError::TooFewSamples {
            file: log.file.clone(),
            samples: log.len(),
            needed,
            window,
        });
    };
    // Output error: the poses the model simulates, where poses are the data.
    let segment = options.segment.unwrap_or(2.0);
    let segment_of = |h: f64| ((segment / h).round() as usize).max(1);
    let refinement =
        if balance == Balance::Chassis && !options.no_refine && fit.undetermined.is_empty() {
            let inputs: Vec<(&Smoothed, usize)> = smoothed
                .iter()
                .zip(&steps)
                .map(|(s, &h)| (s, segment_of(h)))
                .collect();
            let refined =
                output_error::refine(&inputs, robot, friction, chassis, &free, &fit.theta);
            let least_squares = free
                .iter()
                .map(|&p| (Parameter::ALL[p], fit.theta[p]))
                .collect();
            if refined.rms[1] < refined.rms[0] {
                fit.theta = refined.theta;
                fit.covariance = refined.covariance;
            }
            Some(Refinement {
                least_squares,
                rms_before: refined.rms[0],
                rms_after: refined.rms[1].min(refined.rms[0]),
                iterations: refined.iterations,
            })
        } else {
            None
        };
    if !options.priors.is_empty() && fit.undetermined.is_empty() {
        for (parameter, prior, log, half_width) in
            combine_with_priors(&mut fit, &free, &options.priors)
        {
            notes.push(format!(
                "{parameter}: the log says {log:.5} +- {half_width:.5} {unit} and the prior {prior} {unit}, which disagree at 95 %: a held parameter may be off (the chassis' balance holds I_M), or the prior is",
                unit = parameter.unit()
            ));
        }
        notes.push(format!(
            "the fit combines the log with the priors ({}): each estimate and interval is the log's and the prior's together",
            options
                .priors
                .iter()
                .map(|(p, prior)| format!("{p} {prior} {}", p.unit()))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    let excitation: Vec<LogExcitation> = logs
        .iter()
        .zip(&smoothed)
        .zip(&steps)
        .map(|((l, s), &h)| excitation_of(l, s, h))
        .collect();
    // What the logs do not determine: a direction the fit could not
    // resolve, or an interval wider than half its value, judged on what the
    // equations see (the effective inertias, I_M, each friction), not on m
    // and Iz, which a log gives only as differences of those.
    let half_width = |p: usize| -> f64 {
        match free.iter().position(|&f| f == p) {
            Some(j) => 1.96 * fit.covariance[(j, j)].max(0.0).sqrt(),
            None => 0.0,
        }
    };
    let effective = effective_inertias(&fit, &free, robot);
    let undetermined = |parameter: Parameter, h: f64, value: f64| IdentifyError::Undetermined {
        parameter,
        why: why_undetermined(parameter, h, value, balance, &excitation, robot),
    };
    if !fit.undetermined.is_empty() {
        let named = [
            Parameter::WheelInertia,
            Parameter::YawInertia,
            Parameter::Mass,
        ]
        .into_iter()
        .find(|p| fit.undetermined.contains(&p.index()))
        .unwrap_or(Parameter::ALL[fit.undetermined[0]]);
        return Err(undetermined(named, f64::INFINITY, fit.theta[named.index()]));
    }
    let seen = [
        (
            Parameter::Mass,
            effective.translation,
            free.contains(&0) || free.contains(&2),
        ),
        (
            Parameter::YawInertia,
            effective.rotation,
            free.contains(&1) || free.contains(&2),
        ),
    ];
    for (parameter, derived, is_free) in seen {
        if is_free && !(derived.half_width <= DETERMINED_HALF_WIDTH * derived.value.abs()) {
            return Err(undetermined(parameter, derived.half_width, derived.value));
        }
    }
    for &p in free.iter().filter(|&&p| p >= 2) {
        let parameter = Parameter::ALL[p];
        let scale = match parameter {
            Parameter::FrictionAmplitude(i) => fixed[Parameter::Friction(i).index()]
                .abs()
                .max(fit.theta[3 + i].abs()),
            _ => fit.theta[p].abs(),
        };
        let h = half_width(p);
        if !(h <= DETERMINED_HALF_WIDTH * scale) {
            return Err(undetermined(parameter, h, fit.theta[p]));
        }
    }
    for &p in &free {
        let parameter = Parameter::ALL[p];
        let value = fit.theta[p];
        let physical = parameter.physical_bound();
        let given = options.bounds.iter().filter(|(q, _)| *q == parameter);
        let h = half_width(p);
        let inertia = matches!(
            parameter,
            Parameter::Mass | Parameter::YawInertia | Parameter::WheelInertia
        );
        if inertia
            && options.prior(parameter).is_none()
            && !physical.holds(value)
            && physical.holds(value + h.copysign(-value))
        {
            let mut held = unseparated.to_vec();
            held.push((
                parameter,
                format!(
                    "{parameter}: the fit, {value:.4} +- {h:.4} {}, is outside its physical range {physical} by less than its 95 % interval: the log does not separate it from the other inertias, so it is held at the base scenario's {} {} (--fix {parameter}=VALUE holds it elsewhere)",
                    parameter.unit(),
                    parameter.value_in(robot, friction),
                    parameter.unit(),
                ),
            ));
            return identify_holding(logs, robot, friction, options, &held);
        }
        for (bound, origin) in std::iter::once((physical, "its physical range"))
            .chain(given.map(|(_, b)| (*b, "--bound")))
        {
            if !bound.holds(value) {
                return Err(IdentifyError::OutsideBound {
                    parameter,
                    value,
                    unit: parameter.unit(),
                    half_width: half_width(p),
                    bound,
                    origin,
                });
            }
        }
    }
    let estimates: Vec<Estimate> = Parameter::ALL
        .into_iter()
        .filter(|p| options.friction == FrictionForm::Varying || !p.is_amplitude())
        .map(|p| Estimate {
            parameter: p,
            unit: p.unit(),
            value: fit.theta[p.index()],
            half_width: held[p.index()].is_none().then(|| half_width(p.index())),
            base: p.value_in(robot, friction),
            held: held[p.index()].clone(),
            prior: options.prior(p),
        })
        .collect();
    let (identified_robot, identified_friction) =
        output_error::model_of(&fit.theta, robot, friction);
    // The prediction writes the equations that were fitted: the wheels'
    // (15), started from the logged wheel speeds, or the chassis'.
    let predicted_by = match balance {
        Balance::Wheels => ChassisModel::WheelSpace,
        Balance::Chassis => chassis,
    };
    let mut motions = Vec::new();
    let (mut base_error, mut identified_error) = (Vec::new(), Vec::new());
    for ((log, s), &h) in logs.iter().zip(&smoothed).zip(&steps) {
        let segment_samples = segment_of(h);
        let base = predict(s, robot, friction, predicted_by, segment_samples);
        let identified = predict(
            s,
            &identified_robot,
            &identified_friction,
            predicted_by,
            segment_samples,
        );
        base_error.push(PredictionError::of(s, &base));
        identified_error.push(PredictionError::of(s, &identified));
        let arrays = |v: &[mecanum_control::nalgebra::Vector3<f64>]| {
            v.iter().map(|q| [q[0], q[1], q[2]]).collect()
        };
        motions.push(PredictedMotion {
            file: log.file.clone(),
            t: s.t.clone(),
            measured: arrays(&s.pose),
            base: arrays(&base),
            identified: arrays(&identified),
        });
    }
    let residuals = balance
        .groups()
        .iter()
        .enumerate()
        .map(|(g, name)| GroupResidual {
            group: (*name).to_string(),
            unit: balance.unit(g),
            rms: fit.residual_rms[g],
            torque_rms: fit.torque_rms[g],
        })
        .collect();
    Ok((
        Identification {
            balance,
            model: chassis,
            friction_form: options.friction,
            window: WindowChoice {
                span,
                given: options.window.is_some(),
                candidates: tried,
            },
            estimates,
            effective,
            residuals,
            unexplained: fit.unexplained,
            conditioning: fit.conditioning,
            logs: excitation,
            prediction: PredictionErrors {
                segment,
                base: pooled(&base_error),
                identified: pooled(&identified_error),
            },
            refinement,
            notes,
            robot: identified_robot,
            friction: identified_friction,
        },
        motions,
    ))
}

/// The rows of every log, and the covariance's block in samples (four
/// windows of the first log).
fn build_rows(
    smoothed: &[Smoothed],
    filters: &[Smoother],
    balance: Balance,
    chassis: ChassisModel,
    robot: &RobotParameters,
    friction: &ViscousFriction,
) -> (Vec<Row>, usize) {
    let mut out = Vec::new();
    let mut first = 0;
    for s in smoothed {
        rows(s, balance, robot, friction, chassis, first, &mut out);
        // Logs apart by a whole block, so that no block spans two.
        first += s.t.len() + 4 * filters[0].samples();
    }
    (out, 4 * filters[0].samples())
}

fn pooled(errors: &[PredictionError]) -> PredictionError {
    let n = errors.len().max(1) as f64;
    PredictionError {
        rms: core::array::from_fn(|a| {
            (errors.iter().map(|e| e.rms[a].powi(2)).sum::<f64>() / n).sqrt()
        }),
    }
}

/// Checks a log's length, spacing and torques; its step, s.
fn check_log(log: &MotionLog) -> Result<f64, IdentifyError> {
    let n = log.len();
    if n < WINDOWS_PER_LOG * MIN_WINDOW {
        return Err(IdentifyError::TooFewSamples {
            file: log.file.clone(),
            samples: n,
            needed: WINDOWS_PER_LOG * MIN_WINDOW,
            window: if n >= 2 {
                (MIN_WINDOW - 1) as f64 * (log.times[n - 1] - log.times[0]) / (n - 1) as f64
            } else {
                0.0
            },
        });
    }
    // The typical step is the median one: a log whose rate changes part
    // way is named at the first row off it.
    let mut steps: Vec<f64> = log.times.windows(2).map(|w| w[1] - w[0]).collect();
    steps.sort_by(f64::total_cmp);
    let typical = steps[steps.len() / 2];
    for i in 1..n {
        let step = log.times[i] - log.times[i - 1];
        if (step - typical).abs() > 0.01 * typical {
            return Err(IdentifyError::Uneven {
                file: log.file.clone(),
                row: i + 1,
                step,
                mean: typical,
            });
        }
    }
    let first = log.torques[0];
    if log.torques.iter().all(|t| t == &first) {
        return Err(IdentifyError::ConstantTorque {
            file: log.file.clone(),
            torques: first,
        });
    }
    Ok((log.times[n - 1] - log.times[0]) / (n - 1) as f64)
}

fn excitation_of(log: &MotionLog, s: &Smoothed, step: f64) -> LogExcitation {
    let peak = |f: &dyn Fn(usize) -> f64| (0..s.t.len()).map(f).fold(0.0_f64, f64::max);
    let heading = |f: fn(f64, f64) -> f64, init: f64| s.pose.iter().map(|q| q[2]).fold(init, f);
    let null_space_share = s.wheels.as_ref().map(|(_, accelerations)| {
        let n = Vector4::from(NULL_SPACE_MODE);
        let (mut along, mut all) = (0.0, 0.0);
        for a in accelerations {
            along += n.dot(a).powi(2);
            all += a.norm_squared();
        }
        if all > 0.0 { (along / all).sqrt() } else { 0.0 }
    });
    LogExcitation {
        file: log.file.clone(),
        samples: log.len(),
        step,
        duration: log.times[log.len() - 1] - log.times[0],
        peak_speed: peak(&|i| s.velocity[i].xy().norm()),
        peak_turn_rate: peak(&|i| s.velocity[i][2].abs()),
        heading_range: heading(f64::max, f64::NEG_INFINITY) - heading(f64::min, f64::INFINITY),
        null_space_share,
        torque_rms: core::array::from_fn(|w| {
            (log.torques.iter().map(|t| t[w] * t[w]).sum::<f64>() / log.len() as f64).sqrt()
        }),
    }
}

fn why_undetermined(
    parameter: Parameter,
    half_width: f64,
    value: f64,
    balance: Balance,
    logs: &[LogExcitation],
    robot: &RobotParameters,
) -> String {
    let spread = if half_width.is_finite() {
        format!("its 95 % interval, {value:.4} +-{half_width:.3}, is wider than half its value")
    } else {
        "its column is a combination of the others".to_string()
    };
    let hold = format!(
        "or hold it with --fix {}[=value] (default: the base scenario's)",
        parameter.name()
    );
    match parameter {
        Parameter::WheelInertia => {
            let share = logs
                .iter()
                .filter_map(|l| l.null_space_share)
                .fold(0.0_f64, f64::max);
            format!(
                "{spread}. The wheels' null-space mode [1, 1, -1, -1], which spins them without moving the chassis, is the only motion that separates I_M from m and Iz, and it carries {:.2} % of the logged wheel accelerations; log `mecanum excite`'s torques with wheel speeds, {hold}",
                100.0 * share
            )
        }
        Parameter::YawInertia => {
            let turn = logs
                .iter()
                .map(|l| l.peak_turn_rate)
                .fold(0.0_f64, f64::max);
            format!(
                "{spread}. The robot turned at most {turn:.3} rad/s; a log that turns it determines Iz + 4 I_M L^2/r^2 (L = {:.3} m), {hold}",
                robot.lever()
            )
        }
        Parameter::Mass if balance == Balance::Wheels => format!(
            "{spread}. m is {:.1} % of the inertia the chassis moves with; with the wheels' inertia it needs the null-space mode excited (`mecanum excite`), {hold}",
            100.0 * robot.mass
                / (robot.mass + 4.0 * robot.wheel_inertia / robot.wheel_radius.powi(2))
        ),
        Parameter::Friction(i) => format!(
            "{spread}. Wheel {}'s speed never varies apart from its acceleration, so its friction is not separable from the inertias; log a motion with steady speeds as well as changes, {hold}",
            i + 1
        ),
        _ => format!("{spread}; log a richer motion (`mecanum excite`), {hold}"),
    }
}

/// The white noise on each of a log's channels (x, y, theta, then the
/// wheels), standard deviation: from the second differences, whose
/// variance is `6 sigma^2` for white noise and next to nothing for a motion
/// sampled fast (a robust scale, the median absolute deviation, keeps the
/// motion's own jumps out).
fn channel_noise(log: &MotionLog) -> Vec<f64> {
    let mut channels: Vec<Vec<f64>> = (0..3)
        .map(|a| log.poses.iter().map(|q| q[a]).collect())
        .collect();
    channels[2] = equations::unwrapped(&channels[2]);
    if let Some(w) = &log.wheel_speeds {
        for i in 0..4 {
            channels.push(w.iter().map(|v| v[i]).collect());
        }
    }
    channels
        .iter()
        .map(|x| {
            let mut d: Vec<f64> = x
                .windows(3)
                .map(|w| (w[2] - 2.0 * w[1] + w[0]).abs())
                .collect();
            if d.is_empty() {
                return 0.0;
            }
            d.sort_by(f64::total_cmp);
            1.4826 * d[d.len() / 2] / 6f64.sqrt()
        })
        .collect()
}

/// The largest share of a regressor's variance that is noise: the filtered
/// accelerations (and, from poses, velocities).
fn noise_share(log: &MotionLog, filter: &Smoother, smoothed: &Smoothed, balance: Balance) -> f64 {
    let noise = channel_noise(log);
    let mean_square = |v: &mut dyn Iterator<Item = f64>| {
        let (sum, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
        if n > 0 { sum / n as f64 } else { 0.0 }
    };
    let share = |sigma: f64, derivative: usize, signal: f64| {
        if signal > 0.0 {
            sigma * sigma * filter.noise_gain(derivative) / signal
        } else {
            0.0
        }
    };
    let mut worst = 0.0_f64;
    match (balance, &smoothed.wheels) {
        (Balance::Wheels, Some((_, accelerations))) => {
            for i in 0..4 {
                let signal = mean_square(&mut accelerations.iter().map(|a| a[i]));
                worst = worst.max(share(noise[3 + i], 1, signal));
            }
        }
        _ => {
            for a in 0..3 {
                let acceleration = mean_square(&mut smoothed.acceleration.iter().map(|v| v[a]));
                let velocity = mean_square(&mut smoothed.velocity.iter().map(|v| v[a]));
                worst = worst
                    .max(share(noise[a], 2, acceleration))
                    .max(share(noise[a], 1, velocity));
            }
        }
    }
    worst
}

/// The geometric mean of the relative 95 % half-widths of the effective
/// inertias, a free `I_M` and each free friction; infinite where the fit
/// could not resolve a direction.
fn imprecision(fit: &least_squares::WeightedFit, free: &[usize], robot: &RobotParameters) -> f64 {
    if !fit.undetermined.is_empty() {
        return f64::INFINITY;
    }
    let effective = effective_inertias(fit, free, robot);
    let mut logs = vec![
        (effective.translation.half_width / effective.translation.value.abs()).ln(),
        (effective.rotation.half_width / effective.rotation.value.abs()).ln(),
    ];
    for (j, &p) in free.iter().enumerate() {
        if (2..7).contains(&p) {
            let h = 1.96 * fit.covariance[(j, j)].max(0.0).sqrt();
            logs.push((h / fit.theta[p].abs()).ln());
        }
    }
    let mean = logs.iter().sum::<f64>() / logs.len() as f64;
    if mean.is_nan() {
        f64::INFINITY
    } else {
        mean.exp()
    }
}

fn effective_inertias(
    fit: &least_squares::WeightedFit,
    free: &[usize],
    robot: &RobotParameters,
) -> EffectiveInertias {
    let r2 = robot.wheel_radius * robot.wheel_radius;
    let l2 = robot.lever() * robot.lever();
    let combine = |gains: [(usize, f64); 2]| -> f64 {
        let mut variance = 0.0;
        for (p, a) in gains {
            for (q, b) in gains {
                if let (Some(j), Some(k)) = (
                    free.iter().position(|&f| f == p),
                    free.iter().position(|&f| f == q),
                ) {
                    variance += a * b * fit.covariance[(j, k)];
                }
            }
        }
        1.96 * variance.max(0.0).sqrt()
    };
    let t = fit.theta;
    EffectiveInertias {
        translation: Derived {
            value: t[0] + 4.0 * t[2] / r2,
            half_width: combine([(0, 1.0), (2, 4.0 / r2)]),
            base: robot.mass + 4.0 * robot.wheel_inertia / r2,
        },
        rotation: Derived {
            value: t[1] + 4.0 * t[2] * l2 / r2,
            half_width: combine([(1, 1.0), (2, 4.0 * l2 / r2)]),
            base: robot.yaw_inertia + 4.0 * robot.wheel_inertia * l2 / r2,
        },
    }
}

/// Refuses a prior that cannot be used: on a parameter held (by `--fix`,
/// by the balance or the friction's form: a prior moves a fitted value,
/// not a held one), given twice, or whose mean is outside the
/// parameter's physical range.
fn check_priors(
    priors: &[(Parameter, Prior)],
    held: &[Option<String>],
) -> Result<(), IdentifyError> {
    for (k, &(parameter, prior)) in priors.iter().enumerate() {
        let bad = |why: String| IdentifyError::BadPrior {
            parameter,
            prior,
            why,
        };
        if priors[..k].iter().any(|(q, _)| *q == parameter) {
            return Err(bad("given twice; give it once".into()));
        }
        if let Some(why) = &held[parameter.index()] {
            return Err(bad(format!(
                "the parameter is held ({why}), so no prior moves it; leave one of the two out"
            )));
        }
        let bound = parameter.physical_bound();
        if !bound.holds(prior.mean) {
            return Err(bad(format!(
                "the mean is outside the parameter's physical range {bound}"
            )));
        }
    }
    Ok(())
}

/// Combines the fit (the log's estimate `theta` and its covariance `C`,
/// free parameters only) with independent Gaussian priors on some of them,
/// taken as one measurement of those parameters with covariance `R`: with
/// `H` selecting them and `K = C H^T (H C H^T + R)^-1`, the estimate
/// becomes `theta + K (mean - H theta)` and the covariance `(I - K H) C`.
/// A prior moves the parameters correlated with it too: a prior on `I_M`
/// moves `m` along `m + 4 I_M/r^2`, which the log fixes. Returns the
/// priors the log disagrees with, `|mean - theta| > 1.96 sqrt(S)`, each
/// with the log's own value and 95 % half-width.
fn combine_with_priors(
    fit: &mut least_squares::WeightedFit,
    free: &[usize],
    priors: &[(Parameter, Prior)],
) -> Vec<(Parameter, Prior, f64, f64)> {
    use mecanum_control::nalgebra::{DMatrix, DVector};
    let on: Vec<(usize, Prior)> = priors
        .iter()
        .filter_map(|(p, prior)| {
            free.iter()
                .position(|&f| f == p.index())
                .map(|j| (j, *prior))
        })
        .collect();
    if on.is_empty() {
        return Vec::new();
    }
    let c = &fit.covariance;
    let (f, k) = (free.len(), on.len());
    let h = DMatrix::from_fn(k, f, |i, j| if on[i].0 == j { 1.0 } else { 0.0 });
    let r = DMatrix::from_fn(k, k, |i, j| if i == j { on[i].1.variance() } else { 0.0 });
    let combined = &h * c * h.transpose() + r;
    let disagree = on
        .iter()
        .enumerate()
        .filter_map(|(i, &(j, prior))| {
            let log = fit.theta[free[j]];
            let off = (prior.mean - log).abs() > 1.96 * combined[(i, i)].sqrt();
            off.then(|| {
                (
                    Parameter::ALL[free[j]],
                    prior,
                    log,
                    1.96 * c[(j, j)].max(0.0).sqrt(),
                )
            })
        })
        .collect();
    let Some(s_inverse) = combined.try_inverse() else {
        return disagree;
    };
    let gain = c * h.transpose() * s_inverse;
    let innovation = DVector::from_fn(k, |i, _| on[i].1.mean - fit.theta[free[on[i].0]]);
    let step = &gain * innovation;
    for (j, &p) in free.iter().enumerate() {
        fit.theta[p] += step[j];
    }
    fit.covariance = (DMatrix::identity(f, f) - &gain * &h) * c;
    disagree
}
