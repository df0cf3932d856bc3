//! One module per subcommand.

pub mod default_run;
pub mod dynamics;
pub mod json;
pub mod nmpc;
pub mod plan;
pub mod qp;
pub mod simulate;
pub mod smooth;

/// A failure of a subcommand, split by whose fault it is.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// The input (file, argument, value) is wrong: exit code 2.
    #[error("{0}")]
    Input(String),
    /// Something failed inside: exit code 1.
    #[error("internal error: {0}")]
    Internal(String),
}

impl CliError {
    /// The process exit code for this error.
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Input(_) => 2,
            CliError::Internal(_) => 1,
        }
    }
}

/// `agv` with no arguments: the embedded default scenario.
pub fn default_run() -> Result<(), CliError> {
    default_run::run(std::path::Path::new("out"))
}
