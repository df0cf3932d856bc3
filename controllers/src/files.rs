//! Reading input files with a bound on their size: a reader never holds more than it accepts,
//! so `/dev/zero` or a huge file named as a map, scenario or problem file is refused after
//! `max + 1` bytes instead of filling the memory.
//!
//! Only a regular file or a character device (`/dev/stdin` at a terminal, `/dev/zero`) is
//! opened: a FIFO, a socket, a block device or a directory is refused from its metadata,
//! before `open()` (which for a FIFO blocks until a writer comes). [`read_bounded`] is the one
//! entry point of every reader (map YAML and image, scenario, problem and path files).

use std::io::Read;
use std::path::{Path, PathBuf};

/// Why a bounded read failed.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The file cannot be opened or read.
    #[error("cannot read {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// The path names something that is not a file to read: a FIFO, a socket, a block
    /// device or a directory.
    #[error("cannot read {}: it is {kind}, not a regular file", path.display())]
    NotAFile {
        /// The path.
        path: PathBuf,
        /// What it is (`a FIFO (named pipe)`, `a directory`, ...).
        kind: &'static str,
    },
    /// The file holds more bytes than this kind of file may.
    #[error("{}: more than {max} bytes, the most a {what} may have", path.display())]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// The largest accepted size in bytes.
        max: u64,
        /// What the file was read as (`map YAML file`, `scenario file`, ...).
        what: &'static str,
    },
    /// A text file that is not UTF-8.
    #[error("{}: not UTF-8 text ({source})", path.display())]
    NotText {
        /// The file.
        path: PathBuf,
        /// Where the first invalid byte is.
        #[source]
        source: std::string::FromUtf8Error,
    },
}

impl ReadError {
    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            Self::Io { path, .. }
            | Self::NotAFile { path, .. }
            | Self::TooLarge { path, .. }
            | Self::NotText { path, .. } => path,
        }
    }
}

/// What `file_type` is when it is not something to read: `None` for a regular file or a
/// character device.
fn not_readable(file_type: std::fs::FileType) -> Option<&'static str> {
    if file_type.is_file() {
        return None;
    }
    if file_type.is_dir() {
        return Some("a directory");
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if file_type.is_char_device() {
            return None;
        }
        if file_type.is_fifo() {
            return Some("a FIFO (named pipe)");
        }
        if file_type.is_socket() {
            return Some("a socket");
        }
        if file_type.is_block_device() {
            return Some("a block device");
        }
    }
    Some("neither a file nor a device")
}

/// Checks, without opening it, that `path` (links followed) is a regular file or a character
/// device: what [`read_bounded`] does first.
///
/// # Errors
/// [`ReadError::Io`] when it cannot be looked at (missing, no permission),
/// [`ReadError::NotAFile`] for a FIFO, a socket, a block device or a directory.
pub fn check_readable(path: &Path) -> Result<(), ReadError> {
    // `metadata` follows links and opens nothing: a FIFO is told apart before `open()`
    // would wait for a writer.
    let meta = std::fs::metadata(path).map_err(|source| ReadError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    match not_readable(meta.file_type()) {
        None => Ok(()),
        Some(kind) => Err(ReadError::NotAFile {
            path: path.to_path_buf(),
            kind,
        }),
    }
}

/// Reads at most `max` bytes of `path`; a longer file is [`ReadError::TooLarge`] (after
/// reading `max + 1` bytes, whatever the file claims its length is). Only a regular file or a
/// character device is opened ([`check_readable`]).
///
/// # Errors
/// [`ReadError::Io`], [`ReadError::NotAFile`] or [`ReadError::TooLarge`].
pub fn read_bounded(path: &Path, max: u64, what: &'static str) -> Result<Vec<u8>, ReadError> {
    let io = |source| ReadError::Io {
        path: path.to_path_buf(),
        source,
    };
    check_readable(path)?;
    let file = std::fs::File::open(path).map_err(io)?;
    let mut bytes = Vec::new();
    file.take(max.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > max {
        return Err(ReadError::TooLarge {
            path: path.to_path_buf(),
            max,
            what,
        });
    }
    Ok(bytes)
}

/// [`read_bounded`] as UTF-8 text.
///
/// # Errors
/// As [`read_bounded`], and [`ReadError::NotText`].
pub fn read_text_bounded(path: &Path, max: u64, what: &'static str) -> Result<String, ReadError> {
    String::from_utf8(read_bounded(path, max, what)?).map_err(|source| ReadError::NotText {
        path: path.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_device_without_end_is_refused_after_the_bound() {
        let dev = Path::new("/dev/zero");
        if !dev.exists() {
            return;
        }
        let e = read_bounded(dev, 1000, "test file").unwrap_err();
        assert!(matches!(e, ReadError::TooLarge { max: 1000, .. }), "{e}");
        assert!(e.to_string().contains("/dev/zero"), "{e}");
    }

    #[cfg(unix)]
    #[test]
    fn a_fifo_or_a_directory_is_refused_before_it_is_opened() {
        let dir = std::env::temp_dir().join(format!("agv-files-fifo-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let e = read_bounded(&dir, 1000, "test file").unwrap_err();
        assert!(
            matches!(
                e,
                ReadError::NotAFile {
                    kind: "a directory",
                    ..
                }
            ),
            "{e}"
        );
        let fifo = dir.join("pipe");
        let made = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .is_ok_and(|s| s.success());
        if made {
            // Opened, this would block until a writer came.
            let e = read_bounded(&fifo, 1000, "test file").unwrap_err();
            assert!(matches!(e, ReadError::NotAFile { .. }), "{e}");
            assert!(e.to_string().contains("pipe"), "{e}");
            assert!(e.to_string().contains("not a regular file"), "{e}");
            let link = dir.join("link");
            std::os::unix::fs::symlink(&fifo, &link).unwrap();
            assert!(matches!(
                read_bounded(&link, 1000, "test file"),
                Err(ReadError::NotAFile { .. })
            ));
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_file_at_the_bound_is_read_whole() {
        let dir = std::env::temp_dir().join(format!("agv-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("ten.txt");
        std::fs::write(&f, "0123456789").unwrap();
        assert_eq!(
            read_text_bounded(&f, 10, "test file").unwrap(),
            "0123456789"
        );
        assert!(read_bounded(&f, 9, "test file").is_err());
        std::fs::write(&f, [0xff, 0xfe]).unwrap();
        assert!(matches!(
            read_text_bounded(&f, 10, "test file"),
            Err(ReadError::NotText { .. })
        ));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
