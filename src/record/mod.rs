//! MCAP recordings of hierarchy runs, with Foxglove's schemas (README "Recordings").
//!
//! One [`Recording`] per run, on a [`Context`] of its own: runs recorded in parallel never
//! share a channel or a sink. The file is written under a temporary name and renamed when
//! its footer is written ([`Partial`]); a write that fails (a full disk) is kept by
//! [`Latch`] and reported when the recording is finished, naming the file, and nothing is
//! left at its name. Log times are the simulated time since the run's start, in ns.
//!
//! The topics are listed in [`TOPICS`] (name, schema, rate), which the README copies.

mod run;
mod scene;

pub use run::{observed, path_in, McapSwitch};

use crate::cmd::output::{io_error, Partial};
use crate::cmd::CliError;
use agv_controllers::control::hierarchy::{HIGH_TICK_S, LOW_TICKS};
use agv_controllers::control::supervisor::{SupervisorState, Transition};
use agv_controllers::control::tracker::Tracker as _;
use agv_controllers::planning::route::PlannedRoute;
use agv_controllers::planning::velocity::Trajectory;
use agv_controllers::solvers::UnicycleDual20;
use agv_runtime::solver::SolveInfo;
use agv_runtime::vehicle::Actuation;
use agv_sim::faults::Fault;
use agv_sim::hierarchy::{HierarchySettings, TickReport};
use agv_sim::observe::TickView;

use foxglove::messages::{log, FrameTransform, Grid, Log, PoseInFrame, PosesInFrame, SceneUpdate};
use foxglove::{Channel, Context, McapWriterHandle, PartialMetadata, RawChannel, Schema};
use scene::{stamp, BASE, MAP, ODOM};
use serde_json::json;
use std::collections::BTreeMap;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// Every topic of a recording: name, schema, rate (README "Recordings").
pub const TOPICS: [(&str, &str, &str); 20] = [
    ("/map", "foxglove.Grid", "once"),
    ("/planning/astar_path", "foxglove.SceneUpdate", "once"),
    ("/planning/smoothed_path", "foxglove.SceneUpdate", "once"),
    ("/planning/corridors", "foxglove.SceneUpdate", "once"),
    ("/planning/reference", "foxglove.PosesInFrame", "once"),
    ("/tf_static", "foxglove.FrameTransform", "once"),
    ("/vehicle/footprint", "foxglove.SceneUpdate", "once"),
    (
        "/obstacles",
        "foxglove.SceneUpdate",
        "once, then when one is sensed",
    ),
    ("/tf", "foxglove.FrameTransform", "20 Hz"),
    ("/vehicle/state", "agv.VehicleState", "100 Hz"),
    ("/vehicle/measured_pose", "foxglove.PoseInFrame", "20 Hz"),
    ("/mpc/prediction", "foxglove.PosesInFrame", "20 Hz"),
    ("/mpc/reference_window", "foxglove.PosesInFrame", "20 Hz"),
    ("/mpc/solver", "agv.Solver", "20 Hz"),
    ("/control/command", "agv.Command", "20 Hz"),
    ("/control/wheels", "agv.Wheels", "20 Hz"),
    ("/reso/estimates", "agv.ResoEstimates", "20 Hz"),
    ("/reso/payload", "agv.PayloadEstimate", "20 Hz"),
    ("/tracking/errors", "agv.TrackingErrors", "20 Hz"),
    ("/supervisor/log", "foxglove.Log", "per transition or fault"),
];

/// The JSON topics' fields, for their JSON schemas.
const JSON_FIELDS: [(&str, &[&str]); 7] = [
    (
        "agv.VehicleState",
        &["x_m", "y_m", "theta_rad", "v_mps", "omega_radps"],
    ),
    (
        "agv.Solver",
        &[
            "status",
            "sqp_iterations",
            "qp_iterations",
            "solve_time_us",
            "fallbacks",
        ],
    ),
    ("agv.Command", &["v_mps", "omega_radps"]),
    (
        "agv.Wheels",
        &[
            "input_right",
            "input_left",
            "torque_right_nm",
            "torque_left_nm",
        ],
    ),
    ("agv.ResoEstimates", &["d_v_hat", "d_omega_hat"]),
    (
        "agv.PayloadEstimate",
        &["mass_estimate_kg", "inertia_estimate_kgm2"],
    ),
    (
        "agv.TrackingErrors",
        &["position_m", "along_m", "lateral_m", "heading_rad"],
    ),
];

/// A writer that keeps its first error: the MCAP sink reports a failed write only in a log
/// line, so the recording asks [`Latch`] when it is finished.
struct Latch {
    file: BufWriter<std::fs::File>,
    error: Arc<Mutex<Option<std::io::Error>>>,
}

impl Latch {
    fn keep<T>(&self, r: std::io::Result<T>) -> std::io::Result<T> {
        if let Err(e) = &r {
            let mut slot = self.error.lock().unwrap_or_else(|p| p.into_inner());
            if slot.is_none() {
                *slot = Some(std::io::Error::new(e.kind(), e.to_string()));
            }
        }
        r
    }
}

impl Write for Latch {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let r = self.file.write(buf);
        self.keep(r)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        let r = self.file.flush();
        self.keep(r)
    }
}

impl Seek for Latch {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        let r = self.file.seek(pos);
        self.keep(r)
    }
}

/// What a recording's metadata record says of its run.
pub struct RunInfo<'a> {
    /// The run's name (the file's stem).
    pub name: &'a str,
    /// The scenario.
    pub scenario: &'a str,
    /// The hierarchy's settings.
    pub settings: &'a HierarchySettings,
    /// The faults injected.
    pub faults: &'a [Fault],
}

/// What [`Recording::tick`] records of one tick, copied out of the run ([`TickData::of`]) so
/// that the recording is written on a thread of its own.
pub struct TickData {
    k: usize,
    t: f64,
    report: TickReport,
    /// The reference at the tick's start, `[x, y, theta]`.
    reference: [f64; 3],
    predicted: [f64; 3 * (HORIZON + 1)],
    window: [f64; 3 * HORIZON],
    info: Option<SolveInfo>,
    fallbacks: usize,
    estimate: Option<[f64; 2]>,
    obstacles: Vec<[f64; 4]>,
    transitions: Vec<Transition>,
    latched: bool,
}

impl TickData {
    /// The copy of `v`'s tick.
    ///
    /// # Allocation
    /// Only when obstacles are sensed or the supervisor changed state.
    pub fn of(v: &TickView<'_>) -> Self {
        let c = v.hierarchy.controller();
        let mpc = c.mpc();
        let offset = c.time_offset_s();
        let reference = mpc.trajectory().sample_at(v.t - offset).pose();
        let mut predicted = [f64::NAN; 3 * (HORIZON + 1)];
        let z = mpc.predicted_states();
        let n = z.len().min(predicted.len());
        predicted[..n].copy_from_slice(&z[..n]);
        let mut window = [f64::NAN; 3 * HORIZON];
        let w = mpc.window().0;
        let n = w.len().min(window.len());
        window[..n].copy_from_slice(&w[..n]);
        Self {
            k: v.k,
            t: v.t,
            report: *v.report,
            reference,
            predicted,
            window,
            info: mpc.last_info(),
            fallbacks: mpc.stats().fallbacks,
            estimate: c
                .reso()
                .estimator()
                .map(|e| [e.mass_kg(), e.inertia_kgm2()]),
            obstacles: c
                .collision_monitor()
                .obstacles()
                .iter()
                .map(|b| [b.x_min_m, b.y_min_m, b.x_max_m, b.y_max_m])
                .collect(),
            transitions: c.supervisor().transitions().to_vec(),
            latched: c.supervisor().latched(),
        }
    }
}

struct Channels {
    tf: Channel<FrameTransform>,
    measured: Channel<PoseInFrame>,
    prediction: Channel<PosesInFrame>,
    window: Channel<PosesInFrame>,
    obstacles: Channel<SceneUpdate>,
    log: Channel<Log>,
    state: Arc<RawChannel>,
    solver: Arc<RawChannel>,
    command: Arc<RawChannel>,
    wheels: Arc<RawChannel>,
    reso: Arc<RawChannel>,
    payload: Arc<RawChannel>,
    errors: Arc<RawChannel>,
}

/// One run's MCAP recording; see the [module docs](self).
pub struct Recording {
    dest: PathBuf,
    _context: Arc<Context>,
    writer: McapWriterHandle<Latch>,
    error: Arc<Mutex<Option<std::io::Error>>>,
    ch: Channels,
    faults: Vec<(f64, String)>,
    next_fault: usize,
    sensed: usize,
    voltage: bool,
    buf: String,
    // Last: dropped unfinished, the file is closed before it is removed.
    part: Partial,
}

fn fox(dest: &Path, e: impl std::fmt::Display) -> CliError {
    CliError::Input(format!("cannot write {}: {e}", dest.display()))
}

fn json_channel(ctx: &Arc<Context>, topic: &str, schema: &str) -> Arc<RawChannel> {
    let fields = JSON_FIELDS
        .iter()
        .find(|(n, _)| *n == schema)
        .map_or(&[][..], |(_, f)| *f);
    let props: serde_json::Map<String, serde_json::Value> = fields
        .iter()
        .map(|f| {
            let t = if *f == "status" { "string" } else { "number" };
            (f.to_string(), json!({ "type": t }))
        })
        .collect();
    let text = json!({"title": schema, "type": "object", "properties": props}).to_string();
    ctx.channel_builder(topic)
        .message_encoding("json")
        .schema(Schema::new(schema, "jsonschema", text.into_bytes()))
        .build_raw()
        .expect("the message encoding is set")
}

/// `,"name":value` for each field; a value that is not finite is left out (JSON has no NaN).
fn number_fields(buf: &mut String, fields: &[(&str, f64)]) {
    use std::fmt::Write as _;
    for (name, x) in fields {
        if x.is_finite() {
            // Six decimals, as the CSV logs.
            let _ = write!(buf, ",\"{name}\":{x:.6}");
        }
    }
}

/// One JSON message of number fields `a` then `b` on `ch` at `ns`, formatted into `buf`.
fn send(ch: &RawChannel, buf: &mut String, ns: u64, a: &[(&str, f64)], b: &[(&str, f64)]) {
    buf.clear();
    buf.push('{');
    number_fields(buf, a);
    number_fields(buf, b);
    buf.push('}');
    // `{,"a":1}` -> `{"a":1}`.
    if buf.as_bytes().get(1) == Some(&b',') {
        buf.remove(1);
    }
    ch.log_with_meta(buf.as_bytes(), PartialMetadata::with_log_time(ns));
}

const HORIZON: usize = UnicycleDual20::HORIZON;

/// ns since the run's start of low-level step `j` of tick `k`.
fn tick_ns(k: usize, j: usize) -> u64 {
    let high = (HIGH_TICK_S * 1e9).round() as u64;
    k as u64 * high + j as u64 * high / LOW_TICKS as u64
}

impl Recording {
    /// Starts the recording `dest` of a run of `plan` tracking `reference`: the metadata and
    /// the messages that do not change.
    ///
    /// # Errors
    /// [`CliError::Input`] naming `dest` when it cannot be created.
    pub fn start(
        dest: &Path,
        info: &RunInfo<'_>,
        plan: &PlannedRoute,
        reference: &Trajectory,
    ) -> Result<Self, CliError> {
        let part = Partial::new(dest)?;
        let file = std::fs::File::create(part.path()).map_err(|e| io_error(dest, &e))?;
        let error = Arc::new(Mutex::new(None));
        let latch = Latch {
            file: BufWriter::new(file),
            error: error.clone(),
        };
        let ctx = Context::new();
        // LZ4 on the recording's own thread ([`observed`]): zstd cost the run a third more.
        let options =
            foxglove::McapWriteOptions::new().compression(Some(foxglove::McapCompression::Lz4));
        let writer = ctx
            .mcap_writer_with_options(options)
            .create(latch)
            .map_err(|e| fox(dest, e))?;
        let mut meta = BTreeMap::new();
        meta.insert("run".to_string(), info.name.to_string());
        meta.insert("scenario".to_string(), info.scenario.to_string());
        meta.insert("seed".to_string(), info.settings.seed.to_string());
        meta.insert("settings".to_string(), format!("{:?}", info.settings));
        let faults: Vec<String> = info.faults.iter().map(|f| f.text()).collect();
        meta.insert("faults".to_string(), faults.join(" "));
        meta.insert(
            "program".to_string(),
            format!("agv {}", env!("CARGO_PKG_VERSION")),
        );
        writer
            .write_metadata("agv", meta)
            .map_err(|e| fox(dest, e))?;
        // The once-only topics at time 0.
        ctx.channel_builder("/map")
            .build::<Grid>()
            .log_with_time(&scene::map_grid(plan), 0u64);
        for (topic, msg) in [
            ("/planning/astar_path", scene::astar_path(plan)),
            ("/planning/smoothed_path", scene::smoothed_path(plan)),
            ("/planning/corridors", scene::corridors(plan)),
            (
                "/vehicle/footprint",
                scene::footprint(info.settings.controller.collision.footprint_radius_m),
            ),
        ] {
            ctx.channel_builder(topic)
                .build::<SceneUpdate>()
                .log_with_time(&msg, 0u64);
        }
        ctx.channel_builder("/planning/reference")
            .build::<PosesInFrame>()
            .log_with_time(&scene::reference(reference), 0u64);
        ctx.channel_builder("/tf_static")
            .build::<FrameTransform>()
            .log_with_time(&transform(0, ODOM, [0.0; 3]), 0u64);
        let ch = Channels {
            tf: ctx.channel_builder("/tf").build(),
            measured: ctx.channel_builder("/vehicle/measured_pose").build(),
            prediction: ctx.channel_builder("/mpc/prediction").build(),
            window: ctx.channel_builder("/mpc/reference_window").build(),
            obstacles: ctx.channel_builder("/obstacles").build(),
            log: ctx.channel_builder("/supervisor/log").build(),
            state: json_channel(&ctx, "/vehicle/state", "agv.VehicleState"),
            solver: json_channel(&ctx, "/mpc/solver", "agv.Solver"),
            command: json_channel(&ctx, "/control/command", "agv.Command"),
            wheels: json_channel(&ctx, "/control/wheels", "agv.Wheels"),
            reso: json_channel(&ctx, "/reso/estimates", "agv.ResoEstimates"),
            payload: json_channel(&ctx, "/reso/payload", "agv.PayloadEstimate"),
            errors: json_channel(&ctx, "/tracking/errors", "agv.TrackingErrors"),
        };
        ch.obstacles.log_with_time(&scene::obstacles(0, &[]), 0u64);
        let start = format!(
            "run {} started: {}, seed {}, {} fault(s)",
            info.name,
            info.scenario,
            info.settings.seed,
            info.faults.len()
        );
        ch.log
            .log_with_time(&log_line(0, log::Level::Info, start), 0u64);
        let mut faults: Vec<(f64, String)> =
            info.faults.iter().map(|f| (f.at_s, f.text())).collect();
        faults.sort_by(|a, b| a.0.total_cmp(&b.0));
        Ok(Self {
            dest: dest.to_path_buf(),
            part,
            _context: ctx,
            writer,
            error,
            ch,
            faults,
            next_fault: 0,
            sensed: 0,
            buf: String::with_capacity(256),
            voltage: info.settings.controller.actuation == Actuation::DcMotor,
        })
    }

    /// Records one tick.
    pub fn tick(&mut self, d: &TickData) {
        let k = d.k;
        let out = &d.report;
        let ns = tick_ns(k, 0);
        let ch = &self.ch;
        let buf = &mut self.buf;
        // The true pose at 100 Hz, as the CSV log; the rest at the tick's start, 20 Hz.
        for j in 0..LOW_TICKS {
            let nj = tick_ns(k, j);
            let p = out.poses[j];
            let [vm, w] = out.velocities[j];
            let fields = [("x_m", p[0]), ("y_m", p[1]), ("theta_rad", p[2])];
            send(
                ch.state.as_ref(),
                buf,
                nj,
                &fields,
                &[("v_mps", vm), ("omega_radps", w)],
            );
        }
        let p = out.poses[0];
        ch.tf.log_with_time(&transform(ns, BASE, p), ns);
        let [ur, ul] = out.torques[0];
        let [tr, tl] = out.wheel_torques[0];
        let unit = if self.voltage { "V" } else { "N m" };
        buf.clear();
        buf.push_str("{\"unit\":\"");
        buf.push_str(unit);
        buf.push('"');
        number_fields(buf, &[("input_right", ur), ("input_left", ul)]);
        number_fields(buf, &[("torque_right_nm", tr), ("torque_left_nm", tl)]);
        buf.push('}');
        ch.wheels
            .log_with_meta(buf.as_bytes(), PartialMetadata::with_log_time(ns));
        let [dv, dw] = out.estimates[0];
        send(
            ch.reso.as_ref(),
            buf,
            ns,
            &[("d_v_hat", dv), ("d_omega_hat", dw)],
            &[],
        );
        let r = d.reference;
        let (dx, dy) = (p[0] - r[0], p[1] - r[1]);
        let (s, co) = r[2].sin_cos();
        let dth = (p[2] - r[2] + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        send(
            ch.errors.as_ref(),
            buf,
            ns,
            &[("position_m", dx.hypot(dy)), ("along_m", co * dx + s * dy)],
            &[("lateral_m", -s * dx + co * dy), ("heading_rad", dth)],
        );
        ch.measured.log_with_time(
            &PoseInFrame {
                timestamp: stamp(ns),
                frame_id: MAP.to_string(),
                pose: Some(scene::pose(out.measured_pose)),
            },
            ns,
        );
        let poses = |xs: &[f64]| PosesInFrame {
            timestamp: stamp(ns),
            frame_id: MAP.to_string(),
            poses: xs
                .chunks_exact(3)
                .map(|z| scene::pose([z[0], z[1], z[2]]))
                .collect(),
        };
        ch.prediction.log_with_time(&poses(&d.predicted), ns);
        ch.window.log_with_time(&poses(&d.window), ns);
        let info = d.info;
        buf.clear();
        buf.push_str("{\"status\":\"");
        buf.push_str(info.map_or("none", |i| i.status.as_str()));
        buf.push('"');
        let nan = f64::NAN;
        number_fields(
            buf,
            &[
                ("sqp_iterations", info.map_or(nan, |i| i.iterations as f64)),
                (
                    "qp_iterations",
                    info.map_or(nan, |i| i.qp_iterations as f64),
                ),
                ("solve_time_us", info.map_or(nan, |i| i.solve_time_s * 1e6)),
                ("fallbacks", d.fallbacks as f64),
            ],
        );
        buf.push('}');
        ch.solver
            .log_with_meta(buf.as_bytes(), PartialMetadata::with_log_time(ns));
        let c = [
            ("v_mps", out.command.v_mps),
            ("omega_radps", out.command.omega_radps),
        ];
        send(ch.command.as_ref(), buf, ns, &c, &[]);
        let est = d.estimate.unwrap_or([nan; 2]);
        let e = [
            ("mass_estimate_kg", est[0]),
            ("inertia_estimate_kgm2", est[1]),
        ];
        send(ch.payload.as_ref(), buf, ns, &e, &[]);
        if d.obstacles.len() != self.sensed {
            self.sensed = d.obstacles.len();
            ch.obstacles
                .log_with_time(&scene::obstacles(ns, &d.obstacles), ns);
        }
        while let Some((at, text)) = self.faults.get(self.next_fault) {
            if *at > d.t + 1e-9 {
                break;
            }
            let msg = format!("fault injected: {text}");
            ch.log
                .log_with_time(&log_line(ns, log::Level::Warning, msg), ns);
            self.next_fault += 1;
        }
        for tr in &d.transitions {
            let stop = matches!(tr.to, SupervisorState::Stopping | SupervisorState::Stopped);
            let level = if d.latched && stop {
                log::Level::Error
            } else {
                log::Level::Info
            };
            ch.log
                .log_with_time(&log_line(ns, level, transition_text(tr)), ns);
        }
    }

    /// Writes the footer and renames the file to its name.
    ///
    /// # Errors
    /// [`CliError::Input`] naming the file when a write failed (nothing is left at its name).
    pub fn finish(self) -> Result<(), CliError> {
        let Self {
            dest,
            part,
            writer,
            error,
            ..
        } = self;
        let closed = writer.close().map_err(|e| fox(&dest, e));
        let mut latch = closed?;
        latch.flush().map_err(|e| io_error(&dest, &e))?;
        if let Some(e) = error.lock().unwrap_or_else(|p| p.into_inner()).take() {
            return Err(io_error(&dest, &e));
        }
        drop(latch);
        part.commit()
    }
}

fn transition_text(t: &Transition) -> String {
    format!(
        "supervisor {} -> {} ({}) at {:.2} s",
        t.from.as_str(),
        t.to.as_str(),
        t.reason.as_str(),
        t.t
    )
}

fn log_line(ns: u64, level: log::Level, message: String) -> Log {
    Log {
        timestamp: stamp(ns),
        level: level as i32,
        message,
        name: "supervisor".to_string(),
        file: String::new(),
        line: 0,
    }
}

fn transform(ns: u64, child: &str, p: [f64; 3]) -> FrameTransform {
    let q = scene::pose(p);
    FrameTransform {
        timestamp: stamp(ns),
        parent_frame_id: MAP.to_string(),
        child_frame_id: child.to_string(),
        translation: q.position,
        rotation: q.orientation,
    }
}
