//! Scenario files (TOML): schema, loading with file:line:col errors, validation,
//! and construction of the plant, reference and controllers.
//!
//! `scenarios/paper-nominal.toml` and `scenarios/paper-disturbed.toml` write
//! out every parameter; every table refuses unknown keys.

use std::ops::Range;
use std::path::Path;

use mecanum_control::fuzzy::{FUZZY_INPUTS, MembershipSets};
use mecanum_control::math::OddPower;
use mecanum_control::{
    AnyReference, Circle, ConstantPose, FuzzyBasis, Fxafc, FxafcGains, Fxeso, Lemniscate,
    LinearEso, Observer, ObserverInput, ParameterError, PrescribedPerformance, Reference,
    RobotModel, RobotParameters, Stsmc, StsmcGains,
};
use nalgebra::{Vector3, Vector4};
use serde::{Deserialize, Serialize};

use crate::actuator::Actuator;
use crate::conditions::{ActuatorSettings, MismatchSettings, SamplingSettings};
use crate::sensor::SensorSettings;
use crate::{Plant, PlantKind, ViscousFriction, WheelDisturbance};

/// The largest scenario or sweep file read (the parser holds it in memory).
pub const MAX_FILE_BYTES: u64 = 16 * 1024 * 1024;

/// A complete simulation scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name used in output file names (`nominal`, `disturbed`).
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Step, horizon and recording.
    pub simulation: SimulationSettings,
    /// The robot (plant and controllers' nominal model).
    pub robot: RobotSettings,
    /// Which plant equations.
    pub plant: PlantSettings,
    /// `D(t)`.
    pub friction: ViscousFriction,
    /// `d(t)`; absent means none.
    #[serde(default)]
    pub disturbance: WheelDisturbance,
    /// Initial pose and velocity of the robot.
    pub initial: InitialState,
    /// The trajectory to track.
    pub reference: ReferenceSettings,
    /// FXAFC-G settings (`--controller fxafc-g`).
    pub fxafc_g: Option<FxafcSettings>,
    /// FXAFC settings (`--controller fxafc`): as FXAFC-G, normally without a funnel.
    pub fxafc: Option<FxafcSettings>,
    /// STSMC settings (`--controller stsmc`).
    pub stsmc: Option<StsmcSettings>,
    /// Sampled-data mode; absent = continuous (the paper).
    #[serde(default)]
    pub sampling: Option<SamplingSettings>,
    /// Sensor noise, quantisation and delay (needs `[sampling]`).
    #[serde(default)]
    pub sensor: Option<SensorSettings>,
    /// Wheel drives: saturation mode and lag.
    #[serde(default)]
    pub actuator: ActuatorSettings,
    /// Plant parameters relative to the controllers' nominal ones.
    #[serde(default)]
    pub mismatch: MismatchSettings,
}

/// Step, horizon and what is recorded.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSettings {
    /// Horizon, s (project default 100; not printed in the paper).
    pub t_end: f64,
    /// Fixed RK4 step, s (project default 1e-4).
    pub dt: f64,
    /// Interval between trace rows, s (default 0.01): a multiple of `dt`.
    #[serde(default = "default_record_interval")]
    pub record_interval: f64,
    /// Start of the steady-state window for `ss_*` metrics, s (default 20).
    #[serde(default = "default_steady_state_from")]
    pub steady_state_from: f64,
    /// Error threshold of `settle_time`, m or rad (default 0.05).
    #[serde(default = "default_settle_threshold")]
    pub settle_threshold: f64,
    /// A window `[t0, t1]` (s) recorded at every step, for zoomed figures.
    #[serde(default)]
    pub detail_window: Option<[f64; 2]>,
}

fn default_record_interval() -> f64 {
    0.01
}
fn default_steady_state_from() -> f64 {
    20.0
}
fn default_settle_threshold() -> f64 {
    0.05
}

/// The robot's parameters (Table 1) and torque limit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSettings {
    /// `L1`, m.
    pub half_length: f64,
    /// `L2`, m.
    pub half_width: f64,
    /// `r`, m.
    pub wheel_radius: f64,
    /// `Iz`, kg m^2.
    pub yaw_inertia: f64,
    /// `I_M`, kg m^2.
    pub wheel_inertia: f64,
    /// `m`, kg.
    pub mass: f64,
    /// Per-wheel torque limit, N m (12).
    pub torque_limit: f64,
}

impl RobotSettings {
    /// The physical parameters.
    pub fn parameters(&self) -> RobotParameters {
        RobotParameters {
            half_length: self.half_length,
            half_width: self.half_width,
            wheel_radius: self.wheel_radius,
            yaw_inertia: self.yaw_inertia,
            wheel_inertia: self.wheel_inertia,
            mass: self.mass,
        }
    }
}

/// Plant selection.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSettings {
    /// `wheel-space`, `rigid-body` or `design`.
    pub model: PlantKind,
}

/// Initial state of the robot.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialState {
    /// `(x0, y0, theta0)`, (m, m, rad).
    pub pose: [f64; 3],
    /// World velocity at t = 0 (default at rest).
    #[serde(default)]
    pub velocity: [f64; 3],
}

/// The reference, as an externally tagged table: `[reference.lemniscate]`,
/// `[reference.circle]` or `[reference.constant]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum ReferenceSettings {
    /// The paper's (48).
    Lemniscate {
        /// `A_x`, m.
        x_amplitude: f64,
        /// `w_x`, rad/s.
        x_frequency: f64,
        /// `A_y`, m.
        y_amplitude: f64,
        /// `w_y`, rad/s.
        y_frequency: f64,
        /// `A_theta`, rad.
        theta_amplitude: f64,
        /// `w_theta`, rad/s.
        theta_frequency: f64,
    },
    /// A circle.
    Circle {
        /// Centre, m.
        centre: [f64; 2],
        /// Radius, m.
        radius: f64,
        /// Rate along the circle, rad/s.
        angular_rate: f64,
        /// Heading at t = 0, rad.
        #[serde(default)]
        initial_heading: f64,
        /// Heading rate, rad/s.
        #[serde(default)]
        yaw_rate: f64,
    },
    /// A constant pose.
    Constant {
        /// `(x, y, theta)`.
        pose: [f64; 3],
    },
}

impl ReferenceSettings {
    /// The reference object.
    pub fn build(&self) -> AnyReference {
        match *self {
            ReferenceSettings::Lemniscate {
                x_amplitude,
                x_frequency,
                y_amplitude,
                y_frequency,
                theta_amplitude,
                theta_frequency,
            } => AnyReference::Lemniscate(Lemniscate {
                x_amplitude,
                x_frequency,
                y_amplitude,
                y_frequency,
                theta_amplitude,
                theta_frequency,
            }),
            ReferenceSettings::Circle {
                centre,
                radius,
                angular_rate,
                initial_heading,
                yaw_rate,
            } => AnyReference::Circle(Circle {
                centre,
                radius,
                angular_rate,
                initial_heading,
                yaw_rate,
            }),
            ReferenceSettings::Constant { pose } => AnyReference::Constant(ConstantPose { pose }),
        }
    }
}

/// The funnel (8), the same for the three axes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FunnelSettings {
    /// `eta0` (100).
    pub eta0: f64,
    /// `eta_inf` (0.01).
    pub eta_inf: f64,
    /// `a_eta`, 1/s (1).
    pub decay_rate: f64,
}

impl FunnelSettings {
    /// As the core type.
    pub fn build(&self) -> PrescribedPerformance {
        PrescribedPerformance {
            initial: self.eta0,
            terminal: self.eta_inf,
            decay_rate: self.decay_rate,
        }
    }
}

/// Observer selection: `[....observer.fxeso]` or `[....observer.linear]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum ObserverSettings {
    /// The FXESO (33).
    Fxeso {
        /// `k4`.
        k_x: f64,
        /// `h4`.
        h_x: f64,
        /// `kd`.
        k_d: f64,
        /// `hd`.
        h_d: f64,
        /// `wd`.
        w_d: f64,
        /// `mu1`.
        mu1: f64,
        /// `mu2`.
        mu2: f64,
        /// `nu1`.
        nu1: f64,
        /// `nu2`.
        nu2: f64,
    },
    /// A linear ESO.
    Linear {
        /// `beta1`.
        beta1: f64,
        /// `beta2`.
        beta2: f64,
    },
}

impl ObserverSettings {
    /// As the core type.
    pub fn build(&self) -> Observer {
        match *self {
            ObserverSettings::Fxeso {
                k_x,
                h_x,
                k_d,
                h_d,
                w_d,
                mu1,
                mu2,
                nu1,
                nu2,
            } => Observer::FixedTime(Fxeso {
                k_x,
                h_x,
                k_d,
                h_d,
                w_d,
                mu1,
                mu2,
                nu1,
                nu2,
            }),
            ObserverSettings::Linear { beta1, beta2 } => {
                Observer::Linear(LinearEso { beta1, beta2 })
            }
        }
    }

    fn key(&self) -> &'static str {
        match self {
            ObserverSettings::Fxeso { .. } => "fxeso",
            ObserverSettings::Linear { .. } => "linear",
        }
    }
}

/// Which input the observer is fed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObserverInputSetting {
    /// `taubar_applied = R J M^-1 tau_sat` (project default).
    #[default]
    Applied,
    /// The unsaturated command.
    Command,
}

impl ObserverInputSetting {
    fn build(self) -> ObserverInput {
        match self {
            ObserverInputSetting::Applied => ObserverInput::Applied,
            ObserverInputSetting::Command => ObserverInput::Command,
        }
    }
}

/// Gaussian sets per fuzzy input `(theta, xdot, ydot, thetadot)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FuzzySettings {
    /// Centres per input.
    pub centres: [Vec<f64>; 4],
    /// Spreads per input (same lengths, > 0).
    pub spreads: [Vec<f64>; 4],
}

/// FXAFC-G / FXAFC settings (Table 1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FxafcSettings {
    /// `a_1..a_3`.
    pub a_position: [f64; 3],
    /// `b_1..b_3`.
    pub b_position: [f64; 3],
    /// `a_4..a_6`.
    pub a_velocity: [f64; 3],
    /// `b_4..b_6`.
    pub b_velocity: [f64; 3],
    /// `lambda_f`.
    pub lambda_f: f64,
    /// `gamma_f` (not printed in the paper).
    pub gamma_f: f64,
    /// `kappa_f` (not printed in the paper).
    pub kappa_f: f64,
    /// `psi`, s.
    pub psi: f64,
    /// `2q - 1` as `[q1, q2]`, odd integers, `q1 > q2` (`[5, 3]`).
    pub power: [u32; 2],
    /// The funnel; absent = no transform (FXAFC).
    #[serde(default)]
    pub funnel: Option<FunnelSettings>,
    /// The observer.
    pub observer: ObserverSettings,
    /// Observer input (default `applied`).
    #[serde(default)]
    pub observer_input: ObserverInputSetting,
    /// Fuzzy sets (default 3 per input at {-1, 0, 1}, spread 1).
    #[serde(default)]
    pub fuzzy: Option<FuzzySettings>,
}

/// STSMC settings (Table 1 and NOTES.md section 7).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StsmcSettings {
    /// `K1`.
    pub k1: f64,
    /// `K2`.
    pub k2: f64,
    /// `lambda`, 1/s.
    pub lambda: f64,
    /// `D0`, N m s/rad.
    pub nominal_friction: [f64; 4],
    /// The observer (the paper's: linear, 20, 100).
    pub observer: ObserverSettings,
    /// Observer input (default `applied`).
    #[serde(default)]
    pub observer_input: ObserverInputSetting,
}

/// The three controllers of the comparison.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ControllerKind {
    /// FXAFC-G.
    FxafcG,
    /// FXAFC.
    Fxafc,
    /// STSMC.
    Stsmc,
}

impl ControllerKind {
    /// All three, in the paper's order.
    pub const ALL: [ControllerKind; 3] = [
        ControllerKind::FxafcG,
        ControllerKind::Fxafc,
        ControllerKind::Stsmc,
    ];

    /// `fxafc-g`, `fxafc`, `stsmc`.
    pub fn name(&self) -> &'static str {
        match self {
            ControllerKind::FxafcG => "fxafc-g",
            ControllerKind::Fxafc => "fxafc",
            ControllerKind::Stsmc => "stsmc",
        }
    }

    /// The section of the scenario file.
    pub fn section(&self) -> &'static str {
        match self {
            ControllerKind::FxafcG => "fxafc_g",
            ControllerKind::Fxafc => "fxafc",
            ControllerKind::Stsmc => "stsmc",
        }
    }

    /// Parses `fxafc-g`, `fxafc` or `stsmc`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// A built controller of any kind.
#[derive(Clone, Debug)]
pub enum BuiltController {
    /// FXAFC-G or FXAFC.
    Fxafc(Box<Fxafc>),
    /// STSMC.
    Stsmc(Box<Stsmc>),
}

/// A scenario problem, located in its file.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{file}:{line}:{column}: `{key}`: {message}")]
pub struct ScenarioError {
    /// The file (or `<string>`).
    pub file: String,
    /// 1-based line (0 if unknown).
    pub line: usize,
    /// 1-based column (0 if unknown).
    pub column: usize,
    /// The dotted key path, e.g. `fxafc_g.observer.fxeso.k_d`.
    pub key: String,
    /// What is wrong and what is allowed.
    pub message: String,
    /// Byte span in the source, if known.
    pub span: Option<Range<usize>>,
    /// The source text, for reports.
    pub source_text: String,
}

impl ScenarioError {
    /// An error at a byte span of `text` (line and column computed from it).
    pub fn at(
        file: &str,
        text: &str,
        key: &str,
        message: String,
        span: Option<Range<usize>>,
    ) -> Self {
        let (line, column) = span
            .as_ref()
            .map(|s| line_column(text, s.start))
            .unwrap_or((0, 0));
        ScenarioError {
            file: file.to_string(),
            line,
            column,
            key: key.to_string(),
            message,
            span,
            source_text: text.to_string(),
        }
    }

    /// An error about a file as a whole (unreadable, too large).
    pub fn whole_file(file: &str, message: String) -> Self {
        ScenarioError::at(file, "", "", message, None)
    }
}

/// Reads a scenario or sweep file, refusing files over [`MAX_FILE_BYTES`].
pub fn read_input_file(path: &Path) -> Result<String, ScenarioError> {
    let file = path.display().to_string();
    if let Ok(meta) = std::fs::metadata(path) {
        if meta.len() > MAX_FILE_BYTES {
            return Err(ScenarioError::whole_file(
                &file,
                format!(
                    "the file has {} bytes; scenario and sweep files are at most {MAX_FILE_BYTES} bytes",
                    meta.len()
                ),
            ));
        }
    }
    std::fs::read_to_string(path)
        .map_err(|e| ScenarioError::whole_file(&file, format!("cannot read the file: {e}")))
}

impl Scenario {
    /// Reads and validates a scenario file.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let text = read_input_file(path)?;
        Scenario::from_toml(&text, &path.display().to_string())
    }

    /// Parses and validates scenario text; `file` names it in errors.
    pub fn from_toml(text: &str, file: &str) -> Result<Scenario, ScenarioError> {
        let locate = |key: String, message: String, span: Option<Range<usize>>| {
            ScenarioError::at(file, text, &key, message, span)
        };
        let deserializer = toml::Deserializer::parse(text)
            .map_err(|e| locate(String::new(), e.message().to_string(), e.span()))?;
        let scenario: Scenario = serde_path_to_error::deserialize(deserializer).map_err(|e| {
            let key = e.path().to_string();
            let inner = e.into_inner();
            let span = inner.span().or_else(|| key_span(text, &key));
            locate(
                if key == "." { String::new() } else { key },
                with_suggestion(inner.message()),
                span,
            )
        })?;
        scenario.validate().map_err(|(key, message)| {
            let span = key_span(text, &key);
            locate(key, message, span)
        })?;
        Ok(scenario)
    }

    /// Checks every value; returns the offending key path and a message.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let bad = |key: &str, msg: String| Err((key.to_string(), msg));
        let s = &self.simulation;
        for (key, v) in [
            ("simulation.t_end", s.t_end),
            ("simulation.dt", s.dt),
            ("simulation.record_interval", s.record_interval),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(key, format!("must be a finite number > 0, got {v}"));
            }
        }
        if s.dt > s.t_end {
            return bad(
                "simulation.dt",
                format!(
                    "step {} s is larger than the horizon t_end = {} s",
                    s.dt, s.t_end
                ),
            );
        }
        if !is_multiple(s.t_end, s.dt) {
            return bad(
                "simulation.t_end",
                format!("must be a whole number of steps dt = {} s", s.dt),
            );
        }
        if !is_multiple(s.record_interval, s.dt) {
            return bad(
                "simulation.record_interval",
                format!("must be a whole multiple of dt = {} s", s.dt),
            );
        }
        if !(s.steady_state_from.is_finite()
            && s.steady_state_from >= 0.0
            && s.steady_state_from < s.t_end)
        {
            return bad(
                "simulation.steady_state_from",
                format!("must be in [0, t_end), got {}", s.steady_state_from),
            );
        }
        if !(s.settle_threshold.is_finite() && s.settle_threshold > 0.0) {
            return bad(
                "simulation.settle_threshold",
                format!("must be > 0, got {}", s.settle_threshold),
            );
        }
        if let Some([a, b]) = s.detail_window {
            if !(a.is_finite() && b.is_finite() && 0.0 <= a && a < b && b <= s.t_end) {
                return bad(
                    "simulation.detail_window",
                    format!("must satisfy 0 <= t0 < t1 <= t_end, got [{a}, {b}]"),
                );
            }
        }
        if let Err(e) = self.robot.parameters().validate() {
            return Err(locate_parameter("robot", &e));
        }
        if let Err(e) = RobotModel::new(self.robot.parameters()) {
            return Err(locate_parameter("robot", &e));
        }
        if !(self.robot.torque_limit.is_finite() && self.robot.torque_limit > 0.0) {
            return bad(
                "robot.torque_limit",
                format!(
                    "must be a finite number > 0 N m, got {}",
                    self.robot.torque_limit
                ),
            );
        }
        self.validate_conditions()?;
        let f = &self.friction;
        for i in 0..4 {
            for (name, v) in [
                ("base", f.base[i]),
                ("amplitude", f.amplitude[i]),
                ("frequency", f.frequency[i]),
                ("phase", f.phase[i]),
            ] {
                if !v.is_finite() {
                    return bad(
                        &format!("friction.{name}"),
                        format!("entry {} must be finite, got {v}", i + 1),
                    );
                }
            }
        }
        if f.lower_bound() < 0.0 {
            return bad(
                "friction.base",
                format!(
                    "friction must stay >= 0: base - |amplitude| reaches {}",
                    f.lower_bound()
                ),
            );
        }
        for (i, t) in self.disturbance.sinusoids.iter().enumerate() {
            let key = format!("disturbance.sinusoids[{i}]");
            if !(1..=4).contains(&t.wheel) {
                return bad(
                    &format!("{key}.wheel"),
                    format!("wheel must be 1, 2, 3 or 4, got {}", t.wheel),
                );
            }
            if !(t.amplitude.is_finite() && t.frequency.is_finite() && t.phase.is_finite()) {
                return bad(
                    &key,
                    "amplitude, frequency and phase must be finite".to_string(),
                );
            }
        }
        for (key, arr) in [
            ("initial.pose", self.initial.pose),
            ("initial.velocity", self.initial.velocity),
        ] {
            if arr.iter().any(|v| !v.is_finite()) {
                return bad(key, "entries must be finite".to_string());
            }
        }
        let r = self.reference.build();
        for t in [0.0, s.t_end] {
            let smp = r.sample(t);
            if smp
                .pose
                .iter()
                .chain(smp.velocity.iter())
                .chain(smp.acceleration.iter())
                .any(|v| !v.is_finite())
            {
                return bad("reference", "parameters must be finite".to_string());
            }
        }
        for kind in ControllerKind::ALL {
            if self.section(kind) {
                self.build_controller(kind).map_err(|e| e.located)?;
            }
        }
        Ok(())
    }

    fn validate_conditions(&self) -> Result<(), (String, String)> {
        let s = &self.simulation;
        if let Some(sampling) = &self.sampling {
            let rate = sampling.rate;
            if !(rate.is_finite() && rate > 0.0) {
                return Err((
                    "sampling.rate".into(),
                    format!("must be a finite rate > 0 Hz, got {rate}"),
                ));
            }
            let period = sampling.period();
            if !is_multiple(period, s.dt) {
                return Err((
                    "sampling.rate".into(),
                    format!(
                        "the sample period 1/{rate} = {period} s must be a whole multiple of the plant step simulation.dt = {} s",
                        s.dt
                    ),
                ));
            }
            if !is_multiple(s.t_end, period) {
                return Err((
                    "simulation.t_end".into(),
                    format!("must be a whole number of sample periods 1/{rate} s"),
                ));
            }
        }
        if let Some(sensor) = &self.sensor {
            if self.sampling.is_none() {
                return Err((
                    "sensor".into(),
                    "a [sensor] table needs a [sampling] table: noise, quantisation and delay are defined per controller sample".into(),
                ));
            }
            sensor
                .validate()
                .map_err(|(key, msg)| (format!("sensor.{key}"), msg))?;
        }
        let a = &self.actuator;
        if !(a.time_constant.is_finite() && a.time_constant >= 0.0) {
            return Err((
                "actuator.time_constant".into(),
                format!("must be a finite number >= 0 s, got {}", a.time_constant),
            ));
        }
        self.mismatch
            .validate()
            .map_err(|(key, msg)| (format!("mismatch.{key}"), msg))?;
        RobotModel::new(self.plant_parameters())
            .map(|_| ())
            .map_err(|e| {
                (
                    "mismatch".to_string(),
                    format!("the plant's parameters (robot x mismatch) are invalid: {e}"),
                )
            })
    }

    fn section(&self, kind: ControllerKind) -> bool {
        match kind {
            ControllerKind::FxafcG => self.fxafc_g.is_some(),
            ControllerKind::Fxafc => self.fxafc.is_some(),
            ControllerKind::Stsmc => self.stsmc.is_some(),
        }
    }

    /// The controllers this scenario configures.
    pub fn controllers(&self) -> Vec<ControllerKind> {
        ControllerKind::ALL
            .into_iter()
            .filter(|k| self.section(*k))
            .collect()
    }

    /// The robot model (plant and controllers' nominal model).
    pub fn robot_model(&self) -> RobotModel {
        RobotModel::new(self.robot.parameters()).expect("validated")
    }

    /// The true robot's parameters: `[robot]` scaled by `[mismatch]`.
    pub fn plant_parameters(&self) -> RobotParameters {
        let m = &self.mismatch;
        let mut parameters = self.robot.parameters();
        parameters.mass *= m.mass;
        parameters.yaw_inertia *= m.yaw_inertia;
        parameters.wheel_inertia *= m.wheel_inertia;
        parameters
    }

    /// The plant: the nominal robot scaled by `[mismatch]`.
    pub fn plant(&self) -> Plant {
        let m = &self.mismatch;
        let mut friction = self.friction.clone();
        for i in 0..4 {
            friction.base[i] *= m.friction;
            friction.amplitude[i] *= m.friction;
        }
        Plant {
            kind: self.plant.model,
            model: RobotModel::new(self.plant_parameters()).expect("validated"),
            friction,
            disturbance: self.disturbance.clone(),
        }
    }

    /// The wheel drives.
    pub fn actuator(&self) -> Actuator {
        Actuator {
            limit: self.robot.torque_limit,
            saturation: self.actuator.saturation,
            time_constant: self.actuator.time_constant,
        }
    }

    /// The funnel used to score every controller (`bound_margin`, `max_abs_z`):
    /// FXAFC-G's, or the paper's if the scenario has none.
    pub fn scoring_funnel(&self) -> PrescribedPerformance {
        self.fxafc_g
            .as_ref()
            .and_then(|s| s.funnel)
            .map(|f| f.build())
            .unwrap_or(PrescribedPerformance::PAPER)
    }

    /// Initial pose and velocity.
    pub fn initial_state(&self) -> (Vector3<f64>, Vector3<f64>) {
        (
            Vector3::from(self.initial.pose),
            Vector3::from(self.initial.velocity),
        )
    }

    /// Builds a controller, with located errors.
    pub fn build_controller(&self, kind: ControllerKind) -> Result<BuiltController, BuildError> {
        let section = kind.section();
        let missing = || BuildError {
            located: (
                section.to_string(),
                format!(
                    "the scenario has no [{section}] table, needed for --controller {}",
                    kind.name()
                ),
            ),
        };
        match kind {
            ControllerKind::FxafcG | ControllerKind::Fxafc => {
                let s = if kind == ControllerKind::FxafcG {
                    self.fxafc_g.as_ref()
                } else {
                    self.fxafc.as_ref()
                }
                .ok_or_else(missing)?;
                let c = build_fxafc(s, section).map_err(|located| BuildError { located })?;
                if let Some(funnel) = c.funnel() {
                    let (pose, _) = self.initial_state();
                    let r = self.reference.build().sample(0.0);
                    for i in 0..3 {
                        let e = pose[i] - r.pose[i];
                        let eta = funnel[i].bound(0.0).0;
                        if e.abs() >= eta {
                            return Err(BuildError {
                                located: (
                                    format!("{section}.funnel.eta0"),
                                    format!(
                                        "the funnel is infeasible from the start on axis {}: |e(0)| = {} >= eta(0) = {} (by {}); raise eta0 above {}",
                                        mecanum_control::error::AXIS_NAMES[i],
                                        e.abs(),
                                        eta,
                                        e.abs() - eta,
                                        e.abs()
                                    ),
                                ),
                            });
                        }
                    }
                }
                Ok(BuiltController::Fxafc(Box::new(c)))
            }
            ControllerKind::Stsmc => {
                let s = self.stsmc.as_ref().ok_or_else(missing)?;
                let observer = s.observer.build();
                let c = Stsmc::new(
                    StsmcGains {
                        k1: s.k1,
                        k2: s.k2,
                        lambda: s.lambda,
                    },
                    observer,
                    s.observer_input.build(),
                    self.robot_model(),
                    Vector4::from(s.nominal_friction),
                )
                .map_err(|e| BuildError {
                    located: locate_controller_parameter(section, s.observer.key(), &e),
                })?;
                Ok(BuiltController::Stsmc(Box::new(c)))
            }
        }
    }
}

/// A controller that could not be built: `(key path, message)`.
#[derive(Clone, Debug, PartialEq)]
pub struct BuildError {
    /// Key path and message.
    pub located: (String, String),
}

fn build_fxafc(s: &FxafcSettings, section: &str) -> Result<Fxafc, (String, String)> {
    let gains = FxafcGains {
        a_position: s.a_position,
        b_position: s.b_position,
        a_velocity: s.a_velocity,
        b_velocity: s.b_velocity,
        lambda_f: s.lambda_f,
        gamma_f: s.gamma_f,
        kappa_f: s.kappa_f,
        psi: s.psi,
        power: OddPower {
            numerator: s.power[0],
            denominator: s.power[1],
        },
    };
    let basis = match &s.fuzzy {
        None => FuzzyBasis::default(),
        Some(f) => {
            let mut sets = [MembershipSets::project_default(); FUZZY_INPUTS];
            for i in 0..FUZZY_INPUTS {
                let (nc, ns) = (f.centres[i].len(), f.spreads[i].len());
                if nc != ns {
                    return Err((
                        format!("{section}.fuzzy.spreads"),
                        format!(
                            "input {i} ({}): centres and spreads need the same number of entries, one spread per set: centres has {nc}, spreads has {ns}",
                            FUZZY_INPUT_NAMES[i]
                        ),
                    ));
                }
                sets[i] = MembershipSets::new(i, &f.centres[i], &f.spreads[i]).map_err(|e| {
                    let key = if f.centres[i].len() != f.spreads[i].len() || f.centres[i].is_empty()
                    {
                        format!("{section}.fuzzy.centres")
                    } else if matches!(
                        e,
                        ParameterError::NotPositive { .. }
                            | ParameterError::NotFinite {
                                name: "fuzzy spread"
                            }
                    ) {
                        format!("{section}.fuzzy.spreads")
                    } else {
                        format!("{section}.fuzzy.centres")
                    };
                    let extra = if f.centres[i].len() != f.spreads[i].len() {
                        format!(
                            " (centres has {}, spreads has {})",
                            f.centres[i].len(),
                            f.spreads[i].len()
                        )
                    } else {
                        String::new()
                    };
                    (
                        key,
                        format!("input {} ({}): {e}{extra}", i, FUZZY_INPUT_NAMES[i]),
                    )
                })?;
            }
            FuzzyBasis::new(sets).map_err(|e| (format!("{section}.fuzzy"), e.to_string()))?
        }
    };
    let funnel = s.funnel.map(|f| [f.build(); 3]);
    Fxafc::new(
        gains,
        funnel,
        basis,
        s.observer.build(),
        s.observer_input.build(),
    )
    .map_err(|e| locate_controller_parameter(section, s.observer.key(), &e))
}

const FUZZY_INPUT_NAMES: [&str; 4] = ["theta", "xdot", "ydot", "thetadot"];

/// The key path of a core parameter error inside a controller section.
fn locate_controller_parameter(
    section: &str,
    observer: &str,
    e: &ParameterError,
) -> (String, String) {
    let field = match e {
        ParameterError::NotPositive { name, .. }
        | ParameterError::Negative { name, .. }
        | ParameterError::NotFinite { name }
        | ParameterError::ExponentRange { name, .. }
        | ParameterError::ExponentRelation { name, .. } => match *name {
            "eta0" => "funnel.eta0".to_string(),
            "eta_inf" => "funnel.eta_inf".to_string(),
            "a_eta" => "funnel.decay_rate".to_string(),
            "k4" => format!("observer.{observer}.k_x"),
            "h4" => format!("observer.{observer}.h_x"),
            "kd" => format!("observer.{observer}.k_d"),
            "hd" => format!("observer.{observer}.h_d"),
            "wd" => format!("observer.{observer}.w_d"),
            n @ ("mu1" | "mu2" | "nu1" | "nu2" | "beta1" | "beta2") => {
                format!("observer.{observer}.{n}")
            }
            n => n.to_string(),
        },
        ParameterError::OddPower { .. } => "power".to_string(),
        ParameterError::NotHurwitz { matrix, values, .. } => match (*matrix, values.0 > 0.0) {
            ("P1", true) => format!("observer.{observer}.k_d"),
            ("P1", false) => format!("observer.{observer}.k_x"),
            ("P2", true) => format!("observer.{observer}.h_d"),
            ("P2", false) => format!("observer.{observer}.h_x"),
            (_, true) => format!("observer.{observer}.beta2"),
            (_, false) => format!("observer.{observer}.beta1"),
        },
        ParameterError::FunnelOrder { .. } => "funnel.eta0".to_string(),
        ParameterError::FuzzySetCount { .. } | ParameterError::FuzzyRuleCount { .. } => {
            "fuzzy".to_string()
        }
        ParameterError::StateLength { .. } | ParameterError::Degenerate { .. } => String::new(),
    };
    (format!("{section}.{field}"), e.to_string())
}

fn locate_parameter(section: &str, e: &ParameterError) -> (String, String) {
    match e {
        ParameterError::NotPositive { name, .. }
        | ParameterError::NotFinite { name }
        | ParameterError::Negative { name, .. } => (format!("{section}.{name}"), e.to_string()),
        _ => (section.to_string(), e.to_string()),
    }
}

/// Adds "did you mean `x`?" to serde's "unknown field/variant `y`, expected
/// one of ..." messages when one of the allowed names is within two edits
/// (three for names of six letters or more), or the same letters spelt
/// differently (`wheelspace` for `wheel-space`).
pub fn with_suggestion(message: &str) -> String {
    let Some(rest) = message
        .strip_prefix("unknown field `")
        .or_else(|| message.strip_prefix("unknown variant `"))
    else {
        return message.to_string();
    };
    let Some((given, allowed)) = rest.split_once('`') else {
        return message.to_string();
    };
    let candidates: Vec<&str> = allowed.split('`').skip(1).step_by(2).collect();
    let squash = |s: &str| -> String {
        s.chars()
            .filter(|c| c.is_alphanumeric())
            .flat_map(char::to_lowercase)
            .collect()
    };
    let best = candidates
        .iter()
        .map(|c| {
            let d = if squash(c) == squash(given) {
                0
            } else {
                edit_distance(&given.to_lowercase(), &c.to_lowercase())
            };
            (d, *c)
        })
        .min_by_key(|(d, _)| *d);
    match best {
        Some((d, c)) if d <= 2 || (d <= 3 && given.chars().count() >= 6) => {
            format!("{message}; did you mean `{c}`?")
        }
        _ => message.to_string(),
    }
}

/// Levenshtein distance.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut previous = row[0];
        row[0] = i + 1;
        for j in 0..b.len() {
            let substitution = previous + usize::from(ca != b[j]);
            previous = row[j + 1];
            row[j + 1] = substitution.min(row[j] + 1).min(row[j + 1] + 1);
        }
    }
    row[b.len()]
}

/// True if `a / b` is a whole number >= 1, to 1e-9 relative precision
/// (a horizon or record interval that is a whole number of steps).
pub fn is_multiple(a: f64, b: f64) -> bool {
    let n = (a / b).round();
    n >= 1.0 && (n * b - a).abs() <= 1e-9 * a.abs().max(b)
}

/// 1-based line and column of a byte offset.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before
        .rsplit('\n')
        .next()
        .map(|l| l.chars().count())
        .unwrap_or(0)
        + 1;
    (line, column)
}

/// The byte span of a dotted key path (`a.b[2].c`) in TOML text, if present;
/// falls back to the nearest enclosing key that is present.
pub fn key_span(text: &str, path: &str) -> Option<Range<usize>> {
    let mut parts: Vec<(&str, Option<usize>)> = Vec::new();
    for seg in path.split('.').filter(|s| !s.is_empty()) {
        match seg.split_once('[') {
            Some((name, idx)) => parts.push((name, idx.trim_end_matches(']').parse().ok())),
            None => parts.push((seg, None)),
        }
    }
    key_span_in(text, &parts)
}

/// [`key_span`] for a path given as (key, optional array index) segments, so
/// a key may itself contain dots (a quoted TOML key like `"simulation.t_end"`).
pub fn key_span_in(text: &str, parts: &[(&str, Option<usize>)]) -> Option<Range<usize>> {
    use toml::de::{DeTable, DeValue};
    let doc = DeTable::parse(text).ok()?;
    let mut table = doc.get_ref();
    let mut best: Option<Range<usize>> = None;
    for &(name, index) in parts {
        let Some((key, value)) = table.iter().find(|(k, _)| k.get_ref().as_ref() == name) else {
            return best;
        };
        best = Some(key.span());
        let mut value = value;
        if let Some(i) = index {
            if let DeValue::Array(a) = value.get_ref() {
                if let Some(v) = a.get(i) {
                    best = Some(v.span());
                    value = v;
                }
            }
        }
        match value.get_ref() {
            DeValue::Table(t) => table = t,
            _ => return best,
        }
    }
    best
}
