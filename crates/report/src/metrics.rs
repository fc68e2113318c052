//! `metrics.csv`, the format: [`MetricsRow`] (a field per column, [`COLUMNS`] from the same list),
//! [`MetricsTable`] (the one reader, for the trainer, the report, the viewer and the tests) and
//! [`svg_plot`] (one run's curves). Writing a training run's file, resumes included, is the
//! trainer's (`ppo::metrics::MetricsWriter`).

use std::path::Path;

/// Defines [`MetricsRow`], one field per column, and [`COLUMNS`] from the same list, so a column's
/// name and the value written under it cannot drift apart.
macro_rules! metrics_columns {
    ($( $(#[doc = $doc:literal])+ $field:ident, )*) => {
        /// One row of `metrics.csv`: a field per column, named as the column (`NaN` is written as an
        /// empty cell). `docs/training.md` describes every column.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct MetricsRow {
            $( $(#[doc = $doc])+ pub $field: f64, )*
        }

        /// Columns of `metrics.csv`, in order: [`MetricsRow`]'s fields.
        pub const COLUMNS: &[&str] = &[$( stringify!($field) ),*];

        impl MetricsRow {
            /// The values in [`COLUMNS`] order.
            #[must_use]
            pub fn values(&self) -> Vec<f64> {
                vec![$( self.$field ),*]
            }

            /// A row of `NaN`s (every cell empty), to fill in by name.
            #[must_use]
            pub fn empty() -> MetricsRow {
                MetricsRow { $( $field: f64::NAN, )* }
            }
        }
    };
}

metrics_columns! {
    /// Iterations so far.
    iteration,
    /// Samples (control steps) so far.
    samples,
    /// Wall time since the run started, across resumes (s).
    wall_s,
    /// Samples per second in this session.
    samples_per_s,
    /// Mean return of the iteration's training segments.
    train_return,
    /// Mean return of this iteration's periodic test (empty when none ran).
    test_return,
    /// Mean normalised return of the test.
    normalized_test_return,
    /// Standard deviation of the test episodes' normalised returns.
    normalized_test_return_sd,
    /// Lowest normalised return of a test episode.
    normalized_test_return_min,
    /// Fraction of test episodes without a fall.
    test_no_fall_fraction,
    /// Training segments in the iteration.
    segments,
    /// Mean segment length (control steps).
    episode_length,
    /// Mean segment length (s).
    survival_s,
    /// Fraction of segments that ended in a fall.
    fall_fraction,
    /// Fraction that diverged.
    diverged_fraction,
    /// Fraction that reached a one-shot clip's end.
    clip_end_fraction,
    /// Fraction that hit the time limit.
    time_limit_fraction,
    /// Fraction still running when the rollout ended.
    truncated_fraction,
    /// Mean reward per step.
    mean_reward,
    /// Mean pose term.
    pose,
    /// Mean velocity term.
    velocity,
    /// Mean end-effector term.
    end_effector,
    /// Mean root term.
    root,
    /// Mean centre-of-mass term.
    com,
    /// Mean motion term (empty while off).
    motion,
    /// PPO surrogate loss.
    policy_loss,
    /// Value loss.
    value_loss,
    /// Approximate KL between the policies before and after the update.
    approx_kl,
    /// Fraction of samples whose ratio was clipped.
    clip_fraction,
    /// The policy's action standard deviation.
    action_std,
    /// Seconds simulating.
    sim_s,
    /// Seconds in the rollout's policy forward.
    inference_s,
    /// Seconds learning.
    learn_s,
    /// Mean behaviour weight of the decoupled objective (overlap).
    behaviour_weight,
    /// Fraction of behaviour weights truncated.
    behaviour_truncated,
    /// The live policy's normalised test return, with an averaged policy.
    live_normalized_test_return,
}

/// The columns of [`COLUMNS`] that measure time: they differ between any two processes that train
/// the same run, so comparisons of runs (repeats, resumes, ranks) leave them out.
pub const TIMING_COLUMNS: &[&str] = &["wall_s", "samples_per_s", "sim_s", "inference_s", "learn_s"];

/// A whole `metrics.csv`: its header and one row of numbers per iteration (`NaN` for an empty cell).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MetricsTable {
    /// Column names, in file order.
    pub columns: Vec<String>,
    /// Rows; each has `columns.len()` values.
    pub rows: Vec<Vec<f64>>,
}

impl MetricsTable {
    /// Reads `path`. A row being written while we read (the last line without its newline) is
    /// skipped; any other malformed row is an error naming the file and the row.
    pub fn read(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let complete = text.ends_with('\n');
        let mut lines = text.lines().peekable();
        let columns: Vec<String> = lines
            .next()
            .ok_or_else(|| format!("{}: empty", path.display()))?
            .split(',')
            .map(str::to_owned)
            .collect();
        let mut rows = Vec::new();
        let mut i = 1;
        while let Some(line) = lines.next() {
            i += 1;
            if lines.peek().is_none() && !complete {
                break; // being written right now: picked up on the next read
            }
            let cells: Vec<&str> = line.split(',').collect();
            let parsed: Result<Vec<f64>, _> = cells
                .iter()
                .map(|c| if c.is_empty() { Ok(f64::NAN) } else { c.parse::<f64>() })
                .collect();
            match parsed {
                Ok(row) if row.len() == columns.len() => rows.push(row),
                Ok(row) => {
                    return Err(format!(
                        "{}: row {i} has {} cells, expected {}",
                        path.display(),
                        row.len(),
                        columns.len()
                    ));
                }
                Err(e) => return Err(format!("{}: row {i}: {e}", path.display())),
            }
        }
        Ok(MetricsTable { columns, rows })
    }

    /// Index of the column called `name`.
    #[must_use]
    pub fn column_index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// `(x, y)` pairs of two columns, skipping rows where either is empty.
    pub fn pairs(&self, x: &str, y: &str) -> Result<Vec<(f64, f64)>, String> {
        let find = |name: &str| self.column_index(name).ok_or_else(|| format!("no column {name:?}"));
        let (xi, yi) = (find(x)?, find(y)?);
        Ok(self
            .rows
            .iter()
            .filter(|r| r[xi].is_finite() && r[yi].is_finite())
            .map(|r| (r[xi], r[yi]))
            .collect())
    }
}

/// Reads `(samples, value)` pairs of `column` from a `metrics.csv`, skipping empty cells.
pub fn read_column(path: &Path, column: &str) -> Result<Vec<(f64, f64)>, String> {
    MetricsTable::read(path)?
        .pairs("samples", column)
        .map_err(|e| format!("{}: {e}", path.display()))
}

/// An SVG line plot of several named series (x = samples).
#[must_use]
pub fn svg_plot(title: &str, y_label: &str, series: &[(String, Vec<(f64, f64)>)]) -> String {
    const W: f64 = 800.0;
    const H: f64 = 480.0;
    const L: f64 = 70.0;
    const R: f64 = 20.0;
    const T: f64 = 40.0;
    const B: f64 = 60.0;
    let colours = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b"];
    let pts = series.iter().flat_map(|(_, p)| p.iter());
    let (mut x_max, mut y_min, mut y_max) = (1.0_f64, f64::INFINITY, f64::NEG_INFINITY);
    for &(x, y) in pts {
        x_max = x_max.max(x);
        y_min = y_min.min(y);
        y_max = y_max.max(y);
    }
    if !y_min.is_finite() {
        (y_min, y_max) = (0.0, 1.0);
    }
    if (y_max - y_min).abs() < 1e-9 {
        y_max = y_min + 1.0;
    }
    let sx = |x: f64| L + x / x_max * (W - L - R);
    let sy = |y: f64| H - B - (y - y_min) / (y_max - y_min) * (H - T - B);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{W}\" height=\"{H}\" font-family=\"sans-serif\" font-size=\"12\">\n"
    );
    s += &format!(
        "<rect width=\"{W}\" height=\"{H}\" fill=\"white\"/>\n<text x=\"{}\" y=\"24\" text-anchor=\"middle\" font-size=\"16\">{}</text>\n",
        W / 2.0,
        escape(title)
    );
    s += &format!(
        "<line x1=\"{L}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"black\"/>\n",
        H - B,
        W - R,
        H - B
    );
    s += &format!(
        "<line x1=\"{L}\" y1=\"{T}\" x2=\"{L}\" y2=\"{}\" stroke=\"black\"/>\n",
        H - B
    );
    for k in 0..=5 {
        let f = f64::from(k) / 5.0;
        let (x, y) = (f * x_max, y_min + f * (y_max - y_min));
        s += &format!(
            "<text x=\"{:.1}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n",
            sx(x),
            H - B + 18.0,
            human(x)
        );
        s += &format!(
            "<text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">{:.3}</text>\n",
            L - 6.0,
            sy(y) + 4.0,
            y
        );
        s += &format!(
            "<line x1=\"{L}\" y1=\"{0:.1}\" x2=\"{1}\" y2=\"{0:.1}\" stroke=\"#ddd\"/>\n",
            sy(y),
            W - R
        );
    }
    s += &format!(
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">samples</text>\n",
        W / 2.0,
        H - 16.0
    );
    s += &format!(
        "<text x=\"16\" y=\"{}\" text-anchor=\"middle\" transform=\"rotate(-90 16 {})\">{}</text>\n",
        H / 2.0,
        H / 2.0,
        escape(y_label)
    );
    for (i, (name, p)) in series.iter().enumerate() {
        let c = colours[i % colours.len()];
        if !p.is_empty() {
            let path: Vec<String> = p.iter().map(|&(x, y)| format!("{:.1},{:.1}", sx(x), sy(y))).collect();
            s += &format!(
                "<polyline fill=\"none\" stroke=\"{c}\" stroke-width=\"2\" points=\"{}\"/>\n",
                path.join(" ")
            );
        }
        s += &format!(
            "<text x=\"{}\" y=\"{}\" fill=\"{c}\">{}</text>\n",
            L + 10.0,
            T + 16.0 + 16.0 * i as f64,
            escape(name)
        );
    }
    s + "</svg>\n"
}

fn human(x: f64) -> String {
    if x >= 1e6 {
        format!("{:.1}M", x / 1e6)
    } else if x >= 1e3 {
        format!("{:.0}k", x / 1e3)
    } else {
        format!("{x:.0}")
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}
