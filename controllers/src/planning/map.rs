//! Occupancy grids from ROS `map_server` files, inflation, distance and collision queries.
//!
//! A map is a `width x height` grid of cells of side `resolution_m`, placed in the world by
//! `origin = (x, y, yaw)`: the pose of the lower-left corner of cell `(col 0, row 0)`. Cell values
//! follow `nav_msgs/OccupancyGrid`: `-1` unknown, `0` free, `100` occupied (`1..=99` only in
//! `scale`/`raw` mode). Row 0 is the bottom row (the last row of the image).
//!
//! # Reading a map (Nav2 `map_io` rules)
//! [`OccupancyGrid::load`] reads the YAML and its image as Nav2's current `nav2_map_server`
//! (`map_io.cpp`, `loadMapYaml` and `loadMapFromFile`) does:
//! * keys: `image` (relative to the YAML's folder unless absolute), `resolution`,
//!   `origin` (exactly 3 numbers), `occupied_thresh`, `free_thresh` and `negate` (an integer,
//!   non-zero meaning true, or a boolean) are required; `mode` (`trinary`, `scale` or `raw`) is
//!   optional and defaults to `trinary`. Other keys are ignored.
//! * each pixel's `shade` in `[0, 1]` is the mean of its R, G and B channels divided by the
//!   channel maximum (a grey pixel: its value over `maxval`); in `trinary` mode an image with
//!   alpha averages the alpha channel (255 = opaque) in as a fourth channel, as Nav2 does.
//! * `occ = 1 - shade` (`negate: 0`) or `occ = shade` (`negate: 1`). For an 8-bit grey image
//!   that is `occ = (255 - p) / 255`.
//! * `trinary`: occupied (100) if `occ > occupied_thresh`, free (0) if `occ < free_thresh`, else
//!   unknown (-1). Both comparisons are strict: a pixel exactly at a threshold is unknown.
//! * `scale`: a pixel that is not fully opaque is unknown; otherwise as `trinary`, except that
//!   values between the thresholds become `rint(100 (occ - free) / (occupied - free))`.
//! * `raw`: the value is `round(255 shade)` (negate does not apply) if it lies in `0..=100`,
//!   else unknown.
//!
//! Beyond Nav2, which accepts any thresholds, the loader rejects non-finite values,
//! thresholds outside `[0, 1]` or `free_thresh >= occupied_thresh` (Nav2's `map_saver`
//! checks), non-positive resolutions and non-finite origins, each with its own [`MapError`].
//!
//! # Planning semantics
//! For planning only cells of value exactly 0 (known free) are traversable: occupied, unknown and
//! the intermediate `scale`/`raw` values all block, and so does everything outside the map.
//! [`OccupancyGrid::inflate`] computes an exact Euclidean distance transform (Felzenszwalb and
//! Huttenlocher's lower envelope of parabolas, with the nearest obstacle of every cell) and
//! blocks every cell whose centre lies within the inflation radius of a blocking cell's centre;
//! [`InflatedGrid`] then answers free-cell, clearance and dense polyline checks.
//!
//! The origin's yaw is honoured (cells are squares rotated by `yaw` in the world), since the
//! transform is cheap and distances are rotation invariant.

mod edt;
#[cfg(feature = "maps")]
mod image;
mod inflated;
#[cfg(feature = "maps")]
mod meta;

use std::path::{Path, PathBuf};

use crate::geometry::Pose;

#[cfg(feature = "maps")]
pub use image::PgmError;
pub use inflated::{Collision, InflatedGrid, PathCheck};
#[cfg(feature = "maps")]
pub use meta::{MapMetadata, MapMode};

/// A grid cell: column (along the grid's x axis) and row (row 0 at the bottom).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Cell {
    /// Column, `0..width`.
    pub col: usize,
    /// Row, `0..height`, 0 at the bottom.
    pub row: usize,
}

impl Cell {
    /// A cell from column and row.
    pub const fn new(col: usize, row: usize) -> Self {
        Self { col, row }
    }
}

/// How many cells of each kind a grid holds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CellCounts {
    /// Value 0.
    pub free: usize,
    /// Value 100.
    pub occupied: usize,
    /// Value -1 (and any other negative value).
    pub unknown: usize,
    /// Values `1..=99` (`scale` / `raw` mode only).
    pub intermediate: usize,
}

/// Why a map could not be read, built or inflated.
#[derive(Debug, thiserror::Error)]
pub enum MapError {
    /// The YAML or image file does not exist.
    #[error("map file not found: {path}")]
    MissingFile {
        /// The file asked for.
        path: PathBuf,
    },
    /// Any other I/O failure.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file asked for.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A file is larger than a map file can be (its reader would hold it whole), or not text.
    #[error(transparent)]
    Read(crate::files::ReadError),
    /// The YAML text does not parse.
    #[error("malformed map YAML: {message}")]
    Yaml {
        /// Parser message with line and column.
        message: String,
    },
    /// The YAML document is not a mapping of keys.
    #[error("map YAML is not a mapping of keys")]
    NotAMapping,
    /// A required key is absent.
    #[error("map YAML lacks the required key `{key}`")]
    MissingKey {
        /// The key.
        key: &'static str,
    },
    /// A key has a value of the wrong type or shape.
    #[error("map YAML key `{key}`: expected {expected}, found {found}")]
    InvalidValue {
        /// The key.
        key: &'static str,
        /// What was expected.
        expected: &'static str,
        /// What was found.
        found: String,
    },
    /// `mode` is none of `trinary`, `scale`, `raw`.
    #[error("unknown map mode `{mode}` (expected trinary, scale or raw)")]
    UnknownMode {
        /// The mode given.
        mode: String,
    },
    /// The resolution is not a finite positive number.
    #[error("map resolution must be finite and positive, found {value}")]
    InvalidResolution {
        /// The resolution given (m per cell).
        value: f64,
    },
    /// The origin has a non-finite component.
    #[error("map origin must be finite, found [{x}, {y}, {yaw}]")]
    InvalidOrigin {
        /// x (m).
        x: f64,
        /// y (m).
        y: f64,
        /// yaw (rad).
        yaw: f64,
    },
    /// The thresholds are not `0 <= free_thresh < occupied_thresh <= 1`.
    #[error("map thresholds must satisfy 0 <= free_thresh < occupied_thresh <= 1, found free_thresh {free}, occupied_thresh {occupied}")]
    InvalidThresholds {
        /// `free_thresh`.
        free: f64,
        /// `occupied_thresh`.
        occupied: f64,
    },
    /// `image` is empty.
    #[error("map YAML key `image` is empty")]
    EmptyImagePath,
    /// The image is neither PGM (P2/P5) nor PNG.
    #[error("unsupported map image format in {path} (expected PGM P2/P5 or PNG)")]
    UnsupportedImage {
        /// The image file.
        path: PathBuf,
    },
    /// The PGM image is malformed.
    #[cfg(feature = "maps")]
    #[error("PGM image {path}: {problem}")]
    Pgm {
        /// The image file.
        path: PathBuf,
        /// What is wrong.
        problem: PgmError,
    },
    /// The PNG image does not decode.
    #[error("PNG image {path}: {message}")]
    Png {
        /// The image file.
        path: PathBuf,
        /// Decoder message.
        message: String,
    },
    /// Width or height is zero, or their product too large.
    #[error("map size {width} x {height} is empty or exceeds {max} cells")]
    InvalidSize {
        /// Columns.
        width: usize,
        /// Rows.
        height: usize,
        /// Largest accepted number of cells.
        max: usize,
    },
    /// The data handed to [`OccupancyGrid::new`] do not have `width * height` cells.
    #[error("map data has {found} cells, expected {expected}")]
    DataLength {
        /// `width * height`.
        expected: usize,
        /// Cells given.
        found: usize,
    },
    /// An inflation radius is negative or not finite.
    #[error("inflation radius must be finite and non-negative, found {value}")]
    InvalidRadius {
        /// The radius given (m).
        value: f64,
    },
}

/// Largest number of cells a map may have (2^24, a 4096 x 4096 grid: 205 m square at 5 cm).
/// Planning on the largest map stays within a minute and 2 GiB (measured in BENCHMARKS.md).
pub const MAX_CELLS: usize = 1 << 24;

/// An occupancy grid (`nav_msgs/OccupancyGrid` values) placed in the world.
#[derive(Clone, Debug, PartialEq)]
pub struct OccupancyGrid {
    width: usize,
    height: usize,
    resolution_m: f64,
    origin: Pose,
    cos_yaw: f64,
    sin_yaw: f64,
    // width * height, row-major, row 0 at the bottom.
    data: Vec<i8>,
}

impl OccupancyGrid {
    /// Value of a known free cell.
    pub const FREE: i8 = 0;
    /// Value of an occupied cell.
    pub const OCCUPIED: i8 = 100;
    /// Value of an unknown cell.
    pub const UNKNOWN: i8 = -1;

    /// A grid from its values (`width * height`, row-major, row 0 at the bottom).
    ///
    /// # Errors
    /// [`MapError::InvalidSize`], [`MapError::DataLength`], [`MapError::InvalidResolution`],
    /// [`MapError::InvalidOrigin`].
    pub fn new(
        width: usize,
        height: usize,
        resolution_m: f64,
        origin: Pose,
        data: Vec<i8>,
    ) -> Result<Self, MapError> {
        check_size(width, height)?;
        if data.len() != width * height {
            return Err(MapError::DataLength {
                expected: width * height,
                found: data.len(),
            });
        }
        if !(resolution_m.is_finite() && resolution_m > 0.0) {
            return Err(MapError::InvalidResolution {
                value: resolution_m,
            });
        }
        if !origin.is_finite() {
            return Err(MapError::InvalidOrigin {
                x: origin.x,
                y: origin.y,
                yaw: origin.theta,
            });
        }
        let (sin_yaw, cos_yaw) = origin.theta.sin_cos();
        Ok(Self {
            width,
            height,
            resolution_m,
            origin,
            cos_yaw,
            sin_yaw,
            data,
        })
    }

    /// [`OccupancyGrid::new`] for arguments known valid (crate constants).
    pub(crate) fn from_parts(
        width: usize,
        height: usize,
        resolution_m: f64,
        origin: Pose,
        data: Vec<i8>,
    ) -> Self {
        debug_assert!(width * height == data.len() && resolution_m > 0.0 && origin.is_finite());
        let (sin_yaw, cos_yaw) = origin.theta.sin_cos();
        Self {
            width,
            height,
            resolution_m,
            origin,
            cos_yaw,
            sin_yaw,
            data,
        }
    }

    /// A grid with every cell set to `value`.
    ///
    /// # Errors
    /// As [`OccupancyGrid::new`].
    pub fn filled(
        width: usize,
        height: usize,
        resolution_m: f64,
        origin: Pose,
        value: i8,
    ) -> Result<Self, MapError> {
        check_size(width, height)?;
        Self::new(
            width,
            height,
            resolution_m,
            origin,
            vec![value; width * height],
        )
    }

    #[cfg(feature = "maps")]
    /// Reads a ROS `map_server` YAML file and its image (PGM P2/P5 or PNG) by the Nav2 rules of
    /// the [module documentation](self).
    ///
    /// # Errors
    /// [`MapError::MissingFile`] / [`MapError::Io`] for either file; the metadata errors of
    /// [`MapMetadata::parse`]; the image errors of [`OccupancyGrid::from_image_bytes`].
    pub fn load(yaml_path: impl AsRef<Path>) -> Result<Self, MapError> {
        let yaml_path = yaml_path.as_ref();
        let text = read_text(yaml_path)?;
        let base = yaml_path.parent().unwrap_or_else(|| Path::new(""));
        Self::from_yaml_str(&text, base)
    }

    #[cfg(feature = "maps")]
    /// Like [`OccupancyGrid::load`] from YAML text, with `image` resolved against `base_dir`.
    ///
    /// # Errors
    /// As [`OccupancyGrid::load`].
    pub fn from_yaml_str(yaml: &str, base_dir: &Path) -> Result<Self, MapError> {
        let meta = MapMetadata::parse(yaml, base_dir)?;
        Self::from_metadata(&meta)
    }

    #[cfg(feature = "maps")]
    /// Reads the image named by `meta` and classifies its pixels.
    ///
    /// # Errors
    /// [`MapError::MissingFile`] / [`MapError::Io`], and those of
    /// [`OccupancyGrid::from_image_bytes`].
    pub fn from_metadata(meta: &MapMetadata) -> Result<Self, MapError> {
        let bytes = read_bytes(&meta.image)?;
        Self::from_image_bytes(meta, &bytes)
    }

    #[cfg(feature = "maps")]
    /// Classifies the pixels of an image file's bytes (PGM or PNG, told apart by their magic
    /// bytes) by `meta`; `meta.image` only names the image in errors.
    ///
    /// # Errors
    /// [`MapError::UnsupportedImage`], [`MapError::Pgm`], [`MapError::Png`],
    /// [`MapError::InvalidSize`], and [`MapMetadata::validate`]'s errors.
    pub fn from_image_bytes(meta: &MapMetadata, bytes: &[u8]) -> Result<Self, MapError> {
        meta.validate()?;
        let raster = image::decode(bytes, &meta.image)?;
        check_size(raster.width, raster.height)?;
        let (w, h) = (raster.width, raster.height);
        let mut data = vec![Self::UNKNOWN; w * h];
        for y in 0..h {
            // Image row y (top first) is grid row h - 1 - y.
            let row = h - 1 - y;
            for x in 0..w {
                data[row * w + x] = meta.classify(raster.pixel(x, y));
            }
        }
        Self::new(w, h, meta.resolution_m, meta.origin, data)
    }

    /// Writes the grid as a Nav2 `map_saver` trinary map: `yaml_path` and, beside it, a P5 PGM
    /// named `image_name` (free 254, occupied 0, unknown 205), with `occupied_thresh: 0.65` and
    /// `free_thresh: 0.196`: Nav2's default 0.25 would read the 205 of unknown cells
    /// (`occ = 0.196`) as free. Values `1..=99` are saved as Nav2's saver does: occupied from 65,
    /// free up to 25, else unknown.
    ///
    /// # Errors
    /// [`MapError::Io`] when a file cannot be written.
    pub fn save(&self, yaml_path: impl AsRef<Path>, image_name: &str) -> Result<(), MapError> {
        let yaml_path = yaml_path.as_ref();
        let dir = yaml_path.parent().unwrap_or_else(|| Path::new(""));
        let image_path = dir.join(image_name);
        std::fs::write(&image_path, self.to_pgm_bytes()).map_err(|source| MapError::Io {
            path: image_path.clone(),
            source,
        })?;
        let o = self.origin;
        let yaml = format!(
            "image: {image_name}\nmode: trinary\nresolution: {}\norigin: [{}, {}, {}]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
            self.resolution_m, o.x, o.y, o.theta
        );
        std::fs::write(yaml_path, yaml).map_err(|source| MapError::Io {
            path: yaml_path.to_path_buf(),
            source,
        })
    }

    /// The grid as a binary PGM (P5) in Nav2 `map_saver` trinary shades (see
    /// [`OccupancyGrid::save`]).
    pub fn to_pgm_bytes(&self) -> Vec<u8> {
        let mut out = format!(
            "P5\n# agv occupancy grid\n{} {}\n255\n",
            self.width, self.height
        )
        .into_bytes();
        out.reserve(self.data.len());
        for y in 0..self.height {
            let row = self.height - 1 - y;
            for &v in &self.data[row * self.width..(row + 1) * self.width] {
                out.push(match v {
                    v if !(0..=100).contains(&v) => 205,
                    v if v >= 65 => 0,
                    v if v <= 25 => 254,
                    _ => 205,
                });
            }
        }
        out
    }

    /// Columns.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Rows.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Cell side (m).
    pub fn resolution_m(&self) -> f64 {
        self.resolution_m
    }

    /// Pose of the lower-left corner of cell (0, 0).
    pub fn origin(&self) -> Pose {
        self.origin
    }

    /// Extent of the grid along its own axes (m): `[width * res, height * res]`.
    pub fn size_m(&self) -> [f64; 2] {
        [
            self.width as f64 * self.resolution_m,
            self.height as f64 * self.resolution_m,
        ]
    }

    /// All values, row-major, row 0 at the bottom.
    pub fn data(&self) -> &[i8] {
        &self.data
    }

    /// Linear index of a cell (`row * width + col`); the cell must be inside the grid.
    pub fn index(&self, cell: Cell) -> usize {
        cell.row * self.width + cell.col
    }

    /// The cell at a linear index.
    pub fn cell_of_index(&self, index: usize) -> Cell {
        Cell::new(index % self.width, index / self.width)
    }

    /// True when the cell lies inside the grid.
    pub fn contains(&self, cell: Cell) -> bool {
        cell.col < self.width && cell.row < self.height
    }

    /// The value of a cell, `None` outside the grid.
    pub fn value(&self, cell: Cell) -> Option<i8> {
        self.contains(cell).then(|| self.data[self.index(cell)])
    }

    /// Sets a cell's value; does nothing outside the grid.
    pub fn set(&mut self, cell: Cell, value: i8) {
        if self.contains(cell) {
            let i = self.index(cell);
            self.data[i] = value;
        }
    }

    /// Sets every cell whose centre lies in the axis-aligned box `[x0, x1] x [y0, y1]` of the
    /// grid's own frame (metres from the origin along the grid axes).
    pub fn fill_box(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, value: i8) {
        let r = self.resolution_m;
        let lo = |a: f64| ((a / r - 0.5).ceil().max(0.0)) as usize;
        let hi = |a: f64, n: usize| (((a / r - 0.5).floor() + 1.0).clamp(0.0, n as f64)) as usize;
        let (c0, c1) = (lo(x0.min(x1)), hi(x0.max(x1), self.width));
        let (r0, r1) = (lo(y0.min(y1)), hi(y0.max(y1), self.height));
        for row in r0..r1 {
            for col in c0..c1 {
                self.data[row * self.width + col] = value;
            }
        }
    }

    /// Sets every cell whose centre lies in the world-frame box `[x0, x1] x [y0, y1]` (m), for
    /// any yaw of the origin: an obstacle seen by the vehicle, marked on its map.
    pub fn fill_world_box(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, value: i8) {
        let (xa, xb, ya, yb) = (x0.min(x1), x0.max(x1), y0.min(y1), y0.max(y1));
        if !(xa.is_finite() && xb.is_finite() && ya.is_finite() && yb.is_finite()) {
            return;
        }
        let corners =
            [[xa, ya], [xa, yb], [xb, ya], [xb, yb]].map(|[x, y]| self.world_to_grid(x, y));
        let span = |i: usize, n: usize| {
            let lo = corners.iter().map(|c| c[i]).fold(f64::INFINITY, f64::min);
            let hi = corners
                .iter()
                .map(|c| c[i])
                .fold(f64::NEG_INFINITY, f64::max);
            (
                lo.floor().clamp(0.0, n as f64) as usize,
                (hi.ceil() + 1.0).clamp(0.0, n as f64) as usize,
            )
        };
        let (c0, c1) = span(0, self.width);
        let (r0, r1) = span(1, self.height);
        for row in r0..r1 {
            for col in c0..c1 {
                let [x, y] = self.cell_center(Cell::new(col, row));
                if (xa..=xb).contains(&x) && (ya..=yb).contains(&y) {
                    self.data[row * self.width + col] = value;
                }
            }
        }
    }

    /// True for values a planner may drive through: exactly [`OccupancyGrid::FREE`].
    pub const fn is_traversable_value(value: i8) -> bool {
        value == Self::FREE
    }

    /// True when the cell is inside the grid and known free.
    pub fn is_traversable(&self, cell: Cell) -> bool {
        self.value(cell).is_some_and(Self::is_traversable_value)
    }

    /// World point to continuous grid coordinates (in cells, along the grid axes): the cell
    /// `(col, row)` spans `[col, col + 1) x [row, row + 1)`.
    pub fn world_to_grid(&self, x: f64, y: f64) -> [f64; 2] {
        let (dx, dy) = (x - self.origin.x, y - self.origin.y);
        let lx = self.cos_yaw * dx + self.sin_yaw * dy;
        let ly = -self.sin_yaw * dx + self.cos_yaw * dy;
        [lx / self.resolution_m, ly / self.resolution_m]
    }

    /// Continuous grid coordinates (cells) to a world point.
    pub fn grid_to_world(&self, gx: f64, gy: f64) -> [f64; 2] {
        let (lx, ly) = (gx * self.resolution_m, gy * self.resolution_m);
        [
            self.origin.x + self.cos_yaw * lx - self.sin_yaw * ly,
            self.origin.y + self.sin_yaw * lx + self.cos_yaw * ly,
        ]
    }

    /// The cell holding a world point, `None` outside the grid or for a non-finite point.
    pub fn world_to_cell(&self, x: f64, y: f64) -> Option<Cell> {
        let [gx, gy] = self.world_to_grid(x, y);
        if !(gx.is_finite() && gy.is_finite()) || gx < 0.0 || gy < 0.0 {
            return None;
        }
        let (col, row) = (gx.floor(), gy.floor());
        (col < self.width as f64 && row < self.height as f64)
            .then(|| Cell::new(col as usize, row as usize))
    }

    /// World position of a cell's centre.
    pub fn cell_center(&self, cell: Cell) -> [f64; 2] {
        self.grid_to_world(cell.col as f64 + 0.5, cell.row as f64 + 0.5)
    }

    /// How many cells of each kind the grid holds.
    pub fn counts(&self) -> CellCounts {
        let mut c = CellCounts::default();
        for &v in &self.data {
            match v {
                0 => c.free += 1,
                100 => c.occupied += 1,
                v if v < 0 => c.unknown += 1,
                _ => c.intermediate += 1,
            }
        }
        c
    }

    /// Fraction of cells that are known free.
    pub fn free_fraction(&self) -> f64 {
        self.counts().free as f64 / self.data.len() as f64
    }

    /// Inflates the blocking cells (everything but known free, and the outside of the map) by
    /// `radius_m`: a cell is blocked when its centre lies within `radius_m` (inclusive) of the
    /// centre of a blocking cell. Pass the robot's radius plus a margin; since an obstacle cell
    /// extends up to `resolution / sqrt(2)` from its centre, a margin of at least that keeps the
    /// robot's disc off the obstacle's square.
    ///
    /// # Errors
    /// [`MapError::InvalidRadius`] for a negative or non-finite radius.
    ///
    /// # Allocation
    /// About 11 bytes a cell are kept (a copy of the grid, squared distances, nearest obstacles,
    /// blocked flags) and 13 more are used during the transform.
    pub fn inflate(&self, radius_m: f64) -> Result<InflatedGrid, MapError> {
        if !(radius_m.is_finite() && radius_m >= 0.0) {
            return Err(MapError::InvalidRadius { value: radius_m });
        }
        Ok(InflatedGrid::build(self.clone(), radius_m))
    }
}

fn check_size(width: usize, height: usize) -> Result<(), MapError> {
    if width == 0 || height == 0 || width.checked_mul(height).is_none_or(|n| n > MAX_CELLS) {
        return Err(MapError::InvalidSize {
            width,
            height,
            max: MAX_CELLS,
        });
    }
    Ok(())
}

#[cfg(feature = "maps")]
fn io_error(path: &Path, source: std::io::Error) -> MapError {
    if source.kind() == std::io::ErrorKind::NotFound {
        MapError::MissingFile {
            path: path.to_path_buf(),
        }
    } else {
        MapError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// Largest map image read (bytes): a P2 PGM of [`MAX_CELLS`] cells at four bytes a pixel.
pub const MAX_IMAGE_BYTES: u64 = 4 * MAX_CELLS as u64 + 4096;

/// Largest map YAML file read (bytes): a ROS map's YAML is a few hundred bytes.
pub const MAX_YAML_BYTES: u64 = 1 << 20;

#[cfg(feature = "maps")]
fn read_error(e: crate::files::ReadError) -> MapError {
    use crate::files::ReadError;
    match e {
        ReadError::Io { path, source } => io_error(&path, source),
        e => MapError::Read(e),
    }
}

#[cfg(feature = "maps")]
fn read_bytes(path: &Path) -> Result<Vec<u8>, MapError> {
    crate::files::read_bounded(path, MAX_IMAGE_BYTES, "map image").map_err(read_error)
}

#[cfg(feature = "maps")]
fn read_text(path: &Path) -> Result<String, MapError> {
    crate::files::read_text_bounded(path, MAX_YAML_BYTES, "map YAML file").map_err(read_error)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(w: usize, h: usize, yaw: f64) -> OccupancyGrid {
        OccupancyGrid::filled(w, h, 0.05, Pose::new(1.0, -2.0, yaw), 0).unwrap()
    }

    #[test]
    fn world_cell_round_trip_with_yaw() {
        for yaw in [0.0, 0.3, -2.0, std::f64::consts::PI] {
            let g = grid(40, 30, yaw);
            for (c, r) in [(0, 0), (39, 29), (17, 5)] {
                let p = g.cell_center(Cell::new(c, r));
                assert_eq!(
                    g.world_to_cell(p[0], p[1]),
                    Some(Cell::new(c, r)),
                    "yaw {yaw}"
                );
            }
            let o = g.grid_to_world(-0.01, 0.5);
            assert_eq!(g.world_to_cell(o[0], o[1]), None);
            let o = g.grid_to_world(40.001, 0.5);
            assert_eq!(g.world_to_cell(o[0], o[1]), None);
        }
        let g = grid(4, 4, 0.0);
        assert_eq!(g.world_to_cell(1.0, -2.0), Some(Cell::new(0, 0)));
        assert_eq!(g.world_to_cell(f64::NAN, 0.0), None);
        // The corner of cell (0, 0) is the origin; yaw turns the grid about it.
        let g = grid(4, 4, std::f64::consts::FRAC_PI_2);
        let c = g.cell_center(Cell::new(0, 0));
        assert!((c[0] - (1.0 - 0.025)).abs() < 1e-12 && (c[1] - (-2.0 + 0.025)).abs() < 1e-12);
    }

    #[test]
    fn constructor_errors() {
        let o = Pose::default();
        assert!(matches!(
            OccupancyGrid::new(2, 2, 0.05, o, vec![0; 3]),
            Err(MapError::DataLength {
                expected: 4,
                found: 3
            })
        ));
        assert!(matches!(
            OccupancyGrid::new(0, 2, 0.05, o, vec![]),
            Err(MapError::InvalidSize { .. })
        ));
        assert!(matches!(
            OccupancyGrid::new(1, 1, f64::NAN, o, vec![0]),
            Err(MapError::InvalidResolution { .. })
        ));
        assert!(matches!(
            OccupancyGrid::new(1, 1, 0.1, Pose::new(0.0, f64::INFINITY, 0.0), vec![0]),
            Err(MapError::InvalidOrigin { .. })
        ));
        assert!(matches!(
            grid(2, 2, 0.0).inflate(-1.0),
            Err(MapError::InvalidRadius { .. })
        ));
    }

    #[test]
    fn fill_box_and_counts() {
        let mut g = grid(20, 10, 0.0);
        g.fill_box(0.1, 0.1, 0.3, 0.2, OccupancyGrid::OCCUPIED);
        // Centres 0.125, 0.175, 0.225, 0.275 in x; 0.125, 0.175 in y.
        assert_eq!(g.counts().occupied, 8);
        g.set(Cell::new(0, 0), -1);
        g.set(Cell::new(1, 0), 50);
        let c = g.counts();
        assert_eq!((c.unknown, c.intermediate, c.free), (1, 1, 200 - 10));
    }

    #[cfg(feature = "maps")]
    #[test]
    fn pgm_round_trip_keeps_trinary_values() {
        let mut g = grid(7, 5, 0.0);
        g.set(Cell::new(1, 1), 100);
        g.set(Cell::new(2, 4), -1);
        let bytes = g.to_pgm_bytes();
        let meta = MapMetadata {
            image: "mem.pgm".into(),
            resolution_m: 0.05,
            origin: g.origin(),
            negate: false,
            occupied_thresh: 0.65,
            free_thresh: 0.196,
            mode: MapMode::Trinary,
        };
        let back = OccupancyGrid::from_image_bytes(&meta, &bytes).unwrap();
        assert_eq!(back, g);
    }

    #[cfg(feature = "maps")]
    #[test]
    fn loads_png_maps_end_to_end() {
        let dir = std::env::temp_dir().join(format!("agv-map-png-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut bytes = Vec::new();
        {
            // 3 x 1 RGBA: black opaque, white opaque, white fully transparent.
            let mut enc = png::Encoder::new(&mut bytes, 3, 1);
            enc.set_color(png::ColorType::Rgba);
            enc.set_depth(png::BitDepth::Eight);
            let mut w = enc.write_header().unwrap();
            w.write_image_data(&[0, 0, 0, 255, 255, 255, 255, 255, 255, 255, 255, 0])
                .unwrap();
        }
        std::fs::write(dir.join("m.png"), bytes).unwrap();
        let yaml = "image: m.png\nresolution: 0.1\norigin: [1, 2, 0]\nnegate: false\noccupied_thresh: 0.65\nfree_thresh: 0.2\n";
        std::fs::write(dir.join("m.yaml"), yaml).unwrap();
        let g = OccupancyGrid::load(dir.join("m.yaml")).unwrap();
        // Trinary averages alpha in: the transparent white pixel has shade 0.75, occ 0.25.
        assert_eq!(g.data(), &[100, 0, -1]);
        std::fs::write(dir.join("m.yaml"), format!("{yaml}mode: scale\n")).unwrap();
        let g = OccupancyGrid::load(dir.join("m.yaml")).unwrap();
        assert_eq!(g.data(), &[100, 0, -1]);
        std::fs::remove_dir_all(&dir).ok();
    }
}
