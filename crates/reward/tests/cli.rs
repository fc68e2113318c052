//! Invariant: `reward compare` prints the documented JSON, and a malformed clip exits non-zero with
//! the file, frame and column.
use std::path::PathBuf;
use std::process::Command;

fn motion(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../motions")
        .join(format!("humanoid3d_{name}.txt"))
}

#[test]
fn compare_json_has_mean_terms_losses_and_per_frame() {
    let out = Command::new(env!("CARGO_BIN_EXE_reward"))
        .args(["compare"])
        .arg(motion("run"))
        .arg(motion("walk"))
        .args(["--window", "0.3", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "pose",
        "velocity",
        "end_effector",
        "root",
        "com",
        "motion",
        "total",
        "lp",
        "lr",
        "lm",
    ] {
        assert!(v["mean"][key].is_number(), "mean.{key} missing: {}", v["mean"]);
    }
    let frames = v["per_frame"].as_array().unwrap();
    assert_eq!(frames.len(), 39);
    assert!(frames[0]["motion"].is_null() && frames[38]["motion"].is_number());
    assert_eq!(v["window_s"], 0.3);
    let total = v["mean"]["total"].as_f64().unwrap();
    assert!(total > 0.0 && total < 0.6, "run vs walk total {total}");
}

#[test]
fn compare_table_is_readable() {
    let out = Command::new(env!("CARGO_BIN_EXE_reward"))
        .arg("compare")
        .arg(motion("walk"))
        .arg(motion("walk"))
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("total") && text.contains("1.0000") && text.contains("L_M"),
        "{text}"
    );
}

#[test]
fn malformed_clip_exits_nonzero_naming_file_frame_column() {
    let dir = std::env::temp_dir().join(format!("mimic-reward-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.txt");
    let walk = std::fs::read_to_string(motion("walk")).unwrap();
    // Corrupt frame 2's root height.
    let mut v: serde_json::Value = serde_json::from_str(&walk).unwrap();
    v["Frames"][2][2] = serde_json::Value::String("oops".into());
    std::fs::write(&bad, v.to_string()).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_reward"))
        .arg("compare")
        .arg(&bad)
        .arg(motion("walk"))
        .arg("--json")
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.txt") && err.contains("frame 2, column 2 (root position y)"),
        "{err}"
    );
}
