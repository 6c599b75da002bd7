//! The code's shape, checked on its sources: each layer imports only the
//! layers below it, no module imports one that imports it back (directly or
//! round a loop), and no production function is longer than 80 lines (the
//! longest in README's architecture section).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The layers, bottom first; a module may use its own layer and those before.
/// `systems/` is the ECS layer's stages (kept at the top level by the design card).
const LAYERS: [&[&str]; 10] = [
    &["error", "names"],
    &["geometry"],
    &["model"],
    &["knowledge"],
    &["motion"],
    &["plan"],
    &["io"],
    &["ecs", "systems"],
    &["batch"],
    &["cli"],
];

/// Production functions may be at most this long, in lines.
const MAX_FUNCTION_LINES: usize = 80;

/// A source file: its module path (`["plan", "pinch", "search"]`) and its
/// text with comments, strings and `#[cfg(test)]` items blanked.
struct Source {
    path: PathBuf,
    module: Vec<String>,
    code: String,
}

fn sources() -> Vec<Source> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut out = Vec::new();
    for (dir, prefix) in [("src", vec![]), ("systems", vec!["systems".to_string()])] {
        let mut stack = vec![root.join(dir)];
        while let Some(d) = stack.pop() {
            for entry in std::fs::read_dir(&d).unwrap() {
                let path = entry.unwrap().path();
                if path.is_dir() {
                    stack.push(path);
                    continue;
                }
                let rel = path.strip_prefix(root.join(dir)).unwrap();
                let name = rel.to_string_lossy().replace('\\', "/");
                // Unit tests (a module `tests.rs`) and the binary are not library code.
                if !name.ends_with(".rs") || name.ends_with("tests.rs") || name == "main.rs" {
                    continue;
                }
                let mut module = prefix.clone();
                let parts: Vec<&str> = name.trim_end_matches(".rs").split('/').collect();
                for (k, p) in parts.iter().enumerate() {
                    let last = k + 1 == parts.len();
                    if !(last && (*p == "mod" || *p == "lib")) {
                        module.push(p.to_string());
                    }
                }
                let text = std::fs::read_to_string(&path).unwrap();
                out.push(Source {
                    path,
                    module,
                    code: without_tests(&blank_comments_and_strings(&text)),
                });
            }
        }
    }
    out.sort_by(|a, b| a.module.cmp(&b.module));
    out
}

/// The text with comments and the contents of string and char literals
/// replaced by spaces (lines kept), so braces and paths in them do not count.
fn blank_comments_and_strings(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    let blank = |ch: char| if ch == '\n' { '\n' } else { ' ' };
    while i < c.len() {
        if c[i] == '/' && c.get(i + 1) == Some(&'/') {
            while i < c.len() && c[i] != '\n' {
                out.push(' ');
                i += 1;
            }
        } else if c[i] == '/' && c.get(i + 1) == Some(&'*') {
            while i < c.len() && !(c[i] == '*' && c.get(i + 1) == Some(&'/')) {
                out.push(blank(c[i]));
                i += 1;
            }
            out.push_str("  ");
            i += 2;
        } else if c[i] == 'r' && (c.get(i + 1) == Some(&'"') || c.get(i + 1) == Some(&'#')) {
            // A raw string r"..." or r#"..."#.
            let mut j = i + 1;
            let mut hashes = 0;
            while c.get(j) == Some(&'#') {
                hashes += 1;
                j += 1;
            }
            if c.get(j) != Some(&'"') {
                out.push(c[i]);
                i += 1;
                continue;
            }
            out.push('"');
            j += 1;
            let closing: String = std::iter::once('"').chain(std::iter::repeat_n('#', hashes)).collect();
            while j < c.len() && !c[j..].iter().take(closing.len()).copied().eq(closing.chars()) {
                out.push(blank(c[j]));
                j += 1;
            }
            out.push('"');
            i = j + closing.len();
        } else if c[i] == '"' {
            out.push('"');
            i += 1;
            while i < c.len() && c[i] != '"' {
                if c[i] == '\\' {
                    out.push(' ');
                    i += 1;
                }
                out.push(blank(c[i]));
                i += 1;
            }
            out.push('"');
            i += 1;
        } else if c[i] == '\'' && c.get(i + 2) == Some(&'\'') {
            out.push_str("' '");
            i += 3;
        } else if c[i] == '\'' && c.get(i + 1) == Some(&'\\') {
            // An escaped char literal, '\n' or '\u{..}'.
            let mut j = i + 2;
            while j < c.len() && c[j] != '\'' {
                j += 1;
            }
            out.push_str("' '");
            i = j + 1;
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

/// The code without the items marked `#[cfg(test)]` (blanked, lines kept).
fn without_tests(code: &str) -> String {
    let mut out = code.to_string();
    while let Some(at) = out.find("#[cfg(test)]") {
        let open = out[at..].find('{').map(|k| at + k);
        let semi = out[at..].find(';').map(|k| at + k);
        let end = match (open, semi) {
            (Some(o), Some(s)) if s < o => s + 1,
            (Some(o), _) => matching_brace(&out, o) + 1,
            (None, Some(s)) => s + 1,
            (None, None) => out.len(),
        };
        let blanked: String = out[at..end]
            .chars()
            .map(|ch| if ch == '\n' { '\n' } else { ' ' })
            .collect();
        out.replace_range(at..end, &blanked);
    }
    out
}

/// The byte index of the brace closing the one at `open`.
fn matching_brace(code: &str, open: usize) -> usize {
    let mut depth = 0;
    for (k, ch) in code[open..].char_indices() {
        match ch {
            '{' => depth += 1,
            '}' => {
                depth -= 1;
                if depth == 0 {
                    return open + k;
                }
            }
            _ => {}
        }
    }
    code.len()
}

/// Every path the code names from the crate root: `crate::a::b...`,
/// `super::...` and `self::...`, and paths through a child module
/// (`child::item`), resolved against `module`; braces of `use` lists
/// expanded one level. As segment lists.
fn paths(code: &str, module: &[String], children: &BTreeSet<String>) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let bytes = code.as_bytes();
    let ident = |b: u8| b.is_ascii_alphanumeric() || b == b'_';
    let mut i = 0;
    while i < bytes.len() {
        let starts = ident(bytes[i]) && (i == 0 || !(ident(bytes[i - 1]) || bytes[i - 1] == b':'));
        if !starts {
            i += 1;
            continue;
        }
        // The segments up to a `{`, a space or anything else.
        let mut segs: Vec<String> = Vec::new();
        let mut j = i;
        loop {
            let s = j;
            while j < bytes.len() && ident(bytes[j]) {
                j += 1;
            }
            segs.push(code[s..j].to_string());
            if code[j..].starts_with("::") && j + 2 < bytes.len() && ident(bytes[j + 2]) {
                j += 2;
            } else {
                break;
            }
        }
        let through_child = segs.len() > 1 && children.contains(&segs[0]);
        let base: Option<Vec<String>> = match segs[0].as_str() {
            _ if segs.len() == 1 && !code[j..].starts_with("::{") => None,
            "crate" => Some(segs[1..].to_vec()),
            // `super` of module a::b (`a/b.rs` or `a/b/mod.rs`) is `a`.
            "super" => Some(
                module[..module.len().saturating_sub(1)]
                    .iter()
                    .chain(&segs[1..])
                    .cloned()
                    .collect(),
            ),
            "self" => Some(module.iter().chain(&segs[1..]).cloned().collect()),
            _ if through_child || code[j..].starts_with("::{") && children.contains(&segs[0]) => {
                Some(module.iter().chain(&segs).cloned().collect())
            }
            _ => None,
        };
        if let Some(base) = base {
            if code[j..].starts_with("::{") {
                let close = matching_brace(code, j + 2);
                for item in code[j + 3..close].split(',') {
                    let item: Vec<String> = item
                        .trim()
                        .split("::")
                        .map(|s| {
                            s.trim()
                                .trim_matches(|c: char| !c.is_alphanumeric() && c != '_')
                                .to_string()
                        })
                        .filter(|s| !s.is_empty())
                        .collect();
                    out.push(base.iter().cloned().chain(item).collect());
                }
            } else {
                out.push(base);
            }
        }
        i = j.max(i + 1);
    }
    out
}

/// The source file a path lives in: its longest prefix that is a module.
/// The crate root (`lib.rs`, the facade that re-exports every layer's
/// surface) is not a module the layers import.
fn resolve<'a>(path: &[String], modules: &'a BTreeMap<Vec<String>, usize>) -> Option<&'a usize> {
    (1..=path.len()).rev().find_map(|n| modules.get(&path[..n]))
}

fn layer(module: &[String]) -> Option<usize> {
    let top = module.first()?;
    LAYERS.iter().position(|l| l.contains(&top.as_str()))
}

/// The module-to-module graph: which files each file's paths land in.
fn graph(sources: &[Source]) -> Vec<BTreeSet<usize>> {
    let modules: BTreeMap<Vec<String>, usize> =
        sources.iter().enumerate().map(|(k, s)| (s.module.clone(), k)).collect();
    sources
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let children: BTreeSet<String> = modules
                .keys()
                .filter(|m| m.len() == s.module.len() + 1 && m.starts_with(&s.module))
                .map(|m| m[m.len() - 1].clone())
                .collect();
            paths(&s.code, &s.module, &children)
                .iter()
                .filter_map(|p| resolve(p, &modules).copied())
                .filter(|&t| t != k)
                .collect()
        })
        .collect()
}

#[test]
fn each_layer_uses_only_the_layers_below_it() {
    let sources = sources();
    assert!(sources.len() > 40, "the sources are found: {}", sources.len());
    let edges = graph(&sources);
    let mut wrong = Vec::new();
    for (k, s) in sources.iter().enumerate() {
        let Some(mine) = layer(&s.module) else { continue };
        for &t in &edges[k] {
            if layer(&sources[t].module).is_some_and(|theirs| theirs > mine) {
                wrong.push(format!("{} uses {}", s.module.join("::"), sources[t].module.join("::")));
            }
        }
    }
    assert!(wrong.is_empty(), "layer order broken:\n{}", wrong.join("\n"));
    // The check can fail: the simulation (ecs) does use the schedule (systems),
    // and planning the geometry below it.
    let find = |m: &[&str]| sources.iter().position(|s| s.module == m).unwrap();
    assert!(edges[find(&["ecs", "simulation"])].contains(&find(&["systems"])));
    assert!(edges[find(&["plan", "setting"])].contains(&find(&["geometry", "contact"])));
}

#[test]
fn no_module_imports_one_that_imports_it_back() {
    let sources = sources();
    let edges = graph(&sources);
    // Depth-first search for a back edge.
    #[derive(Clone, Copy, PartialEq)]
    enum Mark {
        New,
        Open,
        Done,
    }
    let mut mark = vec![Mark::New; sources.len()];
    let mut cycles = Vec::new();
    for root in 0..sources.len() {
        if mark[root] != Mark::New {
            continue;
        }
        let mut stack: Vec<(usize, Vec<usize>)> = vec![(root, edges[root].iter().copied().collect())];
        mark[root] = Mark::Open;
        while let Some((node, rest)) = stack.last_mut() {
            let node = *node;
            match rest.pop() {
                Some(next) if mark[next] == Mark::Open => {
                    let from = stack.iter().position(|(n, _)| *n == next).unwrap();
                    let ring: Vec<String> = stack[from..]
                        .iter()
                        .map(|(n, _)| sources[*n].module.join("::"))
                        .collect();
                    cycles.push(ring.join(" -> "));
                }
                Some(next) if mark[next] == Mark::New => {
                    mark[next] = Mark::Open;
                    stack.push((next, edges[next].iter().copied().collect()));
                }
                Some(_) => {}
                None => {
                    mark[node] = Mark::Done;
                    stack.pop();
                }
            }
        }
    }
    assert!(cycles.is_empty(), "import cycles:\n{}", cycles.join("\n"));
}

/// Each `fn` item's length in lines, from its signature to its closing brace.
fn functions(code: &str) -> Vec<(String, usize, usize)> {
    let mut out = Vec::new();
    let mut from = 0;
    while let Some(k) = code[from..].find("fn ") {
        let at = from + k;
        from = at + 3;
        let before = code[..at].chars().next_back();
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
            continue;
        }
        let name: String = code[at + 3..]
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        // The body's brace, unless the signature ends first (a trait method, an `fn` type).
        let rest = &code[at..];
        let (Some(open), semi) = (rest.find('{'), rest.find(';')) else {
            continue;
        };
        if semi.is_some_and(|s| s < open) || name.is_empty() {
            continue;
        }
        let close = matching_brace(code, at + open);
        let first = code[..at].matches('\n').count() + 1;
        let last = code[..close].matches('\n').count() + 1;
        out.push((name, first, last - first + 1));
    }
    out
}

#[test]
fn no_production_function_is_longer_than_80_lines() {
    let mut long = Vec::new();
    let mut longest = 0;
    for s in sources() {
        for (name, line, len) in functions(&s.code) {
            longest = longest.max(len);
            if len > MAX_FUNCTION_LINES {
                long.push(format!("{}:{line} {name}: {len} lines", s.path.display()));
            }
        }
    }
    assert!(
        long.is_empty(),
        "functions over {MAX_FUNCTION_LINES} lines:\n{}",
        long.join("\n")
    );
    assert!(
        longest > 40,
        "the functions are measured: the longest is {longest} lines"
    );
    // The measure counts what a reader sees.
    let sample = "fn f() {\n    let s = \"}\";\n    // }\n    g(|| {});\n}\n";
    let code = blank_comments_and_strings(sample);
    assert_eq!(functions(&code), vec![("f".to_string(), 1, 5)]);
}
