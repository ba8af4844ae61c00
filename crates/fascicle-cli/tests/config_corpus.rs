//! Replays the config fuzzer's corpus (fuzz/corpus/config, and any crash kept in
//! fuzz/artifacts/config) through the same calls the fuzz target makes: CI runs the corpus, not
//! the fuzzer. A config may be refused, never panic.

use std::ffi::OsString;
use std::fs;
use std::path::Path;

#[test]
fn config_corpus_replays_without_panics() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz");
    let mut files = Vec::new();
    for dir in [root.join("corpus/config"), root.join("artifacts/config")] {
        if let Ok(entries) = fs::read_dir(&dir) {
            files.extend(entries.flatten().map(|e| e.path()).filter(|p| p.is_file()));
        }
    }
    files.sort();
    assert!(files.len() >= 4, "the config corpus is missing");
    let mut cmd = fascicle_cli::cli::command();
    cmd.build();
    let mut applied = 0;
    for f in &files {
        let bytes = fs::read(f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        let Ok(text) = String::from_utf8(bytes) else {
            continue;
        };
        for sub in ["run", "mesh", "trace", "phantom"] {
            let args: Vec<OsString> = ["fascicle", sub, "input.stl"]
                .iter()
                .map(OsString::from)
                .collect();
            if let Ok(out) =
                fascicle_cli::config::apply_config_text(&cmd, args, Path::new("c.toml"), &text)
            {
                applied += 1;
                let _ = cmd.clone().try_get_matches_from(out);
            }
        }
    }
    assert!(applied > 0, "no corpus config applies: the seeds are lost");
}
