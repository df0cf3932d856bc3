//! One module per subcommand.

pub mod budget;
pub mod default_run;
pub mod dynamics;
pub mod faults;
pub mod json;
pub mod nmpc;
pub mod output;
pub mod plan;
pub mod qp;
pub mod simulate;
pub mod smooth;
pub mod sweep;
pub mod tune;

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

/// `agv` with no arguments: the embedded default scenario, written into `out`.
///
/// # Errors
/// As [`default_run::run`].
pub fn default_run(out: &std::path::Path, mcap: crate::record::McapSwitch) -> Result<(), CliError> {
    default_run::run(out, mcap)
}

/// Writes `dir/name` through `f` with a buffered writer, under a temporary name renamed when
/// complete ([`output::write_atomic`]).
///
/// # Errors
/// [`CliError::Input`] naming the path when it cannot be created, written or renamed.
pub fn write_file(
    dir: &std::path::Path,
    name: &str,
    f: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> Result<(), CliError> {
    output::write_atomic(&dir.join(name), f)
}

/// What a `--scenario` argument names: `paper` (the paper's task on the built-in map),
/// `tuning` (the baselines' tuning task, `scenarios/tuning.toml` built in) or a TOML scenario
/// file. Parsed once, by clap ([`ScenarioArg::value_parser`]: the argument is taken as a path,
/// whatever its bytes).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ScenarioArg {
    /// The paper's task on the built-in map.
    Paper,
    /// The built-in tuning task.
    Tuning,
    /// A scenario file.
    File(std::path::PathBuf),
}

impl ScenarioArg {
    /// Reads an argument: `paper`, `tuning`, a name ending in `.toml` or an existing file.
    ///
    /// # Errors
    /// A message naming the argument when it is none of those.
    pub fn from_os(name: std::ffi::OsString) -> Result<Self, String> {
        match name.to_str() {
            Some("paper") => return Ok(ScenarioArg::Paper),
            Some("tuning") => return Ok(ScenarioArg::Tuning),
            _ => {}
        }
        let path = std::path::PathBuf::from(name);
        if path.as_os_str().as_encoded_bytes().ends_with(b".toml") || path.is_file() {
            Ok(ScenarioArg::File(path))
        } else {
            Err(format!(
                "--scenario {}: unknown (known: paper, tuning, or a .toml scenario file)",
                path.display()
            ))
        }
    }

    /// The parser of `--scenario`: the argument as an `OsString`, so that a file name that is
    /// not UTF-8 is a file name.
    pub fn value_parser() -> impl clap::builder::TypedValueParser<Value = Self> {
        use clap::builder::TypedValueParser;
        clap::builder::OsStringValueParser::new().try_map(Self::from_os)
    }
}

impl std::str::FromStr for ScenarioArg {
    type Err = String;

    fn from_str(name: &str) -> Result<Self, Self::Err> {
        Self::from_os(name.into())
    }
}

impl std::fmt::Display for ScenarioArg {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ScenarioArg::Paper => f.write_str("paper"),
            ScenarioArg::Tuning => f.write_str("tuning"),
            ScenarioArg::File(p) => write!(f, "{}", p.display()),
        }
    }
}

/// What a `--map` argument names: `builtin` (the project's own warehouse map) or a ROS
/// map_server YAML file, taken as a path whatever its bytes ([`MapArg::value_parser`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum MapArg {
    /// The built-in warehouse map.
    Builtin,
    /// A map YAML file.
    File(std::path::PathBuf),
}

impl MapArg {
    /// Reads an argument: `builtin`, else a path.
    pub fn from_os(name: std::ffi::OsString) -> Self {
        if name == "builtin" {
            MapArg::Builtin
        } else {
            MapArg::File(name.into())
        }
    }

    /// The parser of `--map`: the argument as an `OsString`, so that a file name that is not
    /// UTF-8 is a file name.
    pub fn value_parser() -> impl clap::builder::TypedValueParser<Value = Self> {
        use clap::builder::TypedValueParser;
        clap::builder::OsStringValueParser::new().map(Self::from_os)
    }
}

impl std::fmt::Display for MapArg {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MapArg::Builtin => f.write_str("builtin"),
            MapArg::File(p) => write!(f, "{}", p.display()),
        }
    }
}

/// The scenario a `--scenario` argument names.
///
/// # Errors
/// [`CliError::Input`] naming the argument for a bad file.
pub fn scenario_arg(
    arg: &ScenarioArg,
) -> Result<agv_experiments::scenario_file::Scenario, CliError> {
    use agv_experiments::scenario_file::Scenario;
    match arg {
        ScenarioArg::Paper => Ok(Scenario::paper()),
        ScenarioArg::Tuning => Ok(agv_experiments::baseline_tuning::tuning_scenario()),
        ScenarioArg::File(path) => {
            Scenario::load(path).map_err(|e| CliError::Input(format!("--scenario {arg}: {e}")))
        }
    }
}

/// `f` over `items` on `jobs` threads (rayon; default one per core), in the items' order.
///
/// # Errors
/// The first error of `f` (in order), or [`CliError::Internal`] when the thread pool cannot
/// be built.
pub fn parallel<T: Sync, R: Send>(
    jobs: Option<usize>,
    items: &[T],
    f: impl Fn(&T) -> Result<R, CliError> + Sync + Send,
) -> Result<Vec<R>, CliError> {
    use rayon::prelude::*;
    match jobs {
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| CliError::Internal(e.to_string()))?
            .install(|| items.par_iter().map(&f).collect()),
        None => items.par_iter().map(&f).collect(),
    }
}

/// A spinner on stderr for a run of unknown length (hidden when stderr is not a terminal);
/// `finish_and_clear` it when done.
pub fn spinner(what: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new_spinner();
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("{spinner} [{elapsed_precise}] {msg}")
    {
        bar.set_style(style);
    }
    bar.set_message(what.to_string());
    bar.enable_steady_tick(std::time::Duration::from_millis(120));
    bar
}

/// A progress bar of `len` steps on stderr (hidden when stderr is not a terminal).
pub fn progress_bar(len: u64, first: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(len);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} {msg}",
    ) {
        bar.set_style(style);
    }
    bar.set_message(first.to_string());
    bar
}

#[cfg(all(test, unix))]
mod tests {
    use super::*;
    use std::ffi::OsStr;
    use std::os::unix::ffi::OsStrExt;

    #[test]
    fn path_arguments_keep_their_bytes() {
        let latin1 = OsStr::from_bytes(b"caf\xe9.toml").to_os_string();
        assert_eq!(
            ScenarioArg::from_os(latin1.clone()),
            Ok(ScenarioArg::File(latin1.clone().into()))
        );
        assert_eq!(ScenarioArg::from_os("paper".into()), Ok(ScenarioArg::Paper));
        let unknown = OsStr::from_bytes(b"mars\xff").to_os_string();
        let e = ScenarioArg::from_os(unknown).unwrap_err();
        assert!(e.contains("--scenario mars"), "{e}");
        let map = OsStr::from_bytes(b"map-\xe9.yaml").to_os_string();
        assert_eq!(MapArg::from_os(map.clone()), MapArg::File(map.into()));
        assert_eq!(MapArg::from_os("builtin".into()), MapArg::Builtin);
    }
}
