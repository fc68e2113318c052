//! The shipped clips and their training settings: the 15 clip files and `motions/clips.toml` are
//! compiled in ([`ClipSource`], [`ClipSettings`]), so an installed binary has them wherever it runs.
//!
//! DeepMimic trains each clip with its own argument file; what differs between them is which bodies
//! end an episode when they touch the ground (crawl's hands and knees, a getup's back) and the
//! longest training episode. [`Catalogue::settings`] gives a shipped clip's entry and
//! [`Catalogue::defaults`] what a clip file of the user's own takes.
//!
//! ```
//! let catalogue = kinematics::catalogue::shipped();
//! let crawl = catalogue.settings("crawl").unwrap();
//! assert_eq!(crawl.fall_contact_bodies, ["root", "chest", "neck"]);
//! assert!(catalogue.settings("getup_faceup").unwrap().fall_contact_bodies.is_empty());
//! assert_eq!(catalogue.settings("kick").unwrap().time_limit_s, 4.0);
//! assert_eq!(catalogue.defaults().fall_contact_bodies.len(), 13); // all but the two feet
//! ```

use std::collections::BTreeMap;
use std::sync::OnceLock;

use serde::{Deserialize, Serialize};

use crate::Skeleton;

/// The text of `motions/clips.toml` as compiled in.
pub const CLIPS_TOML: &str = include_str!("../../../motions/clips.toml");

/// How episodes of one clip are trained.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClipSettings {
    /// Bodies whose contact with the ground ends an episode as a fall, by name; empty: no contact
    /// ends one.
    pub fall_contact_bodies: Vec<String>,
    /// The longest training episode (s). A one-shot clip ends its episodes at its end before this.
    pub time_limit_s: f64,
}

/// A clip's entry as written: only what differs from the defaults.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct Overrides {
    fall_contact_bodies: Option<Vec<String>>,
    time_limit_s: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CatalogueFile {
    defaults: ClipSettings,
    #[serde(default)]
    clips: BTreeMap<String, Overrides>,
}

/// Why a settings file or a list of body names was refused.
#[derive(Debug, thiserror::Error, PartialEq)]
#[non_exhaustive]
pub enum CatalogueError {
    /// The file is not valid TOML of the expected shape.
    #[error("{file}: {message}")]
    Parse {
        /// The file's name.
        file: String,
        /// What was wrong (from the TOML reader).
        message: String,
    },
    /// A body name that the skeleton does not have.
    #[error(transparent)]
    UnknownBody(#[from] UnknownBody),
    /// A time limit that is not a positive number of seconds.
    #[error("{field}: expected a positive number of seconds, found {found}")]
    TimeLimit {
        /// The field (`clips.kick.time_limit_s`).
        field: String,
        /// The value found.
        found: f64,
    },
}

/// A body name the skeleton does not have.
#[derive(Debug, thiserror::Error, PartialEq)]
#[error("{field}: no body named {name:?}; the bodies are {}", valid.join(", "))]
pub struct UnknownBody {
    /// Where the name was given (`fall_contact_bodies`, `clips.crawl.fall_contact_bodies`).
    pub field: String,
    /// The name given.
    pub name: String,
    /// The skeleton's body names.
    pub valid: Vec<String>,
}

/// The indices of the named bodies of `skeleton`, in the order given (duplicates kept), or an error
/// naming the first unknown one and listing the valid names. `field` says where the names came
/// from, for the message.
pub fn body_indices(skeleton: &Skeleton, names: &[String], field: &str) -> Result<Vec<usize>, UnknownBody> {
    names
        .iter()
        .map(|name| {
            skeleton
                .bodies
                .iter()
                .position(|b| &b.name == name)
                .ok_or_else(|| UnknownBody {
                    field: field.to_owned(),
                    name: name.clone(),
                    valid: skeleton.bodies.iter().map(|b| b.name.clone()).collect(),
                })
        })
        .collect()
}

/// Clips' settings: the defaults and each named clip's.
#[derive(Clone, Debug, PartialEq)]
pub struct Catalogue {
    defaults: ClipSettings,
    clips: BTreeMap<String, ClipSettings>,
}

impl Catalogue {
    /// Parses a settings file (`file` names it in messages), checking every body name against
    /// `skeleton` and every time limit.
    pub fn parse(text: &str, file: &str, skeleton: &Skeleton) -> Result<Self, CatalogueError> {
        let parsed: CatalogueFile = toml::from_str(text).map_err(|e| CatalogueError::Parse {
            file: file.to_owned(),
            message: e.to_string(),
        })?;
        let check = |field: &str, s: &ClipSettings| -> Result<(), CatalogueError> {
            body_indices(
                skeleton,
                &s.fall_contact_bodies,
                &format!("{file}: {field}.fall_contact_bodies"),
            )?;
            if !(s.time_limit_s.is_finite() && s.time_limit_s > 0.0) {
                return Err(CatalogueError::TimeLimit {
                    field: format!("{file}: {field}.time_limit_s"),
                    found: s.time_limit_s,
                });
            }
            Ok(())
        };
        check("defaults", &parsed.defaults)?;
        let mut clips = BTreeMap::new();
        for (name, o) in parsed.clips {
            let settings = ClipSettings {
                fall_contact_bodies: o
                    .fall_contact_bodies
                    .unwrap_or_else(|| parsed.defaults.fall_contact_bodies.clone()),
                time_limit_s: o.time_limit_s.unwrap_or(parsed.defaults.time_limit_s),
            };
            check(&format!("clips.{name}"), &settings)?;
            clips.insert(name, settings);
        }
        Ok(Catalogue {
            defaults: parsed.defaults,
            clips,
        })
    }

    /// What a clip without an entry (a user's own file) takes.
    #[must_use]
    pub fn defaults(&self) -> &ClipSettings {
        &self.defaults
    }

    /// The settings of the clip named `name` (`walk`, `crawl`, …), if it has an entry.
    #[must_use]
    pub fn settings(&self, name: &str) -> Option<&ClipSettings> {
        self.clips.get(name)
    }

    /// The settings of `name` if it has an entry, else the defaults.
    #[must_use]
    pub fn settings_or_defaults(&self, name: &str) -> &ClipSettings {
        self.settings(name).unwrap_or(&self.defaults)
    }

    /// The clips with an entry, in alphabetical order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.clips.keys().map(String::as_str)
    }
}

/// The shipped clips' files, compiled in (`motions/humanoid3d_<name>.txt`): an installed binary
/// has them wherever it runs. `the_shipped_catalogue_parses_and_names_every_shipped_clip` holds
/// that these, the files in `motions/` and the entries of `clips.toml` are the same 15.
const SHIPPED_CLIPS: [(&str, &str); 15] = [
    ("backflip", include_str!("../../../motions/humanoid3d_backflip.txt")),
    ("cartwheel", include_str!("../../../motions/humanoid3d_cartwheel.txt")),
    ("crawl", include_str!("../../../motions/humanoid3d_crawl.txt")),
    ("dance_a", include_str!("../../../motions/humanoid3d_dance_a.txt")),
    ("dance_b", include_str!("../../../motions/humanoid3d_dance_b.txt")),
    (
        "getup_facedown",
        include_str!("../../../motions/humanoid3d_getup_facedown.txt"),
    ),
    (
        "getup_faceup",
        include_str!("../../../motions/humanoid3d_getup_faceup.txt"),
    ),
    ("jump", include_str!("../../../motions/humanoid3d_jump.txt")),
    ("kick", include_str!("../../../motions/humanoid3d_kick.txt")),
    ("punch", include_str!("../../../motions/humanoid3d_punch.txt")),
    ("roll", include_str!("../../../motions/humanoid3d_roll.txt")),
    ("run", include_str!("../../../motions/humanoid3d_run.txt")),
    ("spin", include_str!("../../../motions/humanoid3d_spin.txt")),
    ("spinkick", include_str!("../../../motions/humanoid3d_spinkick.txt")),
    ("walk", include_str!("../../../motions/humanoid3d_walk.txt")),
];

/// The names of the shipped clips (`backflip`, …, `walk`), in alphabetical order.
#[must_use]
pub fn shipped_clip_names() -> Vec<&'static str> {
    SHIPPED_CLIPS.iter().map(|(n, _)| *n).collect()
}

/// The text of a shipped clip's file, compiled in.
#[must_use]
pub fn shipped_clip_text(name: &str) -> Option<&'static str> {
    SHIPPED_CLIPS.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// Where a clip comes from: a file of the user's, or a shipped clip by name.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ClipSource {
    /// A clip file.
    File(std::path::PathBuf),
    /// A shipped clip (its name), read from the compiled-in text.
    Shipped(&'static str),
}

/// A clip name that is neither a file nor a shipped clip.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
#[error("no clip {name:?}: not a file, and not a shipped clip (shipped: {})", shipped_clip_names().join(", "))]
pub struct UnknownClip {
    /// The name given.
    pub name: String,
}

impl ClipSource {
    /// A file at `name_or_path` if there is one, else the shipped clip of that name, else an error
    /// listing the shipped clips.
    pub fn resolve(name_or_path: &str) -> Result<ClipSource, UnknownClip> {
        let path = std::path::Path::new(name_or_path);
        if path.is_file() {
            return Ok(ClipSource::File(path.to_owned()));
        }
        SHIPPED_CLIPS
            .iter()
            .find(|(n, _)| *n == name_or_path)
            .map(|(n, _)| ClipSource::Shipped(n))
            .ok_or_else(|| UnknownClip {
                name: name_or_path.to_owned(),
            })
    }

    /// Reads the clip for `skeleton`. A shipped clip's messages name it as
    /// `motions/humanoid3d_<name>.txt`.
    pub fn load(&self, skeleton: &Skeleton, options: crate::ClipOptions) -> Result<crate::Clip, crate::ClipFileError> {
        match self {
            ClipSource::File(path) => crate::Clip::load(path, skeleton, options),
            ClipSource::Shipped(name) => {
                let text = shipped_clip_text(name).expect("a shipped name");
                let path = std::path::PathBuf::from(format!("motions/humanoid3d_{name}.txt"));
                let file = crate::ClipFile::parse(text, &path, skeleton)?;
                Ok(crate::Clip::from_file(&file, skeleton, options))
            }
        }
    }

    /// The clip's short name: a shipped clip's, or the file's stem without `humanoid3d_`.
    #[must_use]
    pub fn name(&self) -> String {
        match self {
            ClipSource::Shipped(n) => (*n).to_owned(),
            ClipSource::File(p) => p.file_stem().map_or_else(
                || p.display().to_string(),
                |s| s.to_string_lossy().trim_start_matches("humanoid3d_").to_owned(),
            ),
        }
    }
}

/// The shipped catalogue (`motions/clips.toml`, compiled in), checked against humanoid3d.
///
/// # Panics
/// Never for the file as shipped: `the_shipped_catalogue_parses_and_names_every_shipped_clip` (tests)
/// parses it, so a broken edit fails the tests before it can ship.
#[must_use]
pub fn shipped() -> &'static Catalogue {
    static CATALOGUE: OnceLock<Catalogue> = OnceLock::new();
    CATALOGUE.get_or_init(|| {
        Catalogue::parse(CLIPS_TOML, "motions/clips.toml", &crate::humanoid3d())
            .unwrap_or_else(|e| panic!("the compiled-in motions/clips.toml is invalid: {e}"))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Catalogue, CatalogueError> {
        Catalogue::parse(text, "clips.toml", &crate::humanoid3d())
    }

    #[test]
    fn a_clip_entry_takes_the_defaults_for_what_it_does_not_set() {
        let c = parse(
            "[defaults]\nfall_contact_bodies = [\"root\"]\ntime_limit_s = 20.0\n[clips.a]\ntime_limit_s = 4.0\n[clips.b]\n",
        )
        .unwrap();
        assert_eq!(c.settings("a").unwrap().fall_contact_bodies, ["root"]);
        assert_eq!(c.settings("a").unwrap().time_limit_s, 4.0);
        assert_eq!(c.settings("b").unwrap(), c.defaults());
        assert_eq!(c.settings("c"), None);
        assert_eq!(c.settings_or_defaults("c"), c.defaults());
    }

    #[test]
    fn an_unknown_body_name_is_refused_with_the_valid_names() {
        let e = parse("[defaults]\nfall_contact_bodies = [\"root\"]\ntime_limit_s = 20.0\n[clips.a]\nfall_contact_bodies = [\"left_hand\"]\n")
            .unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("clips.a.fall_contact_bodies"), "{msg}");
        assert!(msg.contains("\"left_hand\""), "{msg}");
        assert!(msg.contains("left_wrist") && msg.contains("root"), "{msg}");
        // Control: the same file with a valid name parses.
        assert!(parse("[defaults]\nfall_contact_bodies = [\"root\"]\ntime_limit_s = 20.0\n[clips.a]\nfall_contact_bodies = [\"left_wrist\"]\n").is_ok());
    }

    #[test]
    fn a_non_positive_time_limit_and_an_unknown_key_are_refused() {
        let e = parse("[defaults]\nfall_contact_bodies = []\ntime_limit_s = 20.0\n[clips.a]\ntime_limit_s = 0.0\n")
            .unwrap_err();
        assert!(e.to_string().contains("clips.a.time_limit_s"), "{e}");
        let e = parse("[defaults]\nfall_contact_bodies = []\ntime_limit_s = 20.0\n[clips.a]\ntime_limit = 4.0\n")
            .unwrap_err();
        assert!(e.to_string().contains("time_limit"), "{e}");
    }

    #[test]
    fn the_shipped_catalogue_parses_and_names_every_shipped_clip() {
        let motions = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../motions");
        let mut files: Vec<String> = std::fs::read_dir(&motions)
            .unwrap()
            .filter_map(|e| {
                let name = e.unwrap().file_name().into_string().unwrap();
                Some(name.strip_prefix("humanoid3d_")?.strip_suffix(".txt")?.to_owned())
            })
            .collect();
        files.sort();
        let catalogue = shipped();
        assert_eq!(catalogue.names().collect::<Vec<_>>(), files);
        assert_eq!(shipped_clip_names(), files);
        // The compiled-in texts are the files, byte for byte, and load.
        let skeleton = crate::humanoid3d();
        for name in shipped_clip_names() {
            let file = std::fs::read_to_string(motions.join(format!("humanoid3d_{name}.txt"))).unwrap();
            assert_eq!(shipped_clip_text(name), Some(file.as_str()), "{name}");
            let clip = ClipSource::resolve(name)
                .unwrap()
                .load(&skeleton, crate::ClipOptions::default())
                .unwrap();
            assert_eq!(clip.name, name);
        }
        let e = ClipSource::resolve("moonwalk").unwrap_err().to_string();
        assert!(e.contains("moonwalk") && e.contains("spinkick, walk"), "{e}");
        assert_eq!(files.len(), 15);
        // DeepMimic's argument files (reference notes, 6.2a).
        let all_but_feet = catalogue.defaults().fall_contact_bodies.clone();
        assert!(!all_but_feet.iter().any(|b| b.ends_with("_ankle")));
        assert_eq!(all_but_feet.len(), 13);
        let cartwheel = &catalogue.settings("cartwheel").unwrap().fall_contact_bodies;
        let expected: Vec<String> = all_but_feet
            .iter()
            .filter(|b| !b.ends_with("_wrist"))
            .cloned()
            .collect();
        assert_eq!(cartwheel, &expected);
        for name in ["getup_facedown", "getup_faceup", "roll"] {
            assert!(
                catalogue.settings(name).unwrap().fall_contact_bodies.is_empty(),
                "{name}"
            );
        }
        for name in files.iter().map(String::as_str) {
            let expected_limit = if matches!(name, "kick" | "punch") { 4.0 } else { 20.0 };
            assert_eq!(catalogue.settings(name).unwrap().time_limit_s, expected_limit, "{name}");
        }
    }
}
