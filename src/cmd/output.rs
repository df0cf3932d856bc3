//! Writing results so that nothing is left half-written.
//!
//! * Every file is written under a temporary name beside its final one (`.NAME.partial-PID`,
//!   keeping the extension) and renamed when complete ([`write_atomic`], [`Partial`]); a write
//!   that fails removes the temporary file and names the path.
//! * Only a new name or a regular file is renamed onto ([`Delivery`]): a character device
//!   (links followed: `/dev/null`, a terminal, a link to either) is written through in place
//!   and stays what it is; anything else that is there (a FIFO, whose opening for writing
//!   would wait for a reader, a socket, a block device, a directory) is refused, naming the
//!   path, before it is written. A link to a regular file is replaced, as a rename does.
//! * The output folder is checked to be a writable directory before any work
//!   ([`prepare_dir`]).
//! * SIGINT and SIGTERM ([`install_signal_handlers`]) remove the temporary files in flight and
//!   end the program with 130 / 143: only complete files stay.
//! * Standard output is written through `say!`: a failed write (a closed pipe, a full disk)
//!   ends the program with a message on stderr and exit code 2, not a panic.

use super::CliError;
use std::fmt;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The temporary files being written, removed by the signal handler.
static IN_FLIGHT: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn in_flight() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    IN_FLIGHT.lock().unwrap_or_else(|e| e.into_inner())
}

/// An I/O failure on `path` as the user's problem (exit code 2), naming the path.
pub fn io_error(path: &Path, e: &std::io::Error) -> CliError {
    CliError::Input(format!("cannot write {}: {e}", path.display()))
}

/// How a finished file reaches its name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Delivery {
    /// Written under a temporary name and renamed when complete: the name is new or a regular
    /// file (or a link, which is replaced).
    Rename,
    /// Written through, in place: a character device (`/dev/null`, a terminal, or a link to
    /// one), which a rename would replace by a regular file.
    Through,
}

/// How `dest` is to be written: [`Delivery::Rename`] for a new name or a regular file,
/// [`Delivery::Through`] for a character device (links followed).
///
/// # Errors
/// [`CliError::Input`] naming the path when something else is there: a FIFO (opening it to
/// write would wait for a reader), a socket, a block device or a directory.
pub fn delivery(dest: &Path) -> Result<Delivery, CliError> {
    // `metadata` follows links and opens nothing. A name it cannot look at (missing, a
    // dangling link, no permission) is a new file: creating it says what is wrong.
    let Ok(meta) = std::fs::metadata(dest) else {
        return Ok(Delivery::Rename);
    };
    let ft = meta.file_type();
    if ft.is_file() {
        return Ok(Delivery::Rename);
    }
    if is_char_device(ft) {
        return Ok(Delivery::Through);
    }
    Err(CliError::Input(format!(
        "cannot write {}: it is {}, not a regular file (only a new name, a regular file or a character device is written)",
        dest.display(),
        kind(ft)
    )))
}

#[cfg(unix)]
fn is_char_device(ft: std::fs::FileType) -> bool {
    std::os::unix::fs::FileTypeExt::is_char_device(&ft)
}

#[cfg(not(unix))]
fn is_char_device(_: std::fs::FileType) -> bool {
    false
}

/// What a file type that is neither a regular file nor a character device is.
fn kind(ft: std::fs::FileType) -> &'static str {
    if ft.is_dir() {
        return "a directory";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if ft.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if ft.is_socket() {
            return "a socket";
        }
        if ft.is_block_device() {
            return "a block device";
        }
    }
    "neither a file nor a character device"
}

/// A file being written under a temporary name: [`Partial::commit`] renames it to its final
/// name; dropped before that, it is removed. A character device is written through instead
/// ([`Delivery::Through`]): [`Partial::path`] is the device itself, and nothing is renamed or
/// removed.
pub struct Partial {
    tmp: PathBuf,
    dest: PathBuf,
    done: bool,
    through: bool,
}

impl Partial {
    /// Starts writing `dest`: registers its temporary path (which [`Partial::path`] gives;
    /// the caller creates the file there).
    ///
    /// # Errors
    /// As [`delivery`]: [`CliError::Input`] naming `dest` when it is neither a new name, a
    /// regular file nor a character device.
    pub fn new(dest: &Path) -> Result<Self, CliError> {
        if delivery(dest)? == Delivery::Through {
            // Not registered: the signal handler must not remove a device node or its link.
            return Ok(Self {
                tmp: dest.to_path_buf(),
                dest: dest.to_path_buf(),
                done: false,
                through: true,
            });
        }
        let name = dest
            .file_name()
            .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
        let ext = dest
            .extension()
            .map(|e| format!(".{}", e.to_string_lossy()))
            .unwrap_or_default();
        let tmp = dest.with_file_name(format!(".{name}.partial-{}{ext}", std::process::id()));
        in_flight().push(tmp.clone());
        Ok(Self {
            tmp,
            dest: dest.to_path_buf(),
            done: false,
            through: false,
        })
    }

    /// Where to write.
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// Renames the complete file to its final name.
    ///
    /// # Errors
    /// [`CliError::Input`] naming the path when the rename fails (the temporary file is
    /// removed).
    pub fn commit(mut self) -> Result<(), CliError> {
        if self.through {
            self.done = true;
            return Ok(());
        }
        // Under the lock, so that a signal either sees the temporary file (and removes it)
        // or sees it already renamed.
        let mut list = in_flight();
        let r = std::fs::rename(&self.tmp, &self.dest);
        list.retain(|p| p != &self.tmp);
        drop(list);
        self.done = true;
        r.map_err(|e| {
            let _ = std::fs::remove_file(&self.tmp);
            io_error(&self.dest, &e)
        })
    }
}

impl Drop for Partial {
    fn drop(&mut self) {
        if !self.done && !self.through {
            let _ = std::fs::remove_file(&self.tmp);
            in_flight().retain(|p| p != &self.tmp);
        }
    }
}

/// Writes `path` through `f` (buffered), under a temporary name renamed when complete (a
/// character device: written through, [`Delivery`]).
///
/// # Errors
/// [`CliError::Input`] naming the path when it cannot be created, written or renamed, or
/// when it is neither a new name, a regular file nor a character device; no file is left at
/// `path` or beside it.
pub fn write_atomic(
    path: &Path,
    f: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> Result<(), CliError> {
    let part = Partial::new(path)?;
    let written = std::fs::File::create(part.path()).and_then(|file| {
        let mut w = std::io::BufWriter::new(file);
        f(&mut w)?;
        w.flush()
    });
    written.map_err(|e| io_error(path, &e))?;
    part.commit()
}

/// Creates `dir` if needed and checks that files can be written in it, before any work.
///
/// # Errors
/// [`CliError::Input`] naming `flag` and the path when it is not a writable directory.
pub fn prepare_dir(dir: &Path, flag: &str) -> Result<(), CliError> {
    let bad = |e: &dyn fmt::Display| CliError::Input(format!("{flag} {}: {e}", dir.display()));
    if dir.exists() && !dir.is_dir() {
        return Err(bad(&"exists and is not a directory"));
    }
    std::fs::create_dir_all(dir).map_err(|e| bad(&e))?;
    let probe = Partial::new(&dir.join(".agv-write-check"))?;
    std::fs::File::create(probe.path())
        .and_then(|mut f| f.write_all(b"ok"))
        .map_err(|e| bad(&format!("not writable: {e}")))?;
    drop(probe);
    Ok(())
}

/// Checks that the parent folder of an output file is a writable directory and that the file
/// can be written ([`delivery`]).
///
/// # Errors
/// As [`prepare_dir`], for the parent of `file`, and as [`delivery`], naming `flag`.
pub fn prepare_parent(file: &Path, flag: &str) -> Result<(), CliError> {
    if file.is_dir() {
        return Err(CliError::Input(format!(
            "{flag} {}: is a directory, expected a file name",
            file.display()
        )));
    }
    // A device is written through: its folder (`/dev`) is not written to.
    if delivery(file).map_err(|e| CliError::Input(format!("{flag}: {e}")))? == Delivery::Through {
        return Ok(());
    }
    match file.parent() {
        Some(p) if !p.as_os_str().is_empty() => prepare_dir(p, flag),
        _ => prepare_dir(Path::new("."), flag),
    }
}

/// JSON text of `v` (pretty) with every `null` member of an object left out: `serde_json`
/// writes a NaN or an infinity as `null`, and an undefined number is left out of the output,
/// never `null`.
///
/// # Errors
/// [`CliError::Internal`] if serialisation fails.
pub fn json_text(v: &serde_json::Value) -> Result<String, CliError> {
    fn strip(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(m) => {
                m.retain(|_, x| !x.is_null());
                m.values_mut().for_each(strip);
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(strip),
            _ => {}
        }
    }
    let mut v = v.clone();
    strip(&mut v);
    serde_json::to_string_pretty(&v).map_err(|e| CliError::Internal(e.to_string()))
}

/// Writes one line to standard output.
///
/// # Errors
/// [`CliError::Input`] (exit code 2) when standard output cannot be written (a closed pipe,
/// a full disk).
pub fn write_stdout(args: fmt::Arguments<'_>) -> Result<(), CliError> {
    let mut out = std::io::stdout().lock();
    out.write_fmt(args)
        .and_then(|()| out.write_all(b"\n"))
        .and_then(|()| out.flush())
        .map_err(|e| CliError::Input(format!("cannot write to standard output: {e}")))
}

/// `println!` that reports a failed write as a [`CliError`] instead of panicking.
macro_rules! say {
    () => {
        $crate::cmd::output::write_stdout(format_args!(""))
    };
    ($($arg:tt)*) => {
        $crate::cmd::output::write_stdout(format_args!($($arg)*))
    };
}
pub(crate) use say;

/// Installs the SIGINT / SIGTERM handler: it removes the temporary files being written and
/// ends the program with `128 + signal` (130, 143).
///
/// # Errors
/// [`CliError::Internal`] when the handler cannot be installed.
pub fn install_signal_handlers() -> Result<(), CliError> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM])
        .map_err(|e| CliError::Internal(format!("installing the signal handler: {e}")))?;
    std::thread::Builder::new()
        .name("signals".into())
        .spawn(move || {
            if let Some(sig) = signals.forever().next() {
                // Held until exit: no rename can complete after the files are removed.
                let list = in_flight();
                for p in list.iter() {
                    let _ = std::fs::remove_file(p);
                }
                let name = if sig == SIGINT { "SIGINT" } else { "SIGTERM" };
                let _ = writeln!(
                    std::io::stderr(),
                    "agv: stopped by {name}; files written so far are complete"
                );
                std::process::exit(128 + sig);
            }
        })
        .map_err(|e| CliError::Internal(format!("starting the signal thread: {e}")))?;
    Ok(())
}

#[cfg(all(test, unix))]
mod tests {
    use super::*;

    #[test]
    fn only_new_names_and_regular_files_are_renamed_onto() {
        let dir = std::env::temp_dir().join(format!("agv-output-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("f.csv");
        assert_eq!(delivery(&file).unwrap(), Delivery::Rename);
        std::fs::write(&file, "x").unwrap();
        assert_eq!(delivery(&file).unwrap(), Delivery::Rename);
        let e = delivery(&dir).unwrap_err().to_string();
        assert!(e.contains("a directory, not a regular file"), "{e}");
        if Path::new("/dev/null").exists() {
            assert_eq!(delivery(Path::new("/dev/null")).unwrap(), Delivery::Through);
            let link = dir.join("null.csv");
            std::os::unix::fs::symlink("/dev/null", &link).unwrap();
            assert_eq!(delivery(&link).unwrap(), Delivery::Through);
            write_atomic(&link, |w| w.write_all(b"discarded")).unwrap();
            assert!(std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink());
        }
        let fifo = dir.join("pipe.csv");
        let made = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .is_ok_and(|s| s.success());
        if made {
            let e = write_atomic(&fifo, |w| w.write_all(b"x")).unwrap_err();
            assert!(e.to_string().contains("a FIFO (named pipe)"), "{e}");
            assert!(e.to_string().contains("pipe.csv"), "{e}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
