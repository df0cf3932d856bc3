//! The messages of a recording that do not change tick by tick, and the small conversions
//! (poses, colours, times) every topic shares.

use agv_controllers::planning::route::PlannedRoute;
use agv_controllers::planning::smoothing::corridor_box;
use foxglove::messages::{
    line_primitive, packed_element_field::NumericType, Color, CubePrimitive, Grid, LinePrimitive,
    PackedElementField, Point3, Pose, PosesInFrame, Quaternion, SceneEntity, SceneUpdate,
    Timestamp, Vector2, Vector3,
};

/// The fixed frame of the map.
pub const MAP: &str = "map";
/// The odometry frame (here the map's: the simulation has no drift).
pub const ODOM: &str = "odom";
/// The vehicle's frame.
pub const BASE: &str = "base_link";

/// A timestamp `ns` after the run's start (the epoch of a recording is the run's start).
pub fn stamp(ns: u64) -> Option<Timestamp> {
    Some(Timestamp::new(
        (ns / 1_000_000_000) as u32,
        (ns % 1_000_000_000) as u32,
    ))
}

/// The planar pose `[x, y, theta]` in 3D.
pub fn pose(p: [f64; 3]) -> Pose {
    let h = 0.5 * p[2];
    Pose {
        position: Some(Vector3 {
            x: p[0],
            y: p[1],
            z: 0.0,
        }),
        orientation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: h.sin(),
            w: h.cos(),
        }),
    }
}

fn color(r: f64, g: f64, b: f64, a: f64) -> Option<Color> {
    Some(Color { r, g, b, a })
}

fn point(x: f64, y: f64) -> Point3 {
    Point3 { x, y, z: 0.0 }
}

/// A line strip of `points` in the map.
fn strip(points: Vec<Point3>, thickness: f64, c: Option<Color>) -> LinePrimitive {
    LinePrimitive {
        r#type: line_primitive::Type::LineStrip as i32,
        pose: Some(pose([0.0; 3])),
        thickness,
        scale_invariant: false,
        points,
        color: c,
        ..Default::default()
    }
}

/// A scene of one entity `id` in `frame`.
pub fn scene(id: &str, frame: &str, ns: u64, entity: SceneEntity) -> SceneUpdate {
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![SceneEntity {
            timestamp: stamp(ns),
            frame_id: frame.to_string(),
            id: id.to_string(),
            ..entity
        }],
    }
}

/// The map as a grid in the map frame, two `uint8` fields per cell: `occupancy` (0 free, 100
/// occupied, 255 unknown, as the map file says) and `cost` (0 free, 50 in the planner's
/// inflation band, 100 occupied), rows from the bottom.
pub fn map_grid(plan: &PlannedRoute) -> Grid {
    let g = &plan.map;
    let blocked = plan.grid.blocked();
    let mut data = Vec::with_capacity(2 * g.data().len());
    for (i, &v) in g.data().iter().enumerate() {
        let occ = match v {
            v if v < 0 => 255u8,
            v if v >= 50 => 100,
            _ => 0,
        };
        let cost = match (occ, blocked.get(i).copied().unwrap_or(false)) {
            (100, _) => 100u8,
            (_, true) => 50,
            _ => 0,
        };
        data.extend_from_slice(&[occ, cost]);
    }
    let o = g.origin();
    let field = |name: &str, offset| PackedElementField {
        name: name.to_string(),
        offset,
        r#type: NumericType::Uint8 as i32,
    };
    Grid {
        timestamp: stamp(0),
        frame_id: MAP.to_string(),
        pose: Some(pose([o.x, o.y, o.theta])),
        column_count: g.width() as u32,
        cell_size: Some(Vector2 {
            x: g.resolution_m(),
            y: g.resolution_m(),
        }),
        row_stride: 2 * g.width() as u32,
        cell_stride: 2,
        fields: vec![field("occupancy", 0), field("cost", 1)],
        data: data.into(),
    }
}

/// The raw A* legs, one line strip each.
pub fn astar_path(plan: &PlannedRoute) -> SceneUpdate {
    let lines = plan
        .legs
        .iter()
        .map(|l| {
            let pts = l.points.iter().map(|p| point(p[0], p[1])).collect();
            strip(pts, 0.03, color(0.6, 0.6, 0.6, 1.0))
        })
        .collect();
    scene(
        "astar_path",
        MAP,
        0,
        SceneEntity {
            lines,
            ..Default::default()
        },
    )
}

/// The smoothed path (Algorithm 1's states), one line strip.
pub fn smoothed_path(plan: &PlannedRoute) -> SceneUpdate {
    let pts = plan.smoothed.iter().map(|s| point(s[0], s[1])).collect();
    scene(
        "smoothed_path",
        MAP,
        0,
        SceneEntity {
            lines: vec![strip(pts, 0.04, color(0.1, 0.5, 1.0, 1.0))],
            ..Default::default()
        },
    )
}

/// The corridors of the smoothing: the free box grown from each A* waypoint on the planning
/// grid ([`corridor_box`], with the route's `corridor_max_half_m`), as closed outlines.
pub fn corridors(plan: &PlannedRoute) -> SceneUpdate {
    let half = plan.settings.smoothing.corridor_max_half_m;
    let lines = plan
        .legs
        .iter()
        .flat_map(|l| l.points.iter())
        .filter_map(|p| corridor_box(&plan.grid, p[0], p[1], half))
        .map(|[x0, x1, y0, y1]| {
            let pts = vec![
                point(x0, y0),
                point(x1, y0),
                point(x1, y1),
                point(x0, y1),
                point(x0, y0),
            ];
            strip(pts, 0.01, color(0.2, 0.8, 0.2, 0.4))
        })
        .collect();
    scene(
        "corridors",
        MAP,
        0,
        SceneEntity {
            lines,
            ..Default::default()
        },
    )
}

/// The timed reference the hierarchy tracks, every sample's pose.
pub fn reference(tr: &agv_controllers::planning::velocity::Trajectory) -> PosesInFrame {
    PosesInFrame {
        timestamp: stamp(0),
        frame_id: MAP.to_string(),
        poses: tr.samples().iter().map(|s| pose(s.pose())).collect(),
    }
}

/// The vehicle's footprint, a circle of `radius_m` locked to base_link, with a heading tick.
pub fn footprint(radius_m: f64) -> SceneUpdate {
    let n = 48;
    let pts = (0..=n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            point(radius_m * a.cos(), radius_m * a.sin())
        })
        .collect();
    let heading = vec![point(0.0, 0.0), point(radius_m, 0.0)];
    scene(
        "footprint",
        BASE,
        0,
        SceneEntity {
            frame_locked: true,
            lines: vec![
                strip(pts, 0.02, color(1.0, 0.6, 0.0, 1.0)),
                strip(heading, 0.02, color(1.0, 0.6, 0.0, 1.0)),
            ],
            ..Default::default()
        },
    )
}

/// The sensed obstacles as cubes (0.3 m tall), `[x_min, y_min, x_max, y_max]` each.
pub fn obstacles(ns: u64, boxes: &[[f64; 4]]) -> SceneUpdate {
    let cubes = boxes
        .iter()
        .map(|b| CubePrimitive {
            pose: Some(pose([0.5 * (b[0] + b[2]), 0.5 * (b[1] + b[3]), 0.0])),
            size: Some(Vector3 {
                x: b[2] - b[0],
                y: b[3] - b[1],
                z: 0.3,
            }),
            color: color(0.9, 0.1, 0.1, 0.8),
        })
        .collect();
    scene(
        "obstacles",
        MAP,
        ns,
        SceneEntity {
            cubes,
            ..Default::default()
        },
    )
}
