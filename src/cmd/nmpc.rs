//! Placeholder.
use super::CliError;

/// Arguments.
#[derive(clap::Args)]
pub struct Args {}

/// Run.
pub fn run(_a: Args) -> Result<(), CliError> {
    Err(CliError::Internal("not built yet".into()))
}
