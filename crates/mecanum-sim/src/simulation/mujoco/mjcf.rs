//! The MuJoCo model (MJCF) of the scenario's robot, generated from its
//! parameters: what `mecanum show --mjcf` writes and the MuJoCo plant loads.
//!
//! The geometry reproduces the kinematics `J+` (13) of docs/model.md §2:
//! wheel `i` sits at `(p_x, p_y) = (L1, L2), (-L1, L2), (-L1, -L2), (L1, -L2)`
//! in the body frame, its axle along `x_r` (positive spin about `-x_r`
//! rolls it towards `+y_r`), and its rollers' axes lie at 45 degrees in the
//! rim's tangent plane,
//!
//! ```text
//! a_j = (s_i x_r + t_j) / sqrt 2,   t_j = the rim's tangent at roller j,   s = (-1, 1, -1, 1)
//! ```
//!
//! so that a roller touching the floor transmits force only along `a_j`,
//! and rolling without slip along it gives `r w_i = s_i v_x + v_y` at the
//! wheel's centre: the rows of `J+`.
//!
//! Masses: the wheels and rollers carry small masses of their own (the
//! contact solver needs them), taken out of the chassis so that the robot's
//! mass is `m` and its yaw inertia `Iz`; each wheel's spin inertia is `I_M`,
//! its rollers' share included (the rest is the hinge's `armature`).

use std::f64::consts::{FRAC_1_SQRT_2, PI};
use std::fmt::Write;

use mecanum_control::RobotParameters;

use super::settings::MujocoSettings;
use crate::simulation::floor::GRAVITY;

/// Mass of one wheel hub, kg (a small share of the robot: the contact
/// solver needs bodies with mass; it is taken out of the chassis).
pub const HUB_MASS: f64 = 0.05;
/// Mass of one wheel's rollers together, kg (shared among however many
/// there are, so that the roller count changes nothing else).
pub const ROLLERS_MASS: f64 = 0.04;
/// Armature of a roller's hinge, kg m^2: a free roller with only its own
/// spin inertia (~1e-6) makes the step stiff for nothing.
pub const ROLLER_ARMATURE: f64 = 1e-5;
/// The sign `s_i` of `v_x` in wheel `i`'s row of `J+` (13).
pub const ROLLER_HANDEDNESS: [f64; 4] = [-1.0, 1.0, -1.0, 1.0];

/// Wheel `i`'s centre in the body frame, m.
pub fn wheel_position(p: &RobotParameters, wheel: usize) -> [f64; 2] {
    let (l1, l2) = (p.half_length, p.half_width);
    [[l1, l2], [-l1, l2], [-l1, -l2], [l1, -l2]][wheel]
}

/// Mass, yaw inertia (about its own centre) and spin inertia (about the
/// axle) of one wheel's hub and rollers, without the armature.
struct WheelAssembly {
    mass: f64,
    yaw_inertia: f64,
    spin_inertia: f64,
}

impl WheelAssembly {
    fn of(p: &RobotParameters, s: &MujocoSettings) -> Self {
        let r = p.wheel_radius;
        let rho = s.roller_radius_for(r);
        let n = f64::from(s.rollers);
        let hub = hub_inertia(r);
        let (_, roller_own) = roller_inertia(rho, s.rollers);
        let centre = r - rho;
        WheelAssembly {
            mass: HUB_MASS + ROLLERS_MASS,
            // The rollers' centres are at (0, c sin phi, -c cos phi): about a
            // vertical axis, sum of sin^2 phi over a full ring is n/2.
            yaw_inertia: hub[2] + n * roller_own + ROLLERS_MASS * centre * centre / 2.0,
            spin_inertia: hub[0] + n * roller_own + ROLLERS_MASS * centre * centre,
        }
    }
}

/// One roller's mass, kg, and its inertia about any axis through its
/// centre, kg m^2 (a solid sphere of radius `rho`), with `rollers` on a wheel.
fn roller_inertia(rho: f64, rollers: u32) -> (f64, f64) {
    let mass = ROLLERS_MASS / f64::from(rollers);
    (mass, 0.4 * mass * rho * rho)
}

/// The hub's principal inertia (axle along x): a thin disc of radius `r/2`.
fn hub_inertia(r: f64) -> [f64; 3] {
    let a = 0.5 * r;
    let axial = 0.5 * HUB_MASS * a * a;
    [axial, axial / 2.0, axial / 2.0]
}

/// What the generated model leaves to the robot's own bodies: the chassis
/// mass and yaw inertia, and the wheel hinges' armature.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassBudget {
    /// Chassis mass, kg: `m` less the wheels'.
    pub chassis_mass: f64,
    /// Chassis yaw inertia, kg m^2: `Iz` less the wheels' (parallel axes).
    pub chassis_yaw_inertia: f64,
    /// Wheel hinge armature, kg m^2: `I_M` less the hub's and rollers' spin inertia.
    pub armature: f64,
}

impl MassBudget {
    /// The budget of robot `p` with `s`'s rollers, or what does not fit
    /// (a robot too light or too small for the wheels' own masses).
    pub fn of(p: &RobotParameters, s: &MujocoSettings) -> Result<Self, String> {
        let wheel = WheelAssembly::of(p, s);
        let lever2 = p.half_length.powi(2) + p.half_width.powi(2);
        let budget = MassBudget {
            chassis_mass: p.mass - 4.0 * wheel.mass,
            chassis_yaw_inertia: p.yaw_inertia - 4.0 * (wheel.yaw_inertia + wheel.mass * lever2),
            armature: p.wheel_inertia - wheel.spin_inertia,
        };
        if budget.chassis_mass <= 0.0 || budget.chassis_yaw_inertia <= 0.0 || budget.armature <= 0.0
        {
            return Err(format!(
                "the robot is too light for the MuJoCo model's wheels ({:.3} kg each with their rollers): \
                 chassis mass {:.4} kg, chassis yaw inertia {:.4e} kg m^2 and wheel armature {:.4e} kg m^2 must be positive",
                wheel.mass, budget.chassis_mass, budget.chassis_yaw_inertia, budget.armature
            ));
        }
        Ok(budget)
    }
}

/// The MJCF of robot `p` (the true robot: `[robot]` scaled by `[mismatch]`)
/// on a floor of friction `mu` with settings `s`, MuJoCo stepping at
/// `timestep` seconds.
pub fn mjcf(
    p: &RobotParameters,
    mu: f64,
    s: &MujocoSettings,
    timestep: f64,
) -> Result<String, String> {
    let budget = MassBudget::of(p, s)?;
    let r = p.wheel_radius;
    let rho = s.roller_radius_for(r);
    let n = s.rollers as usize;
    let mut x = String::new();
    let _ = writeln!(
        x,
        "<!-- A four-Mecanum-wheel robot generated by mecanum (docs/mujoco.md):\n     \
         m = {} kg, Iz = {} kg m^2, I_M = {} kg m^2, r = {} m, L1 = {} m, L2 = {} m,\n     \
         {n} rollers of radius {rho} m per wheel, floor friction {}. -->",
        p.mass, p.yaw_inertia, p.wheel_inertia, r, p.half_length, p.half_width, mu
    );
    let _ = writeln!(x, "<mujoco model=\"mecanum\">");
    let _ = writeln!(x, "  <compiler angle=\"radian\" autolimits=\"true\"/>");
    let _ = writeln!(
        x,
        "  <option timestep=\"{timestep:e}\" integrator=\"implicitfast\" cone=\"elliptic\" solver=\"Newton\" iterations=\"{}\" gravity=\"0 0 -{GRAVITY}\"/>",
        s.solver_iterations
    );
    let _ = writeln!(
        x,
        "  <default>\n    <geom solref=\"{} {}\" friction=\"{} 0.005 0.0001\" condim=\"3\"/>\n  </default>",
        s.contact_time_constant, s.contact_damping_ratio, mu
    );
    let _ = writeln!(x, "  <worldbody>");
    let _ = writeln!(
        x,
        "    <light pos=\"0 0 3\" dir=\"0 0 -1\"/>\n    <geom name=\"floor\" type=\"plane\" size=\"0 0 0.05\" rgba=\"0.8 0.8 0.8 1\"/>"
    );
    let _ = writeln!(x, "    <body name=\"chassis\" pos=\"0 0 {r}\">");
    let _ = writeln!(x, "      <freejoint name=\"chassis\"/>");
    // Only the yaw inertia enters the planar model; roll and pitch take the
    // same value, which satisfies MuJoCo's triangle inequality for any Iz
    // (Table 1's 0.1 kg m^2 is far below a plate's of that size and mass).
    let (a, b) = (p.half_length, p.half_width);
    let m = budget.chassis_mass;
    let iz = budget.chassis_yaw_inertia;
    let _ = writeln!(
        x,
        "      <inertial pos=\"0 0 0\" mass=\"{m}\" diaginertia=\"{iz} {iz} {iz}\"/>"
    );
    let _ = writeln!(
        x,
        "      <geom name=\"plate\" type=\"box\" size=\"{} {} 0.01\" contype=\"0\" conaffinity=\"0\" rgba=\"0.2 0.4 0.8 1\"/>",
        0.8 * a,
        b
    );
    let hub = hub_inertia(r);
    let (roller_mass, roller_own) = roller_inertia(rho, s.rollers);
    for wheel in 0..4 {
        let [px, py] = wheel_position(p, wheel);
        let w = wheel + 1;
        let _ = writeln!(x, "      <body name=\"wheel{w}\" pos=\"{px} {py} 0\">");
        let _ = writeln!(
            x,
            "        <joint name=\"wheel{w}\" type=\"hinge\" axis=\"-1 0 0\" armature=\"{}\"/>",
            budget.armature
        );
        let _ = writeln!(
            x,
            "        <inertial pos=\"0 0 0\" mass=\"{HUB_MASS}\" diaginertia=\"{} {} {}\"/>",
            hub[0], hub[1], hub[2]
        );
        let _ = writeln!(
            x,
            "        <geom type=\"cylinder\" size=\"{} {}\" euler=\"0 {} 0\" contype=\"0\" conaffinity=\"0\" rgba=\"0.3 0.3 0.3 1\"/>",
            0.5 * r,
            0.4 * rho,
            PI / 2.0
        );
        let c = r - rho;
        let handedness = ROLLER_HANDEDNESS[wheel];
        for j in 0..n {
            let phi = 2.0 * PI * j as f64 / n as f64;
            let (sin, cos) = phi.sin_cos();
            let axis = [
                handedness * FRAC_1_SQRT_2,
                cos * FRAC_1_SQRT_2,
                sin * FRAC_1_SQRT_2,
            ];
            let _ = writeln!(
                x,
                "        <body name=\"wheel{w}_roller{j}\" pos=\"0 {} {}\">",
                c * sin,
                -c * cos
            );
            let _ = writeln!(
                x,
                "          <joint type=\"hinge\" axis=\"{} {} {}\" armature=\"{ROLLER_ARMATURE}\"/>",
                axis[0], axis[1], axis[2]
            );
            let _ = writeln!(
                x,
                "          <inertial pos=\"0 0 0\" mass=\"{roller_mass}\" diaginertia=\"{roller_own} {roller_own} {roller_own}\"/>"
            );
            let _ = writeln!(
                x,
                "          <geom type=\"sphere\" size=\"{rho}\" contype=\"1\" conaffinity=\"0\" rgba=\"0.1 0.1 0.1 1\"/>"
            );
            let _ = writeln!(x, "        </body>");
        }
        let _ = writeln!(x, "      </body>");
    }
    let _ = writeln!(x, "    </body>\n  </worldbody>\n</mujoco>");
    Ok(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_budget_keeps_the_robots_totals() {
        let p = RobotParameters::default();
        let s = MujocoSettings::default();
        let b = MassBudget::of(&p, &s).unwrap();
        let wheel = WheelAssembly::of(&p, &s);
        assert!((b.chassis_mass + 4.0 * wheel.mass - p.mass).abs() < 1e-12);
        assert!((b.armature + wheel.spin_inertia - p.wheel_inertia).abs() < 1e-12);
        assert!(b.chassis_mass > 7.0 && b.armature > 0.19);
    }

    #[test]
    fn a_robot_too_light_for_its_wheels_is_refused() {
        let p = RobotParameters {
            mass: 0.3,
            ..RobotParameters::default()
        };
        let e = MassBudget::of(&p, &MujocoSettings::default()).unwrap_err();
        assert!(e.contains("too light"), "{e}");
    }

    #[test]
    fn the_model_has_every_wheel_and_roller() {
        let s = MujocoSettings {
            rollers: 12,
            ..MujocoSettings::default()
        };
        let x = mjcf(&RobotParameters::default(), 0.8, &s, 1e-3).unwrap();
        assert_eq!(x.matches("<body name=\"wheel").count(), 4 + 4 * 12);
        assert_eq!(x.matches("type=\"sphere\"").count(), 48);
        assert!(x.contains("timestep=\"1e-3\""), "{x}");
        assert_eq!(x.matches("<body").count(), x.matches("</body>").count());
    }
}
