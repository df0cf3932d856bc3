//! Reading problem files: every error names the key and what is wrong with it.

use super::CliError;
use agv_controllers::files::read_text_bounded;
use serde_json::{Map, Value};
use std::path::Path;

/// A JSON object read from a file.
pub type Object = Map<String, Value>;

/// Reads `path` as a JSON object.
///
/// # Errors
/// [`CliError::Input`] for a missing file, malformed JSON or a non-object top level.
pub fn read_object(path: &Path) -> Result<Object, CliError> {
    let text = read_text_bounded(path, MAX_PROBLEM_BYTES, "problem file")
        .map_err(|e| CliError::Input(e.to_string()))?;
    parse_object(&text).map_err(|e| CliError::Input(format!("{}: {e}", path.display())))
}

/// Largest problem file read (bytes): a dense `P` of the 1024 variables `agv qp` accepts, in
/// full-precision decimals, is about 25 MB; problem files of the MPCs here are kilobytes.
pub const MAX_PROBLEM_BYTES: u64 = 64 << 20;

/// Parses JSON text as an object (what [`read_object`] does after reading the file).
///
/// # Errors
/// [`CliError::Input`] for malformed JSON or a non-object top level.
pub fn parse_object(text: &str) -> Result<Object, CliError> {
    let v: Value =
        serde_json::from_str(text).map_err(|e| CliError::Input(format!("malformed JSON: {e}")))?;
    match v {
        Value::Object(m) => Ok(m),
        _ => Err(CliError::Input(
            "the top level must be a JSON object".to_string(),
        )),
    }
}

fn bad(key: &str, what: impl std::fmt::Display) -> CliError {
    CliError::Input(format!("key `{key}`: {what}"))
}

fn number(key: &str, v: &Value) -> Result<f64, CliError> {
    match v.as_f64() {
        Some(x) if x.is_finite() => Ok(x),
        Some(x) => Err(bad(key, format!("{x} is not finite"))),
        None => Err(bad(key, format!("expected a number, found {v}"))),
    }
}

/// A required finite number.
///
/// # Errors
/// [`CliError::Input`] naming the key.
pub fn f64_key(o: &Object, key: &str) -> Result<f64, CliError> {
    number(key, o.get(key).ok_or_else(|| bad(key, "missing"))?)
}

/// A vector of finite numbers; `len` checks its length when given.
///
/// # Errors
/// [`CliError::Input`] naming the key.
pub fn vec_of(key: &str, v: &Value, len: Option<usize>) -> Result<Vec<f64>, CliError> {
    let arr = v.as_array().ok_or_else(|| {
        bad(
            key,
            format!("expected an array of numbers, found {}", short(v)),
        )
    })?;
    if let Some(n) = len {
        if arr.len() != n {
            return Err(bad(
                key,
                format!("expected {n} numbers, found {}", arr.len()),
            ));
        }
    }
    arr.iter()
        .enumerate()
        .map(|(i, x)| number(&format!("{key}[{i}]"), x))
        .collect()
}

/// A required vector.
///
/// # Errors
/// [`CliError::Input`] naming the key.
pub fn vec_key(o: &Object, key: &str, len: Option<usize>) -> Result<Vec<f64>, CliError> {
    vec_of(key, o.get(key).ok_or_else(|| bad(key, "missing"))?, len)
}

/// A matrix as rows; `cols` checks the row length when given.
///
/// # Errors
/// [`CliError::Input`] naming the key.
pub fn mat_key(
    o: &Object,
    key: &str,
    rows: Option<usize>,
    cols: Option<usize>,
) -> Result<Vec<Vec<f64>>, CliError> {
    let v = o.get(key).ok_or_else(|| bad(key, "missing"))?;
    let arr = v.as_array().ok_or_else(|| {
        bad(
            key,
            format!("expected an array of rows, found {}", short(v)),
        )
    })?;
    if let Some(n) = rows {
        if arr.len() != n {
            return Err(bad(key, format!("expected {n} rows, found {}", arr.len())));
        }
    }
    arr.iter()
        .enumerate()
        .map(|(i, r)| vec_of(&format!("{key}[{i}]"), r, cols))
        .collect()
}

/// `dt` as one number or one per step.
///
/// # Errors
/// [`CliError::Input`] naming the key.
pub fn dt_key(o: &Object, key: &str, steps: usize) -> Result<Vec<f64>, CliError> {
    let v = o.get(key).ok_or_else(|| bad(key, "missing"))?;
    let dt = if v.is_array() {
        vec_of(key, v, Some(steps))?
    } else {
        vec![number(key, v)?; steps]
    };
    if let Some(i) = dt.iter().position(|&x| x < 0.0) {
        return Err(bad(key, format!("step {i} is {} < 0", dt[i])));
    }
    Ok(dt)
}

/// A square weight given as a diagonal (`n` numbers) or as `n` rows of `n`.
///
/// # Errors
/// [`CliError::Input`] naming the key.
pub fn weight_key<const N: usize>(
    o: &Object,
    key: &str,
    default: [[f64; N]; N],
) -> Result<[[f64; N]; N], CliError> {
    let Some(v) = o.get(key) else {
        return Ok(default);
    };
    let arr = v.as_array().ok_or_else(|| {
        bad(
            key,
            format!(
                "expected {N} numbers or {N} rows of {N}, found {}",
                short(v)
            ),
        )
    })?;
    let mut m = [[0.0; N]; N];
    if arr.iter().all(|x| x.is_number()) {
        let d = vec_of(key, v, Some(N))?;
        for i in 0..N {
            m[i][i] = d[i];
        }
    } else {
        let rows = mat_key(o, key, Some(N), Some(N))?;
        for i in 0..N {
            m[i].copy_from_slice(&rows[i]);
        }
    }
    Ok(m)
}

/// `v` as JSON text, cut after 40 characters (never inside one: the text may be any UTF-8).
fn short(v: &Value) -> String {
    const MAX_CHARS: usize = 40;
    let s = v.to_string();
    match s.char_indices().nth(MAX_CHARS) {
        Some((cut, _)) => format!("{}...", &s[..cut]),
        None => s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_text_is_cut_between_characters() {
        // 40 two-byte characters in quotes: byte 40 falls inside the 20th.
        let v = Value::String("\u{e9}".repeat(40));
        let s = short(&v);
        assert_eq!(s, format!("\"{}...", "\u{e9}".repeat(39)));
        let v = Value::String("\u{1f600}".repeat(50));
        assert!(short(&v).ends_with("\u{1f600}..."));
        assert_eq!(short(&Value::from(1.5)), "1.5");
    }

    #[test]
    fn a_non_ascii_string_where_numbers_are_expected_names_the_key() {
        let o = parse_object(&format!("{{\"q\": \"{}\"}}", "\u{e9}".repeat(40))).unwrap();
        let e = vec_key(&o, "q", None).unwrap_err().to_string();
        assert!(e.contains("key `q`"), "{e}");
        let e = weight_key::<3>(&o, "q", [[0.0; 3]; 3])
            .unwrap_err()
            .to_string();
        assert!(e.contains("key `q`"), "{e}");
    }
}
