//! The differential test of `differential.rs` on real model output (the corpus of
//! `scripts/fetch-corpus.sh`): on each readable file's skeleton scenario, random paths of
//! every scheme costed by the reference, the shader's port and the shader agree within
//! MODEL.md §12, at most 1 % excused as near a limit.

use asdplan::Scenario;

use crate::corpus::{folder, readable, scenario};
use crate::differential::compare;

pub fn the_shader_its_port_and_the_reference_agree_on_every_corpus_file() {
    let Some(dir) = folder("real_files::the_shader_its_port_and_the_reference_agree") else {
        return;
    };
    for (k, file) in readable(&dir).iter().enumerate() {
        let tmp = tempfile::tempdir().unwrap();
        let s = Scenario::load(&scenario(file, tmp.path())).unwrap_or_else(|e| panic!("{e}"));
        let name = file.file_name().unwrap().to_string_lossy().into_owned();
        let t = compare(&s, &name, 90_000 + k as u64);
        assert!(
            t.excused * 100 <= t.paths,
            "{name}: {} of {} paths excused, above 1 %",
            t.excused,
            t.paths
        );
        eprintln!(
            "real_files: {name}: {} paths, {} excused",
            t.paths, t.excused
        );
    }
}
