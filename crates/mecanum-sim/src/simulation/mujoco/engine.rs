//! The MuJoCo plant stepped: the generated model (`mjcf`) loaded into
//! MuJoCo, the wheel torques, the disturbance `d(t)` and the friction
//! `D(t) w` applied on the wheel hinges (where (15) puts them), and the
//! state read back in the layout every other part of a run reads ([`VIEW`]).
//!
//! Why `d(t)` acts on the wheels and not as a wrench on the chassis: the
//! wrench it gives through ideal rollers, `R J+^T d`, is up to 80 N for
//! scenario B's 1 N m sinusoids (`J+` carries `1/r = 20`), applied to an
//! 8 kg chassis whose wheels weigh `I_M / r^2 = 80` kg each in spin. On
//! rigid rollers the two are the same; on a floor with friction the
//! wrench must spin the wheels through the contacts and they slip (measured:
//! STSMC's error on scenario B grew to 10 m). That is another disturbance
//! than the paper's, which is a wheel torque.

use mujoco_rs::mujoco_c::mjtWarning;
use mujoco_rs::prelude::{MjData, MjModel, MjtObjBase};
use nalgebra::{Vector3, Vector4};

use super::mjcf::mjcf;
use crate::simulation::grip::WheelGrip;
use crate::simulation::plant::{Plant, PlantSignals};

/// Length of the MuJoCo plant's state as a run reads it:
/// `(x, y, theta, xdot, ydot, thetadot, w1..w4)`.
pub const VIEW: usize = 10;

/// A MuJoCo model of the robot and its state.
pub struct ContactPlant {
    data: MjData<Box<MjModel>>,
    /// Each wheel hinge's index in `qvel`.
    wheel_dof: [usize; 4],
    /// The wheel (0-3) whose roller each geom is, by geom id (`None` for
    /// the floor, the plate and the hubs).
    geom_wheel: Vec<Option<usize>>,
    /// The floor's friction coefficient.
    floor_friction: f64,
    /// MuJoCo steps per simulation step.
    substeps: u32,
    /// The yaw unwrapped across steps (MuJoCo's quaternion gives it modulo 2 pi).
    theta: f64,
    /// MuJoCo's count of bad-acceleration warnings (after which it resets the state).
    resets: i32,
}

/// What can go wrong when building or stepping the MuJoCo plant.
#[derive(Debug, thiserror::Error)]
pub enum ContactError {
    /// The robot does not fit the generated model, or MuJoCo refused it.
    #[error("cannot build the MuJoCo model: {0}")]
    Model(String),
    /// MuJoCo found the state unstable and reset it (its `mjWARN_BADQACC`).
    #[error(
        "MuJoCo's step became unstable (it reset the state): lower simulation.dt or raise plant.mujoco.substeps"
    )]
    Unstable,
}

impl ContactPlant {
    /// The MuJoCo model of `plant` stepping at `dt / substeps`.
    pub fn new(plant: &Plant, dt: f64) -> Result<Self, ContactError> {
        let settings = &plant.mujoco;
        let xml = mjcf(
            &plant.model.parameters,
            plant.floor_friction,
            settings,
            settings.timestep(dt),
        )
        .map_err(ContactError::Model)?;
        let model =
            MjModel::from_xml_string(&xml).map_err(|e| ContactError::Model(e.to_string()))?;
        let mut wheel_dof = [0; 4];
        for (i, dof) in wheel_dof.iter_mut().enumerate() {
            let id = model
                .name_to_id(MjtObjBase::mjOBJ_JOINT, &format!("wheel{}", i + 1))
                .ok_or_else(|| ContactError::Model(format!("no joint wheel{}", i + 1)))?;
            *dof = model.jnt_dofadr()[id] as usize;
        }
        let wheel_bodies: Vec<usize> = (1..=4)
            .map(|i| {
                model
                    .name_to_id(MjtObjBase::mjOBJ_BODY, &format!("wheel{i}"))
                    .ok_or_else(|| ContactError::Model(format!("no body wheel{i}")))
            })
            .collect::<Result<_, _>>()?;
        let parents = model.body_parentid();
        let geom_wheel = model
            .geom_bodyid()
            .iter()
            .map(|&body| {
                let parent = parents[body as usize] as usize;
                wheel_bodies.iter().position(|&w| w == parent)
            })
            .collect();
        let data = MjData::new(Box::new(model));
        Ok(ContactPlant {
            data,
            wheel_dof,
            geom_wheel,
            floor_friction: plant.floor_friction,
            substeps: settings.substeps.max(1),
            theta: 0.0,
            resets: 0,
        })
    }

    /// Places the robot at pose `pose` with world velocity `velocity`, its
    /// wheels turning as rolling implies and its rollers still.
    pub fn reset(&mut self, plant: &Plant, pose: &Vector3<f64>, velocity: &Vector3<f64>) {
        self.data.reset();
        let r = plant.model.parameters.wheel_radius;
        let (s, c) = (0.5 * pose.z).sin_cos();
        let qpos = self.data.qpos_mut();
        qpos[..7].copy_from_slice(&[pose.x, pose.y, r, c, 0.0, 0.0, s]);
        let wheels = plant
            .model
            .kinematics
            .wheel_speeds_from_world(pose.z, velocity);
        let qvel = self.data.qvel_mut();
        qvel[..6].copy_from_slice(&[velocity.x, velocity.y, 0.0, 0.0, 0.0, velocity.z]);
        for (i, dof) in self.wheel_dof.iter().enumerate() {
            qvel[*dof] = wheels[i];
        }
        self.theta = pose.z;
        self.data.forward();
        self.resets = self.bad_accelerations();
    }

    fn bad_accelerations(&self) -> i32 {
        self.data.ffi().warning[mjtWarning::mjWARN_BADQACC as usize].number
    }

    /// Advances one simulation step: on wheel hinge `i`, the torque
    /// `tau_i + d_i(t) - D_i(t) w_i` of (15) (`torque` after saturation and
    /// lag, `signals` held over the step, `w_i` read at each MuJoCo step).
    pub fn step(
        &mut self,
        signals: &PlantSignals,
        torque: &Vector4<f64>,
    ) -> Result<(), ContactError> {
        let driving = torque + signals.disturbance;
        for _ in 0..self.substeps {
            let wheels = self.wheel_speeds();
            let qfrc = self.data.qfrc_applied_mut();
            for (i, dof) in self.wheel_dof.iter().enumerate() {
                qfrc[*dof] = driving[i] - signals.friction[i] * wheels[i];
            }
            self.data.step();
            if self.bad_accelerations() != self.resets {
                return Err(ContactError::Unstable);
            }
            self.unwrap_yaw();
        }
        Ok(())
    }

    fn unwrap_yaw(&mut self) {
        let q = &self.data.qpos()[3..7];
        let (w, x, y, z) = (q[0], q[1], q[2], q[3]);
        let yaw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
        // theta becomes the yaw plus the whole turns that keep it within
        // half a turn of its last value.
        let turn = std::f64::consts::TAU;
        let delta = yaw - self.theta;
        self.theta += delta - turn * (delta / turn).round();
    }

    /// The wheel hinges' speeds, rad/s.
    pub fn wheel_speeds(&self) -> Vector4<f64> {
        let qvel = self.data.qvel();
        Vector4::from_fn(|i, _| qvel[self.wheel_dof[i]])
    }

    /// The state as a run reads it, `(x, y, theta, xdot, ydot, thetadot,
    /// w1..w4)` (world frame; `theta` unwrapped; `thetadot` the world yaw rate).
    pub fn view(&self, state: &mut [f64]) {
        let qpos = self.data.qpos();
        let qvel = self.data.qvel();
        state[..2].copy_from_slice(&qpos[..2]);
        state[2] = self.theta;
        state[3..5].copy_from_slice(&qvel[..2]);
        state[5] = world_z(&qpos[3..7], &qvel[3..6]);
        let w = self.wheel_speeds();
        state[6..10].copy_from_slice(w.as_slice());
    }

    /// The rate of [`ContactPlant::view`] over the last step: the world
    /// acceleration MuJoCo computed, and the wheels' angular accelerations.
    pub fn view_rate(&self, state: &[f64], rate: &mut [f64]) {
        let qpos = self.data.qpos();
        let qacc = self.data.qacc();
        rate[..3].copy_from_slice(&state[3..6]);
        rate[3..5].copy_from_slice(&qacc[..2]);
        rate[5] = world_z(&qpos[3..7], &qacc[3..6]);
        for (i, dof) in self.wheel_dof.iter().enumerate() {
            rate[6 + i] = qacc[*dof];
        }
    }
}

impl ContactPlant {
    /// The grip measured from the contacts of the last MuJoCo step (those
    /// MuJoCo solved at the start of that step): per wheel, the tangential
    /// force of its rollers touching the floor against `mu` times their
    /// normal force, and the fastest sliding speed of those contacts (the
    /// roller surface's velocity at the contact point, in the floor's
    /// plane). A wheel off the floor has ratio and speed 0.
    pub fn grip(&self) -> WheelGrip {
        let mut normal = [0.0f64; 4];
        let mut tangential = [[0.0f64; 3]; 4];
        let mut slip = [0.0f64; 4];
        for (id, contact) in self.data.contact().iter().enumerate() {
            let wheel_of = |geom: i32| self.geom_wheel.get(geom as usize).copied().flatten();
            let (roller, wheel) = match (wheel_of(contact.geom1), wheel_of(contact.geom2)) {
                (Some(wheel), _) => (contact.geom1, wheel),
                (None, Some(wheel)) => (contact.geom2, wheel),
                (None, None) => continue,
            };
            // The force in the contact frame (normal, tangent 1, tangent 2),
            // whose rows are `frame`'s.
            let f = self.data.contact_force(id);
            let frame = &contact.frame;
            normal[wheel] += f[0];
            for (k, t) in tangential[wheel].iter_mut().enumerate() {
                *t += f[1] * frame[3 + k] + f[2] * frame[6 + k];
            }
            let v = self
                .data
                .object_velocity(MjtObjBase::mjOBJ_GEOM, roller as usize, false);
            let centre = self.data.geom_xpos()[roller as usize];
            let arm = Vector3::from_fn(|k, _| contact.pos[k] - centre[k]);
            let point = Vector3::new(v[3], v[4], v[5]) + Vector3::new(v[0], v[1], v[2]).cross(&arm);
            let n = Vector3::new(frame[0], frame[1], frame[2]);
            let sliding = (point - n * point.dot(&n)).norm();
            slip[wheel] = slip[wheel].max(sliding);
        }
        WheelGrip {
            traction_ratio: std::array::from_fn(|w| {
                let t = Vector3::from(tangential[w]).norm();
                if normal[w] > 0.0 {
                    t / (self.floor_friction * normal[w])
                } else {
                    0.0
                }
            }),
            slip_speed: Some(slip),
        }
    }
}

/// The world z component of a body-frame vector `v` of a body with
/// orientation `q = (w, x, y, z)`: the third row of its rotation matrix times `v`.
fn world_z(q: &[f64], v: &[f64]) -> f64 {
    let (w, x, y, z) = (q[0], q[1], q[2], q[3]);
    2.0 * (x * z - w * y) * v[0]
        + 2.0 * (y * z + w * x) * v[1]
        + (1.0 - 2.0 * (x * x + y * y)) * v[2]
}

/// `plant` (of kind `mujoco`) from rest at the origin under constant wheel
/// torques `torque` for `t_end` s, MuJoCo stepping at `dt`: the state at the
/// end (the open-loop check of docs/mujoco.md).
pub fn open_loop(
    plant: &Plant,
    torque: &Vector4<f64>,
    dt: f64,
    t_end: f64,
) -> Result<[f64; VIEW], ContactError> {
    let mut contact = ContactPlant::new(plant, dt)?;
    contact.reset(plant, &Vector3::zeros(), &Vector3::zeros());
    for k in 0..(t_end / dt).round() as u64 {
        contact.step(&plant.signals(k as f64 * dt), torque)?;
    }
    let mut view = [0.0; VIEW];
    contact.view(&mut view);
    Ok(view)
}
