//! The repository's documentation holds together: every `docs/DESIGN.md §N`
//! that code and docs cite exists there, and nothing points outside the
//! repository.

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The text files of the repository's sources and docs.
fn files() -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack: Vec<PathBuf> = [
        "rust",
        "cpp_plugin",
        "tests",
        "launch",
        "config",
        "scripts",
        "fuzz/src",
        "fuzz/fuzz_targets",
    ]
    .iter()
    .map(|d| root().join(d))
    .collect();
    while let Some(dir) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                if p.file_name().is_some_and(|n| n != "target") {
                    stack.push(p);
                }
            } else if p.extension().is_some_and(|x| {
                [
                    "rs", "cpp", "h", "py", "launch", "test", "yaml", "sh", "toml", "xml",
                ]
                .contains(&x.to_str().unwrap_or(""))
            }) {
                out.push(p);
            }
        }
    }
    for f in [
        "README.md",
        "docs/RESULTS.md",
        "CMakeLists.txt",
        "Makefile",
        "package.xml",
    ] {
        out.push(root().join(f));
    }
    out
}

/// The § numbers `text` cites as `DESIGN.md §N`.
fn cited(text: &str) -> Vec<u32> {
    text.match_indices("DESIGN.md §")
        .filter_map(|(i, m)| {
            let digits: String = text[i + m.len()..]
                .chars()
                .take_while(char::is_ascii_digit)
                .collect();
            digits.parse().ok()
        })
        .collect()
}

#[test]
fn every_cited_design_section_exists() {
    let design = std::fs::read_to_string(root().join("docs/DESIGN.md")).unwrap();
    // Sections are `## §N Title`, open points `- §N **Title**`.
    let defined: Vec<u32> = design
        .lines()
        .filter_map(|l| {
            let rest = l.strip_prefix("## §").or_else(|| l.strip_prefix("- §"))?;
            rest.split(' ').next()?.parse().ok()
        })
        .collect();
    assert!(defined.len() >= 20, "{defined:?}");
    let mut count = 0;
    for f in files() {
        let Ok(text) = std::fs::read_to_string(&f) else {
            continue;
        };
        for n in cited(&text) {
            count += 1;
            assert!(
                defined.contains(&n),
                "{} cites docs/DESIGN.md §{n}, which does not exist",
                f.display()
            );
        }
    }
    assert!(count > 20, "only {count} citations found");
}

#[test]
fn nothing_points_outside_the_repository() {
    for f in files() {
        let Ok(text) = std::fs::read_to_string(&f) else {
            continue;
        };
        // Spelt in pieces, so that this file does not match itself.
        for bad in [
            ["READING-THE", "-PAPER"].concat(),
            ["shared", "/docs"].concat(),
            ["../", "shared"].concat(),
        ] {
            assert!(!text.contains(&bad), "{} mentions {bad}", f.display());
        }
        let lower = text.to_lowercase();
        for (i, _) in lower.match_indices("issue ") {
            let next = lower[i + 6..].chars().next();
            assert!(
                !next.is_some_and(|c| c.is_ascii_digit() || c == '#'),
                "{} cites an issue number: {}",
                f.display(),
                &text[i..(i + 12).min(text.len())]
            );
        }
    }
}
