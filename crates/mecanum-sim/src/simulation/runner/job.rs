//! Everything a run needs besides the controller: the [`Job`] both
//! stepping strategies and the recorder read.

use mecanum_control::RobotModel;
use nalgebra::Vector3;

use super::settings::RunSettings;
use crate::simulation::controllers::ControllerId;
use crate::simulation::path_reference::PathReference;
use crate::simulation::plant::Plant;

/// Everything a run needs besides the controller.
#[derive(Clone, Copy, Debug)]
pub struct Job<'a> {
    /// Scenario name.
    pub scenario: &'a str,
    /// Which controller runs.
    pub controller: ControllerId,
    /// The plant.
    pub plant: &'a Plant,
    /// The reference.
    pub reference: &'a PathReference,
    /// The controller's model, for (17).
    pub input_model: &'a RobotModel,
    /// Initial pose.
    pub pose: Vector3<f64>,
    /// Initial world velocity.
    pub velocity: Vector3<f64>,
    /// Step and recording.
    pub settings: &'a RunSettings,
}
