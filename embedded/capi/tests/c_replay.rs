//! A C program (`c/replay.c`, built here with the system's `cc` against `agv.h` and the
//! static library) replays the measurements of a Rust run of the paper's scenario (the
//! simulated hierarchy at 0 kg, seed 1, with its noise) through the C ABI and gets the Rust
//! controller's commands bit for bit, at both rates.

use agv_capi::{agv_controller_settings_default, AgvActuation, AgvControllerSettings};
use agv_controllers::control::hierarchy::{HIGH_TICK_S, LOW_TICKS};
use agv_experiments::table1::{plan_paper, ScenarioSettings};
use agv_sim::hierarchy::{Hierarchy, HierarchySettings};
use agv_sim::load::Load;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn bits(x: f64) -> String {
    format!(" {:016x}", x.to_bits())
}

/// The static library this test's build made, beside the test in `target/<profile>/deps`
/// (or uplifted to `target/<profile>` by a `cargo build`).
fn static_library() -> PathBuf {
    let exe = std::env::current_exe().expect("the test's path");
    let deps = exe.parent().expect("target/<profile>/deps");
    let beside = deps.join("libagv_capi.a");
    if beside.is_file() {
        return beside;
    }
    deps.parent().unwrap_or(deps).join("libagv_capi.a")
}

#[test]
fn the_c_program_replays_a_rust_run_bit_for_bit() {
    if Command::new("cc").arg("--version").output().is_err() {
        eprintln!("skipped: no C compiler `cc` on this machine (the C ABI test needs one)");
        return;
    }
    // The C side's default settings are the simulated controller's.
    let settings = HierarchySettings::with(Load::Payload { mass_kg: 0.0 }, 1);
    let mut c_defaults = std::mem::MaybeUninit::<AgvControllerSettings>::uninit();
    // SAFETY: a valid pointer to one settings struct.
    let status = unsafe {
        agv_controller_settings_default(AgvActuation::Torque as u32, c_defaults.as_mut_ptr())
    };
    assert_eq!(status as i32, 0);
    // SAFETY: written by the call that returned Ok.
    let c_defaults = unsafe { c_defaults.assume_init() };
    assert_eq!(c_defaults.to_rust(), Ok(settings.controller));

    // The Rust run, logged: the reference, every measurement given, every command returned.
    let plan = plan_paper(&ScenarioSettings::plain().lag_aware()).expect("the paper's task plans");
    let reference = &plan.mpc_reference;
    let mut h = Hierarchy::new(reference, &settings).expect("valid settings");
    let (mut log, mut expected) = (String::new(), String::new());
    writeln!(log, "reference {}", reference.samples().len()).unwrap();
    for s in reference.samples() {
        let fields = [s.t, s.x, s.y, s.theta, s.s, s.v_ref, s.w_ref];
        writeln!(log, "s{}", fields.map(bits).concat()).unwrap();
    }
    let ticks = ((reference.duration() + 2.0) / HIGH_TICK_S).ceil() as usize;
    for k in 0..ticks {
        let t = k as f64 * HIGH_TICK_S;
        let r = h.tick(t);
        let [x, y, th] = r.measured_pose;
        writeln!(log, "h{} 1", [t, x, y, th, t].map(bits).concat()).unwrap();
        let c = r.command;
        writeln!(
            expected,
            "c{}{} {} {}",
            bits(c.v_mps),
            bits(c.omega_radps),
            c.status as u8,
            u8::from(c.projected)
        )
        .unwrap();
        for j in 0..LOW_TICKS {
            writeln!(log, "l{}", r.measured_velocities[j].map(bits).concat()).unwrap();
            let w = r.wheel_commands[j];
            let numbers = [w.wheels.right, w.wheels.left, w.d_v_hat, w.d_omega_hat];
            writeln!(
                expected,
                "w{} {} {} {}",
                numbers.map(bits).concat(),
                w.actuation as u8,
                w.v_status as u8,
                w.omega_status as u8
            )
            .unwrap();
        }
    }

    // Build the C program against the header and the static library, then replay.
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    let lib = static_library();
    assert!(
        lib.is_file(),
        "{} is missing: cargo builds it with this crate's tests",
        lib.display()
    );
    let dir = std::env::temp_dir().join(format!("agv-capi-replay-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary folder");
    let exe = dir.join("replay");
    let cc = Command::new("cc")
        .args([
            "-std=c11",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
            "-O2",
            "-I",
        ])
        .arg(here)
        .arg(here.join("c/replay.c"))
        .arg(&lib)
        .args(["-lpthread", "-ldl", "-lm", "-o"])
        .arg(&exe)
        .output()
        .expect("cc runs");
    assert!(
        cc.status.success(),
        "cc failed:\n{}",
        String::from_utf8_lossy(&cc.stderr)
    );
    let log_path = dir.join("log");
    std::fs::write(&log_path, &log).expect("the log is written");
    let run = Command::new(&exe)
        .stdin(std::fs::File::open(&log_path).expect("the log"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .output()
        .expect("the C program runs");
    assert!(
        run.status.success(),
        "replay failed: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    let got = String::from_utf8(run.stdout).expect("text");
    let _ = std::fs::remove_dir_all(&dir);
    let (n_got, n_want) = (got.lines().count(), expected.lines().count());
    for (i, (g, w)) in got.lines().zip(expected.lines()).enumerate() {
        assert_eq!(
            g,
            w,
            "line {} of the C program's commands differs from Rust's",
            i + 1
        );
    }
    assert_eq!(
        n_got, n_want,
        "the C program gave {n_got} commands, Rust {n_want}"
    );
    eprintln!(
        "the C program replayed {ticks} high-level and {} low-level steps: every command equal to Rust's, bit for bit",
        ticks * LOW_TICKS
    );
}
