//! The README is a front page and the reference lives in `docs/`: the README stays short, every
//! docs page is one link from it, and no relative link in either points at a file or heading
//! that is not there.
//!
//! Anchors follow GitHub's rules: the heading's text lowercased, every character that is not a
//! letter, digit, space, `-` or `_` dropped, spaces turned into `-`, and a repeated heading
//! suffixed `-1`, `-2`, ….

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

const README_MAX_LINES: usize = 250;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()))
}

fn docs_pages() -> Vec<PathBuf> {
    let mut pages: Vec<PathBuf> = std::fs::read_dir(root().join("docs"))
        .expect("docs/ exists")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    pages.sort();
    pages
}

/// The lines of a markdown file outside fenced code blocks, with their line numbers.
fn prose_lines(text: &str) -> Vec<(usize, &str)> {
    let mut in_fence = false;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("```") {
            in_fence = !in_fence;
            continue;
        }
        if !in_fence {
            out.push((i + 1, line));
        }
    }
    out
}

/// A line with its inline code spans removed (a `[u8]` in backticks is not a link).
fn without_code_spans(line: &str) -> String {
    let mut out = String::new();
    let mut in_code = false;
    for c in line.chars() {
        if c == '`' {
            in_code = !in_code;
        } else if !in_code {
            out.push(c);
        }
    }
    out
}

/// The targets of every `[text](target)` and `![alt](target)` on the line.
fn link_targets(line: &str) -> Vec<String> {
    let line = without_code_spans(line);
    let mut targets = Vec::new();
    let mut rest = line.as_str();
    while let Some(i) = rest.find("](") {
        let after = &rest[i + 2..];
        let Some(end) = after.find(')') else { break };
        let target = after[..end].split_whitespace().next().unwrap_or("");
        targets.push(target.trim_matches(|c| c == '<' || c == '>').to_string());
        rest = &after[end..];
    }
    targets
}

/// GitHub's anchor for a heading's text.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || *c == ' ' || *c == '-' || *c == '_')
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// Every anchor a markdown file's headings give, repeated headings numbered as GitHub does.
fn anchors(text: &str) -> BTreeSet<String> {
    let mut seen = BTreeSet::new();
    for (_, line) in prose_lines(text) {
        let hashes = line.chars().take_while(|c| *c == '#').count();
        if !(1..=6).contains(&hashes) || !line[hashes..].starts_with(' ') {
            continue;
        }
        let base = slug(&line[hashes..]);
        let mut anchor = base.clone();
        let mut n = 0;
        while seen.contains(&anchor) {
            n += 1;
            anchor = format!("{base}-{n}");
        }
        seen.insert(anchor);
    }
    seen
}

/// Every broken relative link of a markdown file, as "file:line: target: why".
fn broken_links(file: &Path) -> Vec<String> {
    let text = read(file);
    let dir = file.parent().unwrap();
    let mut broken = Vec::new();
    for (n, line) in prose_lines(&text) {
        for target in link_targets(line) {
            if target.is_empty() || target.contains("://") || target.starts_with("mailto:") {
                continue;
            }
            let (path, anchor) = match target.split_once('#') {
                Some((p, a)) => (p, Some(a)),
                None => (target.as_str(), None),
            };
            let at = format!("{}:{n}: {target}", file.strip_prefix(root()).unwrap_or(file).display());
            let resolved = if path.is_empty() { file.to_path_buf() } else { dir.join(path) };
            if !resolved.exists() {
                broken.push(format!("{at}: no such file"));
                continue;
            }
            if let Some(anchor) = anchor
                && resolved.extension().is_some_and(|e| e == "md")
                && !anchors(&read(&resolved)).contains(anchor)
            {
                broken.push(format!("{at}: no heading with that anchor"));
            }
        }
    }
    broken
}

#[test]
fn the_readme_is_a_front_page() {
    let lines = read(&root().join("README.md")).lines().count();
    assert!(
        lines <= README_MAX_LINES,
        "README.md has {lines} lines; at most {README_MAX_LINES}: move the rest to docs/"
    );
}

#[test]
fn every_relative_link_resolves() {
    let mut files = vec![root().join("README.md")];
    files.extend(docs_pages());
    let broken: Vec<String> = files.iter().flat_map(|f| broken_links(f)).collect();
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
}

#[test]
fn every_docs_page_is_linked_from_the_readme() {
    let readme = read(&root().join("README.md"));
    let linked: BTreeSet<String> = prose_lines(&readme)
        .into_iter()
        .flat_map(|(_, l)| link_targets(l))
        .map(|t| t.split('#').next().unwrap().to_string())
        .collect();
    let missing: Vec<String> = docs_pages()
        .iter()
        .map(|p| format!("docs/{}", p.file_name().unwrap().to_string_lossy()))
        .filter(|page| !linked.contains(page))
        .collect();
    assert!(missing.is_empty(), "docs pages the README does not link: {missing:?}");
}

/// Every section the README had before the reference moved out is one link from it.
#[test]
fn every_former_readme_section_is_one_link_away() {
    let former = [
        ("What the main command shows", "docs/pipeline.md#what-the-main-command-shows"),
        ("What the demo shows", "docs/conventions.md#the-worked-examples"),
        ("Conventions", "docs/conventions.md"),
        ("The command line", "docs/cli.md"),
        ("Reachability", "docs/reachability.md"),
        ("Hand-eye calibration", "docs/calibration.md"),
        ("The process graph", "docs/pipeline.md"),
        ("Recording", "docs/recording.md"),
        ("How the camera models are checked", "docs/camera_models.md#how-they-are-checked"),
        ("Performance", "docs/performance.md"),
    ];
    let readme = read(&root().join("README.md"));
    let linked: BTreeSet<String> = prose_lines(&readme).into_iter().flat_map(|(_, l)| link_targets(l)).collect();
    let mut missing = Vec::new();
    for (section, target) in former {
        let (page, anchor) = target.split_once('#').unwrap_or((target, ""));
        if !linked.contains(page) {
            missing.push(format!("{section}: the README does not link {page}"));
        } else if !anchor.is_empty() && !anchors(&read(&root().join(page))).contains(anchor) {
            missing.push(format!("{section}: {page} has no #{anchor}"));
        }
    }
    assert!(missing.is_empty(), "{}", missing.join("\n"));
}

#[test]
fn anchors_follow_githubs_rules() {
    assert_eq!(slug("The process graph"), "the-process-graph");
    assert_eq!(slug("Hand-eye calibration"), "hand-eye-calibration");
    assert_eq!(slug("`reachline report`: the budget, 2.0"), "reachline-report-the-budget-20");
    let text = "# A\n## Speed\n```\n# not a heading\n```\n## Speed\n#not one either\n";
    let found: Vec<String> = anchors(text).into_iter().collect();
    assert_eq!(found, ["a", "speed", "speed-1"]);
    assert_eq!(
        link_targets("see [x](a.md#b), ![p](../p.png) and `[u8](not a link)` [y](https://e.org)"),
        ["a.md#b", "../p.png", "https://e.org"]
    );
}
