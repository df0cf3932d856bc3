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

/// Runs `agv args` with a deadline: a run that blocks (a FIFO opened for reading waits for a
/// writer) is killed and reported instead of hanging the test.
fn agv_within(args: &[&std::ffi::OsStr], secs: u64) -> (i32, String) {
    use std::process::Stdio;
    let mut child = super::agv_command()
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run agv");
    let t0 = std::time::Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
            return (status.code().unwrap_or(-1), err);
        }
        if t0.elapsed().as_secs() >= secs {
            let _ = child.kill();
            let _ = child.wait();
            panic!("agv {args:?} still running after {secs} s (blocked)");
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
}

fn os(s: &str) -> &std::ffi::OsStr {
    std::ffi::OsStr::new(s)
}

/// `mkfifo path`; false where there is no `mkfifo`.
fn mkfifo(path: &Path) -> bool {
    std::process::Command::new("mkfifo")
        .arg(path)
        .status()
        .is_ok_and(|s| s.success())
}

/// A 2 m x 2 m free map (0.1 m cells): `dir/free.yaml` beside `dir/free.pgm`.
fn free_map(dir: &Path, yaml_prefix: &str) -> PathBuf {
    let n = 20usize;
    let mut pgm = format!("P5\n{n} {n}\n255\n").into_bytes();
    pgm.extend(std::iter::repeat_n(254u8, n * n));
    std::fs::write(dir.join("free.pgm"), pgm).unwrap();
    let yaml = dir.join("free.yaml");
    std::fs::write(
        &yaml,
        format!("{yaml_prefix}image: free.pgm\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"),
    )
    .unwrap();
    yaml
}

/// Item 4: a FIFO named as a map, a map image, a scenario, a QP or NMPC problem or a path
/// blocked in `open()` until killed. Refused before it is opened, naming the path.
#[test]
fn a_fifo_for_any_input_file_is_refused_naming_it() {
    let d = tmp("fifo");
    let fifo = d.join("pipe");
    if !mkfifo(&fifo) {
        eprintln!("SKIP a_fifo_for_any_input_file_is_refused_naming_it: no mkfifo");
        return;
    }
    let toml = d.join("pipe.toml");
    std::os::unix::fs::symlink(&fifo, &toml).unwrap();
    free_map(&d, "");
    let yaml = std::fs::read_to_string(d.join("free.yaml")).unwrap();
    let image_fifo = write(&d, "fifo_image.yaml", &yaml.replace("free.pgm", "pipe"));
    let out = d.join("out");
    let (f, t, o) = (fifo.as_os_str(), toml.as_os_str(), out.as_os_str());
    let pose = |s| os(s);
    for args in [
        vec![os("qp"), os("--problem"), f],
        vec![os("nmpc"), os("--problem"), f],
        vec![os("smooth"), os("--path"), f, os("--out"), o],
        vec![
            os("plan"),
            os("--map"),
            f,
            os("--start"),
            pose("0.5,0.5,0"),
            os("--goal"),
            pose("1.5,1.5,0"),
            os("--out"),
            o,
        ],
        vec![
            os("plan"),
            os("--map"),
            os(&image_fifo),
            os("--start"),
            pose("0.5,0.5,0"),
            os("--goal"),
            pose("1.5,1.5,0"),
            os("--out"),
            o,
        ],
        vec![os("simulate"), os("--scenario"), t, os("--out"), o],
        vec![os("faults"), os("--scenario"), t, os("--out"), o],
    ] {
        let (code, err) = agv_within(&args, 20);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(
            err.contains("pipe"),
            "{args:?} does not name the file: {err}"
        );
        assert!(err.contains("not a regular file"), "{args:?}: {err}");
    }
    std::fs::remove_dir_all(&d).ok();
}

fn file_type(p: &Path) -> std::fs::FileType {
    std::fs::symlink_metadata(p).unwrap().file_type()
}

/// Item 7: a device node (or a link to one) where an output file goes was replaced by a
/// regular file. A character device is written through (the node stays), anything else that
/// is not a regular file (a FIFO, a socket, a directory) is refused naming the path.
#[test]
fn output_files_that_are_devices_are_written_through_or_refused() {
    use std::os::unix::fs::FileTypeExt;
    let d = tmp("devout");
    let path = write(&d, "path.csv", "x,y\n0,0\n0.5,0\n1,0.1\n1.5,0.1\n");
    // `--out FILE` a link to /dev/null: written through, the link stays a link.
    let link = d.join("null.csv");
    std::os::unix::fs::symlink("/dev/null", &link).unwrap();
    let (code, _, err) = agv(&["smooth", "--path", &path, "--out", link.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(file_type(&link).is_symlink(), "the link was replaced");
    assert!(file_type(Path::new("/dev/null")).is_char_device());
    // A copy of /dev/null made with mknod inside an output directory (root only).
    let plan = d.join("plan");
    std::fs::create_dir_all(&plan).unwrap();
    let node = plan.join("original.csv");
    let made = std::process::Command::new("mknod")
        .arg(&node)
        .args(["c", "1", "3"])
        .status()
        .is_ok_and(|s| s.success());
    // A link to the program's own standard output (a pipe here: refused, never replaced).
    let own = plan.join("trajectory.csv");
    std::os::unix::fs::symlink("/proc/self/fd/1", &own).unwrap();
    let args = [
        "plan",
        "--map",
        "builtin",
        "--start",
        "1,1,0",
        "--goal",
        "3,1,0",
        "--out",
        plan.to_str().unwrap(),
    ];
    let (code, _, err) = agv(&args);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("trajectory.csv") && err.contains("not a regular file"),
        "{err}"
    );
    assert!(file_type(&own).is_symlink(), "the link was replaced");
    if made {
        assert!(
            file_type(&node).is_char_device(),
            "the device node was replaced"
        );
    }
    // Without the link the plan is written, through the device node.
    std::fs::remove_file(&own).unwrap();
    let (code, _, err) = agv(&args);
    assert_eq!(code, 0, "{err}");
    if made {
        assert!(
            file_type(&node).is_char_device(),
            "the device node was replaced"
        );
    }
    assert!(file_type(&own).is_file());
    // A FIFO where an output goes: refused at once (opening it to write would block).
    let fifo = d.join("fifo.csv");
    if mkfifo(&fifo) {
        let (code, err) = agv_within(
            &[
                os("smooth"),
                os("--path"),
                os(&path),
                os("--out"),
                fifo.as_os_str(),
            ],
            20,
        );
        assert_eq!(code, 2, "{err}");
        assert!(
            err.contains("fifo.csv") && err.contains("not a regular file"),
            "{err}"
        );
        assert!(file_type(&fifo).is_fifo(), "the FIFO was replaced");
    }
    // `--out DIR` a device: not a directory.
    refused(
        &[
            "plan",
            "--map",
            "builtin",
            "--start",
            "1,1,0",
            "--goal",
            "3,1,0",
            "--out",
            "/dev/null",
        ],
        &["--out /dev/null", "not a directory"],
    );
    std::fs::remove_dir_all(&d).ok();
}

/// Item 8: `agv plan` wrote each waypoint twice (the end of one leg and the start of the
/// next), and `agv smooth --path` refused that file ("waypoints 322 and 323 coincide").
#[test]
fn smooth_takes_the_path_plan_writes() {
    let d = tmp("own");
    let plan = d.join("p");
    let (code, _, err) = agv(&[
        "plan",
        "--map",
        "builtin",
        "--start",
        "1,1,0",
        "--waypoint",
        "17,5.8,0",
        "--goal",
        "1,10.8,1.57",
        "--out",
        plan.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let original = plan.join("original.csv");
    let text = std::fs::read_to_string(&original).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    for (i, w) in lines.windows(2).enumerate() {
        assert_ne!(
            w[0],
            w[1],
            "original.csv lines {} and {} repeat",
            i + 1,
            i + 2
        );
    }
    let out = d.join("smoothed.csv");
    let (code, _, err) = agv(&[
        "smooth",
        "--path",
        original.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    // A path with a point repeated (as files written before the fix hold) is read too.
    let repeated = write(
        &d,
        "repeated.csv",
        "x,y\n0,0\n0.5,0\n0.5,0\n1,0.1\n1,0.1\n1.5,0.1\n",
    );
    let (code, out, err) = agv(&[
        "smooth",
        "--path",
        &repeated,
        "--out",
        d.join("r.csv").to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("\"waypoints\": 4"), "{out}");
    std::fs::remove_dir_all(&d).ok();
}

/// Item 9: a map YAML starting with a UTF-8 byte-order mark "lacks the required key `image`".
#[test]
fn a_map_yaml_with_a_byte_order_mark_is_read() {
    let d = tmp("bom");
    let yaml = free_map(&d, "\u{feff}");
    let (code, _, err) = agv(&[
        "plan",
        "--map",
        yaml.to_str().unwrap(),
        "--start",
        "0.5,0.5,0",
        "--goal",
        "1.5,1.5,0",
        "--radius",
        "0.1",
        "--out",
        d.join("out").to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    std::fs::remove_dir_all(&d).ok();
}

/// Item 10: a file name that is not UTF-8 was refused by the argument parser ("invalid UTF-8
/// was detected in one or more arguments", naming no flag) for `--map` and `--scenario`.
#[test]
fn file_names_that_are_not_utf8_are_taken_as_paths() {
    use std::os::unix::ffi::OsStrExt;
    let d = tmp("latin1");
    free_map(&d, "");
    let name = |s: &[u8]| d.join(std::ffi::OsStr::from_bytes(s));
    let map = name(b"map-\xe9.yaml");
    std::fs::copy(d.join("free.yaml"), &map).unwrap();
    let out = d.join("out");
    let (code, err) = agv_within(
        &[
            os("plan"),
            os("--map"),
            map.as_os_str(),
            os("--start"),
            os("0.5,0.5,0"),
            os("--goal"),
            os("1.5,1.5,0"),
            os("--radius"),
            os("0.1"),
            os("--out"),
            out.as_os_str(),
        ],
        120,
    );
    assert_eq!(code, 0, "{err}");
    let path = name(b"path-\xe9.csv");
    std::fs::write(&path, "x,y\n0.5,0.5\n1,0.6\n1.5,0.5\n").unwrap();
    let smoothed = out.join("s.csv");
    let (code, err) = agv_within(
        &[
            os("smooth"),
            os("--path"),
            path.as_os_str(),
            os("--map"),
            map.as_os_str(),
            os("--radius"),
            os("0.1"),
            os("--out"),
            smoothed.as_os_str(),
        ],
        120,
    );
    assert_eq!(code, 0, "{err}");
    // A scenario file of that kind of name is read (and its error names the file).
    let scenario = name(b"bad-\xe9.toml");
    std::fs::write(&scenario, "this is not [toml").unwrap();
    for sub in ["simulate", "faults", "sweep"] {
        let (code, err) = agv_within(
            &[
                os(sub),
                os("--scenario"),
                scenario.as_os_str(),
                os("--out"),
                out.as_os_str(),
            ],
            60,
        );
        assert_eq!(code, 2, "{sub}: {err}");
        assert!(!err.contains("invalid UTF-8"), "{sub}: {err}");
        assert!(
            err.contains("--scenario") && err.contains("bad-"),
            "{sub}: {err}"
        );
    }
    std::fs::remove_dir_all(&d).ok();
}

/// Item 13: a misspelt key of an NMPC problem (`v_mx`) was ignored; `agv dynamics --study`
/// ignored `--out`.
#[test]
fn unknown_nmpc_keys_and_ignored_flags_are_refused() {
    let d = tmp("keys");
    let p = write(&d, "vmx.json", &nmpc_problem(r#", "v_mx": 0.5"#));
    refused(&["nmpc", "--problem", &p], &["key `v_mx`", "unknown"]);
    refused(
        &[
            "dynamics",
            "--study",
            "--out",
            d.join("o").to_str().unwrap(),
        ],
        &["--out", "--study"],
    );
    assert!(!d.join("o").exists());
    std::fs::remove_dir_all(&d).ok();
}

/// Item 15: `u_prev = [1e300, 1e300]` exited 0 with `numerical_error`: every number of an
/// NMPC problem has a stated range (README), and one outside it is bad input naming the key.
#[test]
fn nmpc_numbers_outside_their_range_are_refused() {
    let d = tmp("ranges");
    for (i, (extra, key)) in [
        (r#", "u_prev": [1e300, 1e300]"#, "key `u_prev[0]`"),
        (r#", "u_prev": [0, -2000]"#, "key `u_prev[1]`"),
        (r#", "Q": [1, 1e300, 1]"#, "key `Q[1]`"),
        (r#", "R": [[1, 0], [0, 1e9]]"#, "key `R[1][1]`"),
        (r#", "S": [-1, 1]"#, "key `S[0]`"),
    ]
    .into_iter()
    .enumerate()
    {
        let p = write(&d, &format!("p{i}.json"), &nmpc_problem(extra));
        refused(&["nmpc", "--problem", &p], &[key, "allowed"]);
    }
    for (i, (from, to, key)) in [
        (
            "\"z0\": [0.01, 0, 0]",
            "\"z0\": [1e300, 0, 0]",
            "key `z0[0]`",
        ),
        ("\"z0\": [0.01, 0, 0]", "\"z0\": [0, 0, 1e6]", "key `z0[2]`"),
        ("[0.04, 0, 0]", "[0.04, -1e12, 0]", "key `r[2][1]`"),
        (
            "\"u_ref\": [0.4, 0.0]",
            "\"u_ref\": [0.4, 1e300]",
            "key `u_ref[1]`",
        ),
        ("\"dt\": 0.05", "\"dt\": 1e300", "key `dt`"),
    ]
    .into_iter()
    .enumerate()
    {
        let text = nmpc_problem("").replace(from, to);
        assert_ne!(text, nmpc_problem(""));
        let p = write(&d, &format!("q{i}.json"), &text);
        refused(&["nmpc", "--problem", &p], &[key, "allowed"]);
    }
    std::fs::remove_dir_all(&d).ok();
}

/// Item 11: `torque_saturation` at `fraction=0` collided in every load (reported
/// `protective_stop`), `payload_step` at 500 kg ended `failed`: values the vehicle is not
/// specified for are refused, naming the key and its range.
#[test]
fn faults_the_vehicle_is_not_specified_for_are_refused() {
    let d = tmp("spec");
    let o = d.join("o");
    let o = o.to_str().unwrap();
    for (fault, names) in [
        (
            "torque_saturation@5,fraction=0",
            &["fraction = 0", "0.25 <= fraction <= 1"],
        ),
        (
            "torque_saturation@5,fraction=0.2",
            &["fraction = 0.2", "0.25 <= fraction <= 1"],
        ),
        ("payload_step@5,kg=500", &["kg = 500", "0 <= kg <= 90"]),
        ("payload_step@5,kg=91", &["kg = 91", "0 <= kg <= 90"]),
    ] {
        refused(&["faults", "--fault", fault, "--out", o], names);
        refused(&["simulate", "--fault", fault, "--out", o], names);
    }
    std::fs::remove_dir_all(&d).ok();
}
