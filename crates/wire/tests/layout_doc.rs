//! `docs/wire_layout.md` is what the code renders: a change of layout version, capacity, offset,
//! type name or queue size that is not regenerated into it fails here.
//!
//! `REACHLINE_BLESS=1 cargo test -p reachline-wire --test layout_doc` rewrites the file.

use std::path::PathBuf;

fn doc_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs/wire_layout.md")
}

#[test]
fn the_committed_wire_layout_doc_is_what_the_code_renders() {
    let rendered = reachline_wire::layout_markdown();
    let path = doc_path();
    if std::env::var_os("REACHLINE_BLESS").is_some_and(|v| v == "1") {
        std::fs::write(&path, &rendered).unwrap_or_else(|e| panic!("write {}: {e}", path.display()));
        return;
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!("read {}: {e}\nregenerate it with `{}`", path.display(), reachline_wire::LAYOUT_DOC_BLESS)
    });
    if committed == rendered {
        return;
    }
    let (committed_lines, rendered_lines): (Vec<_>, Vec<_>) = (committed.lines().collect(), rendered.lines().collect());
    let first = (0..committed_lines.len().max(rendered_lines.len()))
        .find(|&i| committed_lines.get(i) != rendered_lines.get(i))
        .unwrap_or(0);
    panic!(
        "{} disagrees with the code (LAYOUT_VERSION, a capacity, an offset, a type name or a queue size changed, or \
         the file was edited by hand); first difference at line {}:\n  file: {}\n  code: {}\nregenerate it with \
         `{}` and commit it",
        path.display(),
        first + 1,
        committed_lines.get(first).unwrap_or(&"<end of file>"),
        rendered_lines.get(first).unwrap_or(&"<end of file>"),
        reachline_wire::LAYOUT_DOC_BLESS,
    );
}
