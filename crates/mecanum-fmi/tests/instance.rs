//! The units' FMI functions called as an importer calls them, without one:
//! refusals (another type, another GUID, NULL arrays, a fixed parameter
//! after initialization, a step before it), and the controller's sampling
//! (a second read at the same time, new inputs at the same time).

use std::ffi::{CString, c_uint, c_void};
use std::path::PathBuf;
use std::ptr;

use mecanum_fmi::fmi2::*;
use mecanum_fmi::instance::Status;
use mecanum_fmi::unit::{SCENARIO_FILE, UNIT_FILE, Unit};
use mecanum_fmi::variables::{INPUT_BASE, OUTPUT_BASE, PARAMETER_BASE, UnitKind};
use mecanum_sim::{ControllerId, Scenario};

/// A unit's resources in a scratch directory, its URI and GUID.
fn resources(kind: UnitKind, name: &str) -> (PathBuf, CString, CString) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let scenario =
        Scenario::load(&root.join("crates/mecanum-ffi/examples/c/scenario-a-1khz.toml")).unwrap();
    let controller = (kind == UnitKind::Controller).then_some(ControllerId::FxafcG);
    let unit = Unit::new(kind, controller, &scenario).unwrap();
    let dir = std::env::temp_dir().join(format!("mecanum-fmi-test-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join(UNIT_FILE), unit.unit_text()).unwrap();
    std::fs::write(dir.join(SCENARIO_FILE), &unit.scenario_text).unwrap();
    let uri = CString::new(format!("file://{}", dir.display())).unwrap();
    (dir, uri, CString::new(unit.guid()).unwrap())
}

fn instantiate(uri: &CString, guid: &CString, kind: i32) -> *mut c_void {
    // SAFETY: NUL-terminated strings, no callbacks.
    unsafe {
        fmi2Instantiate(
            c"t".as_ptr(),
            kind,
            guid.as_ptr(),
            uri.as_ptr(),
            ptr::null(),
            0,
            0,
        )
    }
}

fn get(c: *mut c_void, vr: &[c_uint]) -> Vec<f64> {
    let mut out = vec![0.0; vr.len()];
    // SAFETY: arrays of the stated length.
    assert_eq!(
        unsafe { fmi2GetReal(c, vr.as_ptr(), vr.len(), out.as_mut_ptr()) },
        Status::Ok
    );
    out
}

fn set(c: *mut c_void, vr: &[c_uint], values: &[f64]) -> Status {
    // SAFETY: arrays of the stated length.
    unsafe { fmi2SetReal(c, vr.as_ptr(), vr.len(), values.as_ptr()) }
}

const MEASURED: [c_uint; 6] = [
    INPUT_BASE,
    INPUT_BASE + 1,
    INPUT_BASE + 2,
    INPUT_BASE + 3,
    INPUT_BASE + 4,
    INPUT_BASE + 5,
];
/// Every output of the controller unit (the torques sit at the limit here:
/// the others show the law).
const OUTPUTS: [c_uint; 23] = {
    let mut vr = [0; 23];
    let mut i = 0;
    while i < 23 {
        vr[i] = OUTPUT_BASE + i as c_uint;
        i += 1;
    }
    vr
};

#[test]
fn refusals_are_errors_not_crashes() {
    let (dir, uri, guid) = resources(UnitKind::Controller, "refusals");
    // Model Exchange, another GUID, a location that is no file URI: no instance.
    assert!(instantiate(&uri, &guid, 0).is_null());
    assert!(instantiate(&uri, &CString::new("{0}").unwrap(), 1).is_null());
    assert!(instantiate(&CString::new("http://x/").unwrap(), &guid, 1).is_null());
    let c = instantiate(&uri, &guid, 1);
    assert!(!c.is_null());
    // NULL arrays with a count, a step before initialization, strings.
    // SAFETY: NULL arrays are what is tested.
    unsafe {
        assert_eq!(
            fmi2GetReal(c, ptr::null(), 3, ptr::null_mut()),
            Status::Error
        );
        assert_eq!(
            fmi2SetReal(c, MEASURED.as_ptr(), 1, ptr::null()),
            Status::Error
        );
    }
    assert_eq!(fmi2DoStep(c, 0.0, 1e-3, 1), Status::Error);
    assert_eq!(
        fmi2GetString(c, ptr::null(), 1, ptr::null_mut()),
        Status::Error
    );
    assert_eq!(fmi2GetFMUstate(c, ptr::null_mut()), Status::Error);
    // The inputs start at the scenario's initial state.
    assert_eq!(get(c, &MEASURED), [0.0; 6]);
    // A parameter set before initialization is taken; after, refused.
    assert_eq!(set(c, &[PARAMETER_BASE], &[f64::INFINITY]), Status::Error);
    assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 1.0, 0, 0.0), Status::Error);
    assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), Status::Ok);
    assert_eq!(fmi2EnterInitializationMode(c), Status::Ok);
    assert_eq!(fmi2ExitInitializationMode(c), Status::Ok);
    assert_eq!(set(c, &[PARAMETER_BASE], &[1.0]), Status::Error);
    let mut value = 0.0;
    // SAFETY: one value reference, one value.
    assert_eq!(
        unsafe { fmi2GetReal(c, [999_999].as_ptr(), 1, &mut value) },
        Status::Error
    );
    // A step that does not start at the unit's time.
    assert_eq!(fmi2DoStep(c, 0.5, 1e-3, 1), Status::Error);
    // SAFETY: the instance, freed once.
    unsafe { fmi2FreeInstance(c) };
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_sample_is_taken_once_per_time_and_again_for_new_inputs() {
    let (dir, uri, guid) = resources(UnitKind::Controller, "sampling");
    let start = |c: *mut c_void| {
        assert_eq!(fmi2ExitInitializationMode(c), Status::Ok);
    };
    let a = instantiate(&uri, &guid, 1);
    start(a);
    let first = get(a, &OUTPUTS);
    assert_eq!(get(a, &OUTPUTS), first, "a second read at the same time");
    // New inputs at t = 0: the sample again, as a unit given them first.
    let moved = [0.01, -0.02, 0.003, 0.1, 0.0, 0.0];
    assert_eq!(set(a, &MEASURED, &moved), Status::Ok);
    let again = get(a, &OUTPUTS);
    let b = instantiate(&uri, &guid, 1);
    start(b);
    assert_eq!(set(b, &MEASURED, &moved), Status::Ok);
    assert_eq!(get(b, &OUTPUTS), again);
    assert_ne!(again, first);
    // Unit a stepped by half periods, b by whole ones, the inputs held:
    // a samples at every whole period only, and holds its outputs between.
    let run = |unit: *mut c_void, step: f64, n: usize| -> Vec<Vec<f64>> {
        (0..n)
            .map(|k| {
                assert_eq!(fmi2DoStep(unit, k as f64 * step, step, 1), Status::Ok);
                get(unit, &OUTPUTS)
            })
            .collect()
    };
    let halves = run(a, 5e-4, 20);
    let wholes = run(b, 1e-3, 10);
    assert_eq!(halves[0], again, "held at the first half period");
    for k in 0..10 {
        assert_eq!(halves[2 * k + 1], wholes[k], "at {} ms", k + 1);
        if k > 0 {
            assert_eq!(halves[2 * k], wholes[k - 1], "held at {}.5 ms", k);
        }
    }
    assert_ne!(wholes[0], wholes[9]);
    // SAFETY: the instances, freed once.
    unsafe {
        fmi2FreeInstance(a);
        fmi2FreeInstance(b);
    }
    let _ = std::fs::remove_dir_all(dir);
}
