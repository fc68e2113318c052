//! Invariant: `kinematics check` reports a shipped clip and exits 0; a malformed clip exits non-zero
//! naming file, frame and column; `--json` gives a parseable report.
use std::path::PathBuf;
use std::process::Command;

fn motion(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../motions")
        .join(format!("humanoid3d_{name}.txt"))
}

#[test]
fn check_reports_a_shipped_clip() {
    let out = Command::new(env!("CARGO_BIN_EXE_kinematics"))
        .arg("check")
        .arg(motion("walk"))
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for needle in [
        "frames               39",
        "root drift / cycle",
        "heading drift",
        "lowest body point",
        "loop closes smoothly",
    ] {
        assert!(text.contains(needle), "missing {needle:?} in\n{text}");
    }
    let out = Command::new(env!("CARGO_BIN_EXE_kinematics"))
        .args(["check", "--json"])
        .arg(motion("roll"))
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["frames"], 121);
    assert!(!v["irregular_frames"].as_array().unwrap().is_empty());
}

#[test]
fn check_rejects_a_malformed_clip() {
    let dir = std::env::temp_dir().join(format!("mimic-kin-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("short.txt");
    std::fs::write(&bad, r#"{"Loop": "wrap", "Frames": [[0.1, 1, 2], [0.1, 1, 2]]}"#).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_kinematics"))
        .arg("check")
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("short.txt") && err.contains("frame 0") && err.contains("44 numbers"),
        "{err}"
    );
}
