//! The ABI's contracts, called as C calls them: caller memory, NULL and bad
//! arguments, located messages, and a controller in the caller's memory
//! stepping exactly as one on the heap.

use std::ffi::{CStr, CString, c_char};
use std::ptr;

use mecanum_ffi::*;

mod common;
use common::paper;

fn message_of(buffer: &[c_char]) -> String {
    // SAFETY: the library NUL-terminates what it writes.
    unsafe { CStr::from_ptr(buffer.as_ptr()) }
        .to_string_lossy()
        .into_owned()
}

/// Steps `c` 200 times along a circle of the reference's own making,
/// feeding back a crude plant (the torque integrated), and returns the torques.
fn torques_of(c: *mut MecanumController) -> Vec<[f64; 4]> {
    let mut pose = [0.1, -0.05, 0.02];
    let mut velocity = [0.0; 3];
    let mut out = Vec::new();
    for j in 0..200 {
        let t = j as f64 * 1e-3;
        let reference = MecanumReference {
            pose: [t.sin(), 1.0 - t.cos(), 0.0],
            velocity: [t.cos(), t.sin(), 0.0],
            acceleration: [-t.sin(), t.cos(), 0.0],
        };
        let mut torque = [0.0; 4];
        // SAFETY: live handle, arrays of the stated lengths.
        let status = unsafe {
            mecanum_controller_step(
                c,
                t,
                1e-3,
                pose.as_ptr(),
                velocity.as_ptr(),
                ptr::null(),
                &reference,
                torque.as_mut_ptr(),
            )
        };
        assert_eq!(status, MecanumStatus::Ok);
        for i in 0..3 {
            velocity[i] += 1e-3 * 0.05 * (torque[i] - torque[3]);
            pose[i] += 1e-3 * velocity[i];
        }
        out.push(torque);
    }
    out
}

#[test]
fn a_controller_in_caller_memory_steps_as_one_on_the_heap() {
    for kind in [
        MECANUM_CONTROLLER_FXAFC_G,
        MECANUM_CONTROLLER_FXAFC,
        MECANUM_CONTROLLER_STSMC,
        MECANUM_CONTROLLER_FXAFC_GS,
    ] {
        let p = paper(kind);
        let mut bytes = 0usize;
        let mut message = [0 as c_char; 256];
        // SAFETY: valid pointers.
        let status = unsafe {
            mecanum_controller_memory_size(&p, &mut bytes, message.as_mut_ptr(), message.len())
        };
        assert_eq!(status, MecanumStatus::Ok);
        let mut memory = vec![0u64; bytes / 8];
        let mut placed = ptr::null_mut();
        // SAFETY: `bytes` writable bytes, 8-aligned, kept alive below.
        let status = unsafe {
            mecanum_controller_init(
                &p,
                memory.as_mut_ptr().cast(),
                bytes,
                &mut placed,
                message.as_mut_ptr(),
                message.len(),
            )
        };
        assert_eq!(status, MecanumStatus::Ok, "{}", message_of(&message));
        let mut heap = ptr::null_mut();
        // SAFETY: valid pointers.
        assert_eq!(
            unsafe { mecanum_controller_new(&p, &mut heap, ptr::null_mut(), 0) },
            MecanumStatus::Ok
        );
        let a = torques_of(placed);
        let b = torques_of(heap);
        assert_eq!(a, b, "controller {kind}");
        assert!(a.iter().any(|t| t.iter().any(|v| *v != 0.0)));
        // Reset: the same run again.
        // SAFETY: live handle.
        assert_eq!(
            unsafe { mecanum_controller_reset(placed) },
            MecanumStatus::Ok
        );
        assert_eq!(torques_of(placed), a);
        let mut output = MecanumOutput::default();
        // SAFETY: live handle.
        assert_eq!(
            unsafe { mecanum_controller_output(placed, &mut output) },
            MecanumStatus::Ok
        );
        assert_eq!(output.torque, a[199]);
        assert_eq!(
            output.has_funnel,
            kind != MECANUM_CONTROLLER_FXAFC && kind != MECANUM_CONTROLLER_STSMC
        );
        // SAFETY: live handles, not used again.
        unsafe {
            mecanum_controller_destroy(placed);
            mecanum_controller_destroy(heap);
        }
        drop(memory);
    }
}

#[test]
fn bad_arguments_get_a_status_and_a_message() {
    let p = paper(MECANUM_CONTROLLER_FXAFC_G);
    let mut message = [0 as c_char; 256];
    let mut c = ptr::null_mut();
    // SAFETY: every pointer is valid or NULL.
    unsafe {
        assert_eq!(
            mecanum_parameters_paper(9, &mut paper(0)),
            MecanumStatus::InvalidArgument
        );
        assert_eq!(
            mecanum_controller_new(ptr::null(), &mut c, ptr::null_mut(), 0),
            MecanumStatus::NullArgument
        );
        let mut bad = p;
        bad.robot.mass = -1.0;
        assert_eq!(
            mecanum_controller_new(&bad, &mut c, message.as_mut_ptr(), message.len()),
            MecanumStatus::ParameterError
        );
        assert!(
            message_of(&message).starts_with("robot: `mass`"),
            "{}",
            message_of(&message)
        );
        let mut bad = p;
        bad.fxafc_gains.psi = 0.0;
        assert_eq!(
            mecanum_controller_new(&bad, &mut c, message.as_mut_ptr(), message.len()),
            MecanumStatus::ParameterError
        );
        assert!(
            message_of(&message).contains("psi"),
            "{}",
            message_of(&message)
        );
        let mut bad = p;
        bad.saturation = 7;
        assert_eq!(
            mecanum_controller_new(&bad, &mut c, message.as_mut_ptr(), message.len()),
            MecanumStatus::InvalidArgument
        );
        assert!(
            message_of(&message).starts_with("saturation"),
            "{}",
            message_of(&message)
        );
        // Memory too small, and misaligned.
        let mut bytes = 0;
        mecanum_controller_memory_size(&p, &mut bytes, ptr::null_mut(), 0);
        let mut memory = vec![0u64; bytes / 8 + 1];
        let base = memory.as_mut_ptr().cast::<u8>();
        assert_eq!(
            mecanum_controller_init(
                &p,
                base.cast(),
                bytes - 8,
                &mut c,
                message.as_mut_ptr(),
                message.len()
            ),
            MecanumStatus::InvalidArgument
        );
        assert!(
            message_of(&message).contains("needs"),
            "{}",
            message_of(&message)
        );
        assert_eq!(
            mecanum_controller_init(
                &p,
                base.add(4).cast(),
                bytes,
                &mut c,
                message.as_mut_ptr(),
                message.len()
            ),
            MecanumStatus::InvalidArgument
        );
        // A controller from parameters has no reference of its own.
        assert_eq!(
            mecanum_controller_new(&p, &mut c, ptr::null_mut(), 0),
            MecanumStatus::Ok
        );
        let (pose, velocity, mut torque) = ([0.0; 3], [0.0; 3], [0.0; 4]);
        assert_eq!(
            mecanum_controller_step(
                c,
                0.0,
                1e-3,
                pose.as_ptr(),
                velocity.as_ptr(),
                ptr::null(),
                ptr::null(),
                torque.as_mut_ptr()
            ),
            MecanumStatus::NotAvailable
        );
        let mut output = MecanumOutput::default();
        assert_eq!(
            mecanum_controller_output(c, &mut output),
            MecanumStatus::NotAvailable
        );
        // A NaN measurement: ControlError, the reason kept, the torque untouched.
        let reference = MecanumReference::default();
        let nan = [f64::NAN, 0.0, 0.0];
        torque = [5.0; 4];
        assert_eq!(
            mecanum_controller_step(
                c,
                0.0,
                1e-3,
                nan.as_ptr(),
                velocity.as_ptr(),
                ptr::null(),
                &reference,
                torque.as_mut_ptr()
            ),
            MecanumStatus::ControlError
        );
        assert_eq!(torque, [5.0; 4]);
        assert_eq!(
            mecanum_controller_last_error(c, message.as_mut_ptr(), message.len()),
            MecanumStatus::ControlError
        );
        assert_eq!(message_of(&message), "measurement is not finite");
        assert_eq!(
            mecanum_controller_step(
                ptr::null_mut(),
                0.0,
                1e-3,
                pose.as_ptr(),
                velocity.as_ptr(),
                ptr::null(),
                &reference,
                torque.as_mut_ptr()
            ),
            MecanumStatus::NullArgument
        );
        mecanum_controller_destroy(c);
        mecanum_controller_destroy(ptr::null_mut());
    }
}

#[test]
fn scenario_errors_are_the_clis() {
    let path = CString::new("scenarios/broken.toml").unwrap();
    let text = CString::new("name = \"x\"\n[robot]\nmass = -8.0\n").unwrap();
    let mut scenario = ptr::null_mut();
    let mut message = [0 as c_char; 512];
    // SAFETY: valid strings and buffers.
    let status = unsafe {
        mecanum_scenario_load(
            path.as_ptr(),
            text.as_ptr(),
            &mut scenario,
            message.as_mut_ptr(),
            message.len(),
        )
    };
    assert_eq!(status, MecanumStatus::ScenarioError);
    let expected =
        mecanum_sim::Scenario::from_toml(text.to_str().unwrap(), "scenarios/broken.toml")
            .unwrap_err()
            .to_string();
    assert_eq!(message_of(&message), expected);
    assert!(expected.starts_with("scenarios/broken.toml:"), "{expected}");
    // A controller the scenario does not configure.
    let file = CString::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/c/scenario-a-1khz.toml"
    ))
    .unwrap();
    // SAFETY: as above.
    unsafe {
        assert_eq!(
            mecanum_scenario_load(
                file.as_ptr(),
                ptr::null(),
                &mut scenario,
                message.as_mut_ptr(),
                message.len()
            ),
            MecanumStatus::Ok
        );
        let mut c = ptr::null_mut();
        let name = CString::new("fxafc-gs").unwrap();
        assert_eq!(
            mecanum_controller_from_scenario(
                scenario,
                name.as_ptr(),
                &mut c,
                message.as_mut_ptr(),
                message.len()
            ),
            MecanumStatus::InvalidArgument
        );
        assert!(
            message_of(&message).contains("not in the scenario"),
            "{}",
            message_of(&message)
        );
        let name = CString::new("pid").unwrap();
        assert_eq!(
            mecanum_controller_from_scenario(
                scenario,
                name.as_ptr(),
                &mut c,
                message.as_mut_ptr(),
                message.len()
            ),
            MecanumStatus::InvalidArgument
        );
        let name = CString::new("stsmc").unwrap();
        assert_eq!(
            mecanum_controller_from_scenario(
                scenario,
                name.as_ptr(),
                &mut c,
                message.as_mut_ptr(),
                message.len()
            ),
            MecanumStatus::Ok
        );
        assert_eq!(mecanum_controller_period(c), 1e-3);
        let mut reference = MecanumReference::default();
        assert_eq!(
            mecanum_controller_reference(c, 0.0, &mut reference),
            MecanumStatus::Ok
        );
        assert_eq!(reference.pose[0], 5.0);
        mecanum_controller_destroy(c);
        mecanum_scenario_destroy(scenario);
    }
}

/// Issue 34, cases 18 and 19: an applied torque that is not finite, or so
/// large the state would overflow, is refused with the state untouched (the
/// next valid step goes on as if it had not been made), and every failure,
/// a bad `t` or `period` and text that is not UTF-8 included, leaves a
/// message.
#[test]
fn refused_steps_leave_the_state_untouched_and_every_failure_a_message() {
    let p = paper(MECANUM_CONTROLLER_FXAFC_G);
    let mut message = [0 as c_char; 256];
    let (mut a, mut b) = (ptr::null_mut(), ptr::null_mut());
    let reference = MecanumReference {
        pose: [0.1, 0.0, 0.0],
        ..MecanumReference::default()
    };
    let (pose, velocity) = ([0.0; 3], [0.0; 3]);
    // SAFETY: every pointer is valid or NULL, the handles live until destroyed.
    unsafe {
        assert_eq!(
            mecanum_controller_new(&p, &mut a, ptr::null_mut(), 0),
            MecanumStatus::Ok
        );
        assert_eq!(
            mecanum_controller_new(&p, &mut b, ptr::null_mut(), 0),
            MecanumStatus::Ok
        );
        let step = |c, t: f64, period: f64, applied: Option<&[f64; 4]>, torque: &mut [f64; 4]| {
            mecanum_controller_step(
                c,
                t,
                period,
                pose.as_ptr(),
                velocity.as_ptr(),
                applied.map_or(ptr::null(), |x| x.as_ptr()),
                &reference,
                torque.as_mut_ptr(),
            )
        };
        let (mut ta, mut tb) = ([0.0; 4], [0.0; 4]);
        assert_eq!(step(a, 0.0, 1e-3, None, &mut ta), MecanumStatus::Ok);
        assert_eq!(step(b, 0.0, 1e-3, None, &mut tb), MecanumStatus::Ok);
        for bad in [
            [f64::NAN, 0.0, 0.0, 0.0],
            [1e308, 0.0, 0.0, 0.0],
            [0.0, 0.0, f64::INFINITY, 0.0],
        ] {
            let mut kept = [7.0; 4];
            assert_eq!(
                step(a, 1e-3, 1e-3, Some(&bad), &mut kept),
                MecanumStatus::InvalidArgument
            );
            assert_eq!(kept, [7.0; 4], "the torque is left unchanged");
            assert_eq!(
                mecanum_controller_last_error(a, message.as_mut_ptr(), message.len()),
                MecanumStatus::InvalidArgument
            );
            assert!(
                message_of(&message).contains("applied_torque"),
                "{}",
                message_of(&message)
            );
        }
        // The refused steps changed nothing: `a` steps on as `b`, bit for bit.
        for k in 1..50 {
            let t = k as f64 * 1e-3;
            let (applied_a, applied_b) = (ta, tb);
            assert_eq!(
                step(a, t, 1e-3, Some(&applied_a), &mut ta),
                MecanumStatus::Ok,
                "step {k}"
            );
            assert_eq!(
                step(b, t, 1e-3, Some(&applied_b), &mut tb),
                MecanumStatus::Ok,
                "step {k}"
            );
            assert_eq!(ta.map(f64::to_bits), tb.map(f64::to_bits), "step {k}");
        }
        // A time that is not finite and a negative period, each with its message.
        for (t, period, word) in [
            (f64::NAN, 1e-3, "`t`"),
            (1.0, -1e-3, "`period`"),
            (1.0, f64::INFINITY, "`period`"),
        ] {
            let mut torque = [0.0; 4];
            assert_eq!(
                step(a, t, period, None, &mut torque),
                MecanumStatus::InvalidArgument
            );
            assert_eq!(
                mecanum_controller_last_error(a, message.as_mut_ptr(), message.len()),
                MecanumStatus::InvalidArgument
            );
            assert!(
                message_of(&message).contains(word),
                "{t} {period}: {}",
                message_of(&message)
            );
        }
        let mut sample = MecanumReference::default();
        assert_eq!(
            mecanum_controller_reference(a, f64::NAN, &mut sample),
            MecanumStatus::InvalidArgument
        );
        mecanum_controller_last_error(a, message.as_mut_ptr(), message.len());
        assert!(
            message_of(&message).contains("`t`"),
            "{}",
            message_of(&message)
        );
        // A valid step clears the error.
        assert_eq!(step(a, 0.06, 1e-3, None, &mut ta), MecanumStatus::Ok);
        assert_eq!(
            mecanum_controller_last_error(a, message.as_mut_ptr(), message.len()),
            MecanumStatus::Ok
        );
        assert_eq!(message_of(&message), "");
        mecanum_controller_destroy(a);
        mecanum_controller_destroy(b);

        // Text, path and name that are not UTF-8.
        let invalid = CString::from_vec_with_nul(b"caf\xe9.toml\0".to_vec()).unwrap();
        let good = CString::new("x.toml").unwrap();
        let mut scenario = ptr::null_mut();
        for (path, body, word) in [
            (invalid.as_ptr(), ptr::null(), "`path`"),
            (good.as_ptr(), invalid.as_ptr(), "`text`"),
        ] {
            message[0] = 0;
            assert_eq!(
                mecanum_scenario_load(
                    path,
                    body,
                    &mut scenario,
                    message.as_mut_ptr(),
                    message.len()
                ),
                MecanumStatus::InvalidArgument
            );
            assert!(
                message_of(&message).contains(word),
                "{}",
                message_of(&message)
            );
            assert!(
                message_of(&message).contains("UTF-8"),
                "{}",
                message_of(&message)
            );
        }
        let nominal = std::fs::read_to_string(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../scenarios/paper-nominal.toml"),
        )
        .unwrap();
        let nominal = CString::new(nominal).unwrap();
        assert_eq!(
            mecanum_scenario_load(
                good.as_ptr(),
                nominal.as_ptr(),
                &mut scenario,
                message.as_mut_ptr(),
                message.len()
            ),
            MecanumStatus::Ok,
            "{}",
            message_of(&message)
        );
        let mut c = ptr::null_mut();
        message[0] = 0;
        assert_eq!(
            mecanum_controller_from_scenario(
                scenario,
                invalid.as_ptr(),
                &mut c,
                message.as_mut_ptr(),
                message.len()
            ),
            MecanumStatus::InvalidArgument
        );
        assert!(
            message_of(&message).contains("`name`"),
            "{}",
            message_of(&message)
        );
        mecanum_scenario_destroy(scenario);
    }
}

/// The C ABI's plant is one of the analytic ones: a MuJoCo scenario loads
/// (its controllers can run on a robot), but asking for its plant says
/// `NotAvailable` and writes no handle.
#[test]
fn a_mujoco_scenario_has_no_c_plant() {
    let file = CString::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/mujoco/nominal.toml"
    ))
    .unwrap();
    let mut message = [0 as c_char; 512];
    let mut scenario = ptr::null_mut();
    // SAFETY: valid strings, a writable handle slot and buffer.
    unsafe {
        assert_eq!(
            mecanum_scenario_load(
                file.as_ptr(),
                ptr::null(),
                &mut scenario,
                message.as_mut_ptr(),
                message.len()
            ),
            MecanumStatus::Ok
        );
        let mut plant = ptr::null_mut();
        assert_eq!(
            mecanum_plant_from_scenario(scenario, &mut plant),
            MecanumStatus::NotAvailable
        );
        assert!(plant.is_null());
        mecanum_scenario_destroy(scenario);
    }
}
