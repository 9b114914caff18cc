//! A controller in `MECANUM_PRECISION_F32` through the ABI: the core's
//! `f32` controller in the handle (step for step, bit for bit), in less
//! memory, taking both steps, and a precision code it does not know
//! refused with a message.

use std::ffi::{CStr, c_char};
use std::ptr;

use mecanum_control::actuator::Actuator;
use mecanum_control::sampled::SampledController;
use mecanum_control::{
    Controller, Fxafc, FxafcGs, Measurement, ReferenceSample, RobotModel, RobotParameters, Stsmc,
};
use mecanum_ffi::*;
use nalgebra::{Vector3, Vector4};

mod common;

fn paper(kind: u32, precision: u32) -> MecanumParameters {
    MecanumParameters {
        precision,
        ..common::paper(kind)
    }
}

fn memory_size(p: &MecanumParameters) -> Result<usize, String> {
    let mut bytes = 0usize;
    let mut message = [0 as c_char; 256];
    // SAFETY: valid pointers.
    let status = unsafe {
        mecanum_controller_memory_size(p, &mut bytes, message.as_mut_ptr(), message.len())
    };
    // SAFETY: NUL-terminated by the library.
    let text = unsafe { CStr::from_ptr(message.as_ptr()) }.to_string_lossy();
    match status {
        MecanumStatus::Ok => Ok(bytes),
        other => Err(format!("{other:?}: {text}")),
    }
}

/// Sample `j` of a run along a circle: the reference, and a measurement
/// that starts off it and closes in (the same sequence in every run, so
/// the runs compare step for step), in `f32`.
struct Circle {
    pose: [f32; 3],
    velocity: [f32; 3],
}

impl Circle {
    fn reference(j: u32) -> MecanumReferenceF32 {
        let t = j as f32 * 1e-3;
        MecanumReferenceF32 {
            pose: [t.sin(), 1.0 - t.cos(), 0.0],
            velocity: [t.cos(), t.sin(), 0.0],
            acceleration: [-t.sin(), t.cos(), 0.0],
        }
    }

    fn measured(j: u32) -> Circle {
        let r = Circle::reference(j);
        let decay = (-(j as f32) / 100.0).exp();
        let offset = [0.01f32, -0.005, 0.002];
        Circle {
            pose: std::array::from_fn(|i| r.pose[i] + offset[i] * decay),
            velocity: std::array::from_fn(|i| r.velocity[i] - offset[i] * decay * 10.0),
        }
    }
}

/// The torques (17) before saturation of `c`'s last step, widened.
fn torque_command(c: *mut MecanumController) -> [f64; 4] {
    let mut output = MecanumOutput::default();
    // SAFETY: a live handle.
    assert_eq!(
        unsafe { mecanum_controller_output(c, &mut output) },
        MecanumStatus::Ok
    );
    output.torque_command
}

/// 300 steps of `c` by `mecanum_controller_step_f32`: the torques (17)
/// before saturation (the saturated ones sit at the limit for most of it).
fn torques_f32(c: *mut MecanumController) -> Vec<[f64; 4]> {
    (0..300)
        .map(|j| {
            let reference = Circle::reference(j);
            let plant = Circle::measured(j);
            let mut torque = [0.0f32; 4];
            // SAFETY: live handle, arrays of the stated lengths.
            let status = unsafe {
                mecanum_controller_step_f32(
                    c,
                    j as f64 * 1e-3,
                    1e-3,
                    plant.pose.as_ptr(),
                    plant.velocity.as_ptr(),
                    ptr::null(),
                    &reference,
                    torque.as_mut_ptr(),
                )
            };
            assert_eq!(status, MecanumStatus::Ok);
            torque_command(c)
        })
        .collect()
}

/// The same 300 steps by `mecanum_controller_step`, the `f32` values
/// widened to `double` (exactly) and the torques narrowed back.
fn torques_f64(c: *mut MecanumController) -> Vec<[f64; 4]> {
    (0..300)
        .map(|j| {
            let r = Circle::reference(j);
            let plant = Circle::measured(j);
            let wide = |v: [f32; 3]| v.map(f64::from);
            let reference = MecanumReference {
                pose: wide(r.pose),
                velocity: wide(r.velocity),
                acceleration: wide(r.acceleration),
            };
            let (pose, velocity) = (wide(plant.pose), wide(plant.velocity));
            let mut torque = [0.0f64; 4];
            // SAFETY: live handle, arrays of the stated lengths.
            let status = unsafe {
                mecanum_controller_step(
                    c,
                    j as f64 * 1e-3,
                    1e-3,
                    pose.as_ptr(),
                    velocity.as_ptr(),
                    ptr::null(),
                    &reference,
                    torque.as_mut_ptr(),
                )
            };
            assert_eq!(status, MecanumStatus::Ok);
            torque_command(c)
        })
        .collect()
}

/// The same 300 steps by the core's `f32` controller, without the ABI.
fn torques_core<C: Controller<f32>>(controller: C) -> Vec<[f64; 4]> {
    let n = controller.state_dimension();
    let mut sampled = SampledController::new(controller, vec![0.0f32; n], vec![0.0f32; n]);
    let model: RobotModel<f32> = RobotModel::new(RobotParameters::default()).unwrap().cast();
    let actuator = Actuator::ideal(12.0);
    (0..300)
        .map(|j| {
            let r = Circle::reference(j);
            let plant = Circle::measured(j);
            let reference = ReferenceSample {
                pose: Vector3::from(r.pose),
                velocity: Vector3::from(r.velocity),
                acceleration: Vector3::from(r.acceleration),
            };
            let measurement = Measurement {
                pose: Vector3::from(plant.pose),
                velocity: Vector3::from(plant.velocity),
            };
            let command = sampled
                .step(
                    j as f64 * 1e-3,
                    1e-3,
                    &reference,
                    &measurement,
                    None::<&Vector4<f32>>,
                    &model,
                    &actuator,
                )
                .unwrap();
            command.torque_command.map(f64::from).into()
        })
        .collect()
}

#[test]
fn an_f32_handle_is_the_cores_f32_controller_in_less_memory() {
    let model = RobotModel::new(RobotParameters::default()).unwrap();
    for kind in [
        MECANUM_CONTROLLER_FXAFC_G,
        MECANUM_CONTROLLER_STSMC,
        MECANUM_CONTROLLER_FXAFC_GS,
    ] {
        let single = paper(kind, MECANUM_PRECISION_F32);
        let bytes = memory_size(&single).unwrap();
        let double_bytes = memory_size(&paper(kind, MECANUM_PRECISION_F64)).unwrap();
        assert!(bytes < double_bytes, "{kind}: {bytes} >= {double_bytes}");
        assert_eq!(bytes % 8, 0);
        // In the caller's memory of exactly that size.
        let mut memory = vec![0u64; bytes / 8];
        let mut placed = ptr::null_mut();
        // SAFETY: `bytes` writable bytes, 8-aligned, kept alive below.
        let status = unsafe {
            mecanum_controller_init(
                &single,
                memory.as_mut_ptr().cast(),
                bytes,
                &mut placed,
                ptr::null_mut(),
                0,
            )
        };
        assert_eq!(status, MecanumStatus::Ok);
        // SAFETY: a live handle.
        assert_eq!(
            unsafe { mecanum_controller_precision(placed) },
            MECANUM_PRECISION_F32
        );
        let through_abi = torques_f32(placed);
        let core = match kind {
            MECANUM_CONTROLLER_FXAFC_G => torques_core(Fxafc::paper_fxafc_g().with_precision()),
            MECANUM_CONTROLLER_STSMC => torques_core(Stsmc::paper(model).with_precision()),
            _ => torques_core(FxafcGs::paper().with_precision()),
        };
        assert!(
            through_abi == core,
            "controller {kind}: the ABI's f32 run is not the core's"
        );
        // Within the drives' limit for most of the run: the comparison sees the law.
        // The torques before saturation: the law's own output, changing.
        assert!(core.windows(2).all(|w| w[0] != w[1]), "controller {kind}");
        // The double step on the same handle: the same run.
        // SAFETY: a live handle.
        assert_eq!(
            unsafe { mecanum_controller_reset(placed) },
            MecanumStatus::Ok
        );
        assert!(
            torques_f64(placed) == through_abi,
            "controller {kind}: the double step differs"
        );
        // An f64 handle computes otherwise, within f32's rounding.
        let mut double = ptr::null_mut();
        // SAFETY: valid pointers.
        assert_eq!(
            unsafe {
                mecanum_controller_new(
                    &paper(kind, MECANUM_PRECISION_F64),
                    &mut double,
                    ptr::null_mut(),
                    0,
                )
            },
            MecanumStatus::Ok
        );
        // SAFETY: a live handle.
        assert_eq!(
            unsafe { mecanum_controller_precision(double) },
            MECANUM_PRECISION_F64
        );
        let wide = torques_f32(double);
        assert!(wide != through_abi, "controller {kind}: f64 gave f32's run");
        let scale = wide.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        let gap = wide
            .iter()
            .flatten()
            .zip(through_abi.iter().flatten())
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(gap <= 1e-3 * scale, "controller {kind}: {gap} of {scale}");
        // SAFETY: live handles, not used again.
        unsafe {
            mecanum_controller_destroy(placed);
            mecanum_controller_destroy(double);
        }
        drop(memory);
    }
    // SAFETY: NULL is allowed.
    assert_eq!(
        unsafe { mecanum_controller_precision(ptr::null()) },
        u32::MAX
    );
}

#[test]
fn an_unknown_precision_is_refused_by_name() {
    let p = paper(MECANUM_CONTROLLER_FXAFC_G, 7);
    let error = memory_size(&p).unwrap_err();
    assert_eq!(
        error,
        "InvalidArgument: precision: not a MECANUM_PRECISION_* code"
    );
    let mut handle = ptr::null_mut();
    // SAFETY: valid pointers.
    let status = unsafe { mecanum_controller_new(&p, &mut handle, ptr::null_mut(), 0) };
    assert_eq!(status, MecanumStatus::InvalidArgument);
    assert!(handle.is_null());
}

#[test]
fn the_f32_step_refuses_what_the_double_step_refuses() {
    let p = paper(MECANUM_CONTROLLER_FXAFC_G, MECANUM_PRECISION_F32);
    let mut c = ptr::null_mut();
    // SAFETY: valid pointers.
    assert_eq!(
        unsafe { mecanum_controller_new(&p, &mut c, ptr::null_mut(), 0) },
        MecanumStatus::Ok
    );
    let reference = Circle::reference(0);
    let pose = [0.0f32; 3];
    let mut torque = [7.0f32; 4];
    let step = |c, t, period, pose: &[f32; 3], applied: *const f32, torque: &mut [f32; 4]| {
        // SAFETY: live handle, arrays of the stated lengths.
        unsafe {
            mecanum_controller_step_f32(
                c,
                t,
                period,
                pose.as_ptr(),
                [0.0f32; 3].as_ptr(),
                applied,
                &reference,
                torque.as_mut_ptr(),
            )
        }
    };
    assert_eq!(
        step(c, 0.0, 1e-3, &pose, ptr::null(), &mut torque),
        MecanumStatus::Ok
    );
    let first = torque;
    // A NaN pose, an applied torque beyond the limit, a negative period:
    // refused, the torque untouched.
    let nan = [f32::NAN, 0.0, 0.0];
    let huge = [2e6f32, 0.0, 0.0, 0.0];
    for (pose, applied, period, status) in [
        (&nan, ptr::null(), 1e-3, MecanumStatus::ControlError),
        (&pose, huge.as_ptr(), 1e-3, MecanumStatus::InvalidArgument),
        (&pose, ptr::null(), -1.0, MecanumStatus::InvalidArgument),
    ] {
        let mut torque = first;
        assert_eq!(step(c, 1e-3, period, pose, applied, &mut torque), status);
        assert_eq!(torque, first);
    }
    // SAFETY: NULL arrays.
    let status = unsafe {
        mecanum_controller_step_f32(
            c,
            0.0,
            1e-3,
            ptr::null(),
            ptr::null(),
            ptr::null(),
            ptr::null(),
            torque.as_mut_ptr(),
        )
    };
    assert_eq!(status, MecanumStatus::NullArgument);
    // SAFETY: live handle, not used again.
    unsafe { mecanum_controller_destroy(c) };
}
