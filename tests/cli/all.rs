//! Every subcommand of `agv` on small inputs: exit codes, the files each writes, and bad input
//! (exit code 2 with a message naming the problem).

use super::{agv, agv_command};
use std::path::{Path, PathBuf};

fn tmp(name: &str) -> PathBuf {
    super::temp_dir(&format!("all-{name}"))
}

fn ok(args: &[&str]) -> String {
    let (code, out, err) = agv(args);
    assert_eq!(code, 0, "{args:?}\nstdout: {out}\nstderr: {err}");
    out
}

fn assert_files(dir: &Path, names: &[&str]) {
    for n in names {
        let p = dir.join(n);
        let len = std::fs::metadata(&p)
            .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
            .len();
        assert!(len > 0, "{} is empty", p.display());
    }
}

/// A PNG's width and height, after decoding it and checking that it is not blank: at least
/// 2 % of its pixels are not white (axes, text, lines).
fn png_size(p: &Path) -> (u32, u32) {
    let file = std::fs::File::open(p).unwrap();
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let px = info.color_type.samples();
    let pixels = &buf[..info.buffer_size()];
    let inked = pixels
        .chunks(px)
        .filter(|c| c.iter().take(3).any(|&b| b < 250))
        .count();
    let total = (info.width * info.height) as usize;
    assert!(
        inked * 50 > total,
        "{}: only {inked} of {total} pixels drawn",
        p.display()
    );
    (info.width, info.height)
}

#[test]
fn help_of_every_subcommand_has_examples() {
    const SUBCOMMANDS: [&str; 9] = [
        "plan",
        "smooth",
        "simulate",
        "dynamics",
        "nmpc",
        "qp",
        "sweep",
        "faults",
        "tune-baselines",
    ];
    for sub in SUBCOMMANDS {
        let out = ok(&[sub, "--help"]);
        assert!(out.contains("Example"), "{sub} --help: {out}");
    }
    let out = ok(&["--help"]);
    for sub in SUBCOMMANDS {
        assert!(out.contains(sub), "agv --help lacks {sub}");
    }
}

#[test]
fn default_run_writes_report_figures_and_logs() {
    let d = tmp("default");
    let out = ok(&["--out", d.to_str().unwrap()]);
    for key in ["Table I", "mpc_mpc", "hierarchy", "RESO"] {
        assert!(out.contains(key), "default run output lacks {key}");
    }
    let stems = [
        "fig03_scenario",
        "fig04_mpc_path",
        "fig05_velocity_profile",
        "fig06_trajectories",
        "fig07_tracking_errors",
        "fig08_reso_vs_pid",
        "fig09_reso_estimates",
        "fig11_experiment_plan",
        "fig12_hierarchy_0kg",
        "fig13_hierarchy_60kg",
        "fig14_payload_errors",
    ];
    let report = std::fs::read_to_string(d.join("report.md")).unwrap();
    for s in stems {
        let png = d.join(format!("{s}.png"));
        let (w, h) = png_size(&png);
        assert!(w >= 600 && h >= 300, "{s}: {w} x {h}");
        let svg = std::fs::read_to_string(d.join(format!("{s}.svg"))).unwrap();
        assert!(svg.starts_with("<svg"), "{s}.svg");
        // Axis descriptions with units are drawn as text.
        assert!(
            svg.contains("(m)") || svg.contains("(s)"),
            "{s}.svg has no unit labels"
        );
        assert!(
            report.contains(&format!("({s}.png)")),
            "report.md lacks {s}"
        );
    }
    assert_files(
        &d,
        &[
            "summary.json",
            "original.csv",
            "trajectory.csv",
            "mpc_pid.csv",
            "astar_mpc.csv",
            "mpc_mpc.csv",
            "hierarchy_0kg.csv",
            "hierarchy_60kg.csv",
            "hierarchy_case2.csv",
            "hierarchy_0kg_motors.csv",
            "reso_case1.csv",
            "pid_case2.csv",
        ],
    );
    let h = std::fs::read_to_string(d.join("hierarchy_0kg_motors.csv")).unwrap();
    assert!(h.starts_with("t,x,y,theta,x_ref,y_ref,theta_ref,v_ref,w_ref,v_cmd,w_cmd,v,w,u_right,u_left,torque_right,torque_left,d_v_hat,d_w_hat\n"));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
    let rows = v["table_i"].as_array().unwrap();
    assert!(rows.len() >= 6);
    // Table I: the tuned baselines reach every goal collision-free, with their ratio to
    // MPC + MPC's e_max; the paper's controllers as written beside them.
    for scheme in ["mpc_pid", "astar_mpc"] {
        let row = |controller: &str| {
            rows.iter()
                .find(|r| r["scheme"] == scheme && r["controller"] == controller)
                .unwrap_or_else(|| panic!("no {controller} row of {scheme}"))
        };
        let t = row("tuned");
        assert_eq!(t["goals_reached"], true, "{t}");
        assert_eq!(t["collision_free"], true, "{t}");
        assert!(t["e_max_over_mpc_mpc"].as_f64().unwrap() > 0.0, "{t}");
        assert!(row("plain")["e_max_over_mpc_mpc"].as_f64().is_some());
    }
    assert!(rows
        .iter()
        .any(|r| r["scheme"] == "mpc_mpc" && r["controller"] == "lag_aware"));
    // No NaN, inf or null in any CSV or JSON written (the PID's missing estimates are empty
    // cells), and no temporary file left.
    for entry in std::fs::read_dir(&d).unwrap() {
        let p = entry.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        assert!(!name.starts_with('.'), "a temporary file is left: {name}");
        if name.ends_with(".csv") || name.ends_with(".json") {
            let text = std::fs::read_to_string(&p).unwrap();
            for bad in ["NaN", "nan", "inf", "null"] {
                assert!(!text.contains(bad), "{name} contains {bad}");
            }
        }
    }
    let pid = std::fs::read_to_string(d.join("pid_case1.csv")).unwrap();
    let row: Vec<&str> = pid.lines().nth(1).unwrap().split(',').collect();
    // d_v_hat, d_w_hat, b0_v, b0_w, mass_hat, inertia_hat are empty; b_v, b_w are not.
    assert!(
        row[9..15].iter().all(|c| c.is_empty()) && !row[15].is_empty(),
        "the PID has no estimates: {row:?}"
    );
    // The hierarchy rows carry the true vehicle's peaks, inside 1.01 times the limits.
    for r in v["table_i"].as_array().unwrap() {
        if r["scheme"] == "hierarchy" {
            assert!(r["max_v"].as_f64().unwrap() <= 1.01 * 0.4, "{r}");
            assert!(r["max_omega"].as_f64().unwrap() <= 1.01 * 0.4, "{r}");
        }
    }
}

#[test]
fn sweep_runs_in_parallel_and_writes_its_table_and_plot() {
    let sweep = |jobs: &str| -> (String, PathBuf) {
        let d = tmp(&format!("sweep{jobs}"));
        let out = ok(&[
            "sweep",
            "--payloads",
            "0,60",
            "--disturbances",
            "0.2",
            "--seeds",
            "1",
            "--jobs",
            jobs,
            "--out",
            d.to_str().unwrap(),
        ]);
        (out, d)
    };
    let (out, d) = sweep("2");
    assert!(out.contains("payload kg"), "{out}");
    assert_files(
        &d,
        &[
            "sweep.csv",
            "summary.json",
            "sweep_error_vs_payload.svg",
            "sweep_error_vs_payload.png",
        ],
    );
    png_size(&d.join("sweep_error_vs_payload.png"));
    let csv = std::fs::read_to_string(d.join("sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    // One thread gives the same runs.
    let (_, d1) = sweep("1");
    assert_eq!(csv, std::fs::read_to_string(d1.join("sweep.csv")).unwrap());
}

#[test]
fn small_runs_of_the_other_subcommands() {
    let d = tmp("small");
    let o = d.to_str().unwrap();
    let plan = ok(&[
        "plan", "--map", "builtin", "--start", "1,1,0", "--goal", "4,1.2,0", "--out", o,
    ]);
    assert!(plan.contains("\"status\""));
    assert_files(&d, &["original.csv", "trajectory.csv"]);
    let path = d.join("path.csv");
    std::fs::write(&path, "x,y\n0,0\n1,0\n2,0.5\n3,1\n").unwrap();
    let smoothed = d.join("smoothed.csv");
    let s = ok(&[
        "smooth",
        "--path",
        path.to_str().unwrap(),
        "--out",
        smoothed.to_str().unwrap(),
    ]);
    assert!(s.contains("objective_sum"));
    assert_files(&d, &["smoothed.csv"]);
    let dy = ok(&["dynamics", "--case", "1"]);
    assert!(dy.contains("\"reso\""));
    // `qp` and `nmpc` on small problem files: cli::engine; `simulate`:
    // cli::simulate and cli::scenarios.
}

/// A 6 m x 6 m map (0.1 m cells) with a closed square wall around its centre.
fn walled_map(dir: &Path) -> PathBuf {
    let n = 60usize;
    let mut pix = vec![254u8; n * n];
    for i in 20..=40 {
        for (r, c) in [(20, i), (40, i), (i, 20), (i, 40)] {
            pix[r * n + c] = 0;
        }
    }
    let mut pgm = format!("P5\n{n} {n}\n255\n").into_bytes();
    pgm.extend_from_slice(&pix);
    std::fs::write(dir.join("walled.pgm"), pgm).unwrap();
    let yaml = dir.join("walled.yaml");
    std::fs::write(
        &yaml,
        "image: walled.pgm\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
    )
    .unwrap();
    yaml
}

#[test]
fn bad_input_exits_2_naming_the_problem() {
    let d = tmp("bad");
    let o = d.to_str().unwrap();
    let walled = walled_map(&d);
    let w = walled.to_str().unwrap();
    std::fs::write(
        d.join("broken.yaml"),
        "image: [unclosed\nresolution: 0.05\n",
    )
    .unwrap();
    std::fs::write(
        d.join("short.pgm"),
        [b"P5\n10 10\n255\n".as_slice(), &[254u8; 50]].concat(),
    )
    .unwrap();
    std::fs::write(
        d.join("short.yaml"),
        "image: short.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
    )
    .unwrap();
    std::fs::write(
        d.join("badhead.pgm"),
        [b"P5\n10 ten\n255\n".as_slice(), &[254u8; 100]].concat(),
    )
    .unwrap();
    std::fs::write(
        d.join("badhead.yaml"),
        "image: badhead.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
    )
    .unwrap();
    let broken = d.join("broken.yaml");
    let short = d.join("short.yaml");
    let badhead = d.join("badhead.yaml");
    let plan = |map: &str, start: &str, goal: &str| -> Vec<String> {
        [
            "plan", "--map", map, "--start", start, "--goal", goal, "--out", o,
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    let cases: Vec<(Vec<String>, &str)> = vec![
        // A missing file.
        (
            plan("/no/such/map.yaml", "1,1,0", "4,1,0"),
            "/no/such/map.yaml",
        ),
        // Malformed YAML.
        (
            plan(broken.to_str().unwrap(), "1,1,0", "4,1,0"),
            "broken.yaml",
        ),
        // A truncated PGM (50 of 100 pixels).
        (
            plan(short.to_str().unwrap(), "0.2,0.2,0", "0.3,0.3,0"),
            "short.pgm",
        ),
        // A mis-sized PGM header.
        (
            plan(badhead.to_str().unwrap(), "0.2,0.2,0", "0.3,0.3,0"),
            "badhead.pgm",
        ),
        // A NaN.
        (plan("builtin", "1,1,NaN", "4,1.2,0"), "finite"),
        // A start inside a wall.
        (plan(w, "2.0,3.0,0", "1,1,0"), "obstacle"),
        // An unreachable goal: the centre of the walled square.
        (plan(w, "1,1,0", "3,3,0"), "unreachable"),
        // Limits that allow no motion.
        (
            [
                plan("builtin", "1,1,0", "4,1.2,0"),
                vec!["--vc".into(), "0".into()],
            ]
            .concat(),
            "--vc",
        ),
        // Sweep ranges.
        (
            ["sweep", "--payloads", "-1", "--out", o]
                .iter()
                .map(|s| s.to_string())
                .collect(),
            "--payloads -1",
        ),
        (
            ["sweep", "--seeds", "0", "--out", o]
                .iter()
                .map(|s| s.to_string())
                .collect(),
            "--seeds 0",
        ),
        (
            ["sweep", "--disturbances", "inf", "--out", o]
                .iter()
                .map(|s| s.to_string())
                .collect(),
            "--disturbances inf",
        ),
        // Resource bounds: a thread count no machine has, more runs than a minute holds.
        (
            ["sweep", "--jobs", "100000", "--out", o]
                .iter()
                .map(|s| s.to_string())
                .collect(),
            "--jobs 100000: out of range, allowed 1 <= jobs <= 256",
        ),
        (
            ["sweep", "--seeds", "1000", "--out", o]
                .iter()
                .map(|s| s.to_string())
                .collect(),
            "= 8000 runs: allowed at most 1000",
        ),
        // The baselines' tuning: an unknown scenario, no threads.
        (
            ["tune-baselines", "--scenario", "nosuch"]
                .iter()
                .map(|s| s.to_string())
                .collect(),
            "--scenario nosuch: unknown",
        ),
        (
            ["tune-baselines", "--jobs", "0"]
                .iter()
                .map(|s| s.to_string())
                .collect(),
            "--jobs",
        ),
    ];
    for (args, needle) in cases {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let (code, out, err) = agv(&a);
        assert_eq!(code, 2, "{a:?}\nstdout: {out}\nstderr: {err}");
        assert!(
            err.to_lowercase().contains(&needle.to_lowercase()),
            "{a:?}: the message should name `{needle}`: {err}"
        );
        assert!(!err.contains("panicked"), "{a:?}: {err}");
    }
}

/// A standard output that cannot be written (`> /dev/full`) ends every subcommand with a
/// message on stderr and exit 2, never a panic (exit 101) or a silent 0; `--help` too.
#[test]
fn a_failed_write_to_stdout_is_exit_2_never_a_panic() {
    let full = std::path::Path::new("/dev/full");
    if !full.exists() {
        eprintln!("skipping: this system has no /dev/full");
        return;
    }
    let dir = super::temp_dir("devfull");
    let qp = dir.join("qp.json");
    std::fs::write(
        &qp,
        r#"{"P": [[2, 0], [0, 1]], "q": [-1, 0.3], "c0": 0, "lb": [-1, -1], "ub": [1, 1], "G": [], "h": []}"#,
    )
    .unwrap();
    let nmpc = dir.join("nmpc.json");
    std::fs::write(
        &nmpc,
        r#"{"z0": [0, 0, 0], "r": [[0, 0, 0], [0.02, 0, 0], [0.04, 0, 0]], "u_ref": [0.4, 0], "dt": 0.05}"#,
    )
    .unwrap();
    let plan_out = dir.join("plan");
    let cases: Vec<Vec<String>> = vec![
        vec!["--help".into()],
        vec!["--version".into()],
        vec!["qp".into(), "--help".into()],
        vec![
            "qp".into(),
            "--problem".into(),
            qp.display().to_string(),
            "--repeats".into(),
            "1".into(),
        ],
        vec![
            "nmpc".into(),
            "--problem".into(),
            nmpc.display().to_string(),
        ],
        vec!["dynamics".into(), "--case".into(), "1".into()],
        vec![
            "plan".into(),
            "--map".into(),
            "builtin".into(),
            "--start".into(),
            "1,1,0".into(),
            "--goal".into(),
            "4,1,0".into(),
            "--out".into(),
            plan_out.display().to_string(),
        ],
    ];
    for args in cases {
        let o = agv_command()
            .args(&args)
            .stdout(std::fs::File::create(full).unwrap())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "agv {args:?}: {err}");
        assert!(err.contains("standard output"), "agv {args:?}: {err}");
        assert!(!err.contains("panicked"), "agv {args:?}: {err}");
    }
}

/// `agv faults`: the named keys per row, the CSVs, and bad faults named with exit 2.
#[test]
fn faults_runs_a_fault_and_names_bad_ones() {
    let out = tmp("faults");
    let (code, stdout, err) = agv(&[
        "faults",
        "--fault",
        "dropout@10,for=2",
        "--jobs",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let rows = v["faults"].as_array().unwrap();
    assert_eq!(rows.len(), 3, "one run per load");
    for r in rows {
        for key in [
            "kind",
            "load",
            "seed",
            "outcome",
            "stop_reason",
            "collisions",
            "nan_count",
            "limit_violations",
            "e_max",
            "min_clearance_m",
            "max_v",
            "max_decel",
            "replans",
            "replan_ms",
        ] {
            assert!(r.get(key).is_some(), "{key} in {r}");
        }
        assert_eq!(r["outcome"], "goal_reached", "{r}");
        assert_eq!(r["stop_reason"], "pose_lost", "{r}");
        assert!(r.get("stop_clearance_m").is_none(), "no obstacle: {r}");
    }
    // The campaign's figure, linked from the report.
    let png = std::fs::read(out.join("faults.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG"), "faults.png");
    assert!(out.join("faults.svg").exists());
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("](faults.png)"), "{report}");
    let events = std::fs::read_to_string(out.join("events.csv")).unwrap();
    assert!(
        events.starts_with("kind,load,seed,t,from,to,reason\n"),
        "{events}"
    );
    assert!(events.contains(",stopping,stopped,pose_lost"), "{events}");
    assert!(out.join("faults.csv").exists() && out.join("report.md").exists());
    // An obstacle: stopped before it with the supervisor, driven into without.
    let run = |extra: &[&str]| {
        let mut args = vec![
            "faults",
            "--fault",
            "obstacle@10",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let (code, stdout, err) = agv(&args);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
        v["faults"].as_array().unwrap().clone()
    };
    for r in run(&[]) {
        assert_eq!(r["outcome"], "goal_reached", "{r}");
        assert_eq!(r["stop_reason"], "obstacle", "{r}");
        assert_eq!(r["collisions"], 0, "{r}");
        assert!(r["stop_clearance_m"].as_f64().unwrap() >= 0.3, "{r}");
        assert_eq!(r["replans"], 1, "{r}");
    }
    for r in run(&["--supervisor", "off"]) {
        assert!(r["collisions"].as_u64().unwrap() > 0, "{r}");
        assert_eq!(r["stop_reason"], "none", "{r}");
    }
    let (code, _, err) = agv(&["faults", "--seeds", "20", "--out", out.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("allowed at most 600"), "{err}");
    for (bad, says) in [
        ("melt@3", "unknown kind"),
        ("dropout@1,for=-1", "allowed 0 < for"),
        ("payload_step@1,kg=1e9", "allowed 0 <= kg <= 500"),
        ("obstacle@1,m=0.2", "allowed 1 <= m"),
        ("mpc_failure@1,ticks=0", "allowed 1 <= ticks"),
    ] {
        let (code, _, err) = agv(&["faults", "--fault", bad, "--out", out.to_str().unwrap()]);
        assert_eq!(code, 2, "{bad}: {err}");
        assert!(err.contains(says), "{bad}: {err}");
    }
}
