//! The map YAML (`map_server` metadata) and the per-pixel classification rules.

use std::path::{Path, PathBuf};

use yaml_rust2::parser::{Event, Parser};
use yaml_rust2::{Yaml, YamlLoader};

use super::image::Pixel;
use super::{MapError, OccupancyGrid, Pose};

/// How pixel shades become cell values (`mode` key).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MapMode {
    /// Occupied, free or unknown by the two thresholds (the default).
    #[default]
    Trinary,
    /// As trinary, with values between the thresholds scaled to `1..=99` and transparent
    /// pixels unknown.
    Scale,
    /// The pixel value itself, `0..=100`, anything else unknown.
    Raw,
}

impl MapMode {
    /// The YAML spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            MapMode::Trinary => "trinary",
            MapMode::Scale => "scale",
            MapMode::Raw => "raw",
        }
    }
}

/// The contents of a `map_server` YAML file.
#[derive(Clone, Debug, PartialEq)]
pub struct MapMetadata {
    /// The image file, resolved against the YAML's folder.
    pub image: PathBuf,
    /// Cell side (m), `resolution`.
    pub resolution_m: f64,
    /// Pose of the lower-left corner of the lower-left pixel, `origin: [x, y, yaw]`.
    pub origin: Pose,
    /// `negate`: dark pixels free, light pixels occupied.
    pub negate: bool,
    /// `occupied_thresh`: `occ` above it is occupied.
    pub occupied_thresh: f64,
    /// `free_thresh`: `occ` below it is free.
    pub free_thresh: f64,
    /// `mode`, default trinary.
    pub mode: MapMode,
}

/// A map file needs no anchors or aliases, and an alias can expand a file of a kilobyte into
/// an unbounded document (nested aliases, "billion laughs"): refused before the document is
/// built, from the parser's events (which do not expand them).
fn refuse_aliases(yaml: &str) -> Result<(), MapError> {
    let mut parser = Parser::new_from_str(yaml);
    loop {
        match parser.next_token() {
            Ok((Event::StreamEnd, _)) | Err(_) => return Ok(()), // the loader names a syntax error
            Ok((Event::Alias(_), mark)) => {
                return Err(MapError::Yaml {
                    message: format!(
                        "line {}: an alias (`*name`); a map file may not use anchors and aliases",
                        mark.line()
                    ),
                })
            }
            Ok(_) => {}
        }
    }
}

impl MapMetadata {
    /// Parses map YAML text; a relative `image` is resolved against `base_dir`.
    ///
    /// # Errors
    /// [`MapError::Yaml`] (syntax), [`MapError::NotAMapping`], [`MapError::MissingKey`],
    /// [`MapError::InvalidValue`], [`MapError::UnknownMode`], [`MapError::EmptyImagePath`], and
    /// those of [`MapMetadata::validate`].
    pub fn parse(yaml: &str, base_dir: &Path) -> Result<Self, MapError> {
        // A byte-order mark opens the stream (YAML 1.2, 5.2), it is not part of the first key:
        // the YAML parser keeps it, and `image` would be missing.
        let yaml = yaml.strip_prefix('\u{feff}').unwrap_or(yaml);
        refuse_aliases(yaml)?;
        let docs = YamlLoader::load_from_str(yaml).map_err(|e| MapError::Yaml {
            message: e.to_string(),
        })?;
        let doc = docs.into_iter().next().ok_or(MapError::NotAMapping)?;
        if doc.as_hash().is_none() {
            return Err(MapError::NotAMapping);
        }
        let get = |key: &'static str| -> Result<&Yaml, MapError> {
            match &doc[key] {
                Yaml::BadValue => Err(MapError::MissingKey { key }),
                v => Ok(v),
            }
        };
        let image = match get("image")? {
            Yaml::String(s) => s.clone(),
            other => return Err(invalid("image", "a file name", other)),
        };
        if image.is_empty() {
            return Err(MapError::EmptyImagePath);
        }
        let image_path = Path::new(&image);
        let image = if image_path.is_absolute() {
            image_path.to_path_buf()
        } else {
            base_dir.join(image_path)
        };
        let resolution_m = number("resolution", get("resolution")?)?;
        let origin = match get("origin")? {
            Yaml::Array(a) if a.len() == 3 => Pose::new(
                number("origin", &a[0])?,
                number("origin", &a[1])?,
                number("origin", &a[2])?,
            ),
            other => return Err(invalid("origin", "a list of 3 numbers [x, y, yaw]", other)),
        };
        let free_thresh = number("free_thresh", get("free_thresh")?)?;
        let occupied_thresh = number("occupied_thresh", get("occupied_thresh")?)?;
        let mode = match &doc["mode"] {
            Yaml::BadValue | Yaml::Null => MapMode::Trinary,
            Yaml::String(s) => match s.as_str() {
                "trinary" => MapMode::Trinary,
                "scale" => MapMode::Scale,
                "raw" => MapMode::Raw,
                _ => return Err(MapError::UnknownMode { mode: s.clone() }),
            },
            other => return Err(invalid("mode", "trinary, scale or raw", other)),
        };
        // Nav2 reads `negate` as an int, falling back to a bool.
        let negate = match get("negate")? {
            Yaml::Integer(i) => *i != 0,
            Yaml::Boolean(b) => *b,
            other => return Err(invalid("negate", "0, 1, true or false", other)),
        };
        let meta = Self {
            image,
            resolution_m,
            origin,
            negate,
            occupied_thresh,
            free_thresh,
            mode,
        };
        meta.validate()?;
        Ok(meta)
    }

    /// Checks the numbers: positive finite resolution, finite origin,
    /// `0 <= free_thresh < occupied_thresh <= 1`.
    ///
    /// # Errors
    /// [`MapError::InvalidResolution`], [`MapError::InvalidOrigin`],
    /// [`MapError::InvalidThresholds`].
    pub fn validate(&self) -> Result<(), MapError> {
        if !(self.resolution_m.is_finite() && self.resolution_m > 0.0) {
            return Err(MapError::InvalidResolution {
                value: self.resolution_m,
            });
        }
        if !self.origin.is_finite() {
            let o = self.origin;
            return Err(MapError::InvalidOrigin {
                x: o.x,
                y: o.y,
                yaw: o.theta,
            });
        }
        let (f, o) = (self.free_thresh, self.occupied_thresh);
        // Written so that NaN fails.
        if !(f >= 0.0 && f < o && o <= 1.0) {
            return Err(MapError::InvalidThresholds {
                free: f,
                occupied: o,
            });
        }
        Ok(())
    }

    /// The cell value of one pixel (Nav2 `loadMapFromFile`).
    pub(super) fn classify(&self, px: Pixel) -> i8 {
        match self.mode {
            MapMode::Trinary => {
                let shade = match px.alpha {
                    Some(a) => (3.0 * px.shade + a) / 4.0,
                    None => px.shade,
                };
                let occ = if self.negate { shade } else { 1.0 - shade };
                if self.occupied_thresh < occ {
                    OccupancyGrid::OCCUPIED
                } else if occ < self.free_thresh {
                    OccupancyGrid::FREE
                } else {
                    OccupancyGrid::UNKNOWN
                }
            }
            MapMode::Scale => {
                let occ = if self.negate {
                    px.shade
                } else {
                    1.0 - px.shade
                };
                if px.alpha.is_some_and(|a| a < 1.0) {
                    OccupancyGrid::UNKNOWN
                } else if self.occupied_thresh < occ {
                    OccupancyGrid::OCCUPIED
                } else if occ < self.free_thresh {
                    OccupancyGrid::FREE
                } else {
                    let t = (occ - self.free_thresh) / (self.occupied_thresh - self.free_thresh);
                    (t * 100.0).round_ties_even().clamp(0.0, 100.0) as i8
                }
            }
            MapMode::Raw => {
                let v = (px.shade * 255.0).round();
                if (0.0..=100.0).contains(&v) {
                    v as i8
                } else {
                    OccupancyGrid::UNKNOWN
                }
            }
        }
    }
}

fn describe(v: &Yaml) -> String {
    match v {
        Yaml::Real(s) | Yaml::String(s) => format!("`{s}`"),
        Yaml::Integer(i) => i.to_string(),
        Yaml::Boolean(b) => b.to_string(),
        Yaml::Array(a) => format!("a list of {} items", a.len()),
        Yaml::Hash(_) => "a mapping".into(),
        Yaml::Alias(_) => "an alias".into(),
        Yaml::Null => "null".into(),
        Yaml::BadValue => "nothing".into(),
    }
}

fn invalid(key: &'static str, expected: &'static str, found: &Yaml) -> MapError {
    MapError::InvalidValue {
        key,
        expected,
        found: describe(found),
    }
}

/// A YAML number (`.nan` and `.inf` parse, to be rejected by `validate` with their own error).
fn number(key: &'static str, v: &Yaml) -> Result<f64, MapError> {
    match v {
        Yaml::Integer(i) => Ok(*i as f64),
        Yaml::Real(_) => v.as_f64().ok_or_else(|| invalid(key, "a number", v)),
        other => Err(invalid(key, "a number", other)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "image: m.pgm\nresolution: 0.05\norigin: [-1, 2.5, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";

    fn parse(s: &str) -> Result<MapMetadata, MapError> {
        MapMetadata::parse(s, Path::new("/maps"))
    }

    #[test]
    fn parses_defaults_and_resolves_image() {
        let m = parse(GOOD).unwrap();
        assert_eq!(m.image, PathBuf::from("/maps/m.pgm"));
        assert_eq!(m.mode, MapMode::Trinary);
        assert_eq!(m.origin, Pose::new(-1.0, 2.5, 0.0));
        assert!(!m.negate);
        let m = parse(
            &GOOD
                .replace("negate: 0", "negate: true")
                .replace("m.pgm", "/abs/x.png"),
        )
        .unwrap();
        assert!(m.negate);
        assert_eq!(m.image, PathBuf::from("/abs/x.png"));
        let m = parse(&format!("{GOOD}mode: scale\n")).unwrap();
        assert_eq!(m.mode, MapMode::Scale);
    }

    #[test]
    fn a_byte_order_mark_opens_the_stream() {
        assert_eq!(
            parse(&format!("\u{feff}{GOOD}")).unwrap(),
            parse(GOOD).unwrap()
        );
        // Only at the start: inside a value it is the value's.
        assert!(parse(&format!("\u{feff}\u{feff}{GOOD}")).is_err());
    }

    #[test]
    fn typed_errors() {
        assert!(matches!(
            parse("image: [unclosed"),
            Err(MapError::Yaml { .. })
        ));
        assert!(matches!(parse("- a\n- b\n"), Err(MapError::NotAMapping)));
        assert!(matches!(parse(""), Err(MapError::NotAMapping)));
        assert!(matches!(
            parse(&GOOD.replace("resolution: 0.05\n", "")),
            Err(MapError::MissingKey { key: "resolution" })
        ));
        assert!(matches!(
            parse(&GOOD.replace("0.05", ".nan")),
            Err(MapError::InvalidResolution { value }) if value.is_nan()
        ));
        assert!(matches!(
            parse(&GOOD.replace("0.05", "-0.05")),
            Err(MapError::InvalidResolution { .. })
        ));
        assert!(matches!(
            parse(&GOOD.replace("0.05", "fine")),
            Err(MapError::InvalidValue {
                key: "resolution",
                ..
            })
        ));
        assert!(matches!(
            parse(&GOOD.replace("[-1, 2.5, 0.0]", "[1, 2]")),
            Err(MapError::InvalidValue { key: "origin", .. })
        ));
        assert!(matches!(
            parse(&GOOD.replace("[-1, 2.5, 0.0]", "[1, .inf, 0]")),
            Err(MapError::InvalidOrigin { .. })
        ));
        assert!(matches!(
            parse(&GOOD.replace("0.196", "0.7")),
            Err(MapError::InvalidThresholds { .. })
        ));
        assert!(matches!(
            parse(&format!("{GOOD}mode: fancy\n")),
            Err(MapError::UnknownMode { .. })
        ));
        assert!(matches!(
            parse(&GOOD.replace("negate: 0", "negate: maybe")),
            Err(MapError::InvalidValue { key: "negate", .. })
        ));
        assert!(matches!(
            parse(&GOOD.replace("m.pgm", "''")),
            Err(MapError::EmptyImagePath)
        ));
    }

    fn px(v: u8) -> Pixel {
        Pixel {
            shade: v as f64 / 255.0,
            alpha: None,
        }
    }

    #[test]
    fn nav2_trinary_thresholds_are_strict() {
        let mut m = parse(GOOD).unwrap();
        // occ = (255 - p) / 255: 254 free, 0 occupied, 205 -> 0.19608 > 0.196: unknown.
        assert_eq!(m.classify(px(254)), 0);
        assert_eq!(m.classify(px(0)), 100);
        assert_eq!(m.classify(px(205)), -1);
        m.free_thresh = 0.25;
        assert_eq!(m.classify(px(205)), 0);
        // Exactly at a threshold is unknown (strict comparisons).
        m.occupied_thresh = 1.0;
        assert_eq!(m.classify(px(0)), -1);
        m.negate = true;
        m.occupied_thresh = 0.65;
        assert_eq!(m.classify(px(255)), 100);
        assert_eq!(m.classify(px(0)), 0);
    }

    #[test]
    fn scale_and_raw_modes() {
        let mut m = parse(GOOD).unwrap();
        m.mode = MapMode::Scale;
        m.free_thresh = 0.25;
        // occ = 0.45: (0.45 - 0.25) / 0.4 = 0.5 -> 50.
        let p = Pixel {
            shade: 0.55,
            alpha: None,
        };
        assert_eq!(m.classify(p), 50);
        assert_eq!(
            m.classify(Pixel {
                shade: 0.55,
                alpha: Some(0.5)
            }),
            -1
        );
        m.mode = MapMode::Raw;
        assert_eq!(m.classify(px(37)), 37);
        assert_eq!(m.classify(px(101)), -1);
        m.mode = MapMode::Trinary;
        // Alpha counts as a fourth channel in trinary: white, fully transparent -> 0.75 shade.
        assert_eq!(
            m.classify(Pixel {
                shade: 1.0,
                alpha: Some(0.0)
            }),
            -1
        );
    }
}
