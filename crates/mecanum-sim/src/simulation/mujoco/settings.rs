//! The `[plant.mujoco]` table: how the MuJoCo plant's model is built and
//! stepped. Every value has a default, and each default says why.

use serde::{Deserialize, Serialize};

/// The MuJoCo plant's settings (`[plant.mujoco]`, docs/mujoco.md).
///
/// The robot itself (chassis mass and yaw inertia, wheel inertia and radius,
/// `L1`, `L2`) comes from the scenario's `[robot]` scaled by `[mismatch]`, as
/// on every other plant; these settings say how its wheels touch the floor.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MujocoSettings {
    /// Rollers per wheel (16): each a sphere on a free hinge whose axis lies
    /// at 45 degrees to the axle, as the kinematics `J+` (13) implies. A real
    /// roller is a barrel whose outline is the round rim; spheres make it a
    /// polygon, whose ride ripple `(r - rho)(1 - cos(pi/n))` is 1.9 mm at 8
    /// and 0.5 mm at 16. Measured (docs/mujoco.md): 16 rollers move within
    /// 2.5-3.6 % of the rigid body, 8 within 5.4-8.4 %, at half the cost.
    pub rollers: u32,
    /// Roller sphere radius `rho`, m; `None` (the default) is half the wheel
    /// radius, so neighbouring rollers overlap (they do not collide with each
    /// other) and the rim's envelope is within 2 mm of a circle at 8 rollers.
    pub roller_radius: Option<f64>,
    /// Contact time constant, s (0.004), MuJoCo's `solref[0]`: how soft the
    /// floor is. MuJoCo's default 0.02 lets an 8 kg robot sink by
    /// centimetres; 0.004 keeps it within 2 mm. At least twice MuJoCo's
    /// time step (MuJoCo would otherwise stiffen it silently).
    pub contact_time_constant: f64,
    /// Contact damping ratio (1, critical), MuJoCo's `solref[1]`.
    pub contact_damping_ratio: f64,
    /// MuJoCo steps per simulation step (1): MuJoCo's time step is
    /// `[simulation] dt / substeps`.
    pub substeps: u32,
    /// Newton solver iterations per step (100, MuJoCo's default); the solver
    /// stops earlier when it has converged.
    pub solver_iterations: u32,
}

impl Default for MujocoSettings {
    fn default() -> Self {
        MujocoSettings {
            rollers: 16,
            roller_radius: None,
            contact_time_constant: 0.004,
            contact_damping_ratio: 1.0,
            substeps: 1,
            solver_iterations: 100,
        }
    }
}

/// The fewest and the most rollers per wheel.
pub const ROLLERS: std::ops::RangeInclusive<u32> = 4..=64;
/// The most MuJoCo steps per simulation step.
pub const MAX_SUBSTEPS: u32 = 100;

impl MujocoSettings {
    /// The roller radius for wheel radius `wheel_radius`, m.
    pub fn roller_radius_for(&self, wheel_radius: f64) -> f64 {
        self.roller_radius.unwrap_or(0.5 * wheel_radius)
    }

    /// MuJoCo's time step for a simulation step `dt`, s.
    pub fn timestep(&self, dt: f64) -> f64 {
        dt / f64::from(self.substeps.max(1))
    }

    /// Checks the settings for a robot of wheel radius `wheel_radius` run at
    /// step `dt`: the key (under `plant.mujoco`) and what is wrong with it.
    pub fn validate(&self, wheel_radius: f64, dt: f64) -> Result<(), (&'static str, String)> {
        if !ROLLERS.contains(&self.rollers) {
            return Err((
                "rollers",
                format!(
                    "must be {} to {} rollers per wheel, got {}",
                    ROLLERS.start(),
                    ROLLERS.end(),
                    self.rollers
                ),
            ));
        }
        if let Some(rho) = self.roller_radius {
            if !(rho.is_finite() && rho > 0.0 && rho < wheel_radius) {
                return Err((
                    "roller_radius",
                    format!(
                        "must be above 0 and below the wheel radius {wheel_radius} m, got {rho}"
                    ),
                ));
            }
        }
        if !(1..=MAX_SUBSTEPS).contains(&self.substeps) {
            return Err((
                "substeps",
                format!("must be 1 to {MAX_SUBSTEPS}, got {}", self.substeps),
            ));
        }
        let timestep = self.timestep(dt);
        let tc = self.contact_time_constant;
        if !(tc.is_finite() && tc >= 2.0 * timestep && tc <= 1.0) {
            return Err((
                "contact_time_constant",
                format!(
                    "must be at least twice MuJoCo's time step ({:.3e} s = simulation.dt / substeps) and at most 1 s, got {tc}: \
                     raise it or the substeps",
                    timestep
                ),
            ));
        }
        let z = self.contact_damping_ratio;
        if !(z.is_finite() && z > 0.0 && z <= 10.0) {
            return Err((
                "contact_damping_ratio",
                format!("must be above 0 and at most 10, got {z}"),
            ));
        }
        if !(1..=1000).contains(&self.solver_iterations) {
            return Err((
                "solver_iterations",
                format!("must be 1 to 1000, got {}", self.solver_iterations),
            ));
        }
        Ok(())
    }
}
