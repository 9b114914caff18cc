//! Scenario files and the simulator's plant through the C ABI (std
//! builds): a controller configured as `mecanum run` configures it, and a
//! plant to close the loop against in C.

use core::ffi::{CStr, c_char};
use std::path::Path;

use mecanum_control::integrate::{OdeSystem, Rk4};
use mecanum_sim::simulation::driven_plant::DrivenPlant;
use mecanum_sim::{ControllerId, Plant, RunSettings, Scenario};
use nalgebra::Vector4;

use crate::MecanumStatus;
use crate::controller::{MecanumController, from_any};
use crate::guard::guarded;
use crate::status::write_message;

/// A scenario file, read and checked. Opaque: `mecanum_scenario_load`,
/// `mecanum_scenario_destroy`.
pub struct MecanumScenario {
    scenario: Scenario,
}

impl MecanumScenario {
    /// A scenario read and checked by the Rust API (with changes applied,
    /// [`Scenario::from_toml_with_overrides`]) as a handle: for Rust
    /// callers of the ABI such as the FMI units (`mecanum-fmi`). Give it
    /// to C as `Box::into_raw(Box::new(..))`; the ABI's functions take
    /// `&MecanumScenario` as `*const`.
    pub fn new(scenario: Scenario) -> Self {
        MecanumScenario { scenario }
    }
}

/// `text` as UTF-8, or the status for its absence or encoding, with the
/// message naming the argument `what` written into `message`.
///
/// # Safety
///
/// `text` is NULL or a NUL-terminated string; `message` is NULL or holds
/// `capacity` writable bytes.
unsafe fn text_of<'a>(
    text: *const c_char,
    what: &str,
    message: *mut c_char,
    capacity: usize,
) -> Result<&'a str, MecanumStatus> {
    if text.is_null() {
        write_message(message, capacity, format_args!("`{what}` is NULL"));
        return Err(MecanumStatus::NullArgument);
    }
    // SAFETY: NUL-terminated, as the caller promises.
    unsafe { CStr::from_ptr(text) }.to_str().map_err(|e| {
        write_message(
            message,
            capacity,
            format_args!(
                "`{what}` is not UTF-8 text (an invalid byte at offset {})",
                e.valid_up_to()
            ),
        );
        MecanumStatus::InvalidArgument
    })
}

/// Reads the scenario file at `path` (`text` NULL), or the scenario `text`
/// with `path` naming it in messages and locating the files it `extends`
/// and its pose tables; writes the handle to `*scenario`.
///
/// The schema and the error messages are the CLI's: `ScenarioError` with
/// `file:line:column: key: problem` in `message`.
///
/// # Safety
///
/// `path` and `text` are NULL or NUL-terminated strings; `scenario` is NULL
/// or writable; `message` is NULL or holds `capacity` writable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mecanum_scenario_load(
    path: *const c_char,
    text: *const c_char,
    scenario: *mut *mut MecanumScenario,
    message: *mut c_char,
    capacity: usize,
) -> MecanumStatus {
    guarded(|| {
        if scenario.is_null() {
            return MecanumStatus::NullArgument;
        }
        // SAFETY: NULL or NUL-terminated, as the caller promises.
        let path = match unsafe { text_of(path, "path", message, capacity) } {
            Ok(p) => p,
            Err(status) => return status,
        };
        let loaded = if text.is_null() {
            Scenario::load(Path::new(path))
        } else {
            // SAFETY: as above.
            match unsafe { text_of(text, "text", message, capacity) } {
                Ok(text) => Scenario::from_toml(text, path),
                Err(status) => return status,
            }
        };
        match loaded {
            Ok(s) => {
                let handle = Box::into_raw(Box::new(MecanumScenario { scenario: s }));
                // SAFETY: checked non-NULL.
                unsafe { scenario.write(handle) };
                MecanumStatus::Ok
            }
            Err(e) => {
                write_message(message, capacity, format_args!("{e}"));
                MecanumStatus::ScenarioError
            }
        }
    })
}

/// Destroys a scenario (NULL is ignored). Controllers and plants made from
/// it do not depend on it.
///
/// # Safety
///
/// `scenario` is NULL or a live handle, not used again afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mecanum_scenario_destroy(scenario: *mut MecanumScenario) {
    let _ = guarded(|| {
        if !scenario.is_null() {
            // SAFETY: a live handle from `mecanum_scenario_load`.
            drop(unsafe { Box::from_raw(scenario) });
        }
        MecanumStatus::Ok
    });
}

/// Builds the scenario's controller `name` (`"fxafc-g"`, `"fxafc"`,
/// `"stsmc"`, `"fxafc-gs"`, one the scenario configures) with the
/// scenario's robot model, torque limit, reference and sample period;
/// writes its handle to `*controller`.
///
/// # Safety
///
/// `scenario` is NULL or a live handle; `name` is NULL or NUL-terminated;
/// `controller` is NULL or writable; `message` is NULL or holds `capacity`
/// writable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mecanum_controller_from_scenario(
    scenario: *const MecanumScenario,
    name: *const c_char,
    controller: *mut *mut MecanumController,
    message: *mut c_char,
    capacity: usize,
) -> MecanumStatus {
    guarded(|| {
        // SAFETY: NULL or live.
        let Some(s) = (unsafe { scenario.as_ref() }) else {
            return MecanumStatus::NullArgument;
        };
        if controller.is_null() {
            return MecanumStatus::NullArgument;
        }
        // SAFETY: NULL or NUL-terminated.
        let name = match unsafe { text_of(name, "name", message, capacity) } {
            Ok(n) => n,
            Err(status) => return status,
        };
        let s = &s.scenario;
        let id: ControllerId = match name.parse() {
            Ok(id) => id,
            Err(e) => {
                write_message(message, capacity, format_args!("{e}"));
                return MecanumStatus::InvalidArgument;
            }
        };
        if !s.controller_ids().contains(&id) {
            let configured: Vec<String> =
                s.controller_ids().iter().map(|c| c.to_string()).collect();
            write_message(
                message,
                capacity,
                format_args!(
                    "controller `{id}` is not in the scenario's [controllers] (it has {})",
                    configured.join(", ")
                ),
            );
            return MecanumStatus::InvalidArgument;
        }
        let any = match s.build_controller(id) {
            Ok(any) => any,
            Err((key, problem)) => {
                write_message(message, capacity, format_args!("{key}: {problem}"));
                return MecanumStatus::ParameterError;
            }
        };
        let settings = RunSettings::from_scenario(s);
        let spec = s.controller_spec(id);
        let handle = match from_any(
            any,
            spec.as_ref()
                .map(|spec| spec.precision())
                .unwrap_or_default(),
            s.robot_model(),
            s.actuator,
            spec.and_then(|spec| spec.funnel()),
            s.reference.clone(),
            settings.controller_period(),
        ) {
            Ok(handle) => handle,
            Err(name) => {
                write_message(
                    message,
                    capacity,
                    format_args!(
                        "controllers.{name}.precision: `{name}` has no f32 version (it is written for f64 alone)"
                    ),
                );
                return MecanumStatus::ParameterError;
            }
        };
        // SAFETY: checked non-NULL.
        unsafe { controller.write(handle) };
        MecanumStatus::Ok
    })
}

/// The plant of a scenario (its model, `D(t)`, `d(t)`, mismatch and
/// drives) at its initial state, stepped by RK4 at the scenario's
/// `simulation.dt`: the simulator's plant, so that a loop in C can be
/// checked against `mecanum run`. Opaque: `mecanum_plant_from_scenario`,
/// `mecanum_plant_destroy`.
///
/// The scenario's `[sensor]` is not applied: `mecanum_plant_measure` gives
/// the true pose and velocity, and a C program adds its own sensor.
pub struct MecanumPlant {
    plant: Plant,
    actuator: mecanum_control::Actuator,
    settings: RunSettings,
    state: Vec<f64>,
    rk4: Rk4<Vec<f64>>,
    /// Plant steps taken: the time is `t_k = k dt`.
    k: u64,
}

/// Builds the scenario's plant and writes its handle to `*plant`;
/// `NotAvailable` for `[plant] model = "mujoco"` (the C ABI's plant is one
/// of the analytic ones).
///
/// # Safety
///
/// `scenario` is NULL or a live handle; `plant` is NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mecanum_plant_from_scenario(
    scenario: *const MecanumScenario,
    plant: *mut *mut MecanumPlant,
) -> MecanumStatus {
    guarded(|| {
        // SAFETY: NULL or live.
        let Some(s) = (unsafe { scenario.as_ref() }) else {
            return MecanumStatus::NullArgument;
        };
        if plant.is_null() {
            return MecanumStatus::NullArgument;
        }
        let s = &s.scenario;
        let model = s.plant();
        // The C ABI's plant integrates equations; MuJoCo's is stepped by
        // the simulator's runner only.
        if !model.kind.is_analytic() {
            return MecanumStatus::NotAvailable;
        }
        let settings = RunSettings::from_scenario(s);
        let n = model.dimension() + settings.actuator.dimension();
        let mut state = vec![0.0; n];
        let (pose, velocity) = s.initial_state();
        model.initial_state(&pose, &velocity, &mut state[..model.dimension()]);
        let handle = Box::new(MecanumPlant {
            plant: model,
            actuator: settings.actuator,
            rk4: Rk4::new(std::array::from_fn(|_| vec![0.0; n])),
            settings,
            state,
            k: 0,
        });
        // SAFETY: checked non-NULL.
        unsafe { plant.write(Box::into_raw(handle)) };
        MecanumStatus::Ok
    })
}

/// Destroys a plant (NULL is ignored).
///
/// # Safety
///
/// `plant` is NULL or a live handle, not used again afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mecanum_plant_destroy(plant: *mut MecanumPlant) {
    let _ = guarded(|| {
        if !plant.is_null() {
            // SAFETY: a live handle from `mecanum_plant_from_scenario`.
            drop(unsafe { Box::from_raw(plant) });
        }
        MecanumStatus::Ok
    });
}

/// The plant's true pose and world velocity (3 doubles each).
///
/// # Safety
///
/// `plant` is NULL or a live handle; `pose` and `velocity` are NULL or hold
/// 3 writable doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mecanum_plant_measure(
    plant: *const MecanumPlant,
    pose: *mut f64,
    velocity: *mut f64,
) -> MecanumStatus {
    guarded(|| {
        // SAFETY: NULL or live.
        let Some(p) = (unsafe { plant.as_ref() }) else {
            return MecanumStatus::NullArgument;
        };
        if pose.is_null() || velocity.is_null() {
            return MecanumStatus::NullArgument;
        }
        let m = p.plant.measure(&p.state);
        // SAFETY: 3 writable doubles each, as the caller promises.
        unsafe {
            core::slice::from_raw_parts_mut(pose, 3).copy_from_slice(m.pose.as_slice());
            core::slice::from_raw_parts_mut(velocity, 3).copy_from_slice(m.velocity.as_slice());
        }
        MecanumStatus::Ok
    })
}

/// Advances the plant by one `simulation.dt` (one RK4 step) with the
/// wheel torques `torque` (4 doubles, N m) held, saturated by the
/// scenario's drives (and lagged, if they lag). The time becomes
/// `t_{k+1} = (k + 1) dt`.
///
/// # Safety
///
/// `plant` is NULL or a live handle; `torque` is NULL or holds 4 doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mecanum_plant_step(
    plant: *mut MecanumPlant,
    torque: *const f64,
) -> MecanumStatus {
    guarded(|| {
        // SAFETY: NULL or live.
        let Some(p) = (unsafe { plant.as_mut() }) else {
            return MecanumStatus::NullArgument;
        };
        if torque.is_null() {
            return MecanumStatus::NullArgument;
        }
        // SAFETY: 4 readable doubles, as the caller promises.
        let torque = Vector4::from_column_slice(unsafe { core::slice::from_raw_parts(torque, 4) });
        if !torque.iter().all(|v| v.is_finite()) {
            return MecanumStatus::InvalidArgument;
        }
        let mut drive = DrivenPlant::new(&p.plant, p.actuator);
        // The drives' own limit (the controller's step already applied it:
        // saturating twice changes nothing).
        drive.hold(p.actuator.saturate(&torque));
        let n = p.state.len();
        let t = p.settings.time(p.k);
        let t_next = p.settings.time(p.k + 1);
        let Ok(()) = drive.derivative(t, &p.state, p.rk4.k1_mut(n));
        let Ok(()) = p
            .rk4
            .step_given_k1_to(&mut drive, t, p.settings.dt, t_next, &mut p.state);
        p.k += 1;
        if p.state.iter().all(|v| v.is_finite()) {
            MecanumStatus::Ok
        } else {
            MecanumStatus::ControlError
        }
    })
}

/// The plant's wheel speeds `omega_1..4`, rad/s (4 doubles, wheel order
/// as in the torques): the plant's own for a plant with wheel states,
/// else the kinematics' map of its body velocity.
///
/// # Safety
///
/// `plant` is NULL or a live handle; `speeds` is NULL or holds 4 writable
/// doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mecanum_plant_wheel_speeds(
    plant: *const MecanumPlant,
    speeds: *mut f64,
) -> MecanumStatus {
    guarded(|| {
        // SAFETY: NULL or live.
        let Some(p) = (unsafe { plant.as_ref() }) else {
            return MecanumStatus::NullArgument;
        };
        if speeds.is_null() {
            return MecanumStatus::NullArgument;
        }
        let omega = p.plant.wheel_speeds(&p.state);
        // SAFETY: 4 writable doubles, as the caller promises.
        unsafe { core::slice::from_raw_parts_mut(speeds, 4).copy_from_slice(omega.as_slice()) };
        MecanumStatus::Ok
    })
}

/// The plant's time `t_k = k dt`, s (NaN for a NULL handle).
///
/// # Safety
///
/// `plant` is NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mecanum_plant_time(plant: *const MecanumPlant) -> f64 {
    // SAFETY: NULL or live.
    unsafe { plant.as_ref() }.map_or(f64::NAN, |p| p.settings.time(p.k))
}

/// The scenario's plant step `simulation.dt`, s (NaN for a NULL handle).
///
/// # Safety
///
/// `plant` is NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mecanum_plant_dt(plant: *const MecanumPlant) -> f64 {
    // SAFETY: NULL or live.
    unsafe { plant.as_ref() }.map_or(f64::NAN, |p| p.settings.dt)
}

/// The scenario's number of plant steps, `t_end / dt` (0 for a NULL handle).
///
/// # Safety
///
/// `plant` is NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mecanum_plant_steps(plant: *const MecanumPlant) -> u64 {
    // SAFETY: NULL or live.
    unsafe { plant.as_ref() }.map_or(0, |p| p.settings.steps())
}
