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
pub fn default_run(out: &std::path::Path) -> Result<(), CliError> {
    default_run::run(out)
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
/// file. Parsed once, by clap.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ScenarioArg {
    /// The paper's task on the built-in map.
    Paper,
    /// The built-in tuning task.
    Tuning,
    /// A scenario file.
    File(std::path::PathBuf),
}

impl std::str::FromStr for ScenarioArg {
    type Err = String;

    fn from_str(name: &str) -> Result<Self, Self::Err> {
        match name {
            "paper" => return Ok(ScenarioArg::Paper),
            "tuning" => return Ok(ScenarioArg::Tuning),
            _ => {}
        }
        let path = std::path::Path::new(name);
        if name.ends_with(".toml") || path.is_file() {
            Ok(ScenarioArg::File(path.to_path_buf()))
        } else {
            Err(format!(
                "--scenario {name}: unknown (known: paper, tuning, or a .toml scenario file)"
            ))
        }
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
