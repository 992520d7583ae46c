//! Source conventions that `cargo test` enforces: every `.rs` file opens with a `//!` doc,
//! the simulation crates spell their float type `Real`, never `f64`, and library code does
//! not `unwrap()`.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};

/// Crates whose `src/` must use `Real` instead of `f64`.
const REAL_ONLY: &[&str] = &["crates/crowd-geom", "crates/socialforce", "crates/crowdnav"];

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<_> = entries.filter_map(|e| e.ok()).map(|e| e.path()).collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            if path.file_name().is_some_and(|n| n == "target") {
                continue;
            }
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// Whether a line of code (comments removed) names `f64` as a type.
fn bare_f64(line: &str) -> bool {
    let code = line.split("//").next().unwrap_or("");
    let code = code.replace("f64::consts", "");
    code.match_indices("f64").any(|(i, _)| {
        let before = code[..i].chars().next_back();
        let after = code[i + 3..].chars().next();
        let word = |c: Option<char>| c.is_some_and(|c| c.is_alphanumeric() || c == '_');
        !word(before) && !word(after)
    })
}

/// The lines before the first `#[cfg(test)]`, with comment lines left out, numbered from 1.
fn code_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines()
        .enumerate()
        .take_while(|(_, l)| !l.starts_with("#[cfg(test)]"))
        .filter(|(_, l)| !l.trim_start().starts_with("//"))
        .map(|(n, l)| (n + 1, l))
}

/// The only library folders and files that may hold `unsafe` code (SIMD intrinsics, their
/// run-time dispatch, the bounds-checked `gemm` front), as `docs/ARCHITECTURE.md` says.
const UNSAFE_HOMES: &[&str] = &[
    "crates/socialforce/src/numerics/",
    "crates/policy/src/matmul.rs",
];

/// The numeric kernels, whose functions may run past [`LONGEST_FN`] lines (the fused
/// passes and the SIMD lanes).
const KERNELS: &[&str] = &[
    "crates/policy/src/attention/fused.rs",
    "crates/policy/src/sail/fused.rs",
    "crates/socialforce/src/numerics/",
];

/// The most lines a function may have outside [`KERNELS`].
const LONGEST_FN: usize = 100;

/// The functions of `lines` (code before the tests) longer than `limit` lines: their first
/// line number and length. A function runs from its `fn` line to the line where its braces
/// close.
fn long_functions(lines: &[&str], limit: usize) -> Vec<(usize, usize)> {
    let mut found = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        let t = lines[i].trim_start();
        let is_fn = [
            "fn ",
            "pub fn ",
            "pub(crate) fn ",
            "const fn ",
            "pub const fn ",
        ]
        .iter()
        .any(|p| t.starts_with(p))
            && !t.ends_with(';');
        if !is_fn {
            i += 1;
            continue;
        }
        let (mut depth, mut opened, mut j) = (0i64, false, i);
        while j < lines.len() {
            for c in lines[j].chars() {
                match c {
                    '{' => {
                        depth += 1;
                        opened = true;
                    }
                    '}' => depth -= 1,
                    _ => {}
                }
            }
            if opened && depth <= 0 {
                break;
            }
            j += 1;
        }
        if !opened {
            i += 1;
            continue;
        }
        if j - i + 1 > limit {
            found.push((i + 1, j - i + 1));
        }
        i = j + 1;
    }
    found
}

/// Whether a code line uses `unsafe` (a block, fn, impl or attribute), not in a string.
fn uses_unsafe(line: &str) -> bool {
    let code = line.split("//").next().unwrap_or("");
    ["unsafe {", "unsafe fn", "unsafe impl", "allow(unsafe_code)"]
        .iter()
        .any(|k| code.contains(k))
}

/// Runs the checks; the error lists every offending file and line.
pub(crate) fn check(root: &Path) -> Result<()> {
    let mut files = Vec::new();
    for dir in ["crates", "xtask", "benches"] {
        rust_files(&root.join(dir), &mut files);
    }
    let mut problems = Vec::new();
    for file in &files {
        let text = std::fs::read_to_string(file)?;
        let rel = file.strip_prefix(root).unwrap_or(file);
        if !text.trim_start().starts_with("//!") {
            problems.push(format!(
                "{}: does not open with a `//!` comment",
                rel.display()
            ));
        }
        let rel_str = rel.to_string_lossy().replace('\\', "/");
        if rel_str.starts_with("crates/") && rel_str.contains("/src/") {
            for (n, line) in code_lines(&text) {
                if uses_unsafe(line) && !UNSAFE_HOMES.iter().any(|h| rel_str.starts_with(h)) {
                    problems.push(format!(
                        "{}:{}: `unsafe` outside {UNSAFE_HOMES:?}",
                        rel.display(),
                        n
                    ));
                }
                if line.contains(".unwrap()") {
                    problems.push(format!(
                        "{}:{}: `unwrap()` in library code, use `expect(\"why\")` or `?`",
                        rel.display(),
                        n
                    ));
                }
            }
        }
        if !KERNELS.iter().any(|k| rel_str.starts_with(k)) {
            let code: Vec<&str> = text
                .lines()
                .take_while(|l| !l.starts_with("#[cfg(test)]"))
                .collect();
            if !rel_str.contains("/tests/") {
                for (line, n) in long_functions(&code, LONGEST_FN) {
                    problems.push(format!(
                        "{}:{line}: a function of {n} lines (at most {LONGEST_FN} outside the numeric kernels)",
                        rel.display()
                    ));
                }
            }
        }
        if REAL_ONLY
            .iter()
            .any(|c| rel_str.starts_with(&format!("{c}/src/")))
        {
            let mut in_tests = false;
            for (n, line) in text.lines().enumerate() {
                if line.starts_with("#[cfg(test)]") {
                    in_tests = true;
                }
                if !in_tests && bare_f64(line) && !line.contains("pub type Real = f64;") {
                    problems.push(format!(
                        "{}:{}: bare `f64`, use `Real`",
                        rel.display(),
                        n + 1
                    ));
                }
            }
        }
    }
    if problems.is_empty() {
        Ok(())
    } else {
        bail!("tidy:\n  {}", problems.join("\n  "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sources_are_tidy() {
        check(&crate::workspace_root()).unwrap();
    }

    #[test]
    fn long_function_detection() {
        let short = ["fn f() {", "    1", "}"];
        assert!(long_functions(&short, 3).is_empty());
        let long: Vec<&str> = std::iter::once("pub fn g(x: u8) -> u8 {")
            .chain(std::iter::repeat_n("    x;", 4))
            .chain(["}", "fn h() {}"])
            .collect();
        assert_eq!(long_functions(&long, 5), vec![(1, 6)]);
    }

    #[test]
    fn unsafe_detection() {
        assert!(uses_unsafe(
            "    unsafe { core::arch::x86_64::_mm256_add_pd(a, b) }"
        ));
        assert!(uses_unsafe("#![allow(unsafe_code)]"));
        assert!(!uses_unsafe("// SAFETY: no unsafe { here }"));
        assert!(!uses_unsafe("let safe = 1;"));
    }

    #[test]
    fn f64_detection() {
        assert!(bare_f64("let x: f64 = 1.0;"));
        assert!(!bare_f64(
            "use parry2d_f64::x; let y = std::f64::consts::PI;"
        ));
        assert!(!bare_f64("let x = 1.0; // an f64"));
        assert!(!bare_f64("let x = 2.0_f64;"));
    }
}
