//! `modelDescription.xml` of a unit (FMI 2.0, Co-Simulation): its
//! variables from [`crate::variables`] and [`crate::parameters`], the
//! units they use, the outputs' dependencies (the controller's torques
//! follow its inputs at once: direct feedthrough; the plant's outputs
//! follow its state alone) and the default experiment, the scenario's.

use std::fmt::Write;

use mecanum_sim::{RunSettings, Scenario};

use crate::parameters::{Parameter, ParameterValue};
use crate::unit::Unit;
use crate::variables::{
    INPUT_BASE, OUTPUT_BASE, PARAMETER_BASE, REFERENCE_FROM_INPUTS, UNITS, UnitKind,
};

/// The model identifier: the name of the library in `binaries/<platform>/`.
pub fn model_identifier(unit: &Unit) -> String {
    match unit.controller {
        Some(id) => format!("mecanum_{}", id.to_string().replace('-', "_")),
        None => "mecanum_plant".to_string(),
    }
}

/// The parameters of `unit` (none for a plant), from its scenario text.
pub fn unit_parameters(unit: &Unit) -> Vec<Parameter> {
    let Some(id) = unit.controller else {
        return Vec::new();
    };
    let Ok(root) = toml::from_str::<toml::Table>(&unit.scenario_text) else {
        return Vec::new();
    };
    let name = id.to_string();
    match root
        .get("controllers")
        .and_then(|c| c.get(&name))
        .and_then(|t| t.as_table())
    {
        Some(table) => crate::parameters::parameters_of(&name, table),
        None => Vec::new(),
    }
}

/// `text` escaped for an XML attribute.
fn escaped(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The model description of `unit` on `scenario` (the unit's own,
/// checked), with `guid`.
pub fn model_description(unit: &Unit, scenario: &Scenario, guid: &str) -> String {
    let settings = RunSettings::from_scenario(scenario);
    let identifier = model_identifier(unit);
    let parameters = unit_parameters(unit);
    let kind = unit.kind;
    let (pose, velocity) = scenario.initial_state();
    let (name, description, step) = match unit.controller {
        Some(id) => (
            format!("{} {id}", scenario.name),
            format!(
                "mecanum's {id} on scenario {}, sampled every {} s (the C ABI's sampled-data step)",
                scenario.name,
                settings.controller_period()
            ),
            settings.controller_period(),
        ),
        None => (
            format!("{} plant", scenario.name),
            format!(
                "the robot of scenario {} (its plant model, friction, disturbance and drives), RK4 at {} s",
                scenario.name, settings.dt
            ),
            // Its step: a communication step is a whole number of them.
            settings.dt,
        ),
    };
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{}" guid="{guid}" description="{}" generationTool="mecanum {}" variableNamingConvention="flat" numberOfEventIndicators="0">"#,
        escaped(&name),
        escaped(&description),
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{identifier}" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="false" canSerializeFMUstate="false" providesDirectionalDerivative="false"/>"#
    );
    x.push_str("  <UnitDefinitions>\n");
    for (unit_name, [kg, m, s, rad]) in UNITS {
        let mut base = String::new();
        for (symbol, exponent) in [("kg", kg), ("m", m), ("s", s), ("rad", rad)] {
            if exponent != 0 {
                let _ = write!(base, r#" {symbol}="{exponent}""#);
            }
        }
        let _ = writeln!(
            x,
            r#"    <Unit name="{}"><BaseUnit{base}/></Unit>"#,
            escaped(unit_name)
        );
    }
    x.push_str("  </UnitDefinitions>\n");
    let _ = writeln!(
        x,
        r#"  <DefaultExperiment startTime="0" stopTime="{}" stepSize="{step}"/>"#,
        settings.t_end
    );
    x.push_str("  <ModelVariables>\n");
    // Indices (1-based) of the inputs, for the outputs' dependencies.
    let mut index = 0usize;
    let mut input_indices = Vec::new();
    for (i, v) in kind.inputs().iter().enumerate() {
        index += 1;
        input_indices.push(index);
        let start = match kind {
            UnitKind::Controller if i < 3 => pose[i],
            UnitKind::Controller if i < 6 => velocity[i - 3],
            _ => 0.0,
        };
        let _ = writeln!(
            x,
            r#"    <ScalarVariable name="{}" valueReference="{}" causality="input" variability="continuous" description="{}"><Real unit="{}" start="{start:?}"/></ScalarVariable>"#,
            escaped(v.name),
            INPUT_BASE + i as u32,
            escaped(v.description),
            escaped(v.unit)
        );
    }
    let first_output = index + 1;
    let output_variability = match kind {
        UnitKind::Controller => "discrete",
        UnitKind::Plant => "continuous",
    };
    for (i, v) in kind.outputs().iter().enumerate() {
        index += 1;
        let _ = writeln!(
            x,
            r#"    <ScalarVariable name="{}" valueReference="{}" causality="output" variability="{output_variability}" initial="calculated" description="{}"><Real unit="{}"/></ScalarVariable>"#,
            escaped(v.name),
            OUTPUT_BASE + i as u32,
            escaped(v.description),
            escaped(v.unit)
        );
    }
    let last_output = index;
    if kind == UnitKind::Controller {
        index += 1;
        let _ = writeln!(
            x,
            r#"    <ScalarVariable name="reference_from_inputs" valueReference="{REFERENCE_FROM_INPUTS}" causality="parameter" variability="fixed" initial="exact" description="true: track the reference inputs; false: the scenario's reference"><Boolean start="false"/></ScalarVariable>"#
        );
        input_indices.push(index);
        for (i, p) in parameters.iter().enumerate() {
            let element = match p.start {
                ParameterValue::Real(v) => match crate::parameters::unit_of(&p.name) {
                    Some(unit) => format!(r#"<Real unit="{}" start="{v:?}"/>"#, escaped(unit)),
                    None => format!(r#"<Real start="{v:?}"/>"#),
                },
                ParameterValue::Integer(v) => format!(r#"<Integer start="{v}"/>"#),
            };
            let _ = writeln!(
                x,
                r#"    <ScalarVariable name="{}" valueReference="{}" causality="parameter" variability="fixed" initial="exact" description="{}">{element}</ScalarVariable>"#,
                escaped(&p.name),
                PARAMETER_BASE + i as u32,
                escaped(&format!(
                    "{} of the scenario",
                    match p.index {
                        Some(k) => format!("{}[{}]", p.key, k + 1),
                        None => p.key.clone(),
                    }
                )),
            );
        }
    }
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n    <Outputs>\n");
    let dependencies = match kind {
        // Direct feedthrough: the torques follow the measurement at once.
        UnitKind::Controller => {
            let list: Vec<String> = input_indices[..kind.inputs().len()]
                .iter()
                .map(|i| i.to_string())
                .collect();
            let kinds = vec!["dependent"; list.len()];
            format!(
                r#" dependencies="{}" dependenciesKind="{}""#,
                list.join(" "),
                kinds.join(" ")
            )
        }
        // The plant's outputs follow its state alone.
        UnitKind::Plant => r#" dependencies="""#.to_string(),
    };
    for i in first_output..=last_output {
        let _ = writeln!(x, r#"      <Unknown index="{i}"{dependencies}/>"#);
    }
    x.push_str("    </Outputs>\n    <InitialUnknowns>\n");
    let initial = match kind {
        UnitKind::Controller => {
            let list: Vec<String> = input_indices.iter().map(|i| i.to_string()).collect();
            format!(r#" dependencies="{}""#, list.join(" "))
        }
        UnitKind::Plant => r#" dependencies="""#.to_string(),
    };
    for i in first_output..=last_output {
        let _ = writeln!(x, r#"      <Unknown index="{i}"{initial}/>"#);
    }
    x.push_str("    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n");
    x
}
