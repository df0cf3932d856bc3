//! The dependency direction inside `controllers/src`, checked on the code's path tokens:
//! `geometry` and `solvers` name nothing above them and `planning/` does not name `control/`.
//! The rest of the direction is the crates' own: the simulator and the plant (`agv-sim`) and
//! the experiments (`agv-experiments`) depend on this crate, so nothing here can name them.
//!
//! Every source file is lexed (comments, strings and character literals dropped, so words in
//! them count for nothing), `use` trees are expanded (`use crate::{sim, planning::map}` names
//! `crate::sim` and `crate::planning::map`), `self::` and `super::` are resolved against the
//! file's module, and every path is compared with the forbidden prefixes. A failure lists
//! `file:line: path`.

use std::path::{Path, PathBuf};

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Ident(String),
    PathSep,
    Open,
    Close,
    Comma,
    Semi,
    Star,
    Other,
}

/// Tokens with their line numbers; comments, strings and character literals dropped.
fn lex(src: &str) -> Vec<(Tok, usize)> {
    let c: Vec<char> = src.chars().collect();
    let (mut i, mut line, mut out) = (0, 1, Vec::new());
    let at = |i: usize| c.get(i).copied().unwrap_or('\0');
    while i < c.len() {
        let ch = c[i];
        if ch == '\n' {
            line += 1;
            i += 1;
        } else if ch.is_whitespace() {
            i += 1;
        } else if ch == '/' && at(i + 1) == '/' {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if ch == '/' && at(i + 1) == '*' {
            let mut depth = 0;
            loop {
                if i >= c.len() {
                    break;
                }
                if c[i] == '/' && at(i + 1) == '*' {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && at(i + 1) == '/' {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    line += usize::from(c[i] == '\n');
                    i += 1;
                }
            }
        } else if ch == '"' || (ch == 'b' && at(i + 1) == '"') {
            i += if ch == 'b' { 2 } else { 1 };
            while i < c.len() && c[i] != '"' {
                if c[i] == '\\' {
                    i += 1;
                }
                line += usize::from(at(i) == '\n');
                i += 1;
            }
            i += 1;
        } else if ch == 'r' && (at(i + 1) == '"' || (at(i + 1) == '#' && at(i + 2) != '[')) {
            // Raw string r"..." or r#"..."#.
            let mut j = i + 1;
            let mut hashes = 0;
            while at(j) == '#' {
                hashes += 1;
                j += 1;
            }
            if at(j) != '"' {
                out.push((Tok::Ident("r".into()), line));
                i += 1;
                continue;
            }
            j += 1;
            let close: String = std::iter::once('"')
                .chain(std::iter::repeat_n('#', hashes))
                .collect();
            while j < c.len() && !c[j..].iter().take(close.len()).copied().eq(close.chars()) {
                line += usize::from(c[j] == '\n');
                j += 1;
            }
            i = j + close.len();
        } else if ch == '\'' {
            // A character literal ('x', '\n', '\u{..}'), or a lifetime ('a).
            if at(i + 1) == '\\' {
                i += 2;
                while i < c.len() && c[i] != '\'' {
                    i += 1;
                }
                i += 1;
            } else if at(i + 2) == '\'' {
                i += 3;
            } else {
                i += 1;
                while at(i).is_alphanumeric() || at(i) == '_' {
                    i += 1;
                }
                out.push((Tok::Other, line));
            }
        } else if ch.is_alphabetic() || ch == '_' {
            let s = i;
            while at(i).is_alphanumeric() || at(i) == '_' {
                i += 1;
            }
            out.push((Tok::Ident(c[s..i].iter().collect()), line));
        } else if ch == ':' && at(i + 1) == ':' {
            out.push((Tok::PathSep, line));
            i += 2;
        } else {
            out.push((
                match ch {
                    '{' => Tok::Open,
                    '}' => Tok::Close,
                    ',' => Tok::Comma,
                    ';' => Tok::Semi,
                    '*' => Tok::Star,
                    _ => Tok::Other,
                },
                line,
            ));
            i += 1;
        }
    }
    out
}

/// Expands the use tree at `toks[*i..]` under `prefix` into `out`; stops after its end.
fn use_tree(
    toks: &[(Tok, usize)],
    i: &mut usize,
    prefix: &[String],
    out: &mut Vec<(String, usize)>,
) {
    let mut path = prefix.to_vec();
    let line = toks.get(*i).map_or(0, |t| t.1);
    loop {
        match toks.get(*i).map(|t| &t.0) {
            Some(Tok::Ident(s)) if s == "as" => {
                *i += 2; // the alias
                break;
            }
            Some(Tok::Ident(s)) => {
                path.push(s.clone());
                *i += 1;
            }
            Some(Tok::PathSep) => *i += 1,
            Some(Tok::Star) => {
                path.push("*".into());
                *i += 1;
                break;
            }
            Some(Tok::Open) => {
                *i += 1;
                loop {
                    match toks.get(*i).map(|t| &t.0) {
                        Some(Tok::Close) => {
                            *i += 1;
                            return;
                        }
                        Some(Tok::Comma) => *i += 1,
                        None => return,
                        _ => use_tree(toks, i, &path, out),
                    }
                }
            }
            _ => break,
        }
    }
    if path.len() > prefix.len() {
        out.push((path.join("::"), line));
    }
}

/// A path the code names: as written, its line, and the inline modules (`mod tests { .. }`)
/// it stands in.
struct Named {
    path: String,
    line: usize,
    inline: Vec<String>,
}

/// Every path the code names: `use` trees expanded, other paths as written.
fn paths_of(src: &str) -> Vec<Named> {
    let toks = lex(src);
    let mut out = Vec::new();
    let mut i = 0;
    // Inline modules open at a brace depth.
    let (mut depth, mut mods): (usize, Vec<(String, usize)>) = (0, Vec::new());
    while i < toks.len() {
        let inline: Vec<String> = mods.iter().map(|m| m.0.clone()).collect();
        match &toks[i].0 {
            Tok::Ident(s) if s == "use" => {
                i += 1;
                let mut found = Vec::new();
                use_tree(&toks, &mut i, &[], &mut found);
                out.extend(found.into_iter().map(|(path, line)| Named {
                    path,
                    line,
                    inline: inline.clone(),
                }));
            }
            Tok::Ident(s) if s == "mod" => {
                if let (Some(Tok::Ident(name)), Some(Tok::Open)) =
                    (toks.get(i + 1).map(|t| &t.0), toks.get(i + 2).map(|t| &t.0))
                {
                    depth += 1;
                    mods.push((name.clone(), depth));
                    i += 3;
                } else {
                    i += 1;
                }
            }
            Tok::Ident(first) => {
                let line = toks[i].1;
                let mut path = vec![first.clone()];
                i += 1;
                while let (Some(Tok::PathSep), Some(Tok::Ident(next))) =
                    (toks.get(i).map(|t| &t.0), toks.get(i + 1).map(|t| &t.0))
                {
                    path.push(next.clone());
                    i += 2;
                }
                if path.len() > 1 {
                    out.push(Named {
                        path: path.join("::"),
                        line,
                        inline,
                    });
                }
            }
            Tok::Open => {
                depth += 1;
                i += 1;
            }
            Tok::Close => {
                if mods.last().is_some_and(|m| m.1 == depth) {
                    mods.pop();
                }
                depth = depth.saturating_sub(1);
                i += 1;
            }
            _ => i += 1,
        }
    }
    out
}

/// `path` as an absolute `crate::...` path from module `module` and the inline modules
/// `inline` within it (`self`, `super` resolved).
fn absolute(path: &str, module: &[String], inline: &[String]) -> String {
    let mut segs: Vec<&str> = path.split("::").collect();
    let mut base: Vec<String> = module.iter().chain(inline).cloned().collect();
    let mut relative = false;
    while let Some(&s) = segs.first() {
        match s {
            "self" => relative = true,
            "super" => {
                relative = true;
                base.pop();
            }
            _ => break,
        }
        segs.remove(0);
    }
    if relative {
        let mut p = vec!["crate".to_string()];
        p.extend(base);
        p.extend(segs.iter().map(|s| s.to_string()));
        p.join("::")
    } else {
        path.to_string()
    }
}

fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The module path of a source file below `src` (`control/mod.rs` is `control`).
fn module_of(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let mut m: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if m.last().is_some_and(|s| s == "mod" || s == "lib") {
        m.pop();
    }
    m
}

/// The layers bottom to top: each may name only those below it (and `agv_runtime`).
const LAYERS: [&str; 4] = ["geometry", "solvers", "planning", "control"];

/// The path prefixes layer `i` must not name: every layer above it, and globs that would
/// hide them.
fn banned(i: usize) -> Vec<String> {
    let mut b: Vec<String> = LAYERS[i + 1..]
        .iter()
        .map(|l| format!("crate::{l}"))
        .collect();
    b.extend(["crate::*", "agv_runtime::*"].map(String::from));
    b
}

fn forbidden(path: &str, banned: &[String]) -> bool {
    banned
        .iter()
        .any(|b| path == b || path.starts_with(&format!("{b}::")))
}

#[test]
fn the_scanner_sees_paths_not_words() {
    let src = "use crate::{sim, planning::{map::Cell, astar as a}};\n\
               // crate::sim::hierarchy in a comment\n\
               /* crate::experiments */ let s = \"crate::sim\"; let c = '{';\n\
               fn f<'a>() { super::super::sim::kinematic::simulate(); agv_runtime::plant::Plant::new(); }\n\
               use agv_runtime::{vehicle::WheelInput, plant};\n\
               mod tests { use super::*; use super::super::sim; }";
    let module = vec!["control".to_string(), "hierarchy".to_string()];
    let paths: Vec<(String, usize)> = paths_of(src)
        .into_iter()
        .map(|n| (absolute(&n.path, &module, &n.inline), n.line))
        .collect();
    let names: Vec<&str> = paths.iter().map(|(p, _)| p.as_str()).collect();
    assert_eq!(
        names,
        [
            "crate::sim",
            "crate::planning::map::Cell",
            "crate::planning::astar",
            "crate::sim::kinematic::simulate",
            "agv_runtime::plant::Plant::new",
            "agv_runtime::vehicle::WheelInput",
            "agv_runtime::plant",
            "crate::control::hierarchy::*",
            "crate::control::sim",
        ]
    );
    assert_eq!(paths[3].1, 4, "line of the super:: path");
    let planning = banned(2);
    assert!(forbidden("crate::control", &planning));
    assert!(forbidden("crate::control::tracker", &planning));
    assert!(!forbidden("crate::controller", &planning));
    assert!(!forbidden("crate::planning::map::Cell", &planning));
    assert!(forbidden("crate::planning::map", &banned(1)));
}

#[test]
fn dependencies_point_one_way() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut offences = Vec::new();
    let mut checked = 0;
    for (i, layer) in LAYERS.iter().enumerate() {
        let banned = banned(i);
        let mut list = Vec::new();
        let dir = src.join(layer);
        if dir.is_dir() {
            files(&dir, &mut list);
        } else {
            list.push(src.join(format!("{layer}.rs")));
        }
        assert!(!list.is_empty(), "no sources for {layer}");
        for f in list {
            let module = module_of(&src, &f);
            let text = std::fs::read_to_string(&f).unwrap();
            checked += 1;
            for n in paths_of(&text) {
                let abs = absolute(&n.path, &module, &n.inline);
                if forbidden(&abs, &banned) {
                    offences.push(format!(
                        "{}:{}: {abs}",
                        f.strip_prefix(&src).unwrap().display(),
                        n.line
                    ));
                }
            }
        }
    }
    assert!(checked >= 20, "only {checked} files scanned");
    assert!(
        offences.is_empty(),
        "dependencies against the layering:\n{}",
        offences.join("\n")
    );
}
