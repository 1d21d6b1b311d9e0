//! A designs CSV as `design sweep` writes it, read back: the varied fields (the columns named
//! by a mechanism file's TOML path), the global indices, and the non-dominated designs on two
//! of them. `plot pareto` and the window's Pareto plot both read through this.

use std::path::Path;

use anyhow::{Context, Result, bail};

use super::DesignField;
use crate::limits;

/// Whether a lower value of the index is better (the ICI, ρ and the condition number); a
/// higher one is for M_i, det J and the usable fraction.
pub fn lower_is_better(index: &str) -> bool {
    !matches!(
        index,
        "dominance_min_kg" | "detj_min_m2" | "usable_fraction"
    )
}

/// For each point, whether no other point is at least as good on both and better on one.
pub fn non_dominated(points: &[(f64, f64)], x_low: bool, y_low: bool) -> Vec<bool> {
    let better = |a: f64, b: f64, low: bool| if low { a < b } else { a > b };
    let no_worse = |a: f64, b: f64, low: bool| if low { a <= b } else { a >= b };
    points
        .iter()
        .map(|&(x, y)| {
            !points.iter().any(|&(u, v)| {
                no_worse(u, x, x_low)
                    && no_worse(v, y, y_low)
                    && (better(u, x, x_low) || better(v, y, y_low))
            })
        })
        .collect()
}

/// The rows of a table that have two columns, by index, and their values.
pub type Points = (Vec<usize>, Vec<(f64, f64)>);

/// One row of a designs CSV.
#[derive(Clone, Debug, PartialEq)]
pub struct DesignRecord {
    /// Its line in the file (the header is line 1).
    pub line: usize,
    /// The row's fields as written.
    pub raw: Vec<String>,
}

/// A designs CSV, read whole (its rows are bounded by [`limits::MAX_DESIGNS`]).
#[derive(Clone, Debug, PartialEq)]
pub struct DesignTable {
    /// The file, for messages.
    pub path: String,
    pub header: Vec<String>,
    /// The columns that are fields of a mechanism file, and which field each is.
    pub varied: Vec<(usize, DesignField)>,
    pub rows: Vec<DesignRecord>,
}

impl DesignTable {
    /// Reads `path`; names the file and line of anything that is not a CSV row.
    pub fn read(path: &Path) -> Result<Self> {
        let shown = path.display().to_string();
        let file = std::fs::File::open(path)
            .with_context(|| format!("cannot read the designs CSV {shown}"))?;
        // Read whole: every line and the file bounded.
        let mut r = csv::Reader::from_reader(limits::Bounded::new(
            std::io::BufReader::new(file),
            limits::MAX_LINE_BYTES,
            limits::MAX_TABLE_BYTES,
        ));
        let header: Vec<String> = r
            .headers()
            .with_context(|| format!("{shown}: no readable header"))?
            .iter()
            .map(str::to_owned)
            .collect();
        for (c, h) in header.iter().enumerate() {
            if let Some(first) = header[..c].iter().position(|g| g == h) {
                anyhow::bail!(
                    "{shown}:1: the column `{h}` appears twice (columns {} and {}): which one \
                     is meant cannot be told",
                    first + 1,
                    c + 1
                );
            }
        }
        let varied = header
            .iter()
            .enumerate()
            .filter_map(|(c, h)| DesignField::parse(h).ok().map(|f| (c, f)))
            .collect();
        let mut rows = Vec::new();
        for (k, rec) in r.records().enumerate() {
            let line = k + 2;
            let rec = rec.with_context(|| format!("{shown}:{line}: not a CSV row"))?;
            limits::check(
                "the rows of the designs CSV",
                rows.len() as u64 + 1,
                limits::MAX_DESIGNS,
            )?;
            rows.push(DesignRecord {
                line,
                raw: rec.iter().map(str::to_owned).collect(),
            });
        }
        Ok(Self {
            path: shown,
            header,
            varied,
            rows,
        })
    }

    /// The column named `name`, or an error listing the columns there are.
    pub fn column(&self, name: &str) -> Result<usize> {
        self.header.iter().position(|h| h == name).with_context(|| {
            format!(
                "{}: no column `{name}` (its columns: {})",
                self.path,
                self.header.join(", ")
            )
        })
    }

    /// Row `k`'s value in column `c`: `None` where it is empty (an invalid design) or not
    /// finite; an error naming the line where it is not a number.
    pub fn value(&self, k: usize, c: usize) -> Result<Option<f64>> {
        let row = &self.rows[k];
        let s = row.raw.get(c).map_or("", |s| s.trim());
        if s.is_empty() {
            return Ok(None);
        }
        let v: f64 = s.parse().with_context(|| {
            format!(
                "{}:{}: `{}` = `{s}` is not a number",
                self.path, row.line, self.header[c]
            )
        })?;
        Ok(v.is_finite().then_some(v))
    }

    /// The rows that have both columns `x` and `y` (the others, invalid designs or designs
    /// without a usable cell, are left out): their indices into `rows` and their points.
    pub fn points(&self, x: &str, y: &str) -> Result<Points> {
        let (cx, cy) = (self.column(x)?, self.column(y)?);
        let mut keep = Vec::new();
        let mut points = Vec::new();
        for k in 0..self.rows.len() {
            if let (Some(vx), Some(vy)) = (self.value(k, cx)?, self.value(k, cy)?) {
                keep.push(k);
                points.push((vx, vy));
            }
        }
        if points.is_empty() {
            bail!("{}: no design has both `{x}` and `{y}`", self.path);
        }
        Ok((keep, points))
    }

    /// Row `k`'s varied fields and values, to apply to a base design with [`super::design`].
    pub fn assignments(&self, k: usize) -> Result<Vec<(DesignField, f64)>> {
        self.varied
            .iter()
            .map(|&(c, f)| {
                self.value(k, c)?.map(|v| (f, v)).with_context(|| {
                    format!(
                        "{}:{}: `{}` has no value",
                        self.path, self.rows[k].line, self.header[c]
                    )
                })
            })
            .collect()
    }
}
