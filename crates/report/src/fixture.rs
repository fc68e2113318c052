//! Synthetic run directories for the report's tests.

use std::path::{Path, PathBuf};

use crate::metrics::COLUMNS;

/// A fresh, empty directory under the system temp dir, unique to this process and `name`.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mimic-report-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Writes `dir/metrics.csv` with the real columns: one row per `(samples, wall_s, test return)`,
/// the test cell empty where `None`, the live test column empty (a run that does not average), other
/// columns filled with a placeholder.
pub fn write_metrics(dir: &Path, rows: &[(f64, f64, Option<f64>)]) {
    let rows: Vec<_> = rows.iter().map(|&(s, w, t)| (s, w, t, None)).collect();
    write_metrics_with_live(dir, &rows);
}

/// [`write_metrics`] of a run that averages its policy: rows of `(samples, wall_s, test return,
/// live policy's test return)`.
pub fn write_metrics_with_live(dir: &Path, rows: &[(f64, f64, Option<f64>, Option<f64>)]) {
    std::fs::create_dir_all(dir).unwrap();
    let mut text = COLUMNS.join(",") + "\n";
    for (i, &(samples, wall_s, test, live)) in rows.iter().enumerate() {
        let cells: Vec<String> = COLUMNS
            .iter()
            .map(|&c| match c {
                "iteration" => format!("{}", i + 1),
                "samples" => format!("{samples}"),
                "wall_s" => format!("{wall_s}"),
                "normalized_test_return" | "test_return" => test.map_or(String::new(), |r| format!("{r}")),
                "live_normalized_test_return" => live.map_or(String::new(), |r| format!("{r}")),
                _ => "0.5".to_owned(),
            })
            .collect();
        text += &cells.join(",");
        text += "\n";
    }
    std::fs::write(dir.join("metrics.csv"), text).unwrap();
}
