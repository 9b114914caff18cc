//! The plant unit at run time: the C ABI's plant of the unit's scenario
//! (its model, friction, disturbance and drives; RK4 at `simulation.dt`),
//! each communication step made of whole plant steps with the input
//! torques held, as `mecanum run`'s sampled-data loop holds them.
//!
//! Its measured outputs are the scenario's `[sensor]` (noise, quantisation,
//! delay, differenced velocity) sampled as `mecanum run` samples it: at
//! every plant step `k` that is a sample (`k` a multiple of `Ts / dt`,
//! `k = 0` included), in order, whether or not the importer reads them
//! then; they are held between samples. The true pose and velocity are
//! outputs of their own.

use std::ptr;

use mecanum_control::Measurement;
use mecanum_control::nalgebra::Vector3;
use mecanum_ffi::{
    MecanumPlant, MecanumScenario, MecanumStatus, mecanum_plant_destroy, mecanum_plant_dt,
    mecanum_plant_from_scenario, mecanum_plant_measure, mecanum_plant_step, mecanum_plant_time,
    mecanum_plant_wheel_speeds,
};
use mecanum_sim::simulation::sensor::Sensor;
use mecanum_sim::{RunSettings, Scenario};

/// A plant handle and its sensor.
pub struct PlantUnit {
    handle: *mut MecanumPlant,
    dt: f64,
    /// The sensor, sampled every `substeps` plant steps.
    sensor: Sensor,
    substeps: u64,
    /// Plant steps taken.
    k: u64,
    /// The sensor's latest measurement.
    measured: Measurement,
}

// SAFETY: the handle is owned by the unit and used by one thread at a time.
unsafe impl Send for PlantUnit {}

impl PlantUnit {
    /// The scenario's plant, or why there is none.
    pub fn new(scenario: Scenario) -> Result<PlantUnit, String> {
        let settings = RunSettings::from_scenario(&scenario);
        // The sensor as `mecanum run`'s sampled loop makes it (every plant
        // step, noise-free, without `[sampling]`).
        let (sensor, substeps) = match &settings.sampling {
            Some(s) => (Sensor::new(s.sensor, s.period), s.substeps(settings.dt)),
            None => (Sensor::new(Default::default(), settings.dt), 1),
        };
        let scenario = MecanumScenario::new(scenario);
        let mut handle = ptr::null_mut();
        // SAFETY: a live scenario, a writable pointer.
        match unsafe { mecanum_plant_from_scenario(&scenario, &mut handle) } {
            MecanumStatus::Ok => {
                let mut unit = PlantUnit {
                    handle,
                    // SAFETY: a live handle.
                    dt: unsafe { mecanum_plant_dt(handle) },
                    sensor,
                    substeps,
                    k: 0,
                    measured: Measurement {
                        pose: Vector3::zeros(),
                        velocity: Vector3::zeros(),
                    },
                };
                unit.measured = unit.sensor.sample(&unit.truth());
                Ok(unit)
            }
            MecanumStatus::NotAvailable => Err(
                "the plant is MuJoCo's, which the FMU cannot carry: give a scenario whose [plant] model is one of the analytic ones".into(),
            ),
            other => Err(format!("the plant cannot be built ({other:?})")),
        }
    }

    /// The plant's time, s.
    pub fn time(&self) -> f64 {
        // SAFETY: a live handle.
        unsafe { mecanum_plant_time(self.handle) }
    }

    /// Steps from `t` over `h` (a whole number of plant steps) with
    /// `torque` held.
    pub fn step(&mut self, t: f64, h: f64, torque: &[f64]) -> Result<(), String> {
        let now = self.time();
        if (t - now).abs() > 1e-6 * self.dt {
            return Err(format!(
                "the communication point t = {t} s is not the plant's time {now} s (the plant cannot go back or skip)"
            ));
        }
        let n = (h / self.dt).round();
        if n < 1.0 || (n * self.dt - h).abs() > 1e-9 * self.dt {
            return Err(format!(
                "the communication step {h} s is not a whole number of the plant's steps of {} s (simulation.dt)",
                self.dt
            ));
        }
        for _ in 0..n as u64 {
            // SAFETY: a live handle, 4 doubles.
            match unsafe { mecanum_plant_step(self.handle, torque.as_ptr()) } {
                MecanumStatus::Ok => {
                    self.k += 1;
                    if self.k % self.substeps == 0 {
                        self.measured = self.sensor.sample(&self.truth());
                    }
                }
                MecanumStatus::InvalidArgument => {
                    return Err(format!("an input torque is not finite: {torque:?}"));
                }
                _ => return Err(format!("the plant diverged at t = {} s", self.time())),
            }
        }
        Ok(())
    }

    /// The true pose and velocity.
    fn truth(&self) -> Measurement {
        let (mut pose, mut velocity) = ([0.0; 3], [0.0; 3]);
        // SAFETY: a live handle, 3 and 3 writable doubles.
        unsafe { mecanum_plant_measure(self.handle, pose.as_mut_ptr(), velocity.as_mut_ptr()) };
        Measurement {
            pose: pose.into(),
            velocity: velocity.into(),
        }
    }

    /// The outputs, in [`crate::variables`]' order: the measured pose and
    /// velocity, the wheel speeds, the true pose and velocity.
    pub fn outputs(&self) -> [f64; 16] {
        let mut out = [0.0; 16];
        out[0..3].copy_from_slice(self.measured.pose.as_slice());
        out[3..6].copy_from_slice(self.measured.velocity.as_slice());
        // SAFETY: a live handle, 4 writable doubles.
        unsafe { mecanum_plant_wheel_speeds(self.handle, out[6..10].as_mut_ptr()) };
        let truth = self.truth();
        out[10..13].copy_from_slice(truth.pose.as_slice());
        out[13..16].copy_from_slice(truth.velocity.as_slice());
        out
    }
}

impl Drop for PlantUnit {
    fn drop(&mut self) {
        // SAFETY: the unit's own handle, destroyed once.
        unsafe { mecanum_plant_destroy(self.handle) };
    }
}
