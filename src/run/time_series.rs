//! A CSV file of samples in time (`probes.csv`, `bodies.csv`): due every
//! interval of simulated time, rewritten whole (atomically) with each
//! sample, kept up to the checkpoint when a run continues in its folder,
//! and plotted one chart per column.

use crate::io::run_folder::RunFolder;
use crate::plot::{LineChart, Series, SeriesStyle, line_charts};
use std::path::Path;

/// A CSV file whose first column is the time `t`.
pub struct TimeSeries {
    file: &'static str,
    interval: f64,
    /// The next sample's number: sample `k` is due at `k · interval`.
    next: u64,
    csv: String,
}

impl TimeSeries {
    /// `file` with its `header` line, samples due every `interval` from
    /// `restart` on (the start if `None`), with the rows up to then that
    /// `kept` (the folder of the run continued) holds.
    pub fn new(file: &'static str, header: &str, interval: f64, restart: Option<f64>, kept: Option<&Path>) -> Self {
        let mut series = Self { file, interval, next: 0, csv: format!("{header}\n") };
        if let Some(t0) = restart {
            series.advance(t0);
            if let Some(Ok(old)) = kept.map(|dir| std::fs::read_to_string(dir.join(file))) {
                let keep = |t: f64| t <= t0 * (1.0 + 1e-12);
                for line in old.lines().skip(1) {
                    if line.split(',').next().and_then(|t| t.parse::<f64>().ok()).is_some_and(keep) {
                        series.csv.push_str(line);
                        series.csv.push('\n');
                    }
                }
            }
        }
        series
    }

    /// Marks the samples due up to `t` as taken.
    pub fn advance(&mut self, t: f64) {
        self.next = (t / self.interval * (1.0 + 1e-9)).floor() as u64 + 1;
    }

    /// Whether a sample is due at `t`.
    pub fn due(&self, t: f64) -> bool {
        t >= self.next as f64 * self.interval * (1.0 - 1e-9)
    }

    /// Appends a row: `t`, then the `label` (if any), then the values.
    pub fn push(&mut self, t: f64, label: Option<&str>, values: impl IntoIterator<Item = f64>) {
        crate::io::push_f64(&mut self.csv, t);
        if let Some(label) = label {
            self.csv.push(',');
            self.csv.push_str(label);
        }
        for v in values {
            self.csv.push(',');
            crate::io::push_f64(&mut self.csv, v);
        }
        self.csv.push('\n');
    }

    /// Writes the file.
    pub fn write(&self, folder: &mut RunFolder) -> anyhow::Result<()> {
        folder.write(self.file, &self.csv)?;
        Ok(())
    }

    /// The header's names and the rows, split at commas.
    pub fn table(&self) -> (Vec<&str>, Vec<Vec<&str>>) {
        let mut lines = self.csv.lines();
        let header = lines.next().unwrap_or_default().split(',').collect();
        (header, lines.map(|l| l.split(',').collect()).collect())
    }

    /// The record of column `name`: `(t, value)` rows.
    pub fn column(&self, name: &str) -> Vec<(f64, f64)> {
        let (header, rows) = self.table();
        let Some(c) = header.iter().position(|col| *col == name) else { return Vec::new() };
        rows.iter().filter_map(|r| Some((r.first()?.parse().ok()?, r.get(c)?.parse().ok()?))).collect()
    }

    /// `png`: one chart per value column (after `labels`, the label column's
    /// index if rows carry one), each with a line per label, its unit from `unit`.
    pub fn plot(
        &self,
        folder: &mut RunFolder,
        png: &str,
        title: &str,
        labels: Option<usize>,
        unit: impl Fn(&str) -> &'static str,
    ) -> anyhow::Result<()> {
        let (header, rows) = self.table();
        if rows.is_empty() {
            return Ok(());
        }
        let mut names: Vec<&str> = rows.iter().filter_map(|r| labels.and_then(|c| r.get(c).copied())).collect();
        names.dedup();
        names.sort_unstable();
        names.dedup();
        let groups: Vec<Option<&str>> =
            if labels.is_some() { names.into_iter().map(Some).collect() } else { vec![None] };
        let first_value = labels.map_or(1, |c| c + 1);
        let charts: Vec<LineChart> = (first_value..header.len())
            .map(|c| {
                let name = header[c];
                let series = groups
                    .iter()
                    .map(|&group| Series {
                        label: group.unwrap_or(name).to_string(),
                        points: rows
                            .iter()
                            .filter(|r| group.is_none_or(|g| labels.and_then(|l| r.get(l)) == Some(&g)))
                            .filter_map(|r| Some((r[0].parse::<f64>().ok()?, r.get(c)?.parse::<f64>().ok()?)))
                            .filter(|p| p.1.is_finite())
                            .collect(),
                        style: SeriesStyle::Line,
                    })
                    .collect();
                LineChart {
                    title: format!("{title}: {name}"),
                    x_label: "t (s)".into(),
                    y_label: format!("{name} ({})", unit(name)),
                    log_x: false,
                    log_y: false,
                    series,
                }
            })
            .collect();
        let path = folder.record(&[png])?;
        line_charts(&path, &charts, charts.len().min(2))?;
        Ok(())
    }
}
