//! The controller unit's sample through FMI 2.0 (`fmi2SetReal` of the
//! measurement, `fmi2GetReal` of the torques, `fmi2DoStep`) against the C
//! ABI's step it wraps (`mecanum_controller_step`), on FXAFC-G of paper
//! scenario A at 1 kHz in a closed loop with the C ABI's plant.
//!
//!     cargo run --release -p mecanum-fmi --example fmu_step_cost -- [fmu|abi|both] [SAMPLES]
//!
//! It prints the wall time per sample of each; `scripts/instructions`
//! counts the instructions inside `fmu_sample` and `abi_sample` with
//! callgrind (a figure that does not depend on the machine's load).

use std::ffi::{CString, c_uint};
use std::path::PathBuf;
use std::ptr;
use std::time::Instant;

use mecanum_ffi::{
    MecanumController, MecanumPlant, MecanumScenario, MecanumStatus,
    mecanum_controller_from_scenario, mecanum_controller_step, mecanum_plant_from_scenario,
    mecanum_plant_measure, mecanum_plant_step,
};
use mecanum_fmi::fmi2::{
    fmi2DoStep, fmi2ExitInitializationMode, fmi2GetReal, fmi2Instantiate, fmi2SetReal,
};
use mecanum_fmi::unit::{SCENARIO_FILE, UNIT_FILE, Unit};
use mecanum_fmi::variables::{INPUT_BASE, OUTPUT_BASE, UnitKind};
use mecanum_sim::{ControllerId, Scenario};

const PERIOD: f64 = 1e-3;

/// One sample through FMI: the measurement in, the torques out, the step.
#[inline(never)]
fn fmu_sample(
    c: *mut std::ffi::c_void,
    t: f64,
    pose: &[f64; 3],
    velocity: &[f64; 3],
    torque: &mut [f64; 4],
) {
    let inputs: [c_uint; 6] = std::array::from_fn(|i| INPUT_BASE + i as u32);
    let outputs: [c_uint; 4] = std::array::from_fn(|i| OUTPUT_BASE + i as u32);
    let measured = [
        pose[0],
        pose[1],
        pose[2],
        velocity[0],
        velocity[1],
        velocity[2],
    ];
    // SAFETY: a live instance, arrays of the stated lengths.
    unsafe {
        assert_eq!(
            fmi2SetReal(c, inputs.as_ptr(), 6, measured.as_ptr()) as i32,
            0
        );
        assert_eq!(
            fmi2GetReal(c, outputs.as_ptr(), 4, torque.as_mut_ptr()) as i32,
            0
        );
    }
    assert_eq!(fmi2DoStep(c, t, PERIOD, 1) as i32, 0);
}

/// One sample through the C ABI.
#[inline(never)]
fn abi_sample(
    c: *mut MecanumController,
    t: f64,
    pose: &[f64; 3],
    velocity: &[f64; 3],
    torque: &mut [f64; 4],
) {
    // SAFETY: a live handle, arrays of the stated lengths.
    let status = unsafe {
        mecanum_controller_step(
            c,
            t,
            PERIOD,
            pose.as_ptr(),
            velocity.as_ptr(),
            ptr::null(),
            ptr::null(),
            torque.as_mut_ptr(),
        )
    };
    assert_eq!(status, MecanumStatus::Ok);
}

/// The loop of `samples` samples, the controller's part by `controller`;
/// the wall time per sample of that part, s.
fn closed_loop(
    scenario: &Scenario,
    samples: u64,
    mut controller: impl FnMut(f64, &[f64; 3], &[f64; 3], &mut [f64; 4]),
) -> f64 {
    let handle = MecanumScenario::new(scenario.clone());
    let mut plant: *mut MecanumPlant = ptr::null_mut();
    // SAFETY: a live scenario, a writable pointer.
    assert_eq!(
        unsafe { mecanum_plant_from_scenario(&handle, &mut plant) },
        MecanumStatus::Ok
    );
    let (mut pose, mut velocity, mut torque) = ([0.0; 3], [0.0; 3], [0.0; 4]);
    let mut spent = 0.0;
    for j in 0..samples {
        // SAFETY: a live plant, 3, 3 and 4 doubles.
        unsafe { mecanum_plant_measure(plant, pose.as_mut_ptr(), velocity.as_mut_ptr()) };
        let began = Instant::now();
        controller(j as f64 * PERIOD, &pose, &velocity, &mut torque);
        spent += began.elapsed().as_secs_f64();
        // SAFETY: as above.
        assert_eq!(
            unsafe { mecanum_plant_step(plant, torque.as_ptr()) },
            MecanumStatus::Ok
        );
    }
    spent / samples as f64
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mode = args.get(1).map_or("both", String::as_str);
    let samples: u64 = args
        .get(2)
        .map_or(5000, |n| n.parse().expect("SAMPLES: a count"));
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let scenario = Scenario::load(&root.join("crates/mecanum-ffi/examples/c/scenario-a-1khz.toml"))
        .expect("the example scenario");
    if mode != "abi" {
        let unit =
            Unit::new(UnitKind::Controller, Some(ControllerId::FxafcG), &scenario).expect("a unit");
        let resources =
            std::env::temp_dir().join(format!("mecanum-fmu-step-cost-{}", std::process::id()));
        std::fs::create_dir_all(&resources).expect("a scratch directory");
        std::fs::write(resources.join(UNIT_FILE), unit.unit_text()).expect("written");
        std::fs::write(resources.join(SCENARIO_FILE), &unit.scenario_text).expect("written");
        let uri = CString::new(format!("file://{}", resources.display())).expect("a path");
        let guid = CString::new(unit.guid()).expect("a GUID");
        // SAFETY: NUL-terminated strings; no callbacks.
        let c = unsafe {
            fmi2Instantiate(
                c"step-cost".as_ptr(),
                1,
                guid.as_ptr(),
                uri.as_ptr(),
                ptr::null(),
                0,
                0,
            )
        };
        assert!(!c.is_null());
        assert_eq!(fmi2ExitInitializationMode(c) as i32, 0);
        let per = closed_loop(&scenario, samples, |t, p, v, tau| {
            fmu_sample(c, t, p, v, tau)
        });
        println!(
            "through FMI 2.0: {:.2} us per sample ({samples} samples)",
            per * 1e6
        );
        // SAFETY: the instance, freed once.
        unsafe { mecanum_fmi::fmi2::fmi2FreeInstance(c) };
        let _ = std::fs::remove_dir_all(&resources);
    }
    if mode != "fmu" {
        let handle = MecanumScenario::new(scenario.clone());
        let mut c = ptr::null_mut();
        // SAFETY: a live scenario, a name, writable pointers.
        let status = unsafe {
            mecanum_controller_from_scenario(
                &handle,
                c"fxafc-g".as_ptr(),
                &mut c,
                ptr::null_mut(),
                0,
            )
        };
        assert_eq!(status, MecanumStatus::Ok);
        let per = closed_loop(&scenario, samples, |t, p, v, tau| {
            abi_sample(c, t, p, v, tau)
        });
        println!(
            "through the C ABI: {:.2} us per sample ({samples} samples)",
            per * 1e6
        );
    }
}
