//! Expansion of a study into fully resolved runs: the Cartesian product of its grid axes (zip
//! groups varying together), crossed with its sample points, each resolved and checked as a
//! [`Config`] with a stable `run_id`.

use crate::config::{Config, Setting};
use crate::error::{Error, Result};
use crate::input_error;

use super::definition::{axis_len, location, Axis, Sample, SampleMethod, Scale, Study};

/// One run of a study.
#[derive(Debug, Clone)]
pub struct RunSpec {
    /// Position in the study's expansion order.
    pub index: usize,
    /// The varied parameters and their values, in the study's column order.
    pub varied: Vec<Setting>,
    pub config: Config,
    pub run_id: String,
}

/// The values of a grid axis. Range points are computed from their index, never accumulated;
/// the last point is `max` exactly.
pub fn axis_values(a: &Axis) -> Vec<toml::Value> {
    if let Some(v) = &a.values {
        return v.clone();
    }
    let (r, log) = match (a.linear, a.log) {
        (Some(r), _) => (r, false),
        (_, Some(r)) => (r, true),
        _ => return Vec::new(),
    };
    (0..r.count)
        .map(|k| {
            let v = if r.count == 1 {
                r.min
            } else if k + 1 == r.count {
                r.max
            } else {
                let f = k as f64 / (r.count - 1) as f64;
                if log {
                    (r.min.ln() + f * (r.max.ln() - r.min.ln())).exp()
                } else {
                    r.min + f * (r.max - r.min)
                }
            };
            toml::Value::Float(v)
        })
        .collect()
}

/// SplitMix64: a small, well-mixed deterministic generator (Steele et al. 2014), enough for
/// reproducible sample points from a seed.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn below(&mut self, n: usize) -> usize {
        (self.uniform() * n as f64) as usize
    }
}

/// The sample points, `count` rows of one value per range. Latin hypercube: each range is cut
/// into `count` equal strata, every stratum used once, in a shuffled order, jittered within.
pub fn sample_points(s: &Sample) -> Vec<Vec<f64>> {
    let mut rng = SplitMix64(s.seed);
    let d = s.ranges.len();
    let unit: Vec<Vec<f64>> = match s.method {
        SampleMethod::Random => (0..s.count)
            .map(|_| (0..d).map(|_| rng.uniform()).collect())
            .collect(),
        SampleMethod::LatinHypercube => {
            let mut columns: Vec<Vec<f64>> = Vec::with_capacity(d);
            for _ in 0..d {
                let mut strata: Vec<usize> = (0..s.count).collect();
                for k in (1..s.count).rev() {
                    strata.swap(k, rng.below(k + 1));
                }
                columns.push(
                    strata
                        .into_iter()
                        .map(|k| (k as f64 + rng.uniform()) / s.count as f64)
                        .collect(),
                );
            }
            (0..s.count)
                .map(|row| (0..d).map(|c| columns[c][row]).collect())
                .collect()
        }
    };
    unit.into_iter()
        .map(|u| {
            u.iter()
                .zip(&s.ranges)
                .map(|(&f, r)| match r.scale {
                    Scale::Linear => r.min + f * (r.max - r.min),
                    Scale::Log => (r.min.ln() + f * (r.max.ln() - r.min.ln())).exp(),
                })
                .collect()
        })
        .collect()
}

/// The settings shared by every run: the case, the base table, the scoring window and its
/// pruning bounds.
pub fn base_settings(study: &Study) -> Vec<Setting> {
    let f = &study.file;
    let mut settings = Vec::new();
    if let Some(case) = &f.case {
        settings.push(Setting::new("case.name", case.get_ref().clone()));
    }
    for (path, value) in &f.base {
        settings.push(Setting::new(path.clone(), value.get_ref().clone()));
    }
    if let Some(w) = study.scoring.window_fraction {
        settings.push(Setting::new("scoring.window_fraction", w));
    }
    let prune = study.scoring.prune_bounds();
    if !prune.is_empty() {
        let bounds = prune.into_iter().map(|(score, bound)| {
            let mut t = toml::Table::new();
            t.insert("score".into(), score.into());
            t.insert("bound".into(), bound.into());
            toml::Value::Table(t)
        });
        settings.push(Setting::new(
            "scoring.prune",
            toml::Value::Array(bounds.collect()),
        ));
    }
    settings
}

/// The default case when the study names none (an axis may still vary `case.name`).
const DEFAULT_CASE: &str = "hydrostatic";

fn resolve(settings: &[Setting]) -> Result<Config> {
    Config::resolve(DEFAULT_CASE, settings)
}

/// Names the varied parameters, as the columns of the runs table: grid axes in file order,
/// then sample ranges.
pub fn varied_paths(study: &Study) -> Vec<String> {
    let f = &study.file;
    f.axes
        .iter()
        .map(|a| a.get_ref().path.clone())
        .chain(
            f.sample
                .iter()
                .flat_map(|s| s.get_ref().ranges.iter().map(|r| r.path.clone())),
        )
        .collect()
}

/// Expands a study into its runs, every one resolved and validated. An error names the study
/// file, the line of the entry at fault and the parameter.
pub fn expand(study: &Study, text: &str) -> Result<Vec<RunSpec>> {
    let f = &study.file;
    let at = |offset: usize| location(&study.path, text, offset);
    let base = base_settings(study);
    // The base alone, then each varied value alone on it, so an error points at its entry.
    resolve(&base).map_err(|e| {
        let line = f
            .base
            .iter()
            .find(|(path, _)| e.to_string().contains(path.as_str()))
            .map(|(_, v)| at(v.span().start))
            .or_else(|| f.case.as_ref().map(|c| at(c.span().start)))
            .unwrap_or_else(|| study.path.display().to_string());
        input_error!("{line}: {e}")
    })?;
    let points = f.sample.as_ref().map(|s| sample_points(s.get_ref()));
    if let (Some(s), Some(points)) = (&f.sample, &points) {
        for r in &s.get_ref().ranges {
            for v in [r.min, r.max] {
                let mut settings = base.clone();
                settings.push(Setting::new(r.path.clone(), v));
                resolve(&settings).map_err(|e| {
                    input_error!("{}: sample range `{}`: {e}", at(s.span().start), r.path)
                })?;
            }
        }
        debug_assert_eq!(points.len(), s.get_ref().count);
    }

    let dims = grid_dimensions(study, &base, &at)?;
    let combos = combinations(
        &dims,
        f.sample.as_ref().map(|s| s.get_ref()),
        points.as_deref(),
    );
    let runs = resolved_runs(study, &base, combos)?;
    refuse_twins(study, &runs)?;
    Ok(runs)
}

/// The grid's dimensions: each zip group one dimension of tuples, each other axis its own;
/// each value (each tuple) resolved alone on the base first, so an error points at its axis.
fn grid_dimensions(
    study: &Study,
    base: &[Setting],
    at: &dyn Fn(usize) -> String,
) -> Result<Vec<Vec<Vec<Setting>>>> {
    let f = &study.file;
    let mut dims: Vec<Vec<Vec<Setting>>> = Vec::new();
    // Where each dimension starts in the file (its first axis), for messages.
    let mut dim_spans: Vec<(usize, String)> = Vec::new();
    let mut group_dim: Vec<(String, usize)> = Vec::new();
    for axis in &f.axes {
        let a = axis.get_ref();
        let values = axis_values(a);
        let column: Vec<Setting> = values
            .into_iter()
            .map(|v| Setting::new(a.path.clone(), v))
            .collect();
        match &a.zip {
            Some(g) => match group_dim.iter().find(|(name, _)| name == g) {
                Some(&(_, d)) => {
                    for (tuple, s) in dims[d].iter_mut().zip(column) {
                        tuple.push(s);
                    }
                }
                None => {
                    group_dim.push((g.clone(), dims.len()));
                    dim_spans.push((axis.span().start, format!("zip group `{g}`")));
                    dims.push(column.into_iter().map(|s| vec![s]).collect());
                }
            },
            None => {
                dim_spans.push((axis.span().start, format!("axis `{}`", a.path)));
                dims.push(column.into_iter().map(|s| vec![s]).collect());
            }
        }
        debug_assert!(axis_len(a) > 0);
    }
    // Each value (each tuple of a zip group) alone on the base, so an error points at its axis.
    for (dim, (start, label)) in dims.iter().zip(&dim_spans) {
        for tuple in dim {
            let mut settings = base.to_vec();
            settings.extend(tuple.iter().cloned());
            resolve(&settings).map_err(|e| input_error!("{}: {label}: {e}", at(*start)))?;
        }
    }
    Ok(dims)
}

/// Every combination of one tuple of each dimension, times the sample's points (a sample
/// alone: its points).
fn combinations(
    dims: &[Vec<Vec<Setting>>],
    sample: Option<&Sample>,
    points: Option<&[Vec<f64>]>,
) -> Vec<Vec<Setting>> {
    let mut combos: Vec<Vec<Setting>> = vec![Vec::new()];
    for dim in dims {
        combos = combos
            .iter()
            .flat_map(|c| {
                dim.iter().map(move |tuple| {
                    let mut next = c.clone();
                    next.extend(tuple.iter().cloned());
                    next
                })
            })
            .collect();
    }
    if let (Some(s), Some(points)) = (sample, points) {
        let ranges = &s.ranges;
        combos = combos
            .iter()
            .flat_map(|c| {
                points.iter().map(move |p| {
                    let mut next = c.clone();
                    next.extend(
                        ranges
                            .iter()
                            .zip(p)
                            .map(|(r, &v)| Setting::new(r.path.clone(), v)),
                    );
                    next
                })
            })
            .collect();
    }
    combos
}

/// Each combination as a run: its settings in the table's column order over the base,
/// resolved, with its run id.
fn resolved_runs(
    study: &Study,
    base: &[Setting],
    combos: Vec<Vec<Setting>>,
) -> Result<Vec<RunSpec>> {
    // Order the varied settings as the table's columns.
    let columns = varied_paths(study);
    let mut runs = Vec::with_capacity(combos.len());
    for (index, varied) in combos.into_iter().enumerate() {
        let mut varied_sorted: Vec<Setting> = Vec::with_capacity(varied.len());
        for column in &columns {
            if let Some(s) = varied.iter().find(|s| &s.path == column) {
                varied_sorted.push(s.clone());
            }
        }
        let mut settings = base.to_vec();
        settings.extend(varied_sorted.iter().cloned());
        let config = resolve(&settings).map_err(|e| match e {
            Error::Input(m) => input_error!(
                "{}: run {} ({}): {m}",
                study.path.display(),
                index + 1,
                describe(&varied_sorted)
            ),
            other => other,
        })?;
        let run_id = config.run_id();
        runs.push(RunSpec {
            index,
            varied: varied_sorted,
            config,
            run_id,
        });
    }
    Ok(runs)
}

/// Two runs that resolve to one configuration are a definition's mistake.
fn refuse_twins(study: &Study, runs: &[RunSpec]) -> Result<()> {
    let mut ids: Vec<&str> = runs.iter().map(|r| r.run_id.as_str()).collect();
    ids.sort_unstable();
    if let Some(w) = ids.windows(2).find(|w| w[0] == w[1]) {
        let twins: Vec<String> = runs
            .iter()
            .filter(|r| r.run_id == w[0])
            .map(|r| format!("#{} ({})", r.index + 1, describe(&r.varied)))
            .collect();
        return Err(input_error!(
            "{}: runs {} resolve to the same configuration (run id {}; `numerics.integrator = auto` resolves to the scheme it takes, so `auto` and that scheme's name are one run); remove the duplicate axis values",
            study.path.display(),
            twins.join(" and "),
            w[0]
        ));
    }
    Ok(())
}

/// `path=value, ...` of settings, for messages and listings.
pub fn describe(settings: &[Setting]) -> String {
    settings
        .iter()
        .map(|s| format!("{}={}", s.path, s.value))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The cells of a run's varied parameters, in the study's column order.
pub fn varied_values(spec: &RunSpec) -> Vec<String> {
    spec.varied
        .iter()
        .map(|s| match &s.value {
            toml::Value::String(v) => v.clone(),
            v => v.to_string(),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::definition::{Range, SampleRange};

    #[test]
    fn ranges_are_exact() {
        let axis = |linear, log| Axis {
            path: "x".into(),
            values: None,
            linear,
            log,
            zip: None,
        };
        let lin = axis_values(&axis(
            Some(Range {
                min: 0.1,
                max: 0.7,
                count: 7,
            }),
            None,
        ));
        let expected = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7];
        for (v, e) in lin.iter().zip(expected) {
            assert!((v.as_float().unwrap() - e).abs() < 1e-15, "{v} vs {e}");
        }
        assert_eq!(lin[6].as_float(), Some(0.7));
        let log = axis_values(&axis(
            None,
            Some(Range {
                min: 0.01,
                max: 100.0,
                count: 5,
            }),
        ));
        for (v, e) in log.iter().zip([0.01, 0.1, 1.0, 10.0, 100.0]) {
            assert!(
                (v.as_float().unwrap() / e - 1.0).abs() < 1e-13,
                "{v} vs {e}"
            );
        }
    }

    #[test]
    fn latin_hypercube_uses_every_stratum_once() {
        let s = Sample {
            method: SampleMethod::LatinHypercube,
            count: 10,
            seed: 7,
            ranges: vec![
                SampleRange {
                    path: "a".into(),
                    min: 0.0,
                    max: 1.0,
                    scale: Scale::Linear,
                },
                SampleRange {
                    path: "b".into(),
                    min: 1.0,
                    max: 100.0,
                    scale: Scale::Log,
                },
            ],
        };
        let points = sample_points(&s);
        assert_eq!(points.len(), 10);
        let mut strata: Vec<usize> = points.iter().map(|p| (p[0] * 10.0) as usize).collect();
        strata.sort_unstable();
        assert_eq!(strata, (0..10).collect::<Vec<_>>());
        let mut log_strata: Vec<usize> = points
            .iter()
            .map(|p| (p[1].log10() / 2.0 * 10.0) as usize)
            .collect();
        log_strata.sort_unstable();
        assert_eq!(log_strata, (0..10).collect::<Vec<_>>());
        // Same seed, same points.
        assert_eq!(points, sample_points(&s));
    }
}
