//! SIGINT during the default run and during `agv sweep`, SIGTERM during `agv sweep`: the
//! program exits 130 (143 for SIGTERM) and leaves only complete files (no temporary names, every CSV line with the header's number of fields and a
//! final newline, every JSON file parsing).

use super::{agv_command, temp_dir};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

/// Every file in `dir` is complete.
fn only_complete_files(dir: &Path) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        assert!(
            !name.starts_with('.'),
            "{}: a temporary file is left",
            p.display()
        );
        let bytes = std::fs::read(&p).unwrap();
        if name.ends_with(".csv") {
            let text = String::from_utf8(bytes).unwrap();
            assert!(text.ends_with('\n'), "{name} is cut");
            let fields = text.lines().next().unwrap().split(',').count();
            for (i, line) in text.lines().enumerate() {
                assert_eq!(line.split(',').count(), fields, "{name} line {}", i + 1);
            }
        } else if name.ends_with(".json") {
            serde_json::from_slice::<serde_json::Value>(&bytes)
                .unwrap_or_else(|e| panic!("{name}: {e}"));
        }
    }
}

/// Starts `agv -v args`, sends `sig` (`-INT`, `-TERM`) as soon as a line of its log on stderr
/// contains `sign` (a sign that the run is under way, not a guess at its speed), and returns
/// the exit code (None: ended by the signal itself).
fn signal_at(args: &[&str], sign: &str, sig: &str) -> Option<i32> {
    use std::io::{BufRead, BufReader};
    let mut child = agv_command()
        .arg("-v")
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("agv starts");
    let stderr = child.stderr.take().expect("piped");
    let (tx, rx) = std::sync::mpsc::channel();
    let needle = sign.to_string();
    // Reads the log to its end (so the program never blocks on a full pipe), telling once when
    // the sign appears.
    let reader = std::thread::spawn(move || {
        let mut told = false;
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if !told && line.contains(&needle) {
                told = tx.send(()).is_ok();
            }
        }
    });
    let seen = rx.recv_timeout(Duration::from_secs(120)).is_ok();
    let _ = Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status();
    let code = child.wait().expect("agv ends").code();
    reader.join().expect("the log reader ends");
    assert!(seen, "`{sign}` never appeared on agv's stderr");
    code
}

#[test]
fn sigint_leaves_only_complete_files() {
    // The default run, interrupted once the first Table I run is logged (the hierarchy runs,
    // most of its work, are still ahead).
    let d = temp_dir("sigint-default");
    let code = signal_at(&["--out", d.to_str().unwrap()], "kinematic run", "-INT");
    assert_eq!(code, Some(130), "the default run was not interrupted");
    only_complete_files(&d);
    // A long sweep (800 runs), interrupted once it has planned its runs.
    let d = temp_dir("sigint-sweep");
    let code = signal_at(
        &["sweep", "--seeds", "100", "--out", d.to_str().unwrap()],
        "sweep planned",
        "-INT",
    );
    assert_eq!(code, Some(130), "the sweep was not interrupted");
    only_complete_files(&d);
}

#[test]
fn sigterm_leaves_only_complete_files() {
    let d = temp_dir("sigterm-sweep");
    let code = signal_at(
        &["sweep", "--seeds", "100", "--out", d.to_str().unwrap()],
        "sweep planned",
        "-TERM",
    );
    assert_eq!(code, Some(143), "the sweep was not stopped by SIGTERM");
    only_complete_files(&d);
}
