//! The design optimiser: minimise (or maximise) one global index over a box of fields, subject to
//! requirements on others. Seeded samples of the box find the basins; Nelder–Mead (argmin) polishes
//! the best few. Deterministic for a seed (docs/design-study.md).

use std::sync::Mutex;

use argmin::core::{CostFunction, Error, Executor};
use argmin::solver::neldermead::NelderMead;
use rand_xoshiro::Xoshiro256PlusPlus;
use rand_xoshiro::rand_core::{RngCore, SeedableRng};
use rayon::prelude::*;

use super::{DesignField, GlobalIndices, INDEX_NAMES, Region, design, evaluate};
use crate::model::Mechanism;

/// One field and its range.
#[derive(Clone, Debug, PartialEq)]
pub struct Bound {
    pub path: String,
    pub field: DesignField,
    pub min: f64,
    pub max: f64,
}

/// `INDEX>=VALUE` or `INDEX<=VALUE`.
#[derive(Clone, Debug, PartialEq)]
pub struct Requirement {
    pub index: String,
    pub at_least: bool,
    pub value: f64,
}

impl Requirement {
    /// Whether `g` meets it (its index present and on the required side of the value).
    pub fn met(&self, g: &GlobalIndices) -> bool {
        self.violation(g) == 0.0 && g.get(&self.index).is_some()
    }

    /// How far `g` misses it (0 when met; 1 when the index is absent, no usable cell).
    fn violation(&self, g: &GlobalIndices) -> f64 {
        match g.get(&self.index) {
            None => 1.0,
            Some(x) if self.at_least => (self.value - x).max(0.0),
            Some(x) => (x - self.value).max(0.0),
        }
    }
}

/// An index name, or an error listing the known ones.
pub fn index_name(name: &str) -> Result<String, String> {
    if INDEX_NAMES.contains(&name) || name == super::REAL_FRACTION {
        Ok(name.to_owned())
    } else {
        Err(format!(
            "unknown index `{name}`; known: {}, and with a built machine's limits {}",
            INDEX_NAMES.join(", "),
            super::REAL_FRACTION
        ))
    }
}

/// Settings of the optimiser.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OptimiseOptions {
    /// Seeds the samples. Default 1.
    pub seed: u64,
    /// Seeded samples of the box (besides its centre). Default 256.
    pub samples: usize,
    /// Nelder–Mead runs, from the best samples. Default 4.
    pub starts: usize,
    /// Nelder–Mead iterations a run. Default 200.
    pub max_iterations: u64,
}

impl Default for OptimiseOptions {
    fn default() -> Self {
        Self {
            seed: 1,
            samples: 256,
            starts: 4,
            max_iterations: 200,
        }
    }
}

/// One evaluation of the convergence log.
#[derive(Clone, Debug, PartialEq)]
pub struct LogRow {
    pub evaluation: usize,
    /// `sample`, or `polish K` for the K-th Nelder–Mead run.
    pub phase: String,
    pub values: Vec<f64>,
    /// The cost: the index (negated when maximised) plus the penalties.
    pub cost: f64,
    pub best_cost: f64,
}

/// The optimum found.
#[derive(Clone, Debug)]
pub struct Optimum {
    pub values: Vec<f64>,
    pub mechanism: Mechanism,
    pub indices: GlobalIndices,
    pub cost: f64,
    /// Every requirement is met.
    pub feasible: bool,
    pub log: Vec<LogRow>,
}

/// What is optimised.
pub struct Problem<'a> {
    pub base: &'a Mechanism,
    pub bounds: &'a [Bound],
    pub region: &'a Region,
    pub index: &'a str,
    pub maximise: bool,
    pub requirements: &'a [Requirement],
}

/// A cost for a design that fails (invalid, or without the index): above any real one.
const FAILED: f64 = 1e6;
/// The weight of a requirement's shortfall, and of a step outside the box.
const PENALTY: f64 = 1e3;

impl Problem<'_> {
    /// The field values of a point of the unit box.
    fn values(&self, unit: &[f64]) -> Vec<f64> {
        self.bounds
            .iter()
            .zip(unit)
            .map(|(b, u)| b.min + u.clamp(0.0, 1.0) * (b.max - b.min))
            .collect()
    }

    /// The design and its indices at field values, if valid.
    fn judge(&self, values: &[f64]) -> Option<(Mechanism, GlobalIndices)> {
        let set: Vec<(DesignField, f64)> = self
            .bounds
            .iter()
            .zip(values)
            .map(|(b, v)| (b.field, *v))
            .collect();
        let m = design(self.base, &set).ok()?;
        let g = evaluate(&m, &self.region());
        Some((m, g))
    }

    /// The region the designs are judged over: the problem's, with the crosstalk computed
    /// (at [`super::CROSSTALK_GAINS`] unless the region has gains) when the objective or a
    /// requirement is a crosstalk index.
    pub fn region(&self) -> Region {
        let needed = super::is_crosstalk_index(self.index)
            || self
                .requirements
                .iter()
                .any(|r| super::is_crosstalk_index(&r.index));
        let mut region = *self.region;
        if needed && region.crosstalk_gains.is_none() {
            region.crosstalk_gains = Some(super::CROSSTALK_GAINS);
        }
        region
    }

    /// The cost of a point of the unit box (outside it: the nearest point's, plus a penalty).
    fn cost_of(&self, unit: &[f64]) -> f64 {
        // After a signal every evaluation is skipped: the optimiser then ends at once.
        if crate::interrupt::requested() {
            return FAILED;
        }
        let outside: f64 = unit.iter().map(|u| (u - u.clamp(0.0, 1.0)).abs()).sum();
        let values = self.values(unit);
        let Some((_, g)) = self.judge(&values) else {
            return FAILED + PENALTY * outside;
        };
        let Some(x) = g.get(self.index) else {
            return FAILED + PENALTY * outside;
        };
        let shortfall: f64 = self.requirements.iter().map(|r| r.violation(&g)).sum();
        let sign = if self.maximise { -1.0 } else { 1.0 };
        sign * x + PENALTY * (shortfall + outside)
    }

    fn feasible(&self, g: &GlobalIndices) -> bool {
        self.requirements.iter().all(|r| r.violation(g) == 0.0)
    }
}

/// Nelder–Mead's view of the problem, logging every evaluation.
struct Polish<'a, 'b> {
    problem: &'a Problem<'b>,
    phase: String,
    log: &'a Mutex<Vec<LogRow>>,
}

impl CostFunction for Polish<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, unit: &Self::Param) -> Result<f64, Error> {
        // (An error here would panic inside argmin's Nelder–Mead: after a signal `cost_of` is
        // cheap instead, and `optimise` stops before the next start.)
        let cost = self.problem.cost_of(unit);
        let mut log = self.log.lock().map_err(|_| Error::msg("log poisoned"))?;
        let best = log.last().map_or(cost, |r: &LogRow| r.best_cost.min(cost));
        let evaluation = log.len();
        log.push(LogRow {
            evaluation,
            phase: self.phase.clone(),
            values: self.problem.values(unit),
            cost,
            best_cost: best,
        });
        Ok(cost)
    }
}

/// Runs the optimiser: the box centre and `samples` seeded points, evaluated in parallel; then
/// Nelder–Mead from the `starts` best of them (each an initial simplex a tenth of the box wide).
pub fn optimise(problem: &Problem<'_>, options: &OptimiseOptions) -> Result<Optimum, String> {
    let d = problem.bounds.len();
    if d == 0 {
        return Err("nothing to vary: give at least one --vary NAME=MIN:MAX".into());
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(options.seed);
    let mut points = vec![vec![0.5; d]];
    for _ in 0..options.samples {
        // 53 random bits to a uniform [0, 1).
        points.push(
            (0..d)
                .map(|_| (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
                .collect(),
        );
    }
    let costs: Vec<f64> = points.par_iter().map(|p| problem.cost_of(p)).collect();
    let mut log =
        Vec::with_capacity(points.len() + options.starts * 4 * options.max_iterations as usize);
    let mut best = f64::INFINITY;
    for (k, (p, c)) in points.iter().zip(&costs).enumerate() {
        best = best.min(*c);
        log.push(LogRow {
            evaluation: k,
            phase: "sample".into(),
            values: problem.values(p),
            cost: *c,
            best_cost: best,
        });
    }
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| costs[a].total_cmp(&costs[b]).then(a.cmp(&b)));
    let log = Mutex::new(log);
    let mut best_unit = points[order[0]].clone();
    let mut best_cost = costs[order[0]];
    for (run, &start) in order.iter().take(options.starts.max(1)).enumerate() {
        if crate::interrupt::requested() {
            return Err("interrupted".into());
        }
        let x0 = &points[start];
        let mut simplex = vec![x0.clone()];
        for axis in 0..d {
            let mut v = x0.clone();
            // A tenth of the box, inward from an edge.
            v[axis] += if v[axis] > 0.9 { -0.1 } else { 0.1 };
            simplex.push(v);
        }
        let solver = NelderMead::new(simplex)
            .with_sd_tolerance(1e-10)
            .map_err(|e| e.to_string())?;
        let cost = Polish {
            problem,
            phase: format!("polish {}", run + 1),
            log: &log,
        };
        let result = Executor::new(cost, solver)
            .configure(|state| state.max_iters(options.max_iterations))
            .run()
            .map_err(|e| e.to_string())?;
        let state = result.state();
        if state.best_cost < best_cost
            && let Some(p) = &state.best_param
        {
            best_cost = state.best_cost;
            best_unit = p.clone();
        }
    }
    if crate::interrupt::requested() {
        return Err("interrupted".into());
    }
    let values = problem.values(&best_unit);
    let (mechanism, indices) = problem
        .judge(&values)
        .ok_or_else(|| "no valid design in the box: every sample failed".to_owned())?;
    if best_cost >= FAILED {
        return Err("no design in the box has the index: no usable cell anywhere".into());
    }
    Ok(Optimum {
        feasible: problem.feasible(&indices),
        values,
        mechanism,
        indices,
        cost: best_cost,
        log: log.into_inner().map_err(|_| "log poisoned".to_owned())?,
    })
}
