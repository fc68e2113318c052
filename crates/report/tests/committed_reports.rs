//! Every committed experiment's `report.md` is what the current `write_report` writes from its
//! committed runs: a change to the statistics or the rendering shows up here as a diff to
//! regenerate and review, not as reports that silently disagree with the code.
use std::path::{Path, PathBuf};

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        let target = to.join(p.file_name().unwrap());
        if p.is_dir() {
            copy_dir(&p, &target);
        } else if p.extension().is_none_or(|x| x != "mimic" && x != "png" && x != "svg") {
            std::fs::copy(&p, &target).unwrap();
        }
    }
}

#[test]
fn every_committed_report_regenerates_unchanged() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs/experiments");
    let scratch = std::env::temp_dir().join(format!("mimic-committed-reports-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&scratch);
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&root)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|d| d.join("experiment.json").is_file() && d.join("report.md").is_file())
        .collect();
    dirs.sort();
    assert!(dirs.len() >= 30, "{} committed reports", dirs.len());
    // Recorded arms read other folders (`../spinkick-128-seeds`): copy every folder first.
    for d in &dirs {
        copy_dir(d, &scratch.join(d.file_name().unwrap()));
    }
    let mut stale = Vec::new();
    for d in &dirs {
        let copy = scratch.join(d.file_name().unwrap());
        report::write_report(&copy).unwrap_or_else(|e| panic!("{}: {e}", d.display()));
        let committed = std::fs::read_to_string(d.join("report.md")).unwrap();
        let fresh = std::fs::read_to_string(copy.join("report.md")).unwrap();
        if committed != fresh {
            stale.push(d.file_name().unwrap().to_string_lossy().into_owned());
        }
    }
    let _ = std::fs::remove_dir_all(&scratch);
    assert!(
        stale.is_empty(),
        "committed reports that the current code writes differently (regenerate with `ppo report DIR` and review): {stale:?}"
    );
}
