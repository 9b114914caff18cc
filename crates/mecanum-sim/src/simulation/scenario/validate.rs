//! Checks of a parsed scenario: every value that serde's types do not
//! already rule out, each problem returned as `(key path, message)`.

use mecanum_control::error::Num;
use mecanum_control::{ParameterError, Reference, RobotModel};

use super::schema::Scenario;
use crate::simulation::floor::check_floor_friction;
use crate::simulation::input::quoted;
use crate::simulation::mujoco::mjcf::MassBudget;
use crate::simulation::plant::PlantKind;
use crate::simulation::time_grid::{check_detail_window, is_multiple};

/// A problem: the dotted key path and what is wrong.
type Problem = (String, String);

fn bad(key: &str, message: String) -> Result<(), Problem> {
    Err((key.to_string(), message))
}

/// The fastest drive lag a run integrates, in steps: `time_constant >= 0.5
/// dt` (RK4 diverges on a decay at rate 1/T once dt/T > 2.785).
pub const MIN_LAG_STEPS: f64 = 0.5;

impl Scenario {
    /// Checks every value; returns the offending key path and a message.
    pub fn validate(&self) -> Result<(), Problem> {
        self.validate_name()?;
        self.validate_simulation()?;
        self.validate_robot()?;
        self.validate_conditions()?;
        self.validate_plant()?;
        self.validate_friction()?;
        self.validate_disturbance()?;
        self.validate_initial()?;
        self.validate_reference()?;
        self.validate_controllers()
    }

    fn validate_simulation(&self) -> Result<(), Problem> {
        let s = &self.simulation;
        for (key, v) in [
            ("simulation.t_end", s.t_end),
            ("simulation.dt", s.dt),
            ("simulation.record_interval", s.record_interval),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(key, format!("must be a finite number > 0, got {}", Num(v)));
            }
        }
        if s.dt > s.t_end {
            return bad(
                "simulation.dt",
                format!(
                    "step {} s is larger than the horizon t_end = {} s",
                    Num(s.dt),
                    Num(s.t_end)
                ),
            );
        }
        if !is_multiple(s.t_end, s.dt) {
            return bad(
                "simulation.t_end",
                format!("must be a whole number of steps dt = {} s", Num(s.dt)),
            );
        }
        if !is_multiple(s.record_interval, s.dt) {
            return bad(
                "simulation.record_interval",
                format!("must be a whole multiple of dt = {} s", Num(s.dt)),
            );
        }
        if !(s.steady_state_from.is_finite() && s.steady_state_from >= 0.0) {
            return bad(
                "simulation.steady_state_from",
                format!("must be in [0, t_end), got {}", Num(s.steady_state_from)),
            );
        }
        if !(s.settle_threshold.is_finite() && s.settle_threshold > 0.0) {
            return bad(
                "simulation.settle_threshold",
                format!("must be > 0, got {}", Num(s.settle_threshold)),
            );
        }
        if let Some([a, b]) = s.detail_window {
            if !(a.is_finite() && b.is_finite() && 0.0 <= a && a < b) {
                return bad(
                    "simulation.detail_window",
                    format!(
                        "must satisfy 0 <= t0 < t1 <= t_end, got [{}, {}]",
                        Num(a),
                        Num(b)
                    ),
                );
            }
        }
        self.validate_windows()?;
        check_detail_window(s.detail_window, s.dt)
            .map_err(|m| ("simulation.detail_window".to_string(), m))?;
        Ok(())
    }

    /// The windows that must lie inside the horizon, checked together: one
    /// error names every one that does not, with values that would fit
    /// (the fractions of the horizon that the paper's scenarios use).
    fn validate_windows(&self) -> Result<(), Problem> {
        let s = &self.simulation;
        let t = s.t_end;
        let mut outside = Vec::new();
        let mut fitting = Vec::new();
        if s.steady_state_from >= t {
            outside.push((
                "simulation.steady_state_from",
                format!("steady_state_from = {}", Num(s.steady_state_from)),
            ));
            fitting.push(format!("steady_state_from = {}", Num(0.2 * t)));
        }
        if let Some([a, b]) = s.detail_window {
            if b > t {
                outside.push((
                    "simulation.detail_window",
                    format!("detail_window = [{}, {}]", Num(a), Num(b)),
                ));
                fitting.push(format!(
                    "detail_window = [{}, {}]",
                    Num(0.6 * t),
                    Num(0.62 * t)
                ));
            }
        }
        let Some((key, _)) = outside.first() else {
            return Ok(());
        };
        let given: Vec<&str> = outside.iter().map(|(_, v)| v.as_str()).collect();
        bad(
            key,
            format!(
                "{} {} not fit the horizon t_end = {} s (steady_state_from must be below it, the detail window inside it); values that would: {} (a window that only the horizon changed, by `--t-end` or an override, follows it by itself)",
                given.join(" and "),
                if given.len() > 1 { "do" } else { "does" },
                Num(t),
                fitting.join(", ")
            ),
        )
    }

    /// The scenario's name goes into output file names: letters, digits,
    /// `-`, `_` and `.`, starting with a letter or digit, at most 64.
    fn validate_name(&self) -> Result<(), Problem> {
        let n = &self.name;
        let allowed = |c: char| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.');
        let first_ok = n.chars().next().is_some_and(|c| c.is_ascii_alphanumeric());
        if first_ok && n.len() <= 64 && n.chars().all(allowed) {
            return Ok(());
        }
        bad(
            "name",
            format!(
                "{} is not a valid scenario name: it names the output files, so it may hold only letters, digits, `-`, `_` and `.`, start with a letter or digit, and have at most 64 characters (no `/`, no spaces)",
                quoted(n)
            ),
        )
    }

    fn validate_robot(&self) -> Result<(), Problem> {
        if let Err(e) = self.robot.validate() {
            return Err(locate_parameter("robot", &e));
        }
        if let Err(e) = RobotModel::new(self.robot) {
            return Err(locate_parameter("robot", &e));
        }
        Ok(())
    }

    fn validate_conditions(&self) -> Result<(), Problem> {
        let s = &self.simulation;
        if let Some(sampling) = &self.sampling {
            let rate = sampling.rate;
            if !(rate.is_finite() && rate > 0.0) {
                return bad(
                    "sampling.rate",
                    format!("must be a finite rate > 0 Hz, got {}", Num(rate)),
                );
            }
            let period = sampling.period();
            if !is_multiple(period, s.dt) {
                return bad(
                    "sampling.rate",
                    format!(
                        "the sample period 1/{} = {} s must be a whole multiple of the plant step simulation.dt = {} s",
                        Num(rate),
                        Num(period),
                        Num(s.dt)
                    ),
                );
            }
            if !is_multiple(s.t_end, period) {
                return bad(
                    "simulation.t_end",
                    format!("must be a whole number of sample periods 1/{} s", Num(rate)),
                );
            }
        }
        if let Some(sensor) = &self.sensor {
            if self.sampling.is_none() {
                return bad(
                    "sensor",
                    "a [sensor] table needs a [sampling] table: noise, quantisation and delay are defined per controller sample".into(),
                );
            }
            sensor
                .validate()
                .map_err(|(key, msg)| (format!("sensor.{key}"), msg))?;
        }
        self.validate_actuator()?;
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

    /// The floor's friction; `[plant.mujoco]`: read only by `model = "mujoco"`, checked against
    /// the true robot's wheel radius and the step; the robot must leave
    /// room for the generated model's wheels.
    fn validate_plant(&self) -> Result<(), Problem> {
        check_floor_friction(self.plant.floor_friction)
            .map_err(|msg| ("plant.floor_friction".to_string(), msg))?;
        if self.plant.model != PlantKind::Mujoco {
            if self.plant.mujoco.is_none() {
                return Ok(());
            }
            return bad(
                "plant.mujoco",
                format!(
                    "is read only by model = \"mujoco\", and the plant is \"{}\": remove the table or set plant.model = \"mujoco\"",
                    self.plant.model.name()
                ),
            );
        }
        let settings = &self.plant.mujoco.unwrap_or_default();
        let parameters = self.plant_parameters();
        settings
            .validate(parameters.wheel_radius, self.simulation.dt)
            .map_err(|(key, msg)| (format!("plant.mujoco.{key}"), msg))?;
        MassBudget::of(&parameters, settings)
            .map(|_| ())
            .map_err(|msg| ("plant.mujoco".to_string(), msg))
    }

    fn validate_actuator(&self) -> Result<(), Problem> {
        let a = &self.actuator;
        if let Some(friction) = a.null_space_friction {
            if let Some(bad_value) = friction.iter().find(|d| !(d.is_finite() && **d >= 0.0)) {
                return bad(
                    "actuator.null_space_friction",
                    format!(
                        "must be four finite numbers >= 0 N m s/rad (each wheel's friction as the drives estimate it), got {}",
                        Num(*bad_value)
                    ),
                );
            }
        }
        if !(a.torque_limit.is_finite() && a.torque_limit > 0.0) {
            return bad(
                "actuator.torque_limit",
                format!(
                    "must be a finite number > 0 N m, got {}",
                    Num(a.torque_limit)
                ),
            );
        }
        if !(a.time_constant.is_finite() && a.time_constant >= 0.0) {
            return bad(
                "actuator.time_constant",
                format!(
                    "must be a finite number >= 0 s, got {}",
                    Num(a.time_constant)
                ),
            );
        }
        // RK4 on the lag's decay at rate 1/T is stable only for dt/T < 2.785
        // (the real end of its stability region): a faster lag diverges
        // numerically, which is not the controller's doing. A margin keeps
        // the decay accurate as well as stable.
        let dt = self.simulation.dt;
        let least = MIN_LAG_STEPS * dt;
        if a.time_constant > 0.0 && a.time_constant < least {
            return bad(
                "actuator.time_constant",
                format!(
                    "{} s is too fast for the step dt = {} s: RK4 integrates a lag stably only if time_constant >= {MIN_LAG_STEPS} dt = {} s; raise it, set 0 for no lag, or lower simulation.dt",
                    Num(a.time_constant),
                    Num(dt),
                    Num(least)
                ),
            );
        }
        Ok(())
    }

    fn validate_friction(&self) -> Result<(), Problem> {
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
        Ok(())
    }

    fn validate_disturbance(&self) -> Result<(), Problem> {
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
        Ok(())
    }

    fn validate_initial(&self) -> Result<(), Problem> {
        for (key, arr) in [
            ("initial.pose", self.initial.pose),
            ("initial.velocity", self.initial.velocity),
        ] {
            if arr.iter().any(|v| !v.is_finite()) {
                return bad(key, "entries must be finite".to_string());
            }
        }
        Ok(())
    }

    fn validate_reference(&self) -> Result<(), Problem> {
        use crate::simulation::path_reference::PathReference;
        let key = match &self.reference {
            PathReference::Analytic(_) => "reference",
            PathReference::Table { .. } => "reference.table.file",
            PathReference::Waypoints { waypoints, path } => {
                if path.is_none() {
                    let (key, message) = waypoints.path().expect_err("no path: it failed");
                    return bad(&format!("reference.waypoints.{key}"), message);
                }
                "reference.waypoints.t"
            }
        };
        if let Some((a, b)) = self.reference.span() {
            // A time far beyond the horizon is represented more coarsely than
            // the step (1e16 s is spaced 2 s apart in f64): the spline through
            // it loses the path to round-off. Refuse it before the run.
            let dt = self.simulation.dt;
            for (t, which) in [(a, "first"), (b, "last")] {
                let spacing = ulp(t.abs());
                if !(spacing <= 1e-6 * dt) {
                    return bad(
                        key,
                        format!(
                            "the path's {which} time t = {} s is too large to be resolved at the step dt = {} s (floating-point times that large are {} s apart); keep the path's times within {} s",
                            Num(t),
                            Num(dt),
                            Num(spacing),
                            Num(largest_resolved_time(dt))
                        ),
                    );
                }
            }
            let t_end = self.simulation.t_end;
            if a > 0.0 {
                return bad(
                    key,
                    format!(
                        "the path covers [{}, {}] s, but the run goes from 0 to t_end = {} s: the poses must span the run (start them at t = 0)",
                        Num(a),
                        Num(b),
                        Num(t_end)
                    ),
                );
            }
            if b < t_end {
                return bad(
                    key,
                    format!(
                        "the path covers [{}, {}] s, but the run goes from 0 to t_end = {} s: the poses must span the run. Set `t_end = {}` in the file's [simulation] (the inherited windows follow it) or run with --t-end {}",
                        Num(a),
                        Num(b),
                        Num(t_end),
                        Num(b),
                        Num(b)
                    ),
                );
            }
        }
        for t in [0.0, self.simulation.t_end] {
            let smp = self.reference.sample(t);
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
        Ok(())
    }

    fn validate_controllers(&self) -> Result<(), Problem> {
        for id in self.controller_ids() {
            self.build_controller(id)?;
        }
        Ok(())
    }
}

/// The key path of a core parameter error in a table at `section`.
fn locate_parameter(section: &str, e: &ParameterError) -> Problem {
    match e.field() {
        Some(name) => (format!("{section}.{name}"), e.to_string()),
        None => (section.to_string(), e.to_string()),
    }
}

/// The spacing of `f64` values at `t` (its unit in the last place).
fn ulp(t: f64) -> f64 {
    if !t.is_finite() {
        return f64::INFINITY;
    }
    f64::from_bits(t.to_bits() + 1) - t
}

/// The largest time whose `f64` spacing is at most `1e-6 dt`.
fn largest_resolved_time(dt: f64) -> f64 {
    // Spacing at t is t * 2^-52 (to a factor of 2).
    1e-6 * dt * 2f64.powi(52)
}
