//! The 34 functions of FMI 2.0 for Co-Simulation, exported by name (an
//! importer such as FMPy binds every one). Those the units do not support
//! (FMU state, directional derivatives, input derivatives, asynchronous
//! steps) log why and return `fmi2Error`. No panic crosses into the
//! importer: each function runs inside `catch_unwind` and reports one as
//! `fmi2Fatal`.

#![allow(non_snake_case)]

use std::ffi::{CStr, c_char, c_int, c_uint, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

use crate::instance::{CallbackFunctions, Instance, Status, log_to, path_of_uri};

type Component = *mut c_void;

/// `fmi2CoSimulation`.
const CO_SIMULATION: c_int = 1;

/// Runs `body` on the instance `c`, a panic becoming `fmi2Fatal`.
fn with(c: Component, body: impl FnOnce(&mut Instance) -> Status) -> Status {
    if c.is_null() {
        return Status::Error;
    }
    // SAFETY: a component from `fmi2Instantiate`, used by one thread at a time.
    let instance = unsafe { &mut *c.cast::<Instance>() };
    catch_unwind(AssertUnwindSafe(|| body(instance))).unwrap_or_else(|_| {
        instance.log(Status::Fatal, "internal error (a panic): please report it");
        Status::Fatal
    })
}

/// The `n` value references at `vr`.
///
/// # Safety
///
/// `vr` holds `n` values, or `n` is 0.
unsafe fn references<'a>(vr: *const c_uint, n: usize) -> &'a [c_uint] {
    if n == 0 || vr.is_null() {
        &[]
    } else {
        // SAFETY: as the caller promises.
        unsafe { std::slice::from_raw_parts(vr, n) }
    }
}

/// The `n` value references at `vr` of a getter or setter `name`, or
/// `fmi2Error` (logged) for a NULL array with `n > 0`.
///
/// # Safety
///
/// As [`references`].
unsafe fn checked<'a>(
    i: &Instance,
    name: &str,
    vr: *const c_uint,
    n: usize,
    values_null: bool,
) -> Result<&'a [c_uint], Status> {
    if n > 0 && (vr.is_null() || values_null) {
        i.log(
            Status::Error,
            &format!("{name}: a NULL array for {n} values"),
        );
        return Err(Status::Error);
    }
    // SAFETY: as the caller promises.
    Ok(unsafe { references(vr, n) })
}

/// `"default"`.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

/// `"2.0"`.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// Accepted; the units log errors always and nothing else.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetDebugLogging(
    c: Component,
    _logging_on: c_int,
    _n: usize,
    _categories: *const *const c_char,
) -> Status {
    with(c, |_| Status::Ok)
}

/// A new instance of the unit whose resources are at
/// `fmuResourceLocation`; NULL (with a logged reason) for another type
/// than Co-Simulation, a GUID of another unit or unreadable resources.
///
/// # Safety
///
/// The strings are NULL or NUL-terminated; `functions` is NULL or valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    resource_location: *const c_char,
    functions: *const CallbackFunctions,
    _visible: c_int,
    _logging_on: c_int,
) -> Component {
    let made = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: NULL or valid, as the importer promises.
        let callbacks = unsafe { functions.as_ref() };
        let text = |p: *const c_char| {
            if p.is_null() {
                String::new()
            } else {
                // SAFETY: NUL-terminated, as the importer promises.
                unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
            }
        };
        let name = text(instance_name);
        let fail = |m: String| {
            let n = std::ffi::CString::new(name.replace('\0', "")).unwrap_or_default();
            log_to(
                callbacks.and_then(|c| c.logger),
                callbacks.map_or(std::ptr::null_mut(), |c| c.component_environment),
                &n,
                Status::Error,
                &m,
            );
            std::ptr::null_mut()
        };
        if fmu_type != CO_SIMULATION {
            return fail("this FMU is for Co-Simulation only (fmi2CoSimulation)".into());
        }
        let location = text(resource_location);
        let Some(resources) = path_of_uri(&location) else {
            return fail(format!(
                "the resource location {location:?} is not a file: URI"
            ));
        };
        match Instance::new(&name, &text(guid), &resources, callbacks) {
            Ok(instance) => Box::into_raw(Box::new(instance)).cast::<c_void>(),
            Err((_, _, message)) => fail(message),
        }
    }));
    made.unwrap_or(std::ptr::null_mut())
}

/// Frees the instance (NULL is ignored).
///
/// # Safety
///
/// `c` is NULL or an instance not used again.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: Component) {
    if !c.is_null() {
        let _ = catch_unwind(AssertUnwindSafe(|| {
            // SAFETY: from `fmi2Instantiate`, freed once.
            drop(unsafe { Box::from_raw(c.cast::<Instance>()) });
        }));
    }
}

/// The experiment's start (0: the scenario's).
#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetupExperiment(
    c: Component,
    _tolerance_defined: c_int,
    _tolerance: f64,
    start: f64,
    _stop_defined: c_int,
    _stop: f64,
) -> Status {
    with(c, |i| i.setup(start))
}

/// Initialization mode: parameters and inputs may be set.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2EnterInitializationMode(c: Component) -> Status {
    with(c, |_| Status::Ok)
}

/// Builds the unit with the parameters set; `fmi2Error` with the
/// scenario's message for a refused value.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2ExitInitializationMode(c: Component) -> Status {
    with(c, |i| i.start())
}

/// Ends the run.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2Terminate(c: Component) -> Status {
    with(c, |_| Status::Ok)
}

/// Back to the state after `fmi2Instantiate`.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2Reset(c: Component) -> Status {
    with(c, |i| i.reset())
}

macro_rules! getter {
    ($name:ident, $t:ty, $method:ident, $convert:expr) => {
        /// Reads `n` variables.
        ///
        /// # Safety
        ///
        /// `vr` and `value` hold `n` values.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(
            c: Component,
            vr: *const c_uint,
            n: usize,
            value: *mut $t,
        ) -> Status {
            with(c, |i| {
                // SAFETY: as the importer promises.
                let vr = match unsafe { checked(i, stringify!($name), vr, n, value.is_null()) } {
                    Ok(vr) => vr,
                    Err(status) => return status,
                };
                for (k, r) in vr.iter().enumerate() {
                    match i.$method(*r) {
                        // SAFETY: `value` holds `n` values.
                        Ok(v) => unsafe { value.add(k).write($convert(v)) },
                        Err(status) => return status,
                    }
                }
                Status::Ok
            })
        }
    };
}

macro_rules! setter {
    ($name:ident, $t:ty, $method:ident, $convert:expr) => {
        /// Sets `n` variables.
        ///
        /// # Safety
        ///
        /// `vr` and `value` hold `n` values.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(
            c: Component,
            vr: *const c_uint,
            n: usize,
            value: *const $t,
        ) -> Status {
            with(c, |i| {
                // SAFETY: as the importer promises.
                let vr = match unsafe { checked(i, stringify!($name), vr, n, value.is_null()) } {
                    Ok(vr) => vr,
                    Err(status) => return status,
                };
                for (k, r) in vr.iter().enumerate() {
                    // SAFETY: `value` holds `n` values.
                    let v = unsafe { value.add(k).read() };
                    let status = i.$method(*r, $convert(v));
                    if status != Status::Ok {
                        return status;
                    }
                }
                Status::Ok
            })
        }
    };
}

getter!(fmi2GetReal, f64, get_real, |v: f64| v);
getter!(fmi2GetInteger, c_int, get_integer, |v: i32| v);
getter!(fmi2GetBoolean, c_int, get_boolean, |v: bool| c_int::from(v));
setter!(fmi2SetReal, f64, set_real, |v: f64| v);
setter!(fmi2SetInteger, c_int, set_integer, |v: c_int| v);
setter!(fmi2SetBoolean, c_int, set_boolean, |v: c_int| v != 0);

/// The units have no String variables: `fmi2Error` unless `n` is 0.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetString(
    c: Component,
    _vr: *const c_uint,
    n: usize,
    _value: *mut *const c_char,
) -> Status {
    with(c, |i| no_strings(i, n))
}

/// The units have no String variables: `fmi2Error` unless `n` is 0.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetString(
    c: Component,
    _vr: *const c_uint,
    n: usize,
    _value: *const *const c_char,
) -> Status {
    with(c, |i| no_strings(i, n))
}

fn no_strings(i: &mut Instance, n: usize) -> Status {
    if n == 0 {
        Status::Ok
    } else {
        i.log(Status::Error, "the unit has no String variables");
        Status::Error
    }
}

/// Advances from `t` over `h`: the controller's sample due at `t`, or the
/// plant's steps with the torques held.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2DoStep(c: Component, t: f64, h: f64, _no_set_prior: c_int) -> Status {
    with(c, |i| i.do_step(t, h))
}

/// Logs that `what` is not supported and returns `fmi2Error`.
fn unsupported(c: Component, what: &str) -> Status {
    with(c, |i| {
        i.log(
            Status::Error,
            &format!(
                "{what} is not supported by this unit (see its modelDescription.xml's capabilities)"
            ),
        );
        Status::Error
    })
}

/// Not supported (`canGetAndSetFMUstate = false`).
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetFMUstate(c: Component, _state: *mut *mut c_void) -> Status {
    unsupported(c, "fmi2GetFMUstate")
}

/// Not supported.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetFMUstate(c: Component, _state: *mut c_void) -> Status {
    unsupported(c, "fmi2SetFMUstate")
}

/// Not supported.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2FreeFMUstate(c: Component, _state: *mut *mut c_void) -> Status {
    unsupported(c, "fmi2FreeFMUstate")
}

/// Not supported (`canSerializeFMUstate = false`).
#[unsafe(no_mangle)]
pub extern "C" fn fmi2SerializedFMUstateSize(
    c: Component,
    _state: *mut c_void,
    _size: *mut usize,
) -> Status {
    unsupported(c, "fmi2SerializedFMUstateSize")
}

/// Not supported.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2SerializeFMUstate(
    c: Component,
    _state: *mut c_void,
    _bytes: *mut c_char,
    _size: usize,
) -> Status {
    unsupported(c, "fmi2SerializeFMUstate")
}

/// Not supported.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2DeSerializeFMUstate(
    c: Component,
    _bytes: *const c_char,
    _size: usize,
    _state: *mut *mut c_void,
) -> Status {
    unsupported(c, "fmi2DeSerializeFMUstate")
}

/// Not supported (`providesDirectionalDerivative = false`).
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetDirectionalDerivative(
    c: Component,
    _unknowns: *const c_uint,
    _n_unknowns: usize,
    _knowns: *const c_uint,
    _n_knowns: usize,
    _dv_known: *const f64,
    _dv_unknown: *mut f64,
) -> Status {
    unsupported(c, "fmi2GetDirectionalDerivative")
}

/// Not supported (`canInterpolateInputs = false`).
#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetRealInputDerivatives(
    c: Component,
    _vr: *const c_uint,
    _n: usize,
    _order: *const c_int,
    _value: *const f64,
) -> Status {
    unsupported(c, "fmi2SetRealInputDerivatives")
}

/// Not supported (`maxOutputDerivativeOrder = 0`).
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetRealOutputDerivatives(
    c: Component,
    _vr: *const c_uint,
    _n: usize,
    _order: *const c_int,
    _value: *mut f64,
) -> Status {
    unsupported(c, "fmi2GetRealOutputDerivatives")
}

/// Not supported: `fmi2DoStep` never returns `fmi2Pending`.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2CancelStep(c: Component) -> Status {
    unsupported(c, "fmi2CancelStep")
}

/// `fmi2Discard`: there is never a pending step to ask about.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetStatus(c: Component, _kind: c_int, _value: *mut c_int) -> Status {
    with(c, |_| Status::Discard)
}

/// `fmi2Discard`: there is never a pending step to ask about.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetRealStatus(c: Component, _kind: c_int, _value: *mut f64) -> Status {
    with(c, |_| Status::Discard)
}

/// `fmi2Discard`: there is never a pending step to ask about.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetIntegerStatus(c: Component, _kind: c_int, _value: *mut c_int) -> Status {
    with(c, |_| Status::Discard)
}

/// `fmi2Discard`: there is never a pending step to ask about.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetBooleanStatus(c: Component, _kind: c_int, _value: *mut c_int) -> Status {
    with(c, |_| Status::Discard)
}

/// `fmi2Discard`: there is never a pending step to ask about.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetStringStatus(
    c: Component,
    _kind: c_int,
    _value: *mut *const c_char,
) -> Status {
    with(c, |_| Status::Discard)
}
