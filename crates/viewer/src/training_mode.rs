//! Training mode: learning curves of one or more run directories, re-read while training writes.

use std::path::{Path, PathBuf};
use std::time::SystemTime;

use ppo::metrics::MetricsTable;

/// Columns that are axes or counters rather than curves worth plotting on their own.
const AXIS_COLUMNS: [&str; 3] = ["iteration", "samples", "wall_s"];

/// One run directory's `metrics.csv`.
#[derive(Clone, Debug)]
pub struct RunCurves {
    /// The run directory.
    pub dir: PathBuf,
    /// Label in the legend (the directory's name).
    pub name: String,
    /// Its metrics, as last read.
    pub table: MetricsTable,
    /// Why the last read failed, if it did.
    pub error: Option<String>,
    /// Whether its curve is drawn.
    pub shown: bool,
    stamp: Option<(SystemTime, u64)>,
}

impl RunCurves {
    /// A run directory (read on the next [`RunCurves::refresh`]).
    #[must_use]
    pub fn new(dir: &Path, shown: bool) -> Self {
        let name = dir
            .file_name()
            .map_or_else(|| dir.display().to_string(), |n| n.to_string_lossy().into_owned());
        let mut r = RunCurves {
            dir: dir.to_owned(),
            name,
            table: MetricsTable::default(),
            error: None,
            shown,
            stamp: None,
        };
        r.refresh();
        r
    }

    /// Re-reads `metrics.csv` if its modification time or size changed. Returns whether it did.
    pub fn refresh(&mut self) -> bool {
        let path = self.dir.join("metrics.csv");
        let stamp = std::fs::metadata(&path)
            .ok()
            .map(|m| (m.modified().unwrap_or(SystemTime::UNIX_EPOCH), m.len()));
        if stamp.is_some() && stamp == self.stamp {
            return false;
        }
        self.stamp = stamp;
        match MetricsTable::read(&path) {
            Ok(t) => {
                self.table = t;
                self.error = None;
            }
            Err(e) => self.error = Some(e),
        }
        true
    }
}

/// What the plot's x axis shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum XAxis {
    /// Environment samples.
    Samples,
    /// Wall-clock minutes.
    WallMinutes,
}

/// The training view's state.
pub struct TrainingView {
    /// Runs known to the view (opened, or found under [`TrainingView::runs_root`]).
    pub runs: Vec<RunCurves>,
    /// Column plotted.
    pub column: String,
    /// X axis.
    pub x_axis: XAxis,
    /// Folder scanned for run directories (`runs/`).
    pub runs_root: PathBuf,
    /// Text of the "open" field.
    pub open_input: String,
    last_refresh_s: f64,
}

impl TrainingView {
    /// A view listing the run directories under `runs_root`, none shown yet.
    #[must_use]
    pub fn new(runs_root: &Path) -> Self {
        let mut v = TrainingView {
            runs: Vec::new(),
            column: "normalized_test_return".to_owned(),
            x_axis: XAxis::Samples,
            runs_root: runs_root.to_owned(),
            open_input: String::new(),
            last_refresh_s: f64::NEG_INFINITY,
        };
        v.discover();
        v
    }

    /// Adds the run directories under [`TrainingView::runs_root`] that hold a `metrics.csv`.
    pub fn discover(&mut self) {
        let Ok(entries) = std::fs::read_dir(&self.runs_root) else {
            return;
        };
        let mut dirs: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.join("metrics.csv").is_file())
            .collect();
        dirs.sort();
        for d in dirs {
            if !self.runs.iter().any(|r| r.dir == d) {
                self.runs.push(RunCurves::new(&d, false));
            }
        }
    }

    /// Opens `dir` and shows it. An error names the directory and what is missing.
    pub fn open(&mut self, dir: &Path) -> Result<(), String> {
        if !dir.join("metrics.csv").is_file() {
            return Err(format!("{}: not a run directory (no metrics.csv)", dir.display()));
        }
        if let Some(r) = self.runs.iter_mut().find(|r| r.dir == dir) {
            r.shown = true;
        } else {
            self.runs.push(RunCurves::new(dir, true));
        }
        Ok(())
    }

    /// Re-reads changed files at most once a second (`now_s` = egui's time).
    pub fn refresh(&mut self, now_s: f64) {
        if now_s - self.last_refresh_s < 1.0 {
            return;
        }
        self.last_refresh_s = now_s;
        for r in &mut self.runs {
            r.refresh();
        }
    }

    /// Columns present in any shown run, without the axis columns.
    #[must_use]
    pub fn columns(&self) -> Vec<String> {
        let mut cols: Vec<String> = Vec::new();
        for r in self.runs.iter().filter(|r| r.shown) {
            for c in &r.table.columns {
                if !AXIS_COLUMNS.contains(&c.as_str()) && !cols.contains(c) {
                    cols.push(c.clone());
                }
            }
        }
        cols
    }

    /// `(x, y)` points of run `r` for the chosen column and x axis.
    #[must_use]
    pub fn points(&self, r: &RunCurves) -> Vec<[f64; 2]> {
        let x = match self.x_axis {
            XAxis::Samples => "samples",
            XAxis::WallMinutes => "wall_s",
        };
        let scale = if self.x_axis == XAxis::WallMinutes {
            1.0 / 60.0
        } else {
            1.0
        };
        r.table
            .pairs(x, &self.column)
            .unwrap_or_default()
            .into_iter()
            .map(|(x, y)| [x * scale, y])
            .collect()
    }

    /// Side-panel controls: runs to show, column, x axis, open field. Errors go to `errors`.
    pub fn controls(&mut self, ui: &mut egui::Ui, errors: &mut Vec<String>) {
        ui.label("runs");
        if self.runs.is_empty() {
            ui.label(format!("(no run directories under {})", self.runs_root.display()));
        }
        for r in &mut self.runs {
            let rows = r.table.rows.len();
            ui.checkbox(&mut r.shown, format!("{} ({rows} iterations)", r.name));
            if let Some(e) = &r.error {
                ui.colored_label(egui::Color32::RED, e);
            }
        }
        ui.horizontal(|ui| {
            let field = ui.add(egui::TextEdit::singleline(&mut self.open_input).hint_text("run directory"));
            let go =
                ui.button("open").clicked() || (field.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter)));
            if go && !self.open_input.is_empty() {
                let dir = PathBuf::from(self.open_input.trim());
                if let Err(e) = self.open(&dir) {
                    eprintln!("viewer: {e}");
                    errors.push(e);
                }
            }
        });
        if ui.button("rescan runs/").clicked() {
            self.discover();
        }
        ui.separator();
        let columns = self.columns();
        egui::ComboBox::from_label("column")
            .selected_text(self.column.clone())
            .show_ui(ui, |ui| {
                for c in &columns {
                    ui.selectable_value(&mut self.column, c.clone(), c);
                }
            });
        ui.horizontal(|ui| {
            ui.label("x:");
            ui.selectable_value(&mut self.x_axis, XAxis::Samples, "samples");
            ui.selectable_value(&mut self.x_axis, XAxis::WallMinutes, "wall minutes");
        });
    }

    /// The plot, filling `ui`.
    pub fn plot(&self, ui: &mut egui::Ui) {
        use egui_plot::{Legend, Line, Plot, PlotPoints};
        let x_label = match self.x_axis {
            XAxis::Samples => "samples",
            XAxis::WallMinutes => "wall time (min)",
        };
        ui.heading(&self.column);
        for r in self.runs.iter().filter(|r| r.shown && r.error.is_none()) {
            if r.table.column_index(&self.column).is_none() {
                ui.label(format!("{}: no column {:?} in its metrics.csv", r.name, self.column));
            }
        }
        Plot::new("training_curves")
            .legend(Legend::default())
            .x_axis_label(x_label)
            .y_axis_label(&self.column)
            .show(ui, |plot| {
                for r in self.runs.iter().filter(|r| r.shown) {
                    plot.line(Line::new(r.name.clone(), PlotPoints::from(self.points(r))));
                }
            });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_growing_metrics_file_is_reread_and_a_half_written_row_is_skipped() {
        let dir = std::env::temp_dir().join(format!("mimic-viewer-train-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let csv = dir.join("metrics.csv");
        std::fs::write(
            &csv,
            "iteration,samples,wall_s,normalized_test_return\n1,4096,2.0,\n2,8192,4.0,0.5\n",
        )
        .unwrap();
        let mut view = TrainingView::new(Path::new("/nonexistent"));
        view.open(&dir).unwrap();
        assert_eq!(view.points(&view.runs[0]), vec![[8192.0, 0.5]]);
        // Training appends a row, the last one still being written.
        std::fs::write(
            &csv,
            "iteration,samples,wall_s,normalized_test_return\n1,4096,2.0,\n2,8192,4.0,0.5\n3,12288,6.0,0.7\n4,16",
        )
        .unwrap();
        view.runs[0].stamp = None; // same-second mtimes: force the re-read
        view.refresh(10.0);
        assert_eq!(view.points(&view.runs[0]), vec![[8192.0, 0.5], [12288.0, 0.7]]);
        assert!(view.runs[0].error.is_none());
        view.x_axis = XAxis::WallMinutes;
        assert_eq!(view.points(&view.runs[0])[1], [0.1, 0.7]);
        assert!(
            view.open(Path::new("/nonexistent/run"))
                .unwrap_err()
                .contains("no metrics.csv")
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}
