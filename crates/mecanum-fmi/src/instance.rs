//! One instance of a unit, as `fmi2Instantiate` makes it: the unit's
//! description and parameters, its inputs, its time, the importer's
//! logger, and, from `fmi2ExitInitializationMode` on, the running
//! controller or plant.

use std::ffi::{CString, c_char, c_int, c_void};
use std::path::PathBuf;

use crate::controller_unit::ControllerUnit;
use crate::model_description::unit_parameters;
use crate::parameters::{Parameter, ParameterValue, changes};
use crate::plant_unit::PlantUnit;
use crate::unit::Unit;
use crate::variables::{INPUT_BASE, OUTPUT_BASE, PARAMETER_BASE, REFERENCE_FROM_INPUTS, UnitKind};

/// `fmi2Status`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// `fmi2OK`.
    Ok = 0,
    /// `fmi2Warning`.
    Warning = 1,
    /// `fmi2Discard`.
    Discard = 2,
    /// `fmi2Error`.
    Error = 3,
    /// `fmi2Fatal`.
    Fatal = 4,
    /// `fmi2Pending`.
    Pending = 5,
}

/// `fmi2CallbackLogger`: `(environment, instance name, status, category,
/// format, ...)`.
pub type Logger =
    unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, ...);

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct CallbackFunctions {
    /// The logger.
    pub logger: Option<Logger>,
    /// `allocateMemory` (not used: the unit allocates with Rust's allocator).
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    /// `freeMemory` (not used).
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    /// `stepFinished` (not used: `fmi2DoStep` never returns `fmi2Pending`).
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, c_int)>,
    /// The importer's environment, handed back to the logger.
    pub component_environment: *mut c_void,
}

/// The running unit, from `fmi2ExitInitializationMode` on.
enum Running {
    Controller(Box<ControllerUnit>),
    Plant(Box<PlantUnit>),
}

/// An instance.
pub struct Instance {
    name: CString,
    logger: Option<Logger>,
    environment: *mut c_void,
    unit: Unit,
    parameters: Vec<Parameter>,
    values: Vec<ParameterValue>,
    reference_from_inputs: bool,
    inputs: Vec<f64>,
    /// The outputs, formed where they change (a sample, a plant step), not
    /// at every value reference read.
    outputs: Vec<f64>,
    /// The current communication point, s.
    time: f64,
    running: Option<Running>,
    /// True after an error that leaves the instance unusable until `fmi2Reset`.
    failed: bool,
}

/// The directory a `file:` URI names (`file:///a/b`, `file:/a/b`, with
/// `%xx` escapes).
pub fn path_of_uri(uri: &str) -> Option<PathBuf> {
    let rest = uri
        .strip_prefix("file://")
        .or_else(|| uri.strip_prefix("file:"))?;
    // `file://localhost/a` names `/a`.
    let rest = rest.strip_prefix("localhost").unwrap_or(rest);
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            let hex = std::str::from_utf8(&bytes[i + 1..i + 3]).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    Some(PathBuf::from(String::from_utf8(out).ok()?))
}

impl Instance {
    /// An instance of the unit in `resources`, checked against `guid`.
    pub fn new(
        name: &str,
        guid: &str,
        resources: &std::path::Path,
        callbacks: Option<&CallbackFunctions>,
    ) -> Result<Instance, (Option<Logger>, *mut c_void, String)> {
        let logger = callbacks.and_then(|c| c.logger);
        let environment = callbacks.map_or(std::ptr::null_mut(), |c| c.component_environment);
        let fail = |m: String| (logger, environment, m);
        let unit = Unit::read(resources).map_err(|e| fail(e.to_string()))?;
        let expected = unit.guid();
        if guid != expected {
            return Err(fail(format!(
                "the GUID {guid} is not this unit's {expected}: the modelDescription.xml and the resources are of different FMUs"
            )));
        }
        let parameters = unit_parameters(&unit);
        let values = parameters.iter().map(|p| p.start).collect();
        let scenario = unit.scenario(&[]).map_err(|e| fail(e.to_string()))?;
        let (pose, velocity) = scenario.initial_state();
        let mut inputs = vec![0.0; unit.kind.inputs().len()];
        if unit.kind == UnitKind::Controller {
            inputs[0..3].copy_from_slice(pose.as_slice());
            inputs[3..6].copy_from_slice(velocity.as_slice());
        }
        let outputs = vec![0.0; unit.kind.outputs().len()];
        Ok(Instance {
            name: CString::new(name.replace('\0', "")).unwrap_or_default(),
            logger,
            environment,
            unit,
            parameters,
            values,
            reference_from_inputs: false,
            inputs,
            outputs,
            time: 0.0,
            running: None,
            failed: false,
        })
    }

    /// Sends `message` to the importer's logger with `status`.
    pub fn log(&self, status: Status, message: &str) {
        log_to(self.logger, self.environment, &self.name, status, message);
    }

    /// Logs `message` as an error and returns `fmi2Error`.
    fn error(&self, message: &str) -> Status {
        self.log(Status::Error, message);
        Status::Error
    }

    /// `fmi2SetupExperiment`.
    pub fn setup(&mut self, start: f64) -> Status {
        if start != 0.0 {
            return self.error(&format!(
                "the experiment starts at {start} s; the unit starts at 0 s, its scenario's start"
            ));
        }
        self.time = 0.0;
        Status::Ok
    }

    /// `fmi2ExitInitializationMode`: the unit built with the parameters set.
    pub fn start(&mut self) -> Status {
        if self.running.is_some() {
            return Status::Ok;
        }
        let root: toml::Table = toml::from_str(&self.unit.scenario_text).unwrap_or_default();
        let set = changes(&self.parameters, &self.values, &root);
        let scenario = match self.unit.scenario(&set) {
            Ok(s) => s,
            Err(e) => return self.error(&format!("the parameters are refused: {e}")),
        };
        let running = match (self.unit.kind, self.unit.controller) {
            (UnitKind::Controller, Some(id)) => {
                ControllerUnit::new(scenario, id).map(|c| Running::Controller(Box::new(c)))
            }
            _ => PlantUnit::new(scenario).map(|p| Running::Plant(Box::new(p))),
        };
        match running {
            Ok(r) => {
                self.running = Some(r);
                self.refresh_outputs();
                Status::Ok
            }
            Err(e) => self.error(&e),
        }
    }

    /// `fmi2Reset`: as instantiated.
    pub fn reset(&mut self) -> Status {
        self.running = None;
        self.outputs.fill(0.0);
        self.failed = false;
        self.values = self.parameters.iter().map(|p| p.start).collect();
        self.reference_from_inputs = false;
        self.time = 0.0;
        Status::Ok
    }

    /// Takes the controller's sample due now, if any.
    fn sample(&mut self) -> Status {
        if self.failed {
            return Status::Error;
        }
        if let Some(Running::Controller(c)) = &mut self.running {
            match c.sample(self.time, &self.inputs, self.reference_from_inputs) {
                Ok(true) => self.refresh_outputs(),
                Ok(false) => {}
                Err(e) => {
                    self.failed = true;
                    return self.error(&e);
                }
            }
        }
        Status::Ok
    }

    /// The outputs of the running unit, formed once after what changed them.
    fn refresh_outputs(&mut self) {
        match &self.running {
            Some(Running::Controller(c)) => self.outputs.copy_from_slice(&c.outputs()),
            Some(Running::Plant(p)) => self.outputs.copy_from_slice(&p.outputs()),
            None => self.outputs.fill(0.0),
        }
    }

    /// `fmi2GetReal` of one variable.
    pub fn get_real(&mut self, vr: u32) -> Result<f64, Status> {
        let inputs = self.unit.kind.inputs().len() as u32;
        let outputs = self.unit.kind.outputs().len() as u32;
        if (INPUT_BASE..INPUT_BASE + inputs).contains(&vr) {
            return Ok(self.inputs[(vr - INPUT_BASE) as usize]);
        }
        if (OUTPUT_BASE..OUTPUT_BASE + outputs).contains(&vr) {
            let i = (vr - OUTPUT_BASE) as usize;
            if self.sample() != Status::Ok {
                return Err(Status::Error);
            }
            return Ok(self.outputs[i]);
        }
        match self.parameter_index(vr) {
            Some(i) => match self.values[i] {
                ParameterValue::Real(v) => Ok(v),
                ParameterValue::Integer(_) => Err(self.not_a("Real", vr)),
            },
            None => Err(self.unknown(vr)),
        }
    }

    /// `fmi2SetReal` of one variable.
    pub fn set_real(&mut self, vr: u32, value: f64) -> Status {
        let inputs = self.unit.kind.inputs().len() as u32;
        if (INPUT_BASE..INPUT_BASE + inputs).contains(&vr) {
            self.inputs[(vr - INPUT_BASE) as usize] = value;
            if let Some(Running::Controller(c)) = &mut self.running {
                c.input_changed();
            }
            return Status::Ok;
        }
        match self.parameter_index(vr) {
            Some(i) => match self.values[i] {
                ParameterValue::Real(_) => self.set_parameter(i, ParameterValue::Real(value)),
                ParameterValue::Integer(_) => self.not_a("Real", vr),
            },
            None => self.unknown(vr),
        }
    }

    /// `fmi2GetInteger` of one variable.
    pub fn get_integer(&mut self, vr: u32) -> Result<i32, Status> {
        match self.parameter_index(vr).map(|i| self.values[i]) {
            Some(ParameterValue::Integer(v)) => Ok(v),
            Some(ParameterValue::Real(_)) => Err(self.not_a("Integer", vr)),
            None => Err(self.unknown(vr)),
        }
    }

    /// `fmi2SetInteger` of one variable.
    pub fn set_integer(&mut self, vr: u32, value: i32) -> Status {
        match self.parameter_index(vr) {
            Some(i) if matches!(self.values[i], ParameterValue::Integer(_)) => {
                self.set_parameter(i, ParameterValue::Integer(value))
            }
            Some(_) => self.not_a("Integer", vr),
            None => self.unknown(vr),
        }
    }

    /// `fmi2GetBoolean` of one variable.
    pub fn get_boolean(&mut self, vr: u32) -> Result<bool, Status> {
        if vr == REFERENCE_FROM_INPUTS && self.unit.kind == UnitKind::Controller {
            Ok(self.reference_from_inputs)
        } else {
            Err(self.unknown(vr))
        }
    }

    /// `fmi2SetBoolean` of one variable.
    pub fn set_boolean(&mut self, vr: u32, value: bool) -> Status {
        if vr == REFERENCE_FROM_INPUTS && self.unit.kind == UnitKind::Controller {
            if self.running.is_some() {
                return self
                    .error("reference_from_inputs is fixed: set it before initialization ends");
            }
            self.reference_from_inputs = value;
            Status::Ok
        } else {
            self.unknown(vr)
        }
    }

    fn set_parameter(&mut self, i: usize, value: ParameterValue) -> Status {
        if self.running.is_some() {
            return self.error(&format!(
                "{} is a fixed parameter: set it before initialization ends",
                self.parameters[i].name
            ));
        }
        let finite = match value {
            ParameterValue::Real(v) => v.is_finite(),
            ParameterValue::Integer(_) => true,
        };
        if !finite {
            return self.error(&format!(
                "{}: {value:?} is not a finite number",
                self.parameters[i].name
            ));
        }
        self.values[i] = value;
        Status::Ok
    }

    fn parameter_index(&self, vr: u32) -> Option<usize> {
        let i = vr.checked_sub(PARAMETER_BASE)? as usize;
        (i < self.parameters.len()).then_some(i)
    }

    fn unknown(&self, vr: u32) -> Status {
        self.error(&format!("no variable has the value reference {vr}"))
    }

    fn not_a(&self, kind: &str, vr: u32) -> Status {
        self.error(&format!(
            "the variable of value reference {vr} is not a {kind}"
        ))
    }

    /// `fmi2DoStep` from `t` over `h`.
    pub fn do_step(&mut self, t: f64, h: f64) -> Status {
        if self.running.is_none() {
            return self.error("fmi2DoStep before fmi2ExitInitializationMode");
        }
        if !(h > 0.0 && h.is_finite() && t.is_finite()) {
            return self.error(&format!(
                "the communication step {h} s from {t} s is not a step forward"
            ));
        }
        if (t - self.time).abs() > 1e-9 * h.max(1e-9) + 1e-12 * t.abs() {
            return self.error(&format!(
                "the communication point {t} s is not the unit's time {} s",
                self.time
            ));
        }
        self.time = t;
        if self.sample() != Status::Ok {
            return Status::Error;
        }
        if let Some(Running::Plant(p)) = &mut self.running {
            let stepped = p.step(t, h, &self.inputs);
            // The plant moved, whole steps of it at least, even on an error.
            self.refresh_outputs();
            if let Err(e) = stepped {
                self.failed = true;
                return self.error(&e);
            }
        }
        self.time = t + h;
        Status::Ok
    }
}

/// Sends `message` to `logger` (if any) with `status`, as `"%s"` so that a
/// `%` in it is not read as a format.
pub(crate) fn log_to(
    logger: Option<Logger>,
    environment: *mut c_void,
    name: &std::ffi::CStr,
    status: Status,
    message: &str,
) {
    let Some(logger) = logger else {
        return;
    };
    let category: &std::ffi::CStr = match status {
        Status::Ok | Status::Pending => c"logAll",
        Status::Warning | Status::Discard => c"logStatusWarning",
        Status::Error | Status::Fatal => c"logStatusError",
    };
    let text = CString::new(message.replace('\0', " ")).unwrap_or_default();
    // SAFETY: the importer's logger, called as FMI 2.0 defines it.
    unsafe {
        logger(
            environment,
            name.as_ptr(),
            status as c_int,
            category.as_ptr(),
            c"%s".as_ptr(),
            text.as_ptr(),
        );
    }
}
