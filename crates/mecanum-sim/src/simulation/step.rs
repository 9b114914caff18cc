//! [`StepSample`]: one plant step as both stepping strategies see it, the
//! one value that scoring ([`crate::simulation::metrics::MetricsAccumulator::push`]) and
//! recording (the trace row) read. A new metric reads what it needs from it.

use mecanum_control::{ControlEvaluation, FunnelSample, PrescribedPerformance};

use crate::simulation::closed_loop::StageSample;
use crate::simulation::grip::WheelGrip;
use crate::simulation::plant::Plant;
use crate::simulation::trace::TraceSample;

/// One plant step at `t_k`: the true state, the reference, the error against
/// the scoring funnel, what the controller commanded and estimated, and the
/// torques the wheels got. Fields are in the world frame (m, m, rad; m/s,
/// m/s, rad/s), torques in N m.
#[derive(Clone, Copy, Debug)]
pub struct StepSample<'a> {
    /// Time `t_k`, s.
    pub t: f64,
    /// The true pose `q` (the metrics score the true pose, not the sensor's).
    pub pose: [f64; 3],
    /// The true velocity `qdot`.
    pub velocity: [f64; 3],
    /// The reference pose `q_d(t)`.
    pub reference: [f64; 3],
    /// `e = q - q_d`.
    pub error: [f64; 3],
    /// The scoring funnel `eta(t)` per axis (every controller is scored by it).
    pub bound: [f64; 3],
    /// The prescribed and the enforced funnel, for a controller that can
    /// widen its own (FXAFC-GS); `None` otherwise.
    pub funnel: Option<FunnelSample>,
    /// The controller's command `taubar` (18).
    pub command: [f64; 3],
    /// `taubar_applied`: the torques that reached the wheels, mapped back by (17).
    pub applied_input: [f64; 3],
    /// The observer's disturbance estimate `dhat`.
    pub disturbance_estimate: [f64; 3],
    /// The wheel torques `tau` (after saturation and any lag).
    pub torque: [f64; 4],
    /// The commanded wheel torques, before saturation.
    pub torque_command: [f64; 4],
    /// How much of the floor's friction each wheel uses
    /// ([`crate::simulation::grip`]).
    pub grip: WheelGrip,
    /// The plant, for what is derived from its state on demand.
    pub plant: &'a Plant,
    /// The true plant state (without drive lag or controller states).
    pub plant_state: &'a [f64],
}

impl<'a> StepSample<'a> {
    /// The step of a closed-loop evaluation `stage` with the plant in state
    /// `plant_state` and its wheels' `grip`, scored by `scoring`.
    #[inline]
    pub fn new<E: ControlEvaluation>(
        stage: &StageSample<E>,
        plant: &'a Plant,
        plant_state: &'a [f64],
        grip: WheelGrip,
        scoring: &PrescribedPerformance,
    ) -> Self {
        StepSample {
            t: stage.t,
            pose: stage.measurement.pose.into(),
            velocity: stage.measurement.velocity.into(),
            reference: stage.reference.pose.into(),
            error: (stage.measurement.pose - stage.reference.pose).into(),
            bound: [scoring.bound(stage.t).0; 3],
            funnel: stage.evaluation.funnel(),
            command: stage.evaluation.command().into(),
            applied_input: stage.applied_input.into(),
            disturbance_estimate: stage.evaluation.disturbance_estimate().into(),
            torque: stage.torque.into(),
            torque_command: stage.torque_command.into(),
            grip,
            plant,
            plant_state,
        }
    }

    /// The funnel the controller enforced: its own where it widens it, the
    /// scoring funnel otherwise.
    pub fn enforced_funnel(&self) -> [f64; 3] {
        self.funnel.map_or(self.bound, |f| f.actual.into())
    }

    /// The wheel speeds `w`, rad/s (computed from the plant state when asked).
    pub fn wheel_speeds(&self) -> [f64; 4] {
        self.plant.wheel_speeds(self.plant_state).into()
    }

    /// The trace row of this step, given the plant state's derivative `dx`
    /// (for the lumped disturbance, computed only for recorded rows).
    pub fn trace_row(&self, dx: &[f64]) -> TraceSample {
        use nalgebra::{Vector3, Vector4};
        let n = self.plant.dimension();
        let acceleration = self.plant.world_acceleration(self.plant_state, &dx[..n]);
        let measurement = mecanum_control::Measurement {
            pose: Vector3::from(self.pose),
            velocity: Vector3::from(self.velocity),
        };
        let lumped = self.plant.lumped_disturbance(
            self.t,
            &measurement,
            &acceleration,
            &Vector4::from(self.torque),
        );
        TraceSample {
            t: self.t,
            pose: self.pose,
            velocity: self.velocity,
            reference: self.reference,
            error: self.error,
            bound: self.bound,
            funnel: self.enforced_funnel(),
            torque: self.torque,
            torque_command: self.torque_command,
            command: self.command,
            applied_input: self.applied_input,
            disturbance_estimate: self.disturbance_estimate,
            lumped_disturbance: lumped.into(),
            wheel_speeds: self.wheel_speeds(),
            traction_ratio: self.grip.traction_ratio,
        }
    }
}
