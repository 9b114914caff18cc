//! One control step through the C ABI (`mecanum_controller_step`) or as
//! the Rust call it wraps (`rust_step`), in a loop, for callgrind:
//!
//! ```text
//! cargo build --release -p mecanum-ffi --example step_cost
//! valgrind --tool=callgrind --toggle-collect=mecanum_controller_step \
//!     target/release/examples/step_cost fxafc-g 2000 abi
//! valgrind --tool=callgrind '--toggle-collect=*rust_step*' \
//!     target/release/examples/step_cost fxafc-g 2000 rust
//! ```
//!
//! `scripts/instructions` runs both for every controller and prints the
//! instructions per step and their ratio. The loop feeds the controller a
//! measurement near a moving reference, so it works as on a robot.

use mecanum_ffi::{MecanumController, MecanumParameters, MecanumReference, MecanumStatus};

fn main() {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "fxafc-g".into());
    let n: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(10_000);
    let through_abi = args.next().is_none_or(|m| m == "abi");
    let kind = (0u32..4)
        .find(|&k| {
            // SAFETY: a static C string or NULL.
            let c = mecanum_ffi::mecanum_controller_name(k);
            !c.is_null() && unsafe { std::ffi::CStr::from_ptr(c) }.to_str() == Ok(name.as_str())
        })
        .unwrap_or_else(|| panic!("unknown controller {name}: fxafc-g, fxafc, stsmc, fxafc-gs"));
    let parameters = MecanumParameters::paper(kind).expect("a known code");
    let mut handle: *mut MecanumController = std::ptr::null_mut();
    // SAFETY: valid pointers.
    let status = unsafe {
        mecanum_ffi::mecanum_controller_new(&parameters, &mut handle, std::ptr::null_mut(), 0)
    };
    assert_eq!(status, MecanumStatus::Ok);
    let period = 1e-3;
    let mut sink = 0.0;
    for j in 0..n {
        let t = j as f64 * period;
        // A reference moving along x at 0.2 m/s, and a measurement 1 cm off it.
        let reference = MecanumReference {
            pose: [0.2 * t, 0.0, 0.0],
            velocity: [0.2, 0.0, 0.0],
            acceleration: [0.0; 3],
        };
        let pose = [0.2 * t + 0.01, -0.005, 0.002];
        let velocity = [0.19, 0.001, 0.0];
        let torque = if through_abi {
            let mut torque = [0.0; 4];
            // SAFETY: a live handle and arrays of the stated lengths.
            let status = unsafe {
                mecanum_ffi::mecanum_controller_step(
                    handle,
                    t,
                    period,
                    pose.as_ptr(),
                    velocity.as_ptr(),
                    std::ptr::null(),
                    &reference,
                    torque.as_mut_ptr(),
                )
            };
            assert_eq!(status, MecanumStatus::Ok);
            torque
        } else {
            // SAFETY: a live handle, used by this thread only.
            let c = unsafe { &mut *handle };
            mecanum_ffi::rust_step(c, t, period, &pose, &velocity, None, Some(&reference))
                .expect("a finite step")
        };
        sink += std::hint::black_box(torque)[0];
    }
    // SAFETY: live, not used again.
    unsafe { mecanum_ffi::mecanum_controller_destroy(handle) };
    println!(
        "{name}: {n} steps {} ({sink:e})",
        if through_abi {
            "through the ABI"
        } else {
            "in Rust"
        }
    );
}
