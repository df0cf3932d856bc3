//! MCAP recordings (README "Recordings for Foxglove"): each run in its own file under
//! `--jobs 2`, and a recording that cannot be written is exit 2 naming it.

use super::{agv, temp_dir};
use std::collections::BTreeMap;
use std::path::Path;

/// A recording read back: per topic the log times, the `agv` metadata, the log lines.
struct Read {
    times: BTreeMap<String, Vec<u64>>,
    meta: BTreeMap<String, String>,
    logs: Vec<String>,
}

fn read(path: &Path) -> Read {
    let bytes = std::fs::read(path).unwrap();
    let mut times: BTreeMap<String, Vec<u64>> = BTreeMap::new();
    let mut logs = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        times
            .entry(m.channel.topic.clone())
            .or_default()
            .push(m.log_time);
        if m.channel.topic == "/supervisor/log" {
            logs.push(String::from_utf8_lossy(&m.data).into_owned());
        }
    }
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
    let mut meta = BTreeMap::new();
    for idx in &summary.metadata_indexes {
        let m = mcap::read::metadata(&bytes, idx).unwrap();
        if m.name == "agv" {
            meta = m.metadata;
        }
    }
    Read { times, meta, logs }
}

#[test]
fn with_two_jobs_each_recording_holds_only_its_own_run() {
    let out = temp_dir("mcap-jobs");
    let faults = ["dropout@10,for=0.3", "mpc_failure@10,ticks=10"];
    let (code, _, err) = agv(&[
        "faults",
        "--jobs",
        "2",
        "--mcap",
        "on",
        "--fault",
        faults[0],
        "--fault",
        faults[1],
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let mut files: Vec<_> = std::fs::read_dir(out.join("mcap"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    // Two faults x three loads, each its own file, nothing temporary left.
    assert_eq!(files.len(), 6, "{files:?}");
    for f in &files {
        let stem = f.file_stem().unwrap().to_string_lossy().into_owned();
        assert!(!stem.starts_with('.'), "{f:?}");
        let Read { times, meta, logs } = read(f);
        assert_eq!(meta.get("run"), Some(&stem), "{f:?}");
        let kind = if stem.starts_with("dropout") { 0 } else { 1 };
        let fault = meta.get("faults").unwrap();
        assert!(
            fault.starts_with(faults[kind].split('@').next().unwrap()),
            "{f:?}: {fault}"
        );
        // One run: at 20 Hz every log time once, 50 ms apart; at 100 Hz 10 ms apart.
        for (topic, step) in [
            ("/control/command", 50_000_000),
            ("/vehicle/state", 10_000_000),
        ] {
            let t = &times[topic];
            assert!(t.len() > 100, "{f:?} {topic}");
            for (k, w) in t.windows(2).enumerate() {
                assert_eq!(w[1] - w[0], step, "{f:?} {topic} message {k}");
            }
        }
        // The start line names this run, and only this run's fault is logged.
        assert!(
            logs.iter().filter(|l| l.contains("started")).count() == 1,
            "{f:?}"
        );
        assert!(
            logs.iter()
                .any(|l| l.contains(&format!("run {stem} started"))),
            "{f:?}"
        );
        let other = faults[1 - kind].split('@').next().unwrap();
        assert!(
            !logs
                .iter()
                .any(|l| l.contains(&format!("fault injected: {other}"))),
            "{f:?}"
        );
    }
}

#[test]
fn a_recording_that_cannot_be_written_is_exit_2_naming_it() {
    // The folder for the recordings is a file.
    let out = temp_dir("mcap-notdir");
    std::fs::write(out.join("mcap"), "x").unwrap();
    let args = |o: &Path| {
        vec![
            "faults".to_string(),
            "--mcap".into(),
            "on".into(),
            "--fault".into(),
            "dropout@10,for=0.3".into(),
            "--out".into(),
            o.display().to_string(),
        ]
    };
    let a = args(&out);
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    let (code, _, err) = agv(&a);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("mcap"), "{err}");
    // A full disk: the recording's name leads to /dev/full.
    if !Path::new("/dev/full").exists() {
        eprintln!("skipping the full disk: this system has no /dev/full");
        return;
    }
    let out = temp_dir("mcap-full");
    std::fs::create_dir_all(out.join("mcap")).unwrap();
    let dest = out.join("mcap/dropout_0kg_s1.mcap");
    std::os::unix::fs::symlink("/dev/full", &dest).unwrap();
    let a = args(&out);
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    let (code, _, err) = agv(&a);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("dropout_0kg_s1.mcap"), "{err}");
    // No temporary file left beside it.
    for e in std::fs::read_dir(out.join("mcap")).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.contains("partial"), "{name}");
    }
}
