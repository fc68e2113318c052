//! `metrics.csv` of a training run: [`MetricsWriter`] appends rows, flushed as written, and cuts the
//! file back to a checkpoint's iteration on resume. The format itself (a row type whose fields name
//! the columns, the reader, single-run plots) is the report crate's ([`report::metrics`]),
//! re-exported here.

use std::io::Write;
use std::path::Path;

pub use report::metrics::{COLUMNS, MetricsRow, MetricsTable, TIMING_COLUMNS, read_column, svg_plot};

/// Earlier versions' headers, as the number of [`COLUMNS`] they began with: before
/// `behaviour_weight` and `behaviour_truncated` (2026-12-15), and before
/// `live_normalized_test_return` (2026-12-21). A `metrics.csv` with one of them is upgraded in
/// place on resume, its old rows given empty cells.
const EARLIER_HEADERS: [usize; 2] = [33, 35];

/// Appends rows to a run's `metrics.csv`.
pub struct MetricsWriter {
    file: std::fs::File,
}

impl MetricsWriter {
    /// Opens (or creates, writing the header) `dir/metrics.csv` for appending. A row cut short by a
    /// killed run is dropped first; a file whose header is not [`COLUMNS`] is refused (it belongs
    /// to another version) rather than appended to with misaligned rows.
    pub fn open(dir: &Path) -> std::io::Result<Self> {
        let path = dir.join("metrics.csv");
        let old = if path.exists() {
            std::fs::read(&path)?
        } else {
            Vec::new()
        };
        let old = upgrade(&path, old)?;
        if !old.is_empty() {
            let header = COLUMNS.join(",");
            let first = old.split(|&b| b == b'\n').next().unwrap_or_default();
            if first != header.as_bytes() {
                return Err(std::io::Error::new(
                    std::io::ErrorKind::InvalidData,
                    format!(
                        "{}: its columns are not this version's ({header}); move it away to continue the run",
                        path.display()
                    ),
                ));
            }
            let keep = old.iter().rposition(|&b| b == b'\n').map_or(0, |p| p + 1);
            if keep < old.len() {
                std::fs::OpenOptions::new()
                    .write(true)
                    .open(&path)?
                    .set_len(keep as u64)?;
            }
        }
        let mut file = std::fs::OpenOptions::new().create(true).append(true).open(&path)?;
        if old.is_empty() {
            writeln!(file, "{}", COLUMNS.join(","))?;
        }
        Ok(MetricsWriter { file })
    }

    /// As [`MetricsWriter::open`] for a run resumed from a checkpoint taken after `iteration`: rows
    /// of later iterations (written before the process was killed, and about to be trained again)
    /// are dropped first, so every iteration appears once.
    pub fn open_resumed(dir: &Path, iteration: u64) -> std::io::Result<Self> {
        drop_rows_after(&dir.join("metrics.csv"), iteration)?;
        Self::open(dir)
    }

    /// Writes one row (`NaN` is written empty) and flushes.
    pub fn write(&mut self, row: &MetricsRow) -> std::io::Result<()> {
        self.write_values(&row.values())
    }

    /// Writes one row of values in [`COLUMNS`] order (`NaN` is written empty) and flushes; an error
    /// when there are not as many values as columns.
    pub fn write_values(&mut self, values: &[f64]) -> std::io::Result<()> {
        if values.len() != COLUMNS.len() {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!(
                    "{} values for the {} columns of metrics.csv",
                    values.len(),
                    COLUMNS.len()
                ),
            ));
        }
        let row: Vec<String> = values
            .iter()
            .map(|v| if v.is_finite() { format!("{v}") } else { String::new() })
            .collect();
        writeln!(self.file, "{}", row.join(","))?;
        self.file.flush()
    }
}

/// Drops the rows of a CSV file whose first cell is an iteration after `iteration` (or not a
/// number), keeping the header: the rows a killed run wrote after its last checkpoint.
pub(crate) fn drop_rows_after(path: &Path, iteration: u64) -> std::io::Result<()> {
    if !path.exists() {
        return Ok(());
    }
    let text = std::fs::read_to_string(path)?;
    let mut kept = String::with_capacity(text.len());
    let mut dropped = false;
    for (i, line) in text.split_inclusive('\n').enumerate() {
        let later = i > 0
            && line
                .split(',')
                .next()
                .and_then(|c| c.trim().parse::<u64>().ok())
                .is_none_or(|it| it > iteration);
        if later {
            dropped = true;
        } else {
            kept.push_str(line);
        }
    }
    if dropped {
        let tmp = path.with_extension("csv.tmp");
        std::fs::write(&tmp, kept)?;
        std::fs::rename(&tmp, path)?;
    }
    Ok(())
}

/// A file written with one of [`EARLIER_HEADERS`] gets the columns added since (empty in its rows);
/// returns the file's bytes as they are now.
fn upgrade(path: &Path, old: Vec<u8>) -> std::io::Result<Vec<u8>> {
    let first = old.split(|&b| b == b'\n').next().unwrap_or_default();
    let Some(had) = EARLIER_HEADERS
        .into_iter()
        .find(|&n| first == COLUMNS[..n].join(",").as_bytes())
    else {
        return Ok(old);
    };
    let text = String::from_utf8_lossy(&old);
    let extra = ",".repeat(COLUMNS.len() - had);
    let mut out = format!("{}\n", COLUMNS.join(","));
    for line in text.split_inclusive('\n').skip(1) {
        // A row cut short by a kill (no newline) is left for `open` to drop.
        match line.strip_suffix('\n') {
            Some(row) => out += &format!("{row}{extra}\n"),
            None => out += line,
        }
    }
    let tmp = path.with_extension("csv.tmp");
    std::fs::write(&tmp, &out)?;
    std::fs::rename(&tmp, path)?;
    Ok(out.into_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A row written by field name reads back under the column of that name: the header and the
    /// values come from one list. Control: a row of the wrong width is refused, not written.
    #[test]
    fn a_row_written_by_field_name_reads_back_under_that_column() {
        let dir = std::env::temp_dir().join(format!("mimic-metrics-row-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let _ = std::fs::remove_file(dir.join("metrics.csv"));
        let mut w = MetricsWriter::open(&dir).unwrap();
        let row = MetricsRow {
            iteration: 7.0,
            samples: 14336.0,
            fall_fraction: 0.25,
            pose: 0.5,
            live_normalized_test_return: 0.75,
            ..MetricsRow::empty()
        };
        w.write(&row).unwrap();
        let t = MetricsTable::read(&dir.join("metrics.csv")).unwrap();
        assert_eq!(t.columns, COLUMNS);
        let at = |name: &str| t.rows[0][t.columns.iter().position(|c| c == name).unwrap()];
        assert_eq!(
            [
                at("iteration"),
                at("samples"),
                at("fall_fraction"),
                at("pose"),
                at("live_normalized_test_return")
            ],
            [7.0, 14336.0, 0.25, 0.5, 0.75]
        );
        assert!(at("velocity").is_nan() && at("test_return").is_nan());
        assert!(w.write_values(&[1.0; 3]).is_err());
        assert_eq!(MetricsTable::read(&dir.join("metrics.csv")).unwrap().rows.len(), 1);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
