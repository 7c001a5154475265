//! The design document is the repository's (`docs/design.md`), and every
//! `design §N` a comment, doc or environment file cites is a section of it:
//! a citation of a document a reader cannot open, or of a
//! section it lacks, is caught here.

use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The numbers of `docs/design.md`'s `## N. Title` sections.
fn sections() -> BTreeSet<u32> {
    let text = std::fs::read_to_string(root().join("docs/design.md")).unwrap();
    text.lines()
        .filter_map(|l| l.strip_prefix("## "))
        .filter_map(|l| l.split('.').next()?.trim().parse().ok())
        .collect()
}

/// Every `design §N` (or `design §N-§M`) in `text`, with its line.
fn citations(text: &str) -> Vec<(usize, u32)> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let mut rest = line;
        while let Some(at) = rest.find("design §") {
            rest = &rest[at + "design §".len()..];
            let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
            if let Ok(n) = digits.parse() {
                out.push((i + 1, n));
            }
            if let Some(to) = rest[digits.len()..].strip_prefix("-§") {
                let digits: String = to.chars().take_while(char::is_ascii_digit).collect();
                if let Ok(n) = digits.parse() {
                    out.push((i + 1, n));
                }
            }
        }
    }
    out
}

fn tracked_files() -> Vec<String> {
    let out = Command::new("git")
        .current_dir(root())
        .args(["ls-files", "*.rs", "*.ron", "*.md", "*.tmpl"])
        .output()
        .expect("git runs");
    assert!(out.status.success(), "git ls-files failed");
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(str::to_string)
        .collect()
}

#[test]
fn every_design_citation_names_a_section_of_docs_design_md() {
    let known = sections();
    assert!(known.len() >= 10, "docs/design.md's sections: {known:?}");
    let files = tracked_files();
    let mut cited = 0;
    let mut wrong = Vec::new();
    // Spelled in two parts so that this file does not cite it.
    let outside = ["DESIGN", "§"].join(" ");
    for f in &files {
        let Ok(text) = std::fs::read_to_string(root().join(f)) else {
            continue;
        };
        for (line, n) in citations(&text) {
            cited += 1;
            if !known.contains(&n) {
                wrong.push(format!("{f}:{line}: design §{n}"));
            }
        }
        // The brief the project began from is not in the repository.
        if text.contains(&outside) {
            wrong.push(format!(
                "{f}: cites {outside}, a document outside the repository"
            ));
        }
    }
    assert!(
        cited >= 20,
        "only {cited} citations found in {} files",
        files.len()
    );
    assert!(
        wrong.is_empty(),
        "citations of no section:\n{}",
        wrong.join("\n")
    );
}

#[test]
fn a_citation_of_a_missing_section_is_read_as_one() {
    let found = citations("see design §3, §5.3.6 and (design §6-§7)\n// design §x\n");
    assert_eq!(found, vec![(1, 3), (1, 6), (1, 7)]);
}

#[test]
fn no_file_cites_an_internal_issue_number() {
    // The tracker a number points into is not the reader's: say what the
    // thing is instead. Spelled in two parts so that this file does not
    // match itself.
    let words = [["iss", "ue "].concat(), ["iss", "ues "].concat()];
    let mut found = Vec::new();
    for f in tracked_files() {
        let Ok(text) = std::fs::read_to_string(root().join(&f)) else {
            continue;
        };
        for (i, line) in text.lines().enumerate() {
            let lower = line.to_lowercase();
            let cites = words.iter().any(|word| {
                lower.match_indices(word.as_str()).any(|(at, w)| {
                    let rest = &lower[at + w.len()..];
                    rest.starts_with(|c: char| c.is_ascii_digit())
                })
            });
            if cites {
                found.push(format!("{f}:{}: {}", i + 1, line.trim()));
            }
        }
    }
    assert!(
        found.is_empty(),
        "internal issue numbers:\n{}",
        found.join("\n")
    );
}

#[test]
fn every_relative_link_of_the_readme_and_the_guide_points_at_a_file() {
    let mut broken = Vec::new();
    let mut checked = 0;
    for f in tracked_files().iter().filter(|f| f.ends_with(".md")) {
        if !(f == "README.md" || f.starts_with("docs/")) {
            continue;
        }
        let text = std::fs::read_to_string(root().join(f)).unwrap();
        let dir = root().join(f);
        let dir = dir.parent().unwrap();
        let mut rest = text.as_str();
        while let Some(at) = rest.find("](") {
            rest = &rest[at + 2..];
            let Some(end) = rest.find(')') else { break };
            let target = rest[..end].split('#').next().unwrap_or("");
            if target.is_empty() || target.contains("://") || target.contains(' ') {
                continue;
            }
            checked += 1;
            if !dir.join(target).exists() {
                broken.push(format!("{f}: {target}"));
            }
        }
    }
    assert!(checked >= 20, "only {checked} links checked");
    assert!(
        broken.is_empty(),
        "links to nothing:\n{}",
        broken.join("\n")
    );
}
