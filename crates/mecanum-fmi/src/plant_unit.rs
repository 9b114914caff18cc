//! The plant unit at run time: the C ABI's plant of the unit's scenario
//! (its model, friction, disturbance and drives; RK4 at `simulation.dt`),
//! each communication step made of whole plant steps with the input
//! torques held, as `mecanum run`'s sampled-data loop holds them.
//!
//! The scenario's `[sensor]` is not applied: the outputs are the true
//! pose and velocity (the C ABI's plant gives the same).

use std::ptr;

use mecanum_ffi::{
    MecanumPlant, MecanumScenario, MecanumStatus, mecanum_plant_destroy, mecanum_plant_dt,
    mecanum_plant_from_scenario, mecanum_plant_measure, mecanum_plant_step, mecanum_plant_time,
    mecanum_plant_wheel_speeds,
};
use mecanum_sim::Scenario;

/// A plant handle.
pub struct PlantUnit {
    handle: *mut MecanumPlant,
    dt: f64,
}

// SAFETY: the handle is owned by the unit and used by one thread at a time.
unsafe impl Send for PlantUnit {}

impl PlantUnit {
    /// The scenario's plant, or why there is none.
    pub fn new(scenario: Scenario) -> Result<PlantUnit, String> {
        let scenario = MecanumScenario::new(scenario);
        let mut handle = ptr::null_mut();
        // SAFETY: a live scenario, a writable pointer.
        match unsafe { mecanum_plant_from_scenario(&scenario, &mut handle) } {
            MecanumStatus::Ok => Ok(PlantUnit {
                handle,
                // SAFETY: a live handle.
                dt: unsafe { mecanum_plant_dt(handle) },
            }),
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
                MecanumStatus::Ok => {}
                MecanumStatus::InvalidArgument => {
                    return Err(format!("an input torque is not finite: {torque:?}"));
                }
                _ => return Err(format!("the plant diverged at t = {} s", self.time())),
            }
        }
        Ok(())
    }

    /// The outputs, in [`crate::variables`]' order: pose, velocity, wheel speeds.
    pub fn outputs(&self) -> [f64; 10] {
        let mut out = [0.0; 10];
        let (pose, rest) = out.split_at_mut(3);
        let (velocity, speeds) = rest.split_at_mut(3);
        // SAFETY: a live handle, 3, 3 and 4 writable doubles.
        unsafe {
            mecanum_plant_measure(self.handle, pose.as_mut_ptr(), velocity.as_mut_ptr());
            mecanum_plant_wheel_speeds(self.handle, speeds.as_mut_ptr());
        }
        out
    }
}

impl Drop for PlantUnit {
    fn drop(&mut self) {
        // SAFETY: the unit's own handle, destroyed once.
        unsafe { mecanum_plant_destroy(self.handle) };
    }
}
