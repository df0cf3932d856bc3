//! Recording a run: `--mcap`, where the files go, and the run observed into a recording
//! written on a thread of its own.

use super::{Recording, RunInfo, TickData};
use crate::cmd::CliError;
use agv_controllers::planning::route::PlannedRoute;
use std::path::{Path, PathBuf};

/// `--mcap`: whether runs are recorded.
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum McapSwitch {
    /// One recording per simulated run, in `OUT/mcap/` (default).
    #[default]
    On,
    /// No recordings.
    Off,
}

/// `OUT/mcap/NAME.mcap`, its folder created.
///
/// # Errors
/// [`CliError::Input`] naming the folder when it cannot be made or written.
pub fn path_in(out: &Path, name: &str) -> Result<PathBuf, CliError> {
    let dir = out.join("mcap");
    crate::cmd::output::prepare_dir(&dir, "--out")?;
    Ok(dir.join(format!("{name}.mcap")))
}

/// Runs `run` with an observer that records into `dest` when it is `Some`, and finishes the
/// recording when the run succeeded and `keep` says so of its result (else the recording is
/// removed).
///
/// # Errors
/// The run's error (converted), or the recording's ([`Recording::start`],
/// [`Recording::finish`]).
pub fn observed<R, E: std::fmt::Display>(
    dest: Option<(&Path, &RunInfo<'_>, &PlannedRoute)>,
    run: impl FnOnce(agv_sim::observe::Observer<'_>) -> Result<R, E>,
    keep: impl FnOnce(&R) -> bool,
) -> Result<R, CliError> {
    let internal = |e: E| CliError::Internal(e.to_string());
    let Some((dest, info, plan)) = dest else {
        return run(&mut |_| {}).map_err(internal);
    };
    let reference = agv_sim::hierarchy::hierarchy_reference(plan, info.settings)
        .map_err(|e| CliError::Internal(e.to_string()))?;
    let mut rec = Recording::start(dest, info, plan, &reference)?;
    // The recording is encoded, compressed and written on a thread of its own, a few ticks
    // behind the run.
    let (r, rec) = std::thread::scope(|s| {
        // Ticks go over in batches: one wake-up of the worker per second of the run.
        const BATCH: usize = 20;
        let (tx, rx) = std::sync::mpsc::sync_channel::<Vec<TickData>>(16);
        let worker = s.spawn(move || {
            for batch in rx {
                for d in &batch {
                    rec.tick(d);
                }
            }
            rec
        });
        let mut batch = Vec::with_capacity(BATCH);
        let r = run(&mut |v| {
            batch.push(TickData::of(v));
            if batch.len() == BATCH {
                // The worker ends only when the sender is dropped: the send cannot fail.
                let _ = tx.send(std::mem::replace(&mut batch, Vec::with_capacity(BATCH)));
            }
        });
        let _ = tx.send(batch);
        drop(tx);
        (r, worker.join())
    });
    let rec =
        rec.map_err(|_| CliError::Internal(format!("recording {} failed", dest.display())))?;
    let r = r.map_err(internal)?;
    if keep(&r) {
        rec.finish()?;
    }
    Ok(r)
}
