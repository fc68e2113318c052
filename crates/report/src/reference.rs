//! Published results to set an experiment against: `DIR/reference.toml`, optional.
//!
//! ```toml
//! source = "DeepMimic (Peng et al. 2018), Table 2"
//! [clips.walk]
//! samples = 61_000_000
//! normalized_return = 0.985
//! ```
//!
//! With it, the report gains a table per baseline run set: each clip's final evaluations (mean and
//! every seed), whether any evaluation episode fell, the samples per run against the reference's,
//! and whether the mean is at or above the reference's normalised return.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use serde::Deserialize;

use super::ReportError;
use super::run::FinalSource;
use super::summary::ReportSummary;

/// The file's name in an experiment directory.
pub const REFERENCE_FILE: &str = "reference.toml";

/// Published results, per clip.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reference {
    /// Where the numbers come from, quoted in the report.
    pub source: String,
    /// Clip folder name → its published result.
    pub clips: BTreeMap<String, ReferenceClip>,
}

/// One clip's published result.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceClip {
    /// Samples the published policy trained on.
    pub samples: u64,
    /// Its normalised return.
    pub normalized_return: f64,
}

fn read_text(path: &Path) -> Result<String, ReportError> {
    std::fs::read_to_string(path).map_err(|source| ReportError::Io {
        path: path.to_owned(),
        source,
    })
}

/// Reads `dir/reference.toml` if there is one.
pub fn read(dir: &Path) -> Result<Option<Reference>, ReportError> {
    let path = dir.join(REFERENCE_FILE);
    if !path.is_file() {
        return Ok(None);
    }
    let text = read_text(&path)?;
    let reference: Reference = toml::from_str(&text).map_err(|e| ReportError::Spec {
        path: path.clone(),
        reason: e.to_string(),
    })?;
    for (clip, r) in &reference.clips {
        if r.samples == 0 || !(r.normalized_return.is_finite() && (0.0..=1.0).contains(&r.normalized_return)) {
            return Err(ReportError::Spec {
                path,
                reason: format!(
                    "clips.{clip}: expected a positive sample count and a normalised return in [0, 1], found {} and {}",
                    r.samples, r.normalized_return
                ),
            });
        }
    }
    Ok(Some(reference))
}

/// Whether the evaluation of a run fell in any episode: `evaluation.json`'s `no_fall_fraction`
/// below 1 (`None` without an evaluation).
fn fell(run_dir: &Path) -> Result<Option<bool>, ReportError> {
    let path = run_dir.join("evaluation.json");
    if !path.is_file() {
        return Ok(None);
    }
    let text = read_text(&path)?;
    let value: serde_json::Value = serde_json::from_str(&text).map_err(|source| ReportError::Json {
        path: path.clone(),
        source,
    })?;
    Ok(value["no_fall_fraction"].as_f64().map(|f| f < 1.0))
}

/// The report's section setting the baseline arm's evaluated runs against `reference`.
pub fn render(summary: &ReportSummary, reference: &Reference, dir: &Path) -> Result<String, ReportError> {
    let spec = &summary.spec;
    let mut s = format!("## Against the reference\n\n{}. ", reference.source);
    s += "Ours: the final evaluation (`final_episodes` deterministic episodes from spread start phases, 32 \
          by default) of each seed that finished, their mean and each seed's value; \"falls\" counts the \
          seeds whose evaluation had a fall. The table gives no interval: with the few seeds a clip has, \
          the per-seed values say more. Samples are per run.\n\n";
    s += "| clip | ours: mean (per seed) | falls | samples | reference | reference samples | ours / reference samples | at or above |\n";
    s += "|---|---|---|---|---|---|---|---|\n";
    let (mut at_or_above, mut compared) = (0, 0);
    for clip in &summary.clips {
        let Some(r) = reference.clips.get(&clip.clip) else {
            continue;
        };
        let Some(arm) = clip.arms.iter().find(|a| a.arm == spec.baseline) else {
            continue;
        };
        let mut values = Vec::new();
        let mut falls = 0;
        for run in &arm.runs {
            let evaluated = matches!(
                run.run.final_return.as_ref().map(|f| &f.source),
                Some(FinalSource::Evaluation { .. })
            );
            if let (true, Some(f)) = (evaluated && run.run.reached_budget, &run.run.final_return) {
                values.push((run.seed, f.value));
                let run_dir = spec.arm_run_dir(dir, &clip.clip, &arm.arm, run.seed);
                falls += usize::from(fell(&run_dir)? == Some(true));
            }
        }
        let budget = spec.budget(&clip.clip);
        let ratio = budget as f64 / r.samples as f64;
        let (ours, verdict, fall_cell) = if values.is_empty() {
            ("not evaluated yet".to_owned(), "—".to_owned(), "—".to_owned())
        } else {
            let mean = values.iter().map(|v| v.1).sum::<f64>() / values.len() as f64;
            let per_seed: Vec<String> = values.iter().map(|(seed, v)| format!("s{seed} {v:.3}")).collect();
            compared += 1;
            let above = mean >= r.normalized_return;
            at_or_above += usize::from(above);
            (
                format!("**{mean:.3}** ({})", per_seed.join(", ")),
                if above { "yes" } else { "no" }.to_owned(),
                format!("{falls} of {}", values.len()),
            )
        };
        let _ = writeln!(
            s,
            "| {} | {ours} | {fall_cell} | {:.1} M | {:.3} | {:.0} M | {ratio:.2} | {verdict} |",
            clip.clip,
            budget as f64 / 1e6,
            r.normalized_return,
            r.samples as f64 / 1e6
        );
    }
    let _ = writeln!(
        s,
        "\nAt or above the reference on {at_or_above} of the {compared} clips evaluated so far.\n"
    );
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read_text(text: &str) -> Result<Option<Reference>, ReportError> {
        let dir = std::env::temp_dir().join(format!("mimic-reference-{}-{}", std::process::id(), text.len()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join(REFERENCE_FILE), text).unwrap();
        let r = read(&dir);
        let _ = std::fs::remove_dir_all(&dir);
        r
    }

    #[test]
    fn a_reference_return_outside_0_to_1_or_an_unknown_key_is_an_error_naming_the_clip() {
        let e = read_text("source = \"x\"\n[clips.walk]\nsamples = 61\nnormalized_return = 98.5\n").unwrap_err();
        assert!(
            e.to_string().contains("clips.walk") && e.to_string().contains("98.5"),
            "{e}"
        );
        let e = read_text("source = \"x\"\n[clips.walk]\nsamples = 61\nreturn = 0.9\n").unwrap_err();
        assert!(e.to_string().contains("return"), "{e}");
        // Control: the same clip with a normalised return reads.
        let r = read_text("source = \"x\"\n[clips.walk]\nsamples = 61\nnormalized_return = 0.985\n")
            .unwrap()
            .unwrap();
        assert_eq!(r.clips["walk"].samples, 61);
        // And a directory without the file has no reference.
        assert_eq!(read(&std::env::temp_dir().join("mimic-no-such-dir")).unwrap(), None);
    }
}
