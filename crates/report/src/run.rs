//! One run (one seed of one arm of one clip): its tests, when it first and stably reached each
//! return level, its area under the learning curve, and its final return.

use std::path::Path;

use serde::Deserialize;

use super::ReportError;
use crate::metrics::MetricsTable;

/// Levels of normalised test return whose crossing the report times.
pub const LEVELS: [f64; 3] = [0.7, 0.8, 0.9];

/// Consecutive tests at or above a level for it to count as sustained (the first of them is timed).
pub const SUSTAIN_TESTS: usize = 3;

/// Tests averaged for the final return when a run has no `evaluation.json`.
pub const FINAL_TESTS: usize = 3;

/// One test of a run: a row of `metrics.csv` with `normalized_test_return` filled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Test {
    /// Samples trained when the test ran.
    pub samples: f64,
    /// Seconds since the run started (continuing across resumes).
    pub wall_s: f64,
    /// Normalised test return, in `[0, 1]`.
    pub normalized_return: f64,
}

/// When a run reached a level, or, if it did not, the censoring value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    /// Samples at the crossing test; the experiment's budget when not reached.
    pub samples: f64,
    /// Wall seconds at the crossing test; the run's last `wall_s` when not reached.
    pub wall_s: f64,
    /// Whether the level was reached (false: the values above are censored).
    pub reached: bool,
}

/// The first and the sustained crossing of one level.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LevelCrossings {
    /// The level of normalised test return.
    pub level: f64,
    /// The first test at or above the level.
    pub first: Crossing,
    /// The first of [`SUSTAIN_TESTS`] consecutive tests all at or above the level.
    pub sustained: Crossing,
}

/// Where a run's final return comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FinalSource {
    /// `evaluation.json`'s `normalized_return`.
    Evaluation {
        /// Episodes the evaluation ran, when it says.
        episodes: Option<u64>,
    },
    /// The mean of the last this-many tests (at most [`FINAL_TESTS`]).
    LastTests(usize),
}

/// A run's final normalised return and where it comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FinalReturn {
    /// Normalised return, in `[0, 1]`.
    pub value: f64,
    /// Its source.
    pub source: FinalSource,
}

/// The per-run numbers of the report.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSummary {
    /// The experiment's sample budget.
    pub budget_samples: u64,
    /// Samples of the last row of `metrics.csv`.
    pub last_samples: f64,
    /// `wall_s` of the last row of `metrics.csv`.
    pub last_wall_s: f64,
    /// Whether the run trained its whole budget (`last_samples >= budget_samples`).
    pub reached_budget: bool,
    /// The run's tests in order of samples.
    pub tests: Vec<Test>,
    /// Crossings of each of [`LEVELS`], in that order.
    pub levels: Vec<LevelCrossings>,
    /// Mean normalised test return over samples `0..budget` (or `0..last_samples` when
    /// [`auc_partial`](Self::auc_partial)): see [`auc`].
    pub auc: f64,
    /// The run stopped short of its budget, so [`auc`](Self::auc) covers only what it trained.
    pub auc_partial: bool,
    /// Final return; `None` for a run with neither tests nor an evaluation.
    pub final_return: Option<FinalReturn>,
    /// For a run that tests an averaged policy (`policy_average_samples`), the live policy's tests
    /// at the same iterations (`live_normalized_test_return`), and their crossings of each of
    /// [`LEVELS`]: the same training measured with the last iterate. Empty for other runs.
    pub live_tests: Vec<Test>,
    /// Crossings of [`RunSummary::live_tests`] (empty with them).
    pub live_levels: Vec<LevelCrossings>,
}

impl RunSummary {
    /// The crossings of `level` (one of [`LEVELS`]).
    #[must_use]
    pub fn level(&self, level: f64) -> Option<&LevelCrossings> {
        self.levels.iter().find(|l| (l.level - level).abs() < 1e-9)
    }
}

/// The fields of `evaluation.json` the report reads.
#[derive(Deserialize)]
struct EvaluationFile {
    normalized_return: f64,
    #[serde(default)]
    episodes: Option<u64>,
}

/// Reads `run_dir/metrics.csv` (and `run_dir/evaluation.json` when present) and computes the
/// per-run numbers for a sample budget of `budget` (> 0).
pub fn run_summary(run_dir: &Path, budget: u64) -> Result<RunSummary, ReportError> {
    let path = run_dir.join("metrics.csv");
    if !path.is_file() {
        return Err(ReportError::Io {
            path,
            source: std::io::ErrorKind::NotFound.into(),
        });
    }
    let table = MetricsTable::read(&path).map_err(|reason| ReportError::Metrics {
        path: path.clone(),
        reason,
    })?;
    let column = |name: &str| {
        table.column_index(name).ok_or_else(|| ReportError::Metrics {
            path: path.clone(),
            reason: format!("no column {name:?} (columns: {})", table.columns.join(",")),
        })
    };
    let (si, wi, ri) = (column("samples")?, column("wall_s")?, column("normalized_test_return")?);
    // Files from before the live column have none.
    let li = table.column_index("live_normalized_test_return");
    let (mut last_samples, mut last_wall_s) = (0.0, 0.0);
    let mut tests: Vec<Test> = Vec::new();
    let mut live_tests: Vec<Test> = Vec::new();
    for row in &table.rows {
        let (samples, wall_s) = (row[si], row[wi]);
        if !samples.is_finite() {
            continue;
        }
        // A resume from an earlier checkpoint rewrites rows past it: the later rows supersede.
        for t in [&mut tests, &mut live_tests] {
            while t.last().is_some_and(|t| t.samples >= samples) {
                t.pop();
            }
        }
        last_samples = samples;
        if wall_s.is_finite() {
            last_wall_s = wall_s;
        }
        for (t, i) in [(&mut tests, Some(ri)), (&mut live_tests, li)] {
            if let Some(i) = i
                && row[i].is_finite()
                && wall_s.is_finite()
            {
                t.push(Test {
                    samples,
                    wall_s,
                    normalized_return: row[i],
                });
            }
        }
    }
    let budget_f = budget as f64;
    let reached_budget = last_samples >= budget_f;
    let curve: Vec<(f64, f64)> = tests.iter().map(|t| (t.samples, t.normalized_return)).collect();
    let auc_end = if reached_budget { budget_f } else { last_samples };
    Ok(RunSummary {
        budget_samples: budget,
        last_samples,
        last_wall_s,
        reached_budget,
        levels: crossings(&tests, budget_f, last_samples, last_wall_s),
        auc: auc(&curve, auc_end),
        auc_partial: !reached_budget,
        final_return: final_return(run_dir, &tests)?,
        tests,
        live_levels: if live_tests.is_empty() {
            Vec::new()
        } else {
            crossings(&live_tests, budget_f, last_samples, last_wall_s)
        },
        live_tests,
    })
}

/// When `tests` first and stably reached each of [`LEVELS`], censored at the budget (or the last
/// row, if later) and the last wall time when not reached.
fn crossings(tests: &[Test], budget_f: f64, last_samples: f64, last_wall_s: f64) -> Vec<LevelCrossings> {
    LEVELS
        .iter()
        .map(|&level| {
            // The last iteration can overshoot the budget by part of a batch: a level first
            // reached there must not rank after the runs that never reached it.
            let censored = Crossing {
                samples: budget_f.max(last_samples),
                wall_s: last_wall_s,
                reached: false,
            };
            let at = |i: Option<usize>| {
                i.map_or(censored, |i| Crossing {
                    samples: tests[i].samples,
                    wall_s: tests[i].wall_s,
                    reached: true,
                })
            };
            LevelCrossings {
                level,
                first: at(first_at_or_above(tests, level, 1)),
                sustained: at(first_at_or_above(tests, level, SUSTAIN_TESTS)),
            }
        })
        .collect()
}

/// Index of the first test that starts a run of `consecutive` tests all `>= level`.
#[must_use]
pub fn first_at_or_above(tests: &[Test], level: f64, consecutive: usize) -> Option<usize> {
    tests
        .windows(consecutive.max(1))
        .position(|w| w.iter().all(|t| t.normalized_return >= level))
}

/// Area under the curve `(x, y)` (sorted by x) over `0..end`, divided by `end`: the curve is 0
/// before its first point, linear between points and held at its last value up to `end`; points
/// past `end` only shape the segment that crosses it. 0 for an empty curve or `end <= 0`.
#[must_use]
pub fn auc(curve: &[(f64, f64)], end: f64) -> f64 {
    if end <= 0.0 {
        return 0.0;
    }
    let mut area = 0.0;
    for w in curve.windows(2) {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        if x0 >= end {
            break;
        }
        let xe = x1.min(end);
        let ye = if x1 > x0 {
            y0 + (y1 - y0) * (xe - x0) / (x1 - x0)
        } else {
            y1
        };
        area += (xe - x0) * (y0 + ye) / 2.0;
    }
    if let Some(&(x, y)) = curve.last()
        && x < end
    {
        area += y * (end - x);
    }
    area / end
}

fn final_return(run_dir: &Path, tests: &[Test]) -> Result<Option<FinalReturn>, ReportError> {
    let path = run_dir.join("evaluation.json");
    if path.is_file() {
        let text = std::fs::read_to_string(&path).map_err(|source| ReportError::Io {
            path: path.clone(),
            source,
        })?;
        let eval: EvaluationFile = serde_json::from_str(&text).map_err(|source| ReportError::Json {
            path: path.clone(),
            source,
        })?;
        return Ok(Some(FinalReturn {
            value: eval.normalized_return,
            source: FinalSource::Evaluation {
                episodes: eval.episodes,
            },
        }));
    }
    Ok(last_tests_mean(tests).map(|value| FinalReturn {
        value,
        source: FinalSource::LastTests(tests.len().min(FINAL_TESTS)),
    }))
}

/// Mean normalised return of the last [`FINAL_TESTS`] tests (fewer if the run has fewer); `None`
/// without tests.
#[must_use]
pub fn last_tests_mean(tests: &[Test]) -> Option<f64> {
    let last = &tests[tests.len().saturating_sub(FINAL_TESTS)..];
    (!last.is_empty()).then(|| last.iter().map(|t| t.normalized_return).sum::<f64>() / last.len() as f64)
}

#[cfg(test)]
mod tests {
    use super::super::fixture;
    use super::*;

    const M: f64 = 1e6;

    /// Iterations every 0.05 M samples up to 1.0 M, tests every 0.1 M up to 0.9 M, and a wall
    /// clock that is not proportional to samples (10 s start-up, then 1 ms per sample).
    fn example_run(name: &str) -> std::path::PathBuf {
        let returns = [0.5, 0.75, 0.85, 0.7, 0.82, 0.86, 0.91, 0.88, 0.92];
        let rows: Vec<(f64, f64, Option<f64>)> = (1..=20)
            .map(|i| {
                let samples = 0.05 * M * f64::from(i);
                let test = (i % 2 == 0 && i <= 18).then(|| returns[(i / 2 - 1) as usize]);
                (samples, 10.0 + samples / 1e3, test)
            })
            .collect();
        let dir = fixture::temp_dir(name);
        fixture::write_metrics(&dir, &rows);
        dir
    }

    fn assert_crossing(c: Crossing, samples_m: f64, wall_s: f64, reached: bool) {
        assert!((c.samples - samples_m * M).abs() < 1e-3, "{c:?} vs {samples_m} M");
        assert!((c.wall_s - wall_s).abs() < 1e-6, "{c:?} vs {wall_s} s");
        assert_eq!(c.reached, reached, "{c:?}");
    }

    #[test]
    fn crossings_first_and_sustained_with_censoring() {
        let dir = example_run("crossings");
        let run = run_summary(&dir, 1_000_000).unwrap();
        assert_eq!(run.tests.len(), 9);
        assert!(run.reached_budget);
        assert!((run.last_wall_s - 1010.0).abs() < 1e-9);
        // 0.7: first 0.75 at 0.2 M; 0.75, 0.85, 0.7 are all >= 0.7, so sustained from there too.
        let l = run.level(0.7).unwrap();
        assert_crossing(l.first, 0.2, 210.0, true);
        assert_crossing(l.sustained, 0.2, 210.0, true);
        // 0.8: first 0.85 at 0.3 M, then 0.7 breaks it; 0.82, 0.86, 0.91 from 0.5 M.
        let l = run.level(0.8).unwrap();
        assert_crossing(l.first, 0.3, 310.0, true);
        assert_crossing(l.sustained, 0.5, 510.0, true);
        // 0.9: first 0.91 at 0.7 M; never three in a row (0.88 breaks it, 0.92 is the last test).
        let l = run.level(0.9).unwrap();
        assert_crossing(l.first, 0.7, 710.0, true);
        assert_crossing(l.sustained, 1.0, 1010.0, false);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn auc_by_hand_with_the_hold_after_the_last_test() {
        // 0 on [0, 0.1 M); trapezoids 0.1 × ((0.5 + 0.92) / 2 + 0.75 + 0.85 + 0.7 + 0.82 + 0.86 +
        // 0.91 + 0.88) = 0.648; 0.92 held over [0.9, 1.0] M: 0.092. Total 0.740 over a 1 M budget.
        let dir = example_run("auc");
        let run = run_summary(&dir, 1_000_000).unwrap();
        assert!((run.auc - 0.740).abs() < 1e-9, "{}", run.auc);
        assert!(!run.auc_partial);
        // Final return without evaluation.json: mean of 0.91, 0.88, 0.92.
        let f = run.final_return.unwrap();
        assert_eq!(f.source, FinalSource::LastTests(3));
        assert!((f.value - 2.71 / 3.0).abs() < 1e-12, "{f:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_short_run_is_partial_and_censored_at_the_budget() {
        let dir = example_run("partial");
        let run = run_summary(&dir, 2_000_000).unwrap();
        assert!(!run.reached_budget && run.auc_partial);
        // Same area, over the 1 M it trained.
        assert!((run.auc - 0.740).abs() < 1e-9, "{}", run.auc);
        assert_crossing(run.level(0.9).unwrap().sustained, 2.0, 1010.0, false);
        assert_crossing(run.level(0.9).unwrap().first, 0.7, 710.0, true);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn auc_stops_at_a_budget_inside_the_curve() {
        // Budget 0.75 M: tests 0.1..0.7 M, then the segment 0.91 → 0.88 cut at 0.75 M (0.895).
        // 0.1 × ((0.5 + 0.91) / 2 + 0.75 + 0.85 + 0.7 + 0.82 + 0.86) + 0.05 × (0.91 + 0.895) / 2
        // = 0.513625, over 0.75 M.
        let curve = [(0.1, 0.5), (0.2, 0.75), (0.3, 0.85), (0.4, 0.7), (0.5, 0.82)];
        let curve: Vec<(f64, f64)> = curve
            .into_iter()
            .chain([(0.6, 0.86), (0.7, 0.91), (0.8, 0.88)])
            .collect();
        assert!((auc(&curve, 0.75) - 0.513_625 / 0.75).abs() < 1e-12);
        assert_eq!(auc(&[], 1.0), 0.0);
        assert!((auc(&[(0.5, 1.0)], 1.0) - 0.5).abs() < 1e-12);
    }

    /// Invariant: a run that tests an averaged policy and the live one has the live policy's
    /// crossings timed from its own column, at the same rows; a resume that rewinds supersedes
    /// both. Control: a run without the live column has none, and its averaged crossings are
    /// unchanged by the live column's presence.
    #[test]
    fn the_live_policys_tests_are_timed_from_their_own_column() {
        let dir = fixture::temp_dir("live-column");
        let averaged = [0.5, 0.81, 0.82, 0.85, 0.86, 0.9, 0.91, 0.92];
        let live = [0.6, 0.82, 0.7, 0.85, 0.79, 0.88, 0.84, 0.86];
        let row = |i: usize| {
            (
                (i + 1) as f64 * 1e5,
                (i + 1) as f64 * 10.0,
                Some(averaged[i]),
                Some(live[i]),
            )
        };
        // A run killed after testing at 0.7 and 0.8 M (junk here) and resumed from 0.6 M: the
        // rewritten rows supersede them.
        let mut rows: Vec<_> = (0..6).map(row).collect();
        rows.extend([(7e5, 65.0, Some(0.1), Some(0.1)), (8e5, 66.0, Some(0.1), Some(0.1))]);
        rows.extend((6..8).map(row));
        fixture::write_metrics_with_live(&dir, &rows);
        let run = run_summary(&dir, 1_000_000).unwrap();
        let at = |levels: &[LevelCrossings], level: f64| *levels.iter().find(|l| l.level == level).unwrap();
        assert_eq!(run.live_tests.len(), 8);
        assert_eq!(run.live_tests[6].normalized_return, 0.84);
        let (a, l) = (at(&run.levels, 0.8), at(&run.live_levels, 0.8));
        assert_crossing(a.first, 0.2, 20.0, true);
        assert_crossing(a.sustained, 0.2, 20.0, true);
        assert_crossing(l.first, 0.2, 20.0, true);
        assert_crossing(l.sustained, 0.6, 60.0, true);
        assert!(!at(&run.live_levels, 0.9).first.reached);
        // Control: the same averaged tests without the live column.
        let rows: Vec<_> = rows.iter().map(|&(s, w, t, _)| (s, w, t)).collect();
        fixture::write_metrics(&dir, &rows);
        let plain = run_summary(&dir, 1_000_000).unwrap();
        assert!(plain.live_tests.is_empty() && plain.live_levels.is_empty());
        assert_eq!(plain.levels, run.levels);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn evaluation_json_gives_the_final_return() {
        let dir = example_run("evaluation");
        std::fs::write(
            dir.join("evaluation.json"),
            r#"{"episodes": 32, "normalized_return": 0.875, "normalized_return_sd": 0.1, "mean_return": 5.0}"#,
        )
        .unwrap();
        let f = run_summary(&dir, 1_000_000).unwrap().final_return.unwrap();
        assert_eq!(f.value, 0.875);
        assert_eq!(f.source, FinalSource::Evaluation { episodes: Some(32) });
        std::fs::write(dir.join("evaluation.json"), r#"{"episodes": 32}"#).unwrap();
        let err = run_summary(&dir, 1_000_000).unwrap_err().to_string();
        assert!(
            err.contains("evaluation.json") && err.contains("normalized_return"),
            "{err}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_missing_column_is_an_error_naming_file_and_column() {
        let dir = fixture::temp_dir("column");
        std::fs::write(dir.join("metrics.csv"), "iteration,samples\n1,100\n").unwrap();
        let err = run_summary(&dir, 100).unwrap_err().to_string();
        assert!(err.contains("metrics.csv") && err.contains("wall_s"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_resume_that_rewinds_supersedes_the_later_rows() {
        let dir = fixture::temp_dir("rewind");
        let rows = [
            (100.0, 1.0, Some(0.2)),
            (200.0, 2.0, Some(0.9)),
            (100.0, 3.0, Some(0.3)), // resumed from the checkpoint at 100
            (200.0, 4.0, Some(0.4)),
        ];
        fixture::write_metrics(&dir, &rows);
        let run = run_summary(&dir, 200).unwrap();
        let returns: Vec<f64> = run.tests.iter().map(|t| t.normalized_return).collect();
        assert_eq!(returns, vec![0.3, 0.4]);
        assert_eq!(run.last_wall_s, 4.0);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
