//! Where a rejected key is: the TOML parser's own spans. The document is parsed once more into
//! `toml`'s spanned tree ([`toml::de::DeTable`]); the key (or value) whose span holds the
//! error's span gives the dotted path (`waypoints[2].x`), the value's text and the line.

use super::schema::ScenarioFile;
use super::ScenarioFileError;
use std::ops::Range;
use toml::de::{DeTable, DeValue};

impl ScenarioFile {
    /// Parses TOML text: syntax, key names and types only; [`ScenarioFile::resolve`] checks the
    /// values.
    ///
    /// # Errors
    /// [`ScenarioFileError::Syntax`], [`ScenarioFileError::UnknownKey`],
    /// [`ScenarioFileError::MissingKey`] or [`ScenarioFileError::WrongType`], naming the key's
    /// dotted path and line.
    pub fn parse(text: &str) -> Result<Self, ScenarioFileError> {
        toml::from_str(text).map_err(|e| classify(text, &e))
    }
}

/// A key of the document with the spans of its key and its value.
struct Node {
    /// Dotted path, array elements indexed: `load.payload_kg`, `waypoints[1]`.
    path: String,
    /// The key's span (`None` for an array element).
    key: Option<Range<usize>>,
    /// The value's span: a table's is its header, a scalar's its text.
    value: Range<usize>,
}

fn join(table: &str, key: &str) -> String {
    if table.is_empty() {
        key.to_string()
    } else {
        format!("{table}.{key}")
    }
}

/// Every key and array element of `table` below `prefix`, parents before children.
fn nodes(table: &DeTable<'_>, prefix: &str, out: &mut Vec<Node>) {
    for (k, v) in table.iter() {
        let path = join(prefix, k.get_ref());
        out.push(Node {
            path: path.clone(),
            key: Some(k.span()),
            value: v.span(),
        });
        value_nodes(v.get_ref(), &path, out);
    }
}

fn value_nodes(v: &DeValue<'_>, path: &str, out: &mut Vec<Node>) {
    match v {
        DeValue::Table(t) => nodes(t, path, out),
        DeValue::Array(a) => {
            for (i, e) in a.iter().enumerate() {
                let p = format!("{path}[{i}]");
                out.push(Node {
                    path: p.clone(),
                    key: None,
                    value: e.span(),
                });
                value_nodes(e.get_ref(), &p, out);
            }
        }
        _ => {}
    }
}

/// The node whose key holds `at`, if any.
fn key_at(nodes: &[Node], at: usize) -> Option<&Node> {
    nodes.iter().find(|n| {
        n.key
            .as_ref()
            .is_some_and(|k| k.start <= at && at < k.end.max(k.start + 1))
    })
}

/// The innermost node whose value holds `at` (the deepest of equal spans, as an array of
/// tables and its first element share the first header's).
fn value_at(nodes: &[Node], at: usize) -> Option<&Node> {
    nodes
        .iter()
        .filter(|n| n.value.start <= at && at < n.value.end.max(n.value.start + 1))
        .fold(None, |best: Option<&Node>, n| match best {
            Some(b) if b.value.len() < n.value.len() => Some(b),
            _ => Some(n),
        })
}

/// Sorts a TOML deserialisation error into a [`ScenarioFileError`], naming the key at its span.
fn classify(text: &str, e: &toml::de::Error) -> ScenarioFileError {
    let msg = e.message().trim().to_string();
    let span = e.span();
    let at = span.as_ref().map_or(0, |s| s.start).min(text.len());
    // Bytes, not `&text[..at]`: a span is not promised to fall between characters.
    let line = text.as_bytes()[..at]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1;
    let Ok(doc) = DeTable::parse(text) else {
        return ScenarioFileError::Syntax { line, message: msg };
    };
    let mut all = Vec::new();
    nodes(doc.get_ref(), "", &mut all);
    let quoted = |prefix: &str| {
        msg.strip_prefix(prefix)
            .and_then(|rest| rest.split('`').next())
            .map(str::to_string)
    };
    if let Some(field) = quoted("unknown field `") {
        let key = match (key_at(&all, at), value_at(&all, at)) {
            (Some(n), _) => n.path.clone(),
            (None, Some(t)) => join(&t.path, &field),
            (None, None) => field,
        };
        return ScenarioFileError::UnknownKey {
            key,
            line,
            message: msg,
        };
    }
    if let Some(field) = quoted("missing field `") {
        // The span is that of the table lacking the key: empty for the document itself.
        let top = span.as_ref().is_none_or(|s| s.is_empty());
        let key = match value_at(&all, at).filter(|_| !top) {
            Some(t) => join(&t.path, &field),
            None => field,
        };
        return ScenarioFileError::MissingKey { key };
    }
    if [
        "invalid type",
        "invalid value",
        "unknown variant",
        "invalid length",
    ]
    .iter()
    .any(|p| msg.starts_with(p))
    {
        if let Some(n) = value_at(&all, at) {
            return ScenarioFileError::WrongType {
                key: n.path.clone(),
                value: text[n.value.clone()].trim().to_string(),
                line,
                message: msg,
            };
        }
    }
    ScenarioFileError::Syntax { line, message: msg }
}
