//! An FMU file: the zip of `modelDescription.xml`, the units' shared
//! library under `binaries/<platform>/<modelIdentifier>.<ext>`, and the
//! unit's `resources/` (what [`crate::unit`] describes).

use std::io::Write;
use std::path::Path;

use mecanum_sim::Scenario;
use zip::write::SimpleFileOptions;

use crate::model_description::{model_description, model_identifier};
use crate::unit::{SCENARIO_FILE, UNIT_FILE, Unit};

/// FMI's name for this platform's binaries, and the library's extension.
pub fn platform() -> (&'static str, &'static str) {
    if cfg!(target_os = "windows") {
        ("win64", "dll")
    } else if cfg!(target_os = "macos") {
        ("darwin64", "dylib")
    } else {
        ("linux64", "so")
    }
}

/// The name of the units' library as cargo builds it (`cargo build
/// --release -p mecanum-fmi`).
pub fn library_file_name() -> &'static str {
    if cfg!(target_os = "windows") {
        "mecanum_fmi.dll"
    } else if cfg!(target_os = "macos") {
        "libmecanum_fmi.dylib"
    } else {
        "libmecanum_fmi.so"
    }
}

/// The FMU of `unit` (checked: `scenario` is its scenario) with the
/// library `library`, as the bytes of a zip file.
pub fn fmu_bytes(unit: &Unit, scenario: &Scenario, library: &[u8]) -> Result<Vec<u8>, String> {
    let guid = unit.guid();
    let description = model_description(unit, scenario, &guid);
    let (platform, extension) = platform();
    let binary = format!("binaries/{platform}/{}.{extension}", model_identifier(unit));
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let options = SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .unix_permissions(0o644);
    let executable = options.unix_permissions(0o755);
    let unit_text = unit.unit_text();
    let entries: [(&str, &[u8], SimpleFileOptions); 4] = [
        ("modelDescription.xml", description.as_bytes(), options),
        (&binary, library, executable),
        (
            &format!("resources/{UNIT_FILE}"),
            unit_text.as_bytes(),
            options,
        ),
        (
            &format!("resources/{SCENARIO_FILE}"),
            unit.scenario_text.as_bytes(),
            options,
        ),
    ];
    for (name, bytes, options) in entries {
        zip.start_file(name, options).map_err(|e| e.to_string())?;
        zip.write_all(bytes).map_err(|e| e.to_string())?;
    }
    Ok(zip.finish().map_err(|e| e.to_string())?.into_inner())
}

/// Reads the units' library at `path`, or says how to build it.
pub fn read_library(path: &Path) -> Result<Vec<u8>, String> {
    std::fs::read(path).map_err(|e| {
        format!(
            "cannot read the FMU library {}: {e}; build it with `cargo build --release -p mecanum-fmi` (it is looked for beside the mecanum binary, or at $MECANUM_FMI_LIBRARY)",
            path.display()
        )
    })
}
