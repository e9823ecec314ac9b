//! Tidy checks over the whole repository: every Rust source file has module docs, nothing
//! points outside the repository, and every crate would build from its published package
//! (no `include_str!` / `include_bytes!` reaching outside the crate's folder).

use std::fs;
use std::path::{Path, PathBuf};

fn repo_root() -> PathBuf {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    manifest.parent().unwrap_or(manifest).to_path_buf()
}

/// Folders that are not the project's own text: build output, VCS data, Python build trees.
const SKIPPED_DIRS: &[&str] = &[
    "target",
    ".git",
    "__pycache__",
    ".venv",
    "venv",
    ".pytest_cache",
    "corpus",
    "artifacts",
    "node_modules",
];

fn walk(dir: &Path, files: &mut Vec<PathBuf>) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        let name = entry.file_name();
        let name = name.to_string_lossy();
        if path.is_dir() {
            if !SKIPPED_DIRS.contains(&name.as_ref()) {
                walk(&path, files);
            }
        } else {
            files.push(path);
        }
    }
}

fn repo_files() -> Vec<PathBuf> {
    let mut files = Vec::new();
    walk(&repo_root(), &mut files);
    files.sort();
    files
}

fn relative(path: &Path) -> String {
    path.strip_prefix(repo_root())
        .unwrap_or(path)
        .display()
        .to_string()
}

fn is_text(path: &Path) -> bool {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    matches!(
        ext,
        "rs" | "toml"
            | "md"
            | "csv"
            | "json"
            | "py"
            | "pyi"
            | "sh"
            | "script"
            | "src"
            | "dat"
            | "mod"
            | "ls"
            | "urdf"
            | "txt"
            | "yml"
            | "yaml"
            | "html"
            | "svg"
    ) || path.file_name().is_some_and(|n| n == "run")
}

#[test]
fn every_rust_file_has_module_docs() {
    let mut missing = Vec::new();
    for path in repo_files() {
        if path.extension().is_none_or(|e| e != "rs") {
            continue;
        }
        let Ok(text) = fs::read_to_string(&path) else {
            continue;
        };
        // The crate docs may come from the crate's README (`#![doc = include_str!(..)]`).
        let first = text
            .lines()
            .map(str::trim)
            .find(|l| !l.is_empty() && (!l.starts_with("#![") || l.starts_with("#![doc")));
        if !first.is_some_and(|l| l.starts_with("//!") || l.starts_with("#![doc")) {
            missing.push(relative(&path));
        }
    }
    assert!(
        missing.is_empty(),
        "these Rust files do not start with `//!` module docs:\n{}",
        missing.join("\n")
    );
}

#[test]
fn nothing_points_outside_the_repository() {
    // Built from pieces so that this file does not match itself.
    let patterns = [
        format!("{}/shared", ".."),
        format!("/{}/", "work"),
        format!("{}-spec", "thesis"),
        format!("{} #", "issue"),
        format!("{} #", "Issue"),
        format!("/{}/", "root"),
        format!("/{}/", "tmp/bash_jobs"),
    ];
    let mut hits = Vec::new();
    for path in repo_files() {
        if !is_text(&path) {
            continue;
        }
        let Ok(text) = fs::read_to_string(&path) else {
            continue;
        };
        for (n, line) in text.lines().enumerate() {
            for p in &patterns {
                if line.contains(p.as_str()) {
                    hits.push(format!("{}:{}: {}", relative(&path), n + 1, line.trim()));
                }
            }
        }
    }
    assert!(
        hits.is_empty(),
        "these lines point outside the repository:\n{}",
        hits.join("\n")
    );
}

#[test]
fn every_crate_embeds_only_its_own_files() {
    let mut escapes = Vec::new();
    for path in repo_files() {
        if path.extension().is_none_or(|e| e != "rs") {
            continue;
        }
        let rel = relative(&path);
        // Only library and binary sources are built from a package; tests and benches are not.
        if !rel.contains("/src/") {
            continue;
        }
        // The crate folder: crates/<name>/ or xtask/ or fuzz/.
        let parts: Vec<&str> = rel.split('/').collect();
        let crate_dir = match parts.as_slice() {
            ["crates", name, ..] => repo_root().join("crates").join(name),
            [top, ..] => repo_root().join(top),
            [] => continue,
        };
        let Ok(text) = fs::read_to_string(&path) else {
            continue;
        };
        for (n, line) in text.lines().enumerate() {
            for mac in ["include_str!(\"", "include_bytes!(\""] {
                let Some(start) = line.find(mac) else {
                    continue;
                };
                let rest = &line[start + mac.len()..];
                let Some(end) = rest.find('"') else {
                    continue;
                };
                let target = path.parent().unwrap_or(&path).join(&rest[..end]);
                let resolved = normalise(&target);
                if !resolved.starts_with(normalise(&crate_dir)) {
                    escapes.push(format!("{rel}:{}: {}", n + 1, line.trim()));
                }
            }
        }
    }
    assert!(
        escapes.is_empty(),
        "these embeds reach outside their crate, so the published package would not build:\n{}",
        escapes.join("\n")
    );
}

/// Resolves `..` and `.` lexically (the files need not exist for the check).
fn normalise(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for part in path.components() {
        match part {
            std::path::Component::ParentDir => {
                out.pop();
            }
            std::path::Component::CurDir => {}
            other => out.push(other),
        }
    }
    out
}

/// Functions of library and binary code (`src/` of every crate and of xtask) longer than this
/// many lines, signature to closing brace, are counted against [`MAX_LONG_FUNCTIONS`].
const LONG_FUNCTION_LINES: usize = 80;

/// No function may be longer than this.
const MAX_FUNCTION_LINES: usize = 120;

/// At most this many functions over [`LONG_FUNCTION_LINES`] in the workspace.
const MAX_LONG_FUNCTIONS: usize = 10;

/// Where a source's test module starts: the first `#[cfg(test)]` line whose next non-blank
/// line declares a module (a `#[cfg(test)]` on an import or a function does not end the code
/// that counts). The length of `text` when it has none.
fn test_module_start(text: &str) -> usize {
    let mut offset = 0;
    let mut lines = text.split_inclusive('\n').peekable();
    while let Some(line) = lines.next() {
        if line.trim() == "#[cfg(test)]" {
            let next = lines.clone().map(str::trim).find(|l| !l.is_empty());
            let is_module = next.is_some_and(|l| {
                l.starts_with("mod ")
                    || l.starts_with("pub mod ")
                    || l.starts_with("pub(crate) mod ")
            });
            if is_module {
                return offset;
            }
        }
        offset += line.len();
    }
    text.len()
}

/// One function of a Rust source: its name, first line (1-based) and length in lines.
struct FunctionSpan {
    name: String,
    line: usize,
    lines: usize,
}

/// The functions of a Rust source file, outside `#[cfg(test)]` modules: a small lexer that
/// skips comments, strings (also raw and byte strings) and character literals, and matches
/// the braces of every `fn` body.
fn function_spans(text: &str) -> Vec<FunctionSpan> {
    let code = code_only(text);
    let bytes = code.as_bytes();
    let line_of = |pos: usize| code[..pos].bytes().filter(|b| *b == b'\n').count() + 1;
    let test_module = test_module_start(&code);
    let mut out = Vec::new();
    let mut i = 0;
    while let Some(rel) = code[i..test_module].find("fn ") {
        let at = i + rel;
        i = at + 3;
        let word_start =
            at == 0 || !(bytes[at - 1].is_ascii_alphanumeric() || bytes[at - 1] == b'_');
        if !word_start {
            continue;
        }
        let name: String = code[at + 3..]
            .trim_start()
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        if name.is_empty() {
            continue;
        }
        // The body starts at the first `{` before any `;` (a declaration without a body).
        let Some(open) = code[at..].find(['{', ';']).map(|k| at + k) else {
            break;
        };
        if bytes[open] == b';' {
            continue;
        }
        let mut depth = 0usize;
        let mut close = open;
        for (k, b) in bytes.iter().enumerate().skip(open) {
            match b {
                b'{' => depth += 1,
                b'}' => {
                    depth -= 1;
                    if depth == 0 {
                        close = k;
                        break;
                    }
                }
                _ => {}
            }
        }
        let (first, last) = (line_of(at), line_of(close));
        out.push(FunctionSpan {
            name,
            line: first,
            lines: last - first + 1,
        });
    }
    out
}

/// `text` with every comment, string and character literal blanked (newlines kept), so that
/// braces and `fn` inside them do not count.
fn code_only(text: &str) -> String {
    let chars: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let blank = |c: char| if c == '\n' { '\n' } else { ' ' };
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let next = chars.get(i + 1).copied();
        if c == '/' && next == Some('/') {
            while i < chars.len() && chars[i] != '\n' {
                out.push(' ');
                i += 1;
            }
        } else if c == '/' && next == Some('*') {
            let mut depth = 0;
            while i < chars.len() {
                if chars[i] == '/' && chars.get(i + 1) == Some(&'*') {
                    depth += 1;
                    out.push_str("  ");
                    i += 2;
                } else if chars[i] == '*' && chars.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    out.push_str("  ");
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    out.push(blank(chars[i]));
                    i += 1;
                }
            }
        } else if c == 'r' && matches!(next, Some('"') | Some('#')) && !ident_before(&chars, i) {
            // A raw string r"..." or r#"..."#.
            let mut j = i + 1;
            let mut hashes = 0;
            while chars.get(j) == Some(&'#') {
                hashes += 1;
                j += 1;
            }
            if chars.get(j) != Some(&'"') {
                out.push(c);
                i += 1;
                continue;
            }
            j += 1;
            while j < chars.len() {
                if chars[j] == '"' && (0..hashes).all(|h| chars.get(j + 1 + h) == Some(&'#')) {
                    j += 1 + hashes;
                    break;
                }
                j += 1;
            }
            for &k in &chars[i..j.min(chars.len())] {
                out.push(blank(k));
            }
            i = j;
        } else if c == '"' {
            out.push(' ');
            i += 1;
            while i < chars.len() && chars[i] != '"' {
                if chars[i] == '\\' {
                    out.push(' ');
                    i += 1;
                }
                if i < chars.len() {
                    out.push(blank(chars[i]));
                    i += 1;
                }
            }
            out.push(' ');
            i += 1;
        } else if c == '\'' {
            // A character literal ('x', '\n', '\u{..}') or a lifetime ('a).
            let literal_end = if next == Some('\\') {
                (i + 2..chars.len()).find(|&k| chars[k] == '\'')
            } else if chars.get(i + 2) == Some(&'\'') {
                Some(i + 2)
            } else {
                None
            };
            match literal_end {
                Some(end) => {
                    for _ in i..=end {
                        out.push(' ');
                    }
                    i = end + 1;
                }
                None => {
                    out.push(c);
                    i += 1;
                }
            }
        } else {
            out.push(c);
            i += 1;
        }
    }
    out
}

fn ident_before(chars: &[char], i: usize) -> bool {
    i > 0 && (chars[i - 1].is_alphanumeric() || chars[i - 1] == '_')
}

#[test]
fn the_function_length_scanner_sees_through_strings_comments_and_literals() {
    let text = "fn a() {\n    let s = \"}\";\n    // }\n    let c = '}';\n    let r = r#\"}\"#;\n}\nfn b<'x>(v: &'x str) -> &'x str {\n    /* { */ v\n}\nfn decl();\n";
    let spans = function_spans(text);
    let got: Vec<(&str, usize, usize)> = spans
        .iter()
        .map(|s| (s.name.as_str(), s.line, s.lines))
        .collect();
    assert_eq!(got, [("a", 1, 6), ("b", 7, 3)]);
}

#[test]
fn functions_stay_short() {
    let mut over_limit = Vec::new();
    let mut long = Vec::new();
    for path in repo_files() {
        let rel = relative(&path);
        let in_src = rel.contains("/src/") && !rel.starts_with("fuzz/");
        if path.extension().is_none_or(|e| e != "rs") || !in_src {
            continue;
        }
        let Ok(text) = fs::read_to_string(&path) else {
            continue;
        };
        for f in function_spans(&text) {
            let at = format!("{rel}:{}: fn {} ({} lines)", f.line, f.name, f.lines);
            if f.lines > MAX_FUNCTION_LINES {
                over_limit.push(at.clone());
            }
            if f.lines > LONG_FUNCTION_LINES {
                eprintln!("over {LONG_FUNCTION_LINES} lines: {at}");
                long.push(at);
            }
        }
    }
    assert!(
        over_limit.is_empty(),
        "functions over {MAX_FUNCTION_LINES} lines: split them\n{}",
        over_limit.join("\n")
    );
    assert!(
        long.len() <= MAX_LONG_FUNCTIONS,
        "{} functions are over {LONG_FUNCTION_LINES} lines (at most {MAX_LONG_FUNCTIONS}): split the new ones\n{}",
        long.len(),
        long.join("\n")
    );
}

/// No source file of library or binary code is longer than this many lines (its `#[cfg(test)]`
/// module not counted).
const MAX_FILE_LINES: usize = 1000;

#[test]
fn files_stay_short() {
    let mut problems = Vec::new();
    for path in repo_files() {
        let rel = relative(&path);
        if path.extension().is_none_or(|e| e != "rs") || !rel.contains("/src/") {
            continue;
        }
        let Ok(text) = fs::read_to_string(&path) else {
            continue;
        };
        // Lines of code outside the file's `#[cfg(test)]` module (tests do not count).
        let n = text[..test_module_start(&text)].lines().count();
        if n > MAX_FILE_LINES {
            problems.push(format!(
                "{rel}: {n} lines (at most {MAX_FILE_LINES}): split it into modules"
            ));
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

/// A crate whose integration tests are one binary (`autotests = false`, `tests/main.rs`) runs a
/// test file only if `tests/main.rs` names it: a file left out would silently never run.
#[test]
fn every_test_file_is_a_module_of_its_test_binary() {
    let mut missing = Vec::new();
    let Ok(crates) = fs::read_dir(repo_root().join("crates")) else {
        panic!("no crates/ folder under {}", repo_root().display());
    };
    for dir in crates.flatten().map(|e| e.path()) {
        let manifest = fs::read_to_string(dir.join("Cargo.toml")).unwrap_or_default();
        if !manifest.contains("autotests = false") {
            continue;
        }
        let tests = dir.join("tests");
        let main = fs::read_to_string(tests.join("main.rs")).unwrap_or_default();
        let Ok(entries) = fs::read_dir(&tests) else {
            continue;
        };
        for path in entries.flatten().map(|e| e.path()) {
            let module = if path.is_dir() && path.join("mod.rs").is_file() {
                path.file_name().map(|n| n.to_string_lossy().into_owned())
            } else if path.extension().is_some_and(|e| e == "rs") {
                path.file_stem().map(|n| n.to_string_lossy().into_owned())
            } else {
                None
            };
            let Some(module) = module else { continue };
            if module == "main" {
                continue;
            }
            if !main.lines().any(|l| l.trim() == format!("mod {module};")) {
                missing.push(relative(&path));
            }
        }
    }
    missing.sort();
    assert!(
        missing.is_empty(),
        "these test files are not a `mod` of their crate's tests/main.rs, so they never run:\n{}",
        missing.join("\n")
    );
}
