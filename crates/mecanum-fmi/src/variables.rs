//! The fixed variables of the two units (inputs and outputs), one table
//! each, read by both the unit's `modelDescription.xml` and its run-time
//! code, so the two cannot disagree. The value references are the indices
//! into these tables plus a base per kind; a controller's parameters
//! (from its scenario table) follow in [`crate::parameters`].

/// Which unit an FMU holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UnitKind {
    /// One controller of the scenario: the measurement (and optionally the
    /// reference) in, the wheel torques out, sampled at the scenario's rate.
    Controller,
    /// The scenario's robot: the wheel torques in, the pose and velocity
    /// its sensor measures, the wheel speeds and the true pose and
    /// velocity out.
    Plant,
}

impl UnitKind {
    /// The name in the unit's `resources/unit.toml`.
    pub fn name(self) -> &'static str {
        match self {
            UnitKind::Controller => "controller",
            UnitKind::Plant => "plant",
        }
    }

    /// The kind a `resources/unit.toml` names.
    pub fn of_name(name: &str) -> Option<UnitKind> {
        match name {
            "controller" => Some(UnitKind::Controller),
            "plant" => Some(UnitKind::Plant),
            _ => None,
        }
    }

    /// The unit's inputs, in value-reference order from [`INPUT_BASE`].
    pub fn inputs(self) -> &'static [Variable] {
        match self {
            UnitKind::Controller => CONTROLLER_INPUTS,
            UnitKind::Plant => PLANT_INPUTS,
        }
    }

    /// The unit's outputs, in value-reference order from [`OUTPUT_BASE`].
    pub fn outputs(self) -> &'static [Variable] {
        match self {
            UnitKind::Controller => CONTROLLER_OUTPUTS,
            UnitKind::Plant => PLANT_OUTPUTS,
        }
    }
}

/// An input or output of a unit: a real number.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variable {
    /// The FMI name (flat naming: the connection between the two units
    /// goes by equal names: `torque[i]`, `pose.x`, ...).
    pub name: &'static str,
    /// Its unit, one of [`UNITS`].
    pub unit: &'static str,
    /// What it is.
    pub description: &'static str,
}

/// The units the variables use, with their SI base-unit exponents
/// (kg, m, s, rad) for `UnitDefinitions`.
pub const UNITS: [(&str, [i8; 4]); 10] = [
    ("m", [0, 1, 0, 0]),
    ("rad", [0, 0, 0, 1]),
    ("m/s", [0, 1, -1, 0]),
    ("rad/s", [0, 0, -1, 1]),
    ("m/s2", [0, 1, -2, 0]),
    ("rad/s2", [0, 0, -2, 1]),
    ("N.m", [1, 2, -2, 0]),
    ("s", [0, 0, 1, 0]),
    ("1/s", [0, 0, -1, 0]),
    ("N.m.s/rad", [1, 2, -1, -1]),
];

/// The value reference of input 0.
pub const INPUT_BASE: u32 = 0;
/// The value reference of output 0.
pub const OUTPUT_BASE: u32 = 100;
/// The value reference of the first controller parameter (Real and
/// Integer ones alike, numbered in one run).
pub const PARAMETER_BASE: u32 = 1000;
/// The value reference of the Boolean parameter `reference_from_inputs`.
pub const REFERENCE_FROM_INPUTS: u32 = 900;

const fn v(name: &'static str, unit: &'static str, description: &'static str) -> Variable {
    Variable {
        name,
        unit,
        description,
    }
}

/// The measured pose and velocity: inputs 0..6 of the controller (the
/// plant's first six outputs have the same names and units).
const MEASURED: [Variable; 6] = [
    v("pose.x", "m", "x of the pose q, world frame"),
    v("pose.y", "m", "y of the pose q, world frame"),
    v("pose.theta", "rad", "heading theta of the pose q"),
    v("velocity.x", "m/s", "xdot, world frame"),
    v("velocity.y", "m/s", "ydot, world frame"),
    v("velocity.theta", "rad/s", "thetadot"),
];

const CONTROLLER_INPUTS: &[Variable] = &[
    MEASURED[0],
    MEASURED[1],
    MEASURED[2],
    MEASURED[3],
    MEASURED[4],
    MEASURED[5],
    v(
        "reference.pose.x",
        "m",
        "x_d (read when reference_from_inputs)",
    ),
    v(
        "reference.pose.y",
        "m",
        "y_d (read when reference_from_inputs)",
    ),
    v(
        "reference.pose.theta",
        "rad",
        "theta_d (read when reference_from_inputs)",
    ),
    v(
        "reference.velocity.x",
        "m/s",
        "xdot_d (read when reference_from_inputs)",
    ),
    v(
        "reference.velocity.y",
        "m/s",
        "ydot_d (read when reference_from_inputs)",
    ),
    v(
        "reference.velocity.theta",
        "rad/s",
        "thetadot_d (read when reference_from_inputs)",
    ),
    v(
        "reference.acceleration.x",
        "m/s2",
        "xddot_d (read when reference_from_inputs)",
    ),
    v(
        "reference.acceleration.y",
        "m/s2",
        "yddot_d (read when reference_from_inputs)",
    ),
    v(
        "reference.acceleration.theta",
        "rad/s2",
        "thetaddot_d (read when reference_from_inputs)",
    ),
];

/// The inputs of the controller that carry the reference.
pub const REFERENCE_INPUTS: core::ops::Range<usize> = 6..15;

const CONTROLLER_OUTPUTS: &[Variable] = &[
    v(
        "torque[1]",
        "N.m",
        "sat(tau_1): the torque to send to wheel 1",
    ),
    v(
        "torque[2]",
        "N.m",
        "sat(tau_2): the torque to send to wheel 2",
    ),
    v(
        "torque[3]",
        "N.m",
        "sat(tau_3): the torque to send to wheel 3",
    ),
    v(
        "torque[4]",
        "N.m",
        "sat(tau_4): the torque to send to wheel 4",
    ),
    v(
        "command.x",
        "m/s2",
        "taubar_1, the design model's command (18)",
    ),
    v(
        "command.y",
        "m/s2",
        "taubar_2, the design model's command (18)",
    ),
    v(
        "command.theta",
        "rad/s2",
        "taubar_3, the design model's command (18)",
    ),
    v(
        "torque_command[1]",
        "N.m",
        "tau_1 = (M J+ R^T taubar)_1 (17), before saturation",
    ),
    v("torque_command[2]", "N.m", "tau_2 (17), before saturation"),
    v("torque_command[3]", "N.m", "tau_3 (17), before saturation"),
    v("torque_command[4]", "N.m", "tau_4 (17), before saturation"),
    v(
        "disturbance_estimate.x",
        "m/s2",
        "dhat_1, the observer's estimate (33)",
    ),
    v(
        "disturbance_estimate.y",
        "m/s2",
        "dhat_2, the observer's estimate (33)",
    ),
    v(
        "disturbance_estimate.theta",
        "rad/s2",
        "dhat_3, the observer's estimate (33)",
    ),
    v("error.x", "m", "e_1 = x - x_d"),
    v("error.y", "m", "e_2 = y - y_d"),
    v("error.theta", "rad", "e_3 = theta - theta_d"),
    v(
        "funnel_prescribed.x",
        "m",
        "eta_1(t) (8); 0 without a funnel",
    ),
    v(
        "funnel_prescribed.y",
        "m",
        "eta_2(t) (8); 0 without a funnel",
    ),
    v(
        "funnel_prescribed.theta",
        "rad",
        "eta_3(t) (8); 0 without a funnel",
    ),
    v(
        "funnel_actual.x",
        "m",
        "rho_1(t) >= eta_1(t), the funnel enforced",
    ),
    v("funnel_actual.y", "m", "rho_2(t), the funnel enforced"),
    v(
        "funnel_actual.theta",
        "rad",
        "rho_3(t), the funnel enforced",
    ),
];

const PLANT_INPUTS: &[Variable] = &[
    v(
        "torque[1]",
        "N.m",
        "the torque commanded to wheel 1 (the drives saturate it)",
    ),
    v("torque[2]", "N.m", "the torque commanded to wheel 2"),
    v("torque[3]", "N.m", "the torque commanded to wheel 3"),
    v("torque[4]", "N.m", "the torque commanded to wheel 4"),
];

const PLANT_OUTPUTS: &[Variable] = &[
    v(
        "pose.x",
        "m",
        "x as the scenario's sensor measures it at its samples (held between)",
    ),
    v("pose.y", "m", "y as the sensor measures it"),
    v("pose.theta", "rad", "theta as the sensor measures it"),
    v("velocity.x", "m/s", "xdot as the sensor measures it"),
    v("velocity.y", "m/s", "ydot as the sensor measures it"),
    v(
        "velocity.theta",
        "rad/s",
        "thetadot as the sensor measures it",
    ),
    v("wheel_speed[1]", "rad/s", "omega_1, wheel 1's speed"),
    v("wheel_speed[2]", "rad/s", "omega_2"),
    v("wheel_speed[3]", "rad/s", "omega_3"),
    v("wheel_speed[4]", "rad/s", "omega_4"),
    v("true_pose.x", "m", "the true x, world frame"),
    v("true_pose.y", "m", "the true y"),
    v("true_pose.theta", "rad", "the true theta"),
    v("true_velocity.x", "m/s", "the true xdot, world frame"),
    v("true_velocity.y", "m/s", "the true ydot"),
    v("true_velocity.theta", "rad/s", "the true thetadot"),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_unit_is_defined_and_names_are_unique() {
        for kind in [UnitKind::Controller, UnitKind::Plant] {
            let mut names: Vec<&str> = Vec::new();
            for variable in kind.inputs().iter().chain(kind.outputs()) {
                assert!(
                    UNITS.iter().any(|(u, _)| *u == variable.unit),
                    "{variable:?}"
                );
                assert!(!names.contains(&variable.name), "{}", variable.name);
                names.push(variable.name);
            }
            assert!(kind.inputs().len() < (OUTPUT_BASE - INPUT_BASE) as usize);
            assert_eq!(UnitKind::of_name(kind.name()), Some(kind));
        }
        // The plant's outputs feed the controller's measured inputs, and
        // the controller's torques the plant's inputs, by name.
        for (a, b) in PLANT_OUTPUTS[..6].iter().zip(&CONTROLLER_INPUTS[..6]) {
            assert_eq!((a.name, a.unit), (b.name, b.unit));
        }
        for (a, b) in CONTROLLER_OUTPUTS[..4].iter().zip(PLANT_INPUTS) {
            assert_eq!(a.name, b.name);
        }
    }
}
