//! The controller unit at run time: a C ABI controller handle built from
//! the unit's scenario (with the importer's parameters), sampled at the
//! scenario's rate on the C ABI's step, its outputs held between samples.
//!
//! A sample is taken at the first of `fmi2GetReal` or `fmi2DoStep` at a
//! communication point `t >= k Ts`, from the inputs set at `t`: the
//! torques follow the measurement at once (direct feedthrough). New
//! inputs at the same `t` take the sample again (the state advance to `t`
//! does not depend on them). A sample on the schedule is taken at the time
//! `mecanum run` gives it, `k dt` for plant step `k = j Ts/dt`, whatever
//! rounding the importer's own clock has (`t_j + h` and `(j + 1) Ts` can
//! differ in their last bit).

use std::ptr;

use mecanum_control::integrate::step_time;
use mecanum_ffi::{
    MecanumController, MecanumOutput, MecanumReference, MecanumScenario, MecanumStatus,
    mecanum_controller_destroy, mecanum_controller_from_scenario, mecanum_controller_last_error,
    mecanum_controller_output, mecanum_controller_period, mecanum_controller_reset,
    mecanum_controller_step,
};
use mecanum_sim::{ControllerId, RunSettings, Scenario};

use crate::variables::REFERENCE_INPUTS;

/// A controller handle and its sampling.
pub struct ControllerUnit {
    handle: *mut MecanumController,
    /// `Ts`, s.
    period: f64,
    /// The scenario's plant step `dt`, s, and `Ts / dt`.
    dt: f64,
    substeps: u64,
    /// Samples taken since the start: the next is due at `samples Ts`.
    samples: u64,
    /// The time of the last sample, if any.
    last: Option<f64>,
    /// True when an input changed since the last sample.
    inputs_changed: bool,
    /// The last sample's output.
    output: MecanumOutput,
}

// SAFETY: the handle is owned by the unit and used by one thread at a time
// (FMI's rule for an instance), as the C ABI asks.
unsafe impl Send for ControllerUnit {}

impl ControllerUnit {
    /// The scenario's controller `id`, or the C ABI's message.
    pub fn new(scenario: Scenario, id: ControllerId) -> Result<ControllerUnit, String> {
        let settings = RunSettings::from_scenario(&scenario);
        let scenario = MecanumScenario::new(scenario);
        let name = std::ffi::CString::new(id.to_string()).expect("no NUL in a name");
        let mut handle = ptr::null_mut();
        let mut message = [0 as std::ffi::c_char; 1024];
        // SAFETY: a live scenario, a NUL-terminated name, writable pointers.
        let status = unsafe {
            mecanum_controller_from_scenario(
                &scenario,
                name.as_ptr(),
                &mut handle,
                message.as_mut_ptr(),
                message.len(),
            )
        };
        if status != MecanumStatus::Ok {
            return Err(text_of(&message));
        }
        // SAFETY: a live handle.
        let period = unsafe { mecanum_controller_period(handle) };
        Ok(ControllerUnit {
            handle,
            period,
            dt: settings.dt,
            substeps: ((period / settings.dt).round() as u64).max(1),
            samples: 0,
            last: None,
            inputs_changed: false,
            output: MecanumOutput::default(),
        })
    }

    /// Notes that an input changed.
    pub fn input_changed(&mut self) {
        self.inputs_changed = true;
    }

    /// Takes the sample due at `t`, if one is, from `inputs` (the unit's
    /// inputs) with the reference from the inputs or the scenario; whether
    /// it took one.
    pub fn sample(
        &mut self,
        t: f64,
        inputs: &[f64],
        reference_from_inputs: bool,
    ) -> Result<bool, String> {
        let tolerance = 1e-9 * self.period;
        // The time of the next sample on the schedule, as `mecanum run` forms it.
        let scheduled = step_time(0.0, self.dt, self.samples * self.substeps);
        let on_schedule = (t - scheduled).abs() <= tolerance;
        let t = match self.last {
            // The sample just taken, asked for again.
            Some(last) if (t - last).abs() <= tolerance => last,
            _ if on_schedule => scheduled,
            _ => t,
        };
        let again = self.last == Some(t);
        let due = on_schedule || t > scheduled;
        let take = if again { self.inputs_changed } else { due };
        if !take {
            return Ok(false);
        }
        let period = if again {
            // The state is at `t` already.
            if self.samples == 1 {
                // The first sample initialises the state from the measurement.
                // SAFETY: a live handle.
                unsafe { mecanum_controller_reset(self.handle) };
            }
            0.0
        } else {
            match self.last {
                // On the schedule: the scenario's period, as `mecanum run` steps.
                Some(last) if (t - last - self.period).abs() <= tolerance => self.period,
                Some(last) => t - last,
                None => 0.0,
            }
        };
        let r = &inputs[REFERENCE_INPUTS];
        let reference = MecanumReference {
            pose: [r[0], r[1], r[2]],
            velocity: [r[3], r[4], r[5]],
            acceleration: [r[6], r[7], r[8]],
        };
        let mut torque = [0.0; 4];
        // SAFETY: a live handle; 3, 3 and 4 doubles; a valid reference or NULL.
        let status = unsafe {
            mecanum_controller_step(
                self.handle,
                t,
                period,
                inputs[0..3].as_ptr(),
                inputs[3..6].as_ptr(),
                ptr::null(),
                if reference_from_inputs {
                    &reference
                } else {
                    ptr::null()
                },
                torque.as_mut_ptr(),
            )
        };
        if status != MecanumStatus::Ok {
            let mut message = [0 as std::ffi::c_char; 512];
            // SAFETY: a live handle, a writable buffer.
            unsafe {
                mecanum_controller_last_error(self.handle, message.as_mut_ptr(), message.len())
            };
            return Err(format!(
                "the controller's step at t = {t} s: {}",
                text_of(&message)
            ));
        }
        // SAFETY: a live handle, a writable output.
        unsafe { mecanum_controller_output(self.handle, &mut self.output) };
        if !again {
            self.samples += 1;
        }
        self.last = Some(t);
        self.inputs_changed = false;
        Ok(true)
    }

    /// The outputs, in [`crate::variables`]' order.
    pub fn outputs(&self) -> [f64; 23] {
        let o = &self.output;
        let mut out = [0.0; 23];
        out[0..4].copy_from_slice(&o.torque);
        out[4..7].copy_from_slice(&o.command);
        out[7..11].copy_from_slice(&o.torque_command);
        out[11..14].copy_from_slice(&o.disturbance_estimate);
        out[14..17].copy_from_slice(&o.error);
        out[17..20].copy_from_slice(&o.funnel_prescribed);
        out[20..23].copy_from_slice(&o.funnel_actual);
        out
    }
}

impl Drop for ControllerUnit {
    fn drop(&mut self) {
        // SAFETY: the unit's own handle, destroyed once.
        unsafe { mecanum_controller_destroy(self.handle) };
    }
}

/// The NUL-terminated text in `buffer`.
pub(crate) fn text_of(buffer: &[std::ffi::c_char]) -> String {
    // SAFETY: the C ABI NUL-terminates what it writes; the buffer starts zeroed.
    unsafe { std::ffi::CStr::from_ptr(buffer.as_ptr()) }
        .to_string_lossy()
        .into_owned()
}
