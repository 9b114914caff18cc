//! Open-loop replay: drive a plant with a logged torque time series
//! (zero-order hold between rows) and record its state. This is how a user
//! checks the model against logs from a real robot.
//!
//! Each RK4 step `[t_k, t_k + dt)` is integrated with the torque of the row
//! that holds at its start, `t_i <= t_k` (a zero-order hold over the step,
//! as the sampled-data runner does): RK4's last stage is not given the next
//! row's torque. On the `mujoco` plant (with the `mujoco` feature) MuJoCo
//! takes the steps instead, the torque held over each as in a closed-loop
//! run on it: a log of MuJoCo's robot under a torque sequence (`excite`'s).
//! The log is read row by row ([`crate::files::torque_log::LogRows`]), so memory does not
//! depend on its length; [`crate::files::torque_log::scan`] checks a whole file and finds its span
//! before a run, [`replay_rows`] integrates while reading.

use mecanum_control::integrate::{OdeSystem, Rk4, step_time};
use nalgebra::{Vector3, Vector4};

use crate::files::replay_trace::ReplaySample;
use crate::files::torque_log::{LogRow, LogSpan, TorqueLog, TorqueLogError};
#[cfg(feature = "mujoco")]
use crate::simulation::mujoco::engine::{ContactError, ContactPlant, VIEW};
use crate::simulation::plant::{Plant, PlantKind};

/// The plant with the torque of the current step held.
struct OpenLoop<'a> {
    plant: &'a Plant,
    torque: Vector4<f64>,
}

impl OdeSystem for OpenLoop<'_> {
    type Error = core::convert::Infallible;
    fn derivative(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), Self::Error> {
        self.plant.derivative(t, x, &self.torque, dx);
        Ok(())
    }
}

/// How a replay ended early: a bad row found while integrating, the state
/// diverging, MuJoCo failing, or the output failing.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The log (a bad row) or the plant (divergence).
    #[error(transparent)]
    Log(#[from] TorqueLogError),
    /// The output could not take a row.
    #[error("cannot write the replay trace: {0}")]
    Output(#[from] std::io::Error),
    /// MuJoCo refused the model or its step became unstable.
    #[cfg(feature = "mujoco")]
    #[error(transparent)]
    Contact(#[from] ContactError),
    /// The plant is `mujoco` and this build has none.
    #[error("{}", crate::simulation::mujoco::UNAVAILABLE)]
    NoMujoco,
}

/// How far after a step's start, in steps, a log row still counts as
/// holding from it.
pub const HOLD_TOLERANCE: f64 = 1e-6;

/// Integrates the plant over `span` (the log's first to last time) with
/// steps of `dt` from `pose` and world `velocity`, each step with the
/// torque of the row holding at its start saturated at `limit`, and hands
/// every `stride`-th state to `record`. A plant given by equations steps by
/// RK4; the `mujoco` plant (with the `mujoco` feature) by MuJoCo at
/// `dt / plant.mujoco.substeps`.
/// Reads `rows` as it goes. Stops at a non-finite state
/// ([`TorqueLogError::Diverged`], naming time and state entry), or where
/// MuJoCo's step became unstable.
pub fn replay_rows(
    plant: &Plant,
    rows: impl Iterator<Item = Result<LogRow, TorqueLogError>>,
    span: &LogSpan,
    dt: f64,
    limit: f64,
    stride: u64,
    pose: Vector3<f64>,
    velocity: Vector3<f64>,
    record: &mut dyn FnMut(&ReplaySample) -> std::io::Result<()>,
) -> Result<u64, ReplayError> {
    let mut stepper = Stepper::new(plant, dt, &pose, &velocity)?;
    let t0 = span.start;
    let steps = ((span.end - t0) / dt).floor() as u64;
    let stride = stride.max(1);
    let mut rows = rows.peekable();
    let mut current: Option<LogRow> = None;
    let mut written = 0;
    for k in 0..=steps {
        let t = step_time(t0, dt, k);
        // The row that holds at t_k: the last with t_i <= t_k, up to
        // `HOLD_TOLERANCE` dt: a log's time stamps (rounded to ns in MCAP,
        // or written in decimal) can land a hair after the step they
        // belong to, which would otherwise hold the previous row a step longer.
        let holds_until = t + HOLD_TOLERANCE * dt;
        while let Some(next) = rows.peek() {
            match next {
                Ok(row) if row.t <= holds_until => current = rows.next().and_then(Result::ok),
                Ok(_) => break,
                Err(_) => return Err(rows.next().expect("peeked").expect_err("an error").into()),
            }
        }
        let held = current.map_or([0.0; 4], |r| r.torque);
        let torque = Vector4::from(held).map(|v| mecanum_control::math::saturate(v, limit));
        if k % stride == 0 {
            record(&sample(plant, t, stepper.state(), &torque))?;
            written += 1;
        }
        if k == steps {
            break;
        }
        stepper.step(t, dt, &torque)?;
        if let Some(i) = stepper.state().iter().position(|v| !v.is_finite()) {
            return Err(TorqueLogError::Diverged {
                t: step_time(t0, dt, k + 1),
                what: plant.state_name(i).to_string(),
            }
            .into());
        }
    }
    Ok(written)
}

/// How a replay advances the plant by one step.
enum Stepper<'a> {
    /// A plant given by equations, by RK4 on its state.
    Equations {
        system: OpenLoop<'a>,
        rk4: Rk4<Vec<f64>>,
        state: Vec<f64>,
    },
    /// MuJoCo's contact physics, its state read back as [`Plant::measure`] reads it.
    #[cfg(feature = "mujoco")]
    Contact {
        plant: &'a Plant,
        contact: Box<ContactPlant>,
        state: [f64; VIEW],
    },
}

impl<'a> Stepper<'a> {
    fn new(
        plant: &'a Plant,
        dt: f64,
        pose: &Vector3<f64>,
        velocity: &Vector3<f64>,
    ) -> Result<Self, ReplayError> {
        if plant.kind == PlantKind::Mujoco {
            return Self::contact(plant, dt, pose, velocity);
        }
        let n = plant.dimension();
        let mut state = vec![0.0; n];
        plant.initial_state(pose, velocity, &mut state);
        Ok(Stepper::Equations {
            system: OpenLoop {
                plant,
                torque: Vector4::zeros(),
            },
            rk4: Rk4::new(std::array::from_fn(|_| vec![0.0; n])),
            state,
        })
    }

    #[cfg(feature = "mujoco")]
    fn contact(
        plant: &'a Plant,
        dt: f64,
        pose: &Vector3<f64>,
        velocity: &Vector3<f64>,
    ) -> Result<Self, ReplayError> {
        let mut contact = Box::new(ContactPlant::new(plant, dt)?);
        contact.reset(plant, pose, velocity);
        let mut state = [0.0; VIEW];
        contact.view(&mut state);
        Ok(Stepper::Contact {
            plant,
            contact,
            state,
        })
    }

    #[cfg(not(feature = "mujoco"))]
    fn contact(
        _: &'a Plant,
        _: f64,
        _: &Vector3<f64>,
        _: &Vector3<f64>,
    ) -> Result<Self, ReplayError> {
        Err(ReplayError::NoMujoco)
    }

    fn state(&self) -> &[f64] {
        match self {
            Stepper::Equations { state, .. } => state,
            #[cfg(feature = "mujoco")]
            Stepper::Contact { state, .. } => state,
        }
    }

    /// From `t` to `t + dt` under `torque` (held).
    fn step(&mut self, t: f64, dt: f64, torque: &Vector4<f64>) -> Result<(), ReplayError> {
        match self {
            Stepper::Equations { system, rk4, state } => {
                system.torque = *torque;
                let Ok(()) = rk4.step(system, t, dt, state);
            }
            #[cfg(feature = "mujoco")]
            Stepper::Contact {
                plant,
                contact,
                state,
            } => {
                contact.step(&plant.signals(t), torque)?;
                contact.view(state);
            }
        }
        Ok(())
    }
}

fn sample(plant: &Plant, t: f64, x: &[f64], torque: &Vector4<f64>) -> ReplaySample {
    let m = plant.measure(x);
    let w = plant.wheel_speeds(x);
    ReplaySample {
        t,
        values: [
            m.pose.x,
            m.pose.y,
            m.pose.z,
            m.velocity.x,
            m.velocity.y,
            m.velocity.z,
            w[0],
            w[1],
            w[2],
            w[3],
        ],
        torque: [torque[0], torque[1], torque[2], torque[3]],
    }
}

/// [`replay_rows`] of an in-memory log, collected.
pub fn replay(
    plant: &Plant,
    log: &TorqueLog,
    dt: f64,
    limit: f64,
    stride: u64,
    pose: Vector3<f64>,
) -> Result<Vec<ReplaySample>, ReplayError> {
    let span = LogSpan {
        start: log.times[0],
        end: *log.times.last().expect("two rows"),
        rows: log.times.len() as u64,
    };
    let mut out = Vec::new();
    replay_rows(
        plant,
        log.rows(),
        &span,
        dt,
        limit,
        stride,
        pose,
        Vector3::zeros(),
        &mut |s| {
            out.push(*s);
            Ok(())
        },
    )?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_files_name_the_row() {
        let e = TorqueLog::parse("t,tau1,tau2,tau3\n0,1,2,3\n", "f.csv").unwrap_err();
        assert!(
            matches!(e, TorqueLogError::MissingColumn { ref column, .. } if column == "tau4"),
            "{e}"
        );
        let e = TorqueLog::parse("t,tau1,tau2,tau3,tau4\n0,1,2,3,4\n0.1,NaN,0,0,0\n", "f.csv")
            .unwrap_err();
        assert!(matches!(e, TorqueLogError::BadRow { line: 3, .. }), "{e}");
        assert!(e.to_string().contains("tau1"));
        let e = TorqueLog::parse(
            "t,tau1,tau2,tau3,tau4\n0,1,2,3,4\n0.2,0,0,0,0\n0.1,0,0,0,0\n",
            "f.csv",
        )
        .unwrap_err();
        assert!(matches!(e, TorqueLogError::BadRow { line: 4, .. }), "{e}");
        assert!(e.to_string().contains("does not increase"));
        let e = TorqueLog::parse("t,tau1,tau2,tau3,tau4\ninf,1,2,3,4\n1,0,0,0,0\n", "f.csv")
            .unwrap_err();
        assert!(matches!(e, TorqueLogError::BadRow { line: 2, .. }), "{e}");
        let e = TorqueLog::parse("t,tau1,tau2,tau3,tau4\n0,1,2,3,4\n", "f.csv").unwrap_err();
        assert!(matches!(e, TorqueLogError::TooShort { rows: 1, .. }));
    }

    #[test]
    fn a_step_of_torque_is_held_over_each_step_exactly() {
        // No friction, no disturbance, the design plant (18) at theta = 0:
        // a torque on all four wheels pushing along x gives a constant
        // acceleration, so x(t) is piecewise quadratic and RK4 with the
        // torque held over each step is exact. The torque changes at a row
        // that falls on a step boundary (t = 0.5): an integrator that gave
        // the last stage of [0.4, 0.5) the next row's torque would be off.
        let plant = Plant {
            kind: crate::simulation::plant::PlantKind::Design,
            model: mecanum_control::RobotModel::new(Default::default()).unwrap(),
            friction: crate::simulation::friction::ViscousFriction::constant([0.0; 4]),
            disturbance: crate::simulation::disturbance::WheelDisturbance::none(),
            floor_friction: crate::simulation::floor::DEFAULT_FLOOR_FRICTION,
            mujoco: Default::default(),
        };
        // The wheel torques that accelerate the robot along x at 1 m/s^2 (17).
        let up = plant.model.wheel_torques(0.0, &Vector3::new(1.0, 0.0, 0.0));
        let row = |t: f64, scale: f64| {
            format!(
                "{t},{},{},{},{}\n",
                scale * up[0],
                scale * up[1],
                scale * up[2],
                scale * up[3]
            )
        };
        let text = format!(
            "t,tau1,tau2,tau3,tau4\n{}{}{}",
            row(0.0, 1.0),
            row(0.5, -2.0),
            row(1.0, -2.0)
        );
        let log = TorqueLog::parse(&text, "f").unwrap();
        let samples = replay(&plant, &log, 0.1, 12.0, 1, Vector3::zeros()).unwrap();
        let a1 = 1.0;
        let exact = |t: f64| {
            if t <= 0.5 {
                0.5 * a1 * t * t
            } else {
                let (x5, v5) = (0.5 * a1 * 0.25, a1 * 0.5);
                x5 + v5 * (t - 0.5) - a1 * (t - 0.5) * (t - 0.5)
            }
        };
        assert_eq!(samples.len(), 11);
        for s in &samples {
            let want = exact(s.t);
            assert!(
                (s.values[0] - want).abs() <= 1e-13 * want.abs().max(1.0),
                "t = {}: x = {:e}, exact {want:e}",
                s.t,
                s.values[0]
            );
        }
    }

    #[test]
    fn a_diverging_replay_stops_and_names_the_state() {
        let plant = Plant {
            kind: crate::simulation::plant::PlantKind::WheelSpace,
            model: mecanum_control::RobotModel::new(Default::default()).unwrap(),
            friction: crate::simulation::friction::ViscousFriction::constant([0.0; 4]),
            disturbance: crate::simulation::disturbance::WheelDisturbance::none(),
            floor_friction: crate::simulation::floor::DEFAULT_FLOOR_FRICTION,
            mujoco: Default::default(),
        };
        let log = TorqueLog::parse(
            "t,tau1,tau2,tau3,tau4\n0,1e308,1e308,1e308,1e308\n10,0,0,0,0\n",
            "f",
        )
        .unwrap();
        let e = replay(&plant, &log, 0.1, f64::MAX, 1, Vector3::zeros()).unwrap_err();
        assert!(
            matches!(e, ReplayError::Log(TorqueLogError::Diverged { .. })),
            "{e}"
        );
        assert!(e.to_string().contains("diverged at t = "), "{e}");
    }

    #[test]
    fn long_cells_are_cut_in_messages() {
        let long = "x".repeat(10_000);
        let e = TorqueLog::parse(
            &format!("t,tau1,tau2,tau3,tau4\n0,{long},0,0,0\n1,0,0,0,0\n"),
            "f",
        )
        .unwrap_err()
        .to_string();
        assert!(e.len() < 200, "{} characters", e.len());
        assert!(e.contains("..."), "{e}");
    }

    #[test]
    fn zero_order_hold() {
        let log = TorqueLog::parse(
            "t,tau1,tau2,tau3,tau4\n0,1,0,0,0\n1,2,0,0,0\n2,3,0,0,0\n",
            "f",
        )
        .unwrap();
        assert_eq!(log.torque_at(0.5)[0], 1.0);
        assert_eq!(log.torque_at(1.0)[0], 2.0);
        assert_eq!(log.torque_at(5.0)[0], 3.0);
    }
}
