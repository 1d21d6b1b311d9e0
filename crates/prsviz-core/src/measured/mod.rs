//! A measured run of a real robot: its slider travels from the encoders, optionally the drives'
//! forces and the commanded travels, read from a CSV and replayed on the model
//! ([`replay`]). docs/measured-data.md.
//!
//! The CSV's columns are by default named as `export` and `simulate` name them (`t`,
//! `h1`..`h3`, `tau1`..`tau3`, `href1`..`href3`, SI units), so prsviz's own outputs load as
//! they are. A [`ColumnMap`] (a small TOML file, or `--column`, `--scale`, `--offset`) names
//! other columns and converts their units: the SI value is raw × scale + offset.

pub mod excite;
pub mod identify;
pub mod replay;
pub mod smooth;

use std::collections::BTreeMap;
use std::io::Read;

use nalgebra::Vector3;
use serde::Deserialize;

use crate::limits;
use crate::model::Mechanism;

/// The most samples a run may have (each is held in memory with its replayed row, about
/// 400 bytes: 2 GB at this bound; 83 minutes at 1 kHz).
pub const MAX_RUN_SAMPLES: u64 = 5_000_000;
/// A run's times (s) lie within ± this (about 32 years): beyond it a time is not seconds.
pub const MAX_RUN_TIME_S: f64 = 1.0e9;
/// The closest two samples may be (s): a rate of 1 GHz. Closer, the rates and accelerations
/// the smoothing makes overflow, or come from a scale of t that is not seconds.
pub const MIN_RUN_SPACING_S: f64 = 1.0e-9;

/// A channel of a run: time, or one leg's measured travel, force or commanded travel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Channel {
    Time,
    Height(usize),
    Force(usize),
    Commanded(usize),
}

impl Channel {
    /// Every channel: time, the three travels, the three forces, the three commanded travels.
    pub const ALL: [Channel; 10] = [
        Channel::Time,
        Channel::Height(0),
        Channel::Height(1),
        Channel::Height(2),
        Channel::Force(0),
        Channel::Force(1),
        Channel::Force(2),
        Channel::Commanded(0),
        Channel::Commanded(1),
        Channel::Commanded(2),
    ];

    /// Its name: the default column name, and its key in a column map.
    pub fn key(self) -> String {
        match self {
            Channel::Time => "t".into(),
            Channel::Height(i) => format!("h{}", i + 1),
            Channel::Force(i) => format!("tau{}", i + 1),
            Channel::Commanded(i) => format!("href{}", i + 1),
        }
    }

    fn index(self) -> usize {
        match self {
            Channel::Time => 0,
            Channel::Height(i) => 1 + i,
            Channel::Force(i) => 4 + i,
            Channel::Commanded(i) => 7 + i,
        }
    }

    /// What it is, in words and SI units, for messages.
    fn what(self) -> &'static str {
        match self {
            Channel::Time => "time (s)",
            Channel::Height(_) => "measured slider travel (m)",
            Channel::Force(_) => "measured actuator force (N)",
            Channel::Commanded(_) => "commanded slider travel (m)",
        }
    }
}

/// Which column holds each channel and how its numbers become SI units.
#[derive(Clone, Debug, PartialEq)]
pub struct ColumnMap {
    names: [String; 10],
    /// Whether the name was given (a given optional column must exist).
    given: [bool; 10],
    scale: [f64; 10],
    offset: [f64; 10],
}

impl Default for ColumnMap {
    fn default() -> Self {
        Self {
            names: Channel::ALL.map(Channel::key),
            given: [false; 10],
            scale: [1.0; 10],
            offset: [0.0; 10],
        }
    }
}

/// Why a column map, or a setting of one, is refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ColumnMapError {
    #[error(
        "{origin}: no channel `{key}` (channels: t, h1..h3, tau1..tau3, href1..href3; for \
         scale and offset also h, tau and href for all three legs)"
    )]
    Key { origin: String, key: String },
    #[error(
        "{origin}: {key}'s {what} must be a finite number{extra}, got {}",
        crate::human::Num(*.value)
    )]
    Value {
        origin: String,
        key: String,
        what: &'static str,
        extra: &'static str,
        value: f64,
    },
    #[error("{origin}: `{key}`'s column name is empty")]
    EmptyName { origin: String, key: String },
    #[error(transparent)]
    Toml(#[from] crate::toml_source::TomlError),
    /// The file could not be read (its message names it).
    #[error("{0}")]
    Read(String),
}

/// A column map file: `[columns]` names, `[scale]` and `[offset]` factors (docs/measured-data.md).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ColumnFile {
    #[serde(default)]
    columns: BTreeMap<String, String>,
    #[serde(default)]
    scale: BTreeMap<String, f64>,
    #[serde(default)]
    offset: BTreeMap<String, f64>,
}

impl ColumnMap {
    /// The column map that goes with a run by its name: `run.columns.toml` beside `run.csv`.
    /// `replay`, `identify` and the window read it when no map is given (and say so).
    pub fn beside(data: &std::path::Path) -> std::path::PathBuf {
        let stem = data
            .file_stem()
            .map_or_else(|| "run".into(), |s| s.to_string_lossy().into_owned());
        data.with_file_name(format!("{stem}.columns.toml"))
    }

    /// The map a run is read with: the file `given`, else the one beside the run's file
    /// `data` ([`ColumnMap::beside`]; `None` for a run with no file, such as standard input)
    /// where there is one, else prsviz's own names; with the file it was read from. `replay`,
    /// `identify` and the window all choose it so.
    pub fn for_run(
        data: Option<&std::path::Path>,
        given: Option<&std::path::Path>,
    ) -> Result<(Self, Option<std::path::PathBuf>), ColumnMapError> {
        let path = match (given, data) {
            (Some(p), _) => Some(p.to_path_buf()),
            (None, Some(d)) => Some(Self::beside(d)).filter(|b| b.is_file()),
            (None, None) => None,
        };
        let map = match &path {
            Some(p) => Self::from_toml_str(
                &crate::toml_source::read(p, "column map")
                    .map_err(|e| ColumnMapError::Read(e.to_string()))?,
                &p.display().to_string(),
            )?,
            None => Self::default(),
        };
        Ok((map, path))
    }

    /// Reads a column map's TOML `text`; `origin` names it in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, ColumnMapError> {
        let file: ColumnFile = crate::toml_source::parse(text, origin)?;
        let mut map = Self::default();
        for (key, name) in &file.columns {
            map.set_name(key, name, origin)?;
        }
        for (key, value) in &file.scale {
            map.set_scale(key, *value, origin)?;
        }
        for (key, value) in &file.offset {
            map.set_offset(key, *value, origin)?;
        }
        Ok(map)
    }

    /// The channels `key` stands for: one (`h2`), or a leg group (`h`, `tau`, `href`) where
    /// `groups`.
    fn channels(key: &str, groups: bool, origin: &str) -> Result<Vec<Channel>, ColumnMapError> {
        let group = |make: fn(usize) -> Channel| (0..3).map(make).collect::<Vec<_>>();
        match key {
            "h" if groups => Ok(group(Channel::Height)),
            "tau" if groups => Ok(group(Channel::Force)),
            "href" if groups => Ok(group(Channel::Commanded)),
            _ => Channel::ALL
                .into_iter()
                .find(|c| c.key() == key)
                .map(|c| vec![c])
                .ok_or_else(|| ColumnMapError::Key {
                    origin: origin.into(),
                    key: key.into(),
                }),
        }
    }

    /// `key`'s column is `name` (`origin` names the setting in errors).
    pub fn set_name(&mut self, key: &str, name: &str, origin: &str) -> Result<(), ColumnMapError> {
        let name = name.trim();
        if name.is_empty() {
            return Err(ColumnMapError::EmptyName {
                origin: origin.into(),
                key: key.into(),
            });
        }
        for c in Self::channels(key, false, origin)? {
            self.names[c.index()] = name.into();
            self.given[c.index()] = true;
        }
        Ok(())
    }

    /// The SI value of `key` (a channel or a leg group) is raw × `value` + offset.
    pub fn set_scale(&mut self, key: &str, value: f64, origin: &str) -> Result<(), ColumnMapError> {
        if !(value.is_finite() && value != 0.0) {
            return Err(ColumnMapError::Value {
                origin: origin.into(),
                key: key.into(),
                what: "scale",
                extra: " other than 0",
                value,
            });
        }
        for c in Self::channels(key, true, origin)? {
            self.scale[c.index()] = value;
        }
        Ok(())
    }

    /// The SI value of `key` is raw × scale + `value` (an encoder's zero, in SI units).
    pub fn set_offset(
        &mut self,
        key: &str,
        value: f64,
        origin: &str,
    ) -> Result<(), ColumnMapError> {
        if !value.is_finite() {
            return Err(ColumnMapError::Value {
                origin: origin.into(),
                key: key.into(),
                what: "offset",
                extra: "",
                value,
            });
        }
        for c in Self::channels(key, true, origin)? {
            self.offset[c.index()] = value;
        }
        Ok(())
    }

    /// The column name of `channel`.
    pub fn name(&self, channel: Channel) -> &str {
        &self.names[channel.index()]
    }

    fn to_si(&self, channel: Channel, raw: f64) -> f64 {
        raw * self.scale[channel.index()] + self.offset[channel.index()]
    }
}

/// A measured run in SI units: strictly increasing times, three travels per sample, and the
/// forces and commanded travels where the data has them.
#[derive(Clone, Debug, PartialEq)]
pub struct MeasuredRun {
    pub times_s: Vec<f64>,
    pub heights_m: Vec<Vector3<f64>>,
    pub forces_n: Option<Vec<Vector3<f64>>>,
    pub commanded_m: Option<Vec<Vector3<f64>>>,
    /// Where each sample came from, for messages ("run.csv:12" for a CSV's line 12).
    pub places: Vec<String>,
}

/// Why a run cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("{origin}: {message}")]
    Csv { origin: String, message: String },
    #[error("{place}: {message}")]
    Value { place: String, message: String },
    #[error("{origin}: {error}")]
    Limit {
        origin: String,
        #[source]
        error: limits::LimitError,
    },
}

impl MeasuredRun {
    /// A run from arrays (the Python package's route): checked as a CSV's rows are, each
    /// sample named `{what}[k]` in errors.
    pub fn from_arrays(
        what: &str,
        times_s: Vec<f64>,
        heights_m: Vec<Vector3<f64>>,
        forces_n: Option<Vec<Vector3<f64>>>,
        commanded_m: Option<Vec<Vector3<f64>>>,
        mech: &Mechanism,
    ) -> Result<Self, RunError> {
        let n = times_s.len();
        let places = (0..n).map(|k| format!("{what}[{k}]")).collect();
        let run = Self {
            times_s,
            heights_m,
            forces_n,
            commanded_m,
            places,
        };
        run.check(mech)?;
        Ok(run)
    }

    /// Reads the CSV run in the file `path` (named by it in errors), as [`MeasuredRun::read_csv`].
    pub fn read_file(
        path: &std::path::Path,
        map: &ColumnMap,
        mech: &Mechanism,
    ) -> Result<Self, RunError> {
        let origin = path.display().to_string();
        let file = std::fs::File::open(path).map_err(|e| RunError::Csv {
            origin: origin.clone(),
            message: format!("cannot read the run: {e}"),
        })?;
        Self::read_csv(std::io::BufReader::new(file), &origin, map, mech)
    }

    /// Reads a CSV run from `reader` (`origin` names it), with `map`'s columns and units, and
    /// checks it against `mech`'s rails.
    pub fn read_csv(
        reader: impl Read,
        origin: &str,
        map: &ColumnMap,
        mech: &Mechanism,
    ) -> Result<Self, RunError> {
        let csv_error = |message: String| RunError::Csv {
            origin: origin.into(),
            message,
        };
        // Lines bounded (a run's rows are bounded by MAX_RUN_SAMPLES, and each keeps only its
        // numbers, so the whole need not be).
        let mut r =
            csv::ReaderBuilder::new()
                .trim(csv::Trim::All)
                .from_reader(limits::Bounded::new(
                    reader,
                    limits::MAX_LINE_BYTES,
                    u64::MAX,
                ));
        let header = r
            .headers()
            .map_err(|e| csv_error(format!("unreadable header: {e}")))?
            .clone();
        let mut seen = BTreeMap::new();
        for (k, name) in header.iter().enumerate() {
            if let Some(first) = seen.insert(name.to_owned(), k) {
                return Err(csv_error(format!(
                    "the header names column `{name}` twice (columns {} and {})",
                    first + 1,
                    k + 1
                )));
            }
        }
        let find = |c: Channel| seen.get(map.name(c)).copied();
        let mut index = [None; 10];
        for c in Channel::ALL {
            index[c.index()] = find(c);
        }
        // One column is one channel's: two channels named to one column (`--column h1=h2`)
        // would read one leg's travel as another's.
        for (a, ca) in Channel::ALL.iter().enumerate() {
            for cb in &Channel::ALL[a + 1..] {
                if let (Some(i), Some(j)) = (index[ca.index()], index[cb.index()])
                    && i == j
                {
                    return Err(csv_error(format!(
                        "{} and {} both name column `{}` (column {}): a column can be one \
                         channel's only",
                        ca.key(),
                        cb.key(),
                        map.name(*ca),
                        i + 1
                    )));
                }
            }
        }
        let missing = |c: Channel| {
            csv_error(format!(
                "no column `{}` for {} ({}); the header has: {}",
                map.name(c),
                c.key(),
                c.what(),
                header.iter().collect::<Vec<_>>().join(", ")
            ))
        };
        for c in [
            Channel::Time,
            Channel::Height(0),
            Channel::Height(1),
            Channel::Height(2),
        ] {
            if index[c.index()].is_none() {
                return Err(missing(c));
            }
        }
        // An optional group is there whole or not at all; a name given must be found.
        let group = |make: fn(usize) -> Channel| -> Result<bool, RunError> {
            let present: Vec<bool> = (0..3).map(|i| index[make(i).index()].is_some()).collect();
            for i in 0..3 {
                let c = make(i);
                if !present[i] && (map.given[c.index()] || present.iter().any(|&p| p)) {
                    return Err(missing(c));
                }
            }
            Ok(present[0])
        };
        let (has_forces, has_commanded) = (group(Channel::Force)?, group(Channel::Commanded)?);
        let mut run = Self {
            times_s: Vec::new(),
            heights_m: Vec::new(),
            forces_n: has_forces.then(Vec::new),
            commanded_m: has_commanded.then(Vec::new),
            places: Vec::new(),
        };
        for record in r.records() {
            let record = record.map_err(|e| match e.kind() {
                // A short or long row: its line, as the other refusals give it.
                csv::ErrorKind::UnequalLengths {
                    pos: Some(pos),
                    expected_len,
                    len,
                } => RunError::Value {
                    place: format!("{origin}:{}", pos.line()),
                    message: format!(
                        "the row has {len} fields where the header has {expected_len}"
                    ),
                },
                _ => csv_error(e.to_string()),
            })?;
            let line = record.position().map_or(0, |p| p.line());
            let place = format!("{origin}:{line}");
            limits::check("samples", run.times_s.len() as u64 + 1, MAX_RUN_SAMPLES).map_err(
                |error| RunError::Limit {
                    origin: origin.into(),
                    error,
                },
            )?;
            let value = |c: Channel| -> Result<f64, RunError> {
                let k = index[c.index()].unwrap_or(0);
                let field = record.get(k).unwrap_or("");
                let bad = |what: &str| RunError::Value {
                    place: place.clone(),
                    message: format!("column `{}` ({}): {what}", map.name(c), c.what()),
                };
                if field.is_empty() {
                    return Err(bad("no value"));
                }
                let raw: f64 = field
                    .parse()
                    .map_err(|_| bad(&format!("`{field}` is not a number")))?;
                let v = map.to_si(c, raw);
                if !v.is_finite() {
                    return Err(bad(&format!("`{field}` is not finite")));
                }
                Ok(v)
            };
            let legs = |make: fn(usize) -> Channel| -> Result<Vector3<f64>, RunError> {
                Ok(Vector3::new(
                    value(make(0))?,
                    value(make(1))?,
                    value(make(2))?,
                ))
            };
            run.times_s.push(value(Channel::Time)?);
            run.heights_m.push(legs(Channel::Height)?);
            if let Some(f) = &mut run.forces_n {
                f.push(legs(Channel::Force)?);
            }
            if let Some(c) = &mut run.commanded_m {
                c.push(legs(Channel::Commanded)?);
            }
            run.places.push(place);
        }
        if run.times_s.is_empty() {
            return Err(csv_error("no samples after the header".into()));
        }
        run.check(mech)?;
        Ok(run)
    }

    /// Times finite and strictly increasing, every value finite, travels on the rails.
    fn check(&self, mech: &Mechanism) -> Result<(), RunError> {
        let n = self.times_s.len();
        limits::check("samples", n as u64, MAX_RUN_SAMPLES).map_err(|error| RunError::Limit {
            origin: self.places.first().cloned().unwrap_or_default(),
            error,
        })?;
        let bad = |k: usize, message: String| RunError::Value {
            place: self.places[k].clone(),
            message,
        };
        let lengths = [
            ("heights", Some(self.heights_m.len())),
            ("forces", self.forces_n.as_ref().map(Vec::len)),
            ("commanded travels", self.commanded_m.as_ref().map(Vec::len)),
        ];
        for (what, len) in lengths {
            if let Some(len) = len
                && len != n
            {
                return Err(RunError::Csv {
                    origin: self.places.first().cloned().unwrap_or_default(),
                    message: format!("{n} times but {len} {what}"),
                });
            }
        }
        let g = &mech.geometry;
        use crate::human::{Num, apart};
        use limits::physical::{MAX_FORCE_N, MAX_LENGTH_M};
        for k in 0..n {
            let t = self.times_s[k];
            if !t.is_finite() {
                return Err(bad(k, format!("time {} is not finite", Num(t))));
            }
            if t.abs() > MAX_RUN_TIME_S {
                return Err(bad(
                    k,
                    format!(
                        "time {} s is beyond ±{} s (a scale of t that is not seconds?)",
                        Num(t),
                        Num(MAX_RUN_TIME_S)
                    ),
                ));
            }
            if k > 0 && t <= self.times_s[k - 1] {
                let (now, before) = apart(t, self.times_s[k - 1]);
                return Err(bad(
                    k,
                    format!(
                        "time {now} s does not come after the previous sample's {before} s \
                         (times must increase strictly)"
                    ),
                ));
            }
            if k > 0 && t - self.times_s[k - 1] < MIN_RUN_SPACING_S {
                return Err(bad(
                    k,
                    format!(
                        "time {} s is {} s after the previous sample: samples closer than {} s \
                         (a rate above 1 GHz) cannot be differentiated (a scale of t that is \
                         not seconds?)",
                        Num(t),
                        Num(t - self.times_s[k - 1]),
                        Num(MIN_RUN_SPACING_S)
                    ),
                ));
            }
            let vectors = [
                ("h", Some(&self.heights_m[k]), MAX_LENGTH_M, "m"),
                (
                    "tau",
                    self.forces_n.as_ref().map(|f| &f[k]),
                    MAX_FORCE_N,
                    "N",
                ),
                (
                    "href",
                    self.commanded_m.as_ref().map(|c| &c[k]),
                    MAX_LENGTH_M,
                    "m",
                ),
            ];
            for (name, v, max, unit) in vectors {
                if let Some(v) = v
                    && let Some(i) = (0..3).find(|&i| !v[i].is_finite())
                {
                    return Err(bad(k, format!("{name}{} is not finite", i + 1)));
                }
                if let Some(v) = v
                    && let Some(i) = (0..3).find(|&i| v[i].abs() > max)
                {
                    return Err(bad(
                        k,
                        format!(
                            "{name}{} = {} {unit} is beyond ±{} {unit} (the physical range; a \
                             scale that is not SI?)",
                            i + 1,
                            Num(v[i]),
                            Num(max)
                        ),
                    ));
                }
            }
            for i in 0..3 {
                let h = self.heights_m[k][i];
                let below = g.rail_min_m.filter(|&lo| h < lo);
                let above = g.rail_max_m.filter(|&hi| h > hi);
                if let Some(end) = below.or(above) {
                    let (h, end) = apart(h, end);
                    return Err(bad(
                        k,
                        format!(
                            "h{} = {h} m is off the rail (its {} end is at {end} m): check the \
                             scale and offset of the travels",
                            i + 1,
                            if below.is_some() { "lower" } else { "upper" }
                        ),
                    ));
                }
            }
        }
        Ok(())
    }
}
