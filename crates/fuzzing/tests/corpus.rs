//! Every input in `fuzz/corpus/<target>/` and `fuzz/regressions/<target>/` through its target,
//! on the stable toolchain: the seeds still parse as they did, and every crash the fuzzer ever
//! found (kept under `regressions/`) is still fixed.

use std::path::Path;

#[test]
fn every_corpus_and_regression_input_is_an_answer_not_a_panic() {
    let fuzz = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz");
    let mut seen = 0;
    for (name, target) in reachline_fuzzing::TARGETS {
        let mut files = 0;
        for folder in ["corpus", "regressions"] {
            let dir = fuzz.join(folder).join(name);
            let Ok(entries) = std::fs::read_dir(&dir) else { continue };
            for entry in entries {
                let path = entry.unwrap().path();
                let data = std::fs::read(&path).unwrap();
                let result = std::panic::catch_unwind(|| target(&data));
                assert!(result.is_ok(), "{name}: {} panicked", path.display());
                files += 1;
            }
        }
        assert!(files > 0, "fuzz/corpus/{name}/ has no seeds");
        seen += files;
    }
    println!("{seen} inputs replayed");
}
