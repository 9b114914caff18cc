//! CLI errors: bad input (exit code 2, a report pointing at the bad key) and
//! failed runs (exit code 1).

use std::process::ExitCode;

use mecanum_sim::ScenarioError;
use miette::{Diagnostic, NamedSource, SourceSpan};

/// A scenario error rendered by miette with the offending key highlighted.
#[derive(Debug, thiserror::Error, Diagnostic)]
#[error("{location}: {message}")]
struct ScenarioReport {
    /// `file:line:col`, or the file alone.
    location: String,
    message: String,
    #[source_code]
    source_code: NamedSource<String>,
    #[label("{key}")]
    span: Option<SourceSpan>,
    key: String,
}

/// What went wrong in a command.
#[derive(Debug)]
pub enum CliError {
    /// Bad input: scenario, arguments, data files. Exit code 2.
    Input(String),
    /// A scenario file problem. Exit code 2.
    Scenario(Box<ScenarioError>),
    /// A run stopped or an output could not be written. Exit code 1.
    Failed(String),
}

impl From<mecanum_sim::files::output_plan::OutputError> for CliError {
    fn from(e: mecanum_sim::files::output_plan::OutputError) -> Self {
        use mecanum_sim::files::output_plan::OutputError;
        match e {
            OutputError::Refused(message) => CliError::Input(message),
            OutputError::Failed(message) => CliError::Failed(message),
        }
    }
}

impl From<ScenarioError> for CliError {
    fn from(e: ScenarioError) -> Self {
        CliError::Scenario(Box::new(e))
    }
}

impl CliError {
    /// Prints the error and gives the exit code.
    pub fn report(self) -> ExitCode {
        match self {
            CliError::Input(msg) => {
                eprintln!("error: {msg}");
                ExitCode::from(2)
            }
            CliError::Scenario(e) => {
                let key = if e.key.is_empty() {
                    "here".to_string()
                } else {
                    e.key.clone()
                };
                let report = ScenarioReport {
                    location: e.location(),
                    message: e.keyed_message(),
                    source_code: NamedSource::new(e.file.clone(), e.source_text.clone()),
                    span: e.span.clone().map(|s| {
                        SourceSpan::from(
                            s.start..s.end.max(s.start + 1).min(e.source_text.len().max(1)),
                        )
                    }),
                    key,
                };
                let _ = miette::set_hook(Box::new(|_| {
                    Box::new(miette::MietteHandlerOpts::new().width(120).build())
                }));
                eprintln!("{:?}", miette::Report::new(report));
                ExitCode::from(2)
            }
            CliError::Failed(msg) => {
                eprintln!("error: {msg}");
                ExitCode::from(1)
            }
        }
    }
}
