//! `ppo --clip NAME` trains with the clip's own settings from `motions/clips.toml` and saves them
//! in `config.json`; a config file overrides them; an unknown body name is refused with the list of
//! valid ones.
mod common;
use common::{ppo, temp_dir};

/// Trains a run of one iteration (256 samples, tiny networks, no tests or final evaluation) with
/// `settings` as its config file and returns its saved config.
fn tiny_run(dir: &std::path::Path, name: &str, clip: &str, settings: &str) -> serde_json::Value {
    let out = dir.join(name);
    let file = dir.join(format!("{name}.toml"));
    let base = "samples = 256\nnum_envs = 2\nnum_steps = 128\nhidden = [8]\nminibatch_size = 128\n\
                threads = 1\ntest_every = 0\nfinal_episodes = 0\n";
    std::fs::write(&file, format!("{base}{settings}")).unwrap();
    let run = ppo(&[
        "--clip",
        clip,
        "--config",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
    .output()
    .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let text = std::fs::read_to_string(out.join("config.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

#[test]
fn a_shipped_clip_trains_with_its_own_settings_and_a_config_file_overrides_them() {
    let dir = temp_dir("clip-settings");
    let crawl = tiny_run(&dir, "crawl", "crawl", "");
    assert_eq!(
        crawl["fall_contact_bodies"],
        serde_json::json!(["root", "chest", "neck"])
    );
    assert_eq!(crawl["episode_time_limit_s"], 20.0);
    let kick = tiny_run(&dir, "kick", "kick", "");
    assert_eq!(kick["episode_time_limit_s"], 4.0);
    assert_eq!(kick["fall_contact_bodies"].as_array().unwrap().len(), 13);
    // Control: crawl again, with a config file that names its own bodies and limit.
    let own = tiny_run(
        &dir,
        "crawl-own",
        "crawl",
        "fall_contact_bodies = [\"root\", \"left_wrist\"]\nepisode_time_limit_s = 3.5\n",
    );
    assert_eq!(own["fall_contact_bodies"], serde_json::json!(["root", "left_wrist"]));
    assert_eq!(own["episode_time_limit_s"], 3.5);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_clip_file_of_the_users_own_takes_the_defaults() {
    let dir = temp_dir("clip-settings-own");
    let clip = dir.join("humanoid3d_crawl.txt");
    // The shipped crawl under the user's own path: a file takes the defaults, not crawl's entry.
    std::fs::copy(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../motions/humanoid3d_crawl.txt"),
        &clip,
    )
    .unwrap();
    let own = tiny_run(&dir, "own", clip.to_str().unwrap(), "");
    assert_eq!(own["fall_contact_bodies"].as_array().unwrap().len(), 13);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_unknown_fall_body_is_refused_with_the_valid_names() {
    let dir = temp_dir("clip-settings-bad");
    let file = dir.join("bad.toml");
    std::fs::write(&file, "fall_contact_bodies = [\"root\", \"left_hand\"]\n").unwrap();
    let out = dir.join("run");
    let run = ppo(&[
        "--clip",
        "walk",
        "--samples",
        "256",
        "--config",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
    .output()
    .unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{err}");
    assert!(
        err.contains("fall_contact_bodies") && err.contains("\"left_hand\"") && err.contains("left_wrist"),
        "{err}"
    );
    assert!(!out.join("config.json").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// A saved `config.json` carries its clip's resolved settings; given with another `--clip`, the new
/// clip takes its own settings, not the old one's. Control: settings the file chose itself (not
/// its clip's) are kept.
#[test]
fn another_clip_over_a_saved_config_takes_its_own_settings() {
    let dir = temp_dir("clip-settings-switch");
    tiny_run(&dir, "crawl", "crawl", "");
    let saved = dir.join("crawl").join("config.json");
    let run = |out: &str, config: &std::path::Path| -> serde_json::Value {
        let out = dir.join(out);
        let r = ppo(&[
            "--config",
            config.to_str().unwrap(),
            "--clip",
            "kick",
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        serde_json::from_str(&std::fs::read_to_string(out.join("config.json")).unwrap()).unwrap()
    };
    let kick = run("kick", &saved);
    assert_eq!(kick["episode_time_limit_s"], 4.0);
    assert_eq!(kick["fall_contact_bodies"].as_array().unwrap().len(), 13);
    // Control: a crawl config that chose its own bodies keeps them under --clip kick.
    tiny_run(&dir, "own", "crawl", "fall_contact_bodies = [\"root\"]\n");
    let own = run("kick-own", &dir.join("own").join("config.json"));
    assert_eq!(own["fall_contact_bodies"], serde_json::json!(["root"]));
    assert_eq!(own["episode_time_limit_s"], 4.0);
    let _ = std::fs::remove_dir_all(&dir);
}
