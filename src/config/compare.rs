//! What separates resolved configurations, so that a comparison shows what it compares: the
//! dotted paths at which two configurations differ ([`differences`]), and over a set of runs the
//! parameters that change together ([`covarying`]), whose effects no comparison among those runs
//! can tell apart (issue 44: Tait *with* density diffusion against PID *without* read as an
//! effect of the EOS).

use std::collections::BTreeMap;

use super::paths::leaf_paths;
use super::types::Config;

/// One parameter at which two configurations differ: its dotted path and each side's value as
/// TOML text (`None`: the path is absent on that side).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Difference {
    pub path: String,
    pub left: Option<String>,
    pub right: Option<String>,
}

impl std::fmt::Display for Difference {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let side = |v: &Option<String>| v.clone().unwrap_or_else(|| "(absent)".into());
        write!(
            f,
            "{} = {} / {}",
            self.path,
            side(&self.left),
            side(&self.right)
        )
    }
}

/// Every leaf of a TOML table by its dotted path, its value as TOML text; arrays (probes, boxes,
/// field times) are one leaf each, compared whole.
pub fn flatten(table: &toml::Table) -> BTreeMap<String, String> {
    leaf_paths(table)
        .into_iter()
        .map(|(path, value)| (path, value.to_string()))
        .collect()
}

/// The parameters at which `left` and `right` differ, in path order.
pub fn differences(left: &toml::Table, right: &toml::Table) -> Vec<Difference> {
    let (a, b) = (flatten(left), flatten(right));
    let mut paths: Vec<&String> = a.keys().chain(b.keys()).collect();
    paths.sort();
    paths.dedup();
    paths
        .into_iter()
        .filter(|p| a.get(*p) != b.get(*p))
        .map(|p| Difference {
            path: p.clone(),
            left: a.get(p).cloned(),
            right: b.get(p).cloned(),
        })
        .collect()
}

/// [`differences`] of two resolved configurations.
pub fn config_differences(left: &Config, right: &Config) -> Vec<Difference> {
    differences(&left.to_table(), &right.to_table())
}

/// [`differences`] of the resolved `config.toml` of two run folders (a study's run against its
/// reference run); `None` when either is missing or unreadable.
pub fn folder_differences(
    left: &std::path::Path,
    right: &std::path::Path,
) -> Option<Vec<Difference>> {
    Some(differences(&folder_config(left)?, &folder_config(right)?))
}

/// A run folder's resolved `config.toml` as a table ([`with_defaults`]); `None` when missing or
/// unreadable.
pub fn folder_config(dir: &std::path::Path) -> Option<toml::Table> {
    let table = std::fs::read_to_string(dir.join("config.toml"))
        .ok()?
        .parse()
        .ok()?;
    Some(with_defaults(table))
}

/// A resolved configuration with every parameter it leaves out at its default, as [`Config`]
/// reads and writes it: a run folder written before a parameter existed lacks it, and the
/// comparison would list it as differing (`scoring.prune = [] / (absent)`) though the runs
/// share its value (their run ids agree). A table that no longer reads is kept as it is.
pub fn with_defaults(table: toml::Table) -> toml::Table {
    match table.clone().try_into::<Config>() {
        Ok(config) => config.to_table(),
        Err(_) => table,
    }
}

/// Runs that differ only in parameters none of them reads (`params.rs`, each parameter's
/// reader): the same physics under more than one run id, one line a group, such as a Tait run
/// at two values of `eos.ki_factor`. `runs` are `(run id, resolved configuration)`.
pub fn same_physics(runs: &[(&str, &Config)]) -> Vec<String> {
    let mut groups: BTreeMap<Vec<(String, String)>, Vec<usize>> = BTreeMap::new();
    for (k, (_, config)) in runs.iter().enumerate() {
        let ignored: Vec<&str> = super::params::ignored(config)
            .iter()
            .map(|p| p.path)
            .collect();
        let read: Vec<(String, String)> = flatten(&config.to_table())
            .into_iter()
            .filter(|(path, _)| !ignored.contains(&path.as_str()))
            .collect();
        groups.entry(read).or_default().push(k);
    }
    let mut lines: Vec<(usize, String)> = groups
        .into_values()
        .filter(|members| members.len() > 1)
        .map(|members| {
            let (first_id, first) = runs[members[0]];
            let mut paths: Vec<String> = members[1..]
                .iter()
                .flat_map(|&k| config_differences(runs[k].1, first))
                .map(|d| d.path)
                .collect();
            paths.sort();
            paths.dedup();
            let why: Vec<String> = paths
                .iter()
                .map(|p| {
                    let reader = super::param_of(first.case.name(), p)
                        .map_or(String::new(), |param| param.readers());
                    format!("{p} (read by {reader})")
                })
                .collect();
            let ids: Vec<&str> = std::iter::once(first_id)
                .chain(members[1..].iter().map(|&k| runs[k].0))
                .collect();
            (
                members[0],
                format!(
                    "runs {} differ only in {}, which none of them reads: the same physics under {} run ids",
                    ids.join(", "),
                    why.join(", "),
                    ids.len()
                ),
            )
        })
        .collect();
    lines.sort();
    lines.into_iter().map(|(_, line)| line).collect()
}

/// Differences as one line: `a = x / y; b = ...`, or `the same configuration`.
pub fn describe(differences: &[Difference]) -> String {
    if differences.is_empty() {
        return "the same configuration".into();
    }
    differences
        .iter()
        .map(|d| d.to_string())
        .collect::<Vec<_>>()
        .join("; ")
}

/// The parameters that vary across `configs`, grouped by how they split the runs: two paths
/// fall in one group when every pair of runs that differs in one differs in the other (the same
/// partition of the runs by value). A group of more than one path is a confounded factor: along
/// it these runs change several parameters at once (a zipped axis, or a setting that resolves
/// differently with another, as `numerics.integrator = "auto"` does with the EOS). Groups in the
/// order of their first path; each group's paths in path order.
pub fn covarying(configs: &[toml::Table]) -> Vec<Vec<String>> {
    let flat: Vec<BTreeMap<String, String>> = configs.iter().map(flatten).collect();
    let mut paths: Vec<&String> = flat.iter().flat_map(|f| f.keys()).collect();
    paths.sort();
    paths.dedup();
    // A path's partition as the label of each run: the index of the first run with its value.
    let mut groups: BTreeMap<Vec<usize>, Vec<String>> = BTreeMap::new();
    let mut order: Vec<Vec<usize>> = Vec::new();
    for path in paths {
        let values: Vec<Option<&String>> = flat.iter().map(|f| f.get(path)).collect();
        let labels: Vec<usize> = values
            .iter()
            .map(|v| values.iter().position(|w| w == v).unwrap_or(0))
            .collect();
        if labels.iter().all(|&l| l == 0) {
            continue;
        }
        if !groups.contains_key(&labels) {
            order.push(labels.clone());
        }
        groups.entry(labels).or_default().push(path.clone());
    }
    order
        .into_iter()
        .filter_map(|labels| groups.remove(&labels))
        .collect()
}

/// The confounded groups of [`covarying`] (more than one path) as lines of text, e.g.
/// `eos.model, density_diffusion.model change together`.
pub fn confounded_lines(configs: &[toml::Table]) -> Vec<String> {
    covarying(configs)
        .into_iter()
        .filter(|g| g.len() > 1)
        .map(|g| format!("{} change together", g.join(", ")))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> toml::Table {
        text.parse().expect("valid TOML")
    }

    #[test]
    fn differences_name_every_leaf_that_differs_and_only_those() {
        let a = table("[eos]\nmodel = \"tait\"\nki_factor = 1.0\n[case]\nprobes = [1, 2]\nx = 1\n");
        let b = table("[eos]\nmodel = \"pid\"\nki_factor = 1.0\n[case]\nprobes = [1, 3]\ny = 2\n");
        let d = differences(&a, &b);
        let paths: Vec<&str> = d.iter().map(|d| d.path.as_str()).collect();
        assert_eq!(paths, ["case.probes", "case.x", "case.y", "eos.model"]);
        assert_eq!(d[1].right, None);
        assert_eq!(d[2].left, None);
        assert_eq!(d[3].to_string(), "eos.model = \"tait\" / \"pid\"");
        assert!(differences(&a, &a).is_empty());
    }

    /// A zipped pair (two parameters changed together) is one group; an axis crossed with
    /// another is a group of its own; a parameter that never changes is in none.
    #[test]
    fn covarying_groups_parameters_that_split_the_runs_alike() {
        let run = |eos: &str, diffusion: &str, c: f64| {
            table(&format!(
                "[eos]\nmodel = \"{eos}\"\n[density_diffusion]\nmodel = \"{diffusion}\"\n[case]\nc_factor = {c:?}\ndp = 0.03\n"
            ))
        };
        let zipped = [run("tait", "fourtakas", 10.0), run("pid", "none", 10.0)];
        assert_eq!(
            covarying(&zipped),
            [vec!["density_diffusion.model", "eos.model"]]
        );
        assert_eq!(
            confounded_lines(&zipped),
            ["density_diffusion.model, eos.model change together"]
        );
        let crossed = [
            run("tait", "none", 10.0),
            run("tait", "fourtakas", 10.0),
            run("pid", "none", 10.0),
            run("pid", "fourtakas", 10.0),
        ];
        assert_eq!(
            covarying(&crossed),
            [vec!["density_diffusion.model"], vec!["eos.model"]]
        );
        assert!(confounded_lines(&crossed).is_empty());
        // The same partition with other values (tait/pid against 10/7) is still one factor.
        let renamed = [run("tait", "none", 10.0), run("pid", "none", 7.0)];
        assert_eq!(covarying(&renamed), [vec!["case.c_factor", "eos.model"]]);
        assert!(covarying(&[run("pid", "none", 7.0)]).is_empty());
    }

    /// A run folder written before `scoring.prune` existed (its resolved table without the key)
    /// is the same configuration as one with the default written out, and stays different
    /// where it differs.
    #[test]
    fn a_parameter_left_out_at_its_default_is_no_difference() {
        let config = Config::resolve("spheric2", &[]).expect("valid");
        let mut old = config.to_table();
        let scoring = old.get_mut("scoring").and_then(|s| s.as_table_mut());
        assert!(scoring.expect("a scoring table").remove("prune").is_some());
        assert_eq!(differences(&old, &config.to_table()).len(), 1);
        assert!(differences(&with_defaults(old.clone()), &config.to_table()).is_empty());
        old["eos"]["ki_factor"] = toml::Value::Float(2.0);
        let paths: Vec<String> = differences(&with_defaults(old), &config.to_table())
            .into_iter()
            .map(|d| d.path)
            .collect();
        assert_eq!(paths, ["eos.ki_factor"]);
    }

    /// The resolved configurations of the shipped validation pair differ in exactly the EOS and
    /// the diffusion, and the EOS alone against the same run with Tait's diffusion.
    #[test]
    fn the_spheric2_validation_pair_differs_in_two_factors() {
        let resolve = |settings: &[&str]| {
            let settings: Vec<_> = settings
                .iter()
                .map(|s| super::super::paths::parse_setting(s).expect("setting"))
                .collect();
            Config::resolve("spheric2", &settings).expect("valid")
        };
        let tait = resolve(&[
            "eos.model=tait",
            "density_diffusion.model=fourtakas",
            "numerics.integrator=kick-drift-kick",
        ]);
        let pid = resolve(&[
            "eos.model=pid",
            "density_diffusion.model=none",
            "numerics.integrator=kick-drift-kick",
        ]);
        let pid_fourtakas = resolve(&[
            "eos.model=pid",
            "density_diffusion.model=fourtakas",
            "numerics.integrator=kick-drift-kick",
        ]);
        let paths = |d: Vec<Difference>| d.into_iter().map(|d| d.path).collect::<Vec<_>>();
        assert_eq!(
            paths(config_differences(&tait, &pid)),
            ["density_diffusion.model", "eos.model"]
        );
        assert_eq!(
            paths(config_differences(&tait, &pid_fourtakas)),
            ["eos.model"]
        );
    }
}
