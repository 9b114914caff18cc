//! `mecanum fmu`: a scenario's controller, or its robot, as an FMI 2.0
//! Co-Simulation unit (an `.fmu` file) for Simulink, OpenModelica and FMPy
//! (`mecanum-fmi`; docs/fmi.md).

use std::path::{Path, PathBuf};

use mecanum_fmi::package::{fmu_bytes, library_file_name, read_library};
use mecanum_fmi::unit::Unit;
use mecanum_fmi::variables::UnitKind;
use mecanum_sim::ControllerId;
use mecanum_sim::files::output_plan::{Inputs, check_output_file};
use mecanum_sim::files::writers::write_atomic;

use super::changes::ScenarioChanges;
use crate::error::CliError;

/// Arguments of `mecanum fmu`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario file (TOML): the controller's table, its robot model,
    /// reference and sample rate, or the plant's model.
    pub scenario: PathBuf,
    /// The controller to write (one the scenario configures).
    #[arg(long, conflicts_with = "plant", required_unless_present = "plant")]
    pub controller: Option<ControllerId>,
    /// Write the scenario's robot (its plant) in place of a controller.
    #[arg(long)]
    pub plant: bool,
    /// The FMU file (default: `<scenario name>-<controller or plant>.fmu`).
    #[arg(long, value_name = "FILE.fmu")]
    pub out: Option<PathBuf>,
    /// Replace the file if it exists.
    #[arg(long)]
    pub force: bool,
    /// Changes to the scenario, as `run` applies them.
    #[command(flatten)]
    pub changes: ScenarioChanges,
}

/// The units' library: `$MECANUM_FMI_LIBRARY`, or beside this executable.
fn library_path() -> PathBuf {
    if let Some(path) = std::env::var_os("MECANUM_FMI_LIBRARY") {
        return PathBuf::from(path);
    }
    let beside = std::env::current_exe()
        .ok()
        .and_then(|exe| exe.parent().map(Path::to_path_buf))
        .unwrap_or_default();
    beside.join(library_file_name())
}

/// Runs the command.
pub fn execute(args: Args) -> Result<(), CliError> {
    let scenario = args.changes.load(&args.scenario)?;
    let what = args.scenario.display().to_string();
    let kind = if args.plant {
        if !scenario.plant.model.is_analytic() {
            return Err(CliError::Input(format!(
                "{what}: plant.model = \"mujoco\": the plant unit carries the analytic plants only (rigid-body, wheel-space, design)"
            )));
        }
        UnitKind::Plant
    } else {
        UnitKind::Controller
    };
    if let Some(id) = args.controller {
        if !scenario.controller_ids().contains(&id) {
            let configured: Vec<String> = scenario
                .controller_ids()
                .iter()
                .map(|c| c.to_string())
                .collect();
            return Err(CliError::Input(format!(
                "{what}: controller `{id}` is not in the scenario's [controllers] (it has {})",
                configured.join(", ")
            )));
        }
    }
    let unit = Unit::new(kind, args.controller, &scenario).map_err(|e| CliError::Failed(e.0))?;
    // The unit's library reads back what it carries: check it now, not in
    // the importer.
    let carried = unit.scenario(&[]).map_err(|e| {
        CliError::Input(format!(
            "{what}: the scenario cannot be carried in an FMU as written out ({e}); a reference from a pose-table file is one reason"
        ))
    })?;
    let out = args.out.clone().unwrap_or_else(|| {
        let part = args
            .controller
            .map_or_else(|| "plant".to_string(), |id| id.to_string());
        PathBuf::from(format!("{}-{part}.fmu", scenario.name))
    });
    if out.extension().and_then(|e| e.to_str()) != Some("fmu") {
        return Err(CliError::Input(format!(
            "--out {}: an FMU's file name ends in .fmu",
            out.display()
        )));
    }
    let mut given = vec![args.scenario.clone()];
    given.extend(scenario.files_read().into_iter().map(Path::to_path_buf));
    check_output_file(&out, "the FMU", &Inputs::resolve(&given), args.force)?;
    let library = read_library(&library_path()).map_err(CliError::Input)?;
    let bytes = fmu_bytes(&unit, &carried, &library).map_err(CliError::Failed)?;
    write_atomic(&out, &bytes).map_err(|e| CliError::Failed(e.to_string()))?;
    eprintln!(
        "wrote {} ({} of {}, {:.1} MB, GUID {})",
        out.display(),
        match args.controller {
            Some(id) => format!("controller {id}"),
            None => "the plant".to_string(),
        },
        scenario.name,
        bytes.len() as f64 / 1e6,
        unit.guid()
    );
    Ok(())
}
