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

#[test]
fn check_refuses_frames_too_short_to_move_time_and_keeps_a_10_khz_clip() {
    let dir = std::env::temp_dir().join(format!("mimic-kin-cli-short-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let walk = std::fs::read_to_string(motion("walk")).unwrap();
    // Every frame of the shipped walk, with its duration replaced (the first number of each row).
    let with_durations = |d: &str| {
        walk.lines()
            .map(|l| match l.trim_start().strip_prefix('[') {
                Some(rest) if rest.contains(',') => format!("[{d},{}", rest.split_once(',').unwrap().1),
                _ => l.to_owned(),
            })
            .collect::<Vec<_>>()
            .join("\n")
    };
    let check = |name: &str, d: &str| {
        let file = dir.join(name);
        std::fs::write(&file, with_durations(d)).unwrap();
        Command::new(env!("CARGO_BIN_EXE_kinematics"))
            .arg("check")
            .arg(&file)
            .output()
            .unwrap()
    };
    let out = check("tiny.txt", "1e-300");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("tiny.txt") && err.contains("frame 0, column 0") && err.contains("at least 0.0001 s"),
        "{err}"
    );
    // Control: frames of exactly the bound are a clip (39 frames of 0.1 ms).
    let out = check("fast.txt", "0.0001");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let _ = std::fs::remove_dir_all(&dir);
}
