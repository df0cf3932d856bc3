//! Issue 22, "every input handled": what hostile probes gave the program (non-ASCII text where
//! a number is expected, FIFOs and devices for files, its own output, byte-order marks, names
//! that are not UTF-8, misspelt keys, numbers out of range) is bad input, exit code 2 with a
//! message naming the key, flag or path; never a panic, a hang or a silent default.

use super::{agv, temp_dir};
use std::path::{Path, PathBuf};

fn tmp(tag: &str) -> PathBuf {
    temp_dir(&format!("inputs-{tag}"))
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

/// `agv args` must exit 2 with every one of `names` in its message.
fn refused(args: &[&str], names: &[&str]) {
    let (code, out, err) = agv(args);
    assert_eq!(code, 2, "{args:?}\nstdout: {out}\nstderr: {err}");
    for n in names {
        assert!(err.contains(n), "{args:?}: `{n}` not in: {err}");
    }
}

/// The anchors' tracking problem shape, small (H = 2): the keys `agv nmpc` needs.
fn nmpc_problem(extra: &str) -> String {
    format!(
        r#"{{"z0": [0.01, 0, 0], "r": [[0, 0, 0], [0.02, 0, 0], [0.04, 0, 0]], "u_ref": [0.4, 0.0], "dt": 0.05{extra}}}"#
    )
}

/// Item 1: a string of 40 two-byte characters where numbers are expected was cut at byte 40,
/// inside a character: a panic (exit 101).
#[test]
fn non_ascii_text_where_a_number_is_expected_names_the_key() {
    let d = tmp("utf8");
    let e40 = "\u{e9}".repeat(40);
    let qp = format!(
        r#"{{"P": [[1, 0], [0, 1]], "q": "{e40}", "c0": 0, "lb": [-1, -1], "ub": [1, 1], "G": [], "h": []}}"#
    );
    refused(
        &["qp", "--problem", &write(&d, "qp.json", &qp)],
        &["key `q`"],
    );
    let z0 = nmpc_problem("").replace("[0.01, 0, 0]", &format!("\"{e40}\""));
    refused(
        &["nmpc", "--problem", &write(&d, "z0.json", &z0)],
        &["key `z0`"],
    );
    let q = nmpc_problem(&format!(r#", "Q": "{e40}""#));
    refused(
        &["nmpc", "--problem", &write(&d, "q.json", &q)],
        &["key `Q`"],
    );
    std::fs::remove_dir_all(&d).ok();
}
