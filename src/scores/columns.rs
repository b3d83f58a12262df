//! The score columns: one table ([`COLUMNS`]) from which the [`Scores`] struct, the CSV header
//! and rows of `summary.csv` and `runs.csv`, the reading back of a row, a study's objective
//! lookup ([`value`]), the figures' axis labels and the README's list all come. A column is
//! added in one place, the `score_columns!` invocation below.

use crate::scores::Status;

/// Which tables carry a column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Group {
    /// Every run's `summary.csv` and every study's `runs.csv`.
    Run,
    /// Only a study with a reference run (`[reference]`), after the run's columns.
    Reference,
}

/// How a number is written into its cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Shortest round-trip scientific notation (`1.5e-3`).
    Exp,
    /// Four decimals (shares of steps).
    Fixed4,
    /// Three decimals (wall-clock seconds).
    Fixed3,
    /// As it is (text and counts).
    Plain,
}

/// One score column.
#[derive(Clone, Copy)]
pub struct Column {
    pub name: &'static str,
    pub group: Group,
    /// The unit of its values (`-` for a pure number, `text` for words).
    pub unit: &'static str,
    /// What it measures (the field's doc comment, one line).
    pub meaning: &'static str,
    cell: fn(&Scores) -> String,
    number: fn(&Scores) -> Option<f64>,
    read: fn(&mut Scores, &str),
}

impl std::fmt::Debug for Column {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Column").field("name", &self.name).finish()
    }
}

impl Column {
    /// The column's cell of a run's scores.
    pub fn cell(&self, scores: &Scores) -> String {
        (self.cell)(scores)
    }

    /// The column's value as a number (`None`: not applicable, not reached, or text).
    pub fn number(&self, scores: &Scores) -> Option<f64> {
        (self.number)(scores)
    }

    /// Sets the column's field from a cell read back from a table; an empty or unreadable cell
    /// leaves "not applicable" (or zero for counts).
    pub fn read(&self, scores: &mut Scores, text: &str) {
        (self.read)(scores, text)
    }

    /// The column's meaning as one line of text.
    pub fn meaning(&self) -> String {
        self.meaning
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ")
    }
}

/// A field type of [`Scores`]: how it is written, read back and seen as a number.
trait Value: Sized {
    fn cell(&self, format: Format) -> String;
    fn number(&self) -> Option<f64>;
    fn read(text: &str) -> Self;
}

fn number_cell(v: f64, format: Format) -> String {
    match format {
        Format::Fixed4 => format!("{v:.4}"),
        Format::Fixed3 => format!("{v:.3}"),
        Format::Exp | Format::Plain => format!("{v:e}"),
    }
}

impl Value for Option<f64> {
    fn cell(&self, format: Format) -> String {
        self.map(|v| number_cell(v, format)).unwrap_or_default()
    }
    fn number(&self) -> Option<f64> {
        *self
    }
    fn read(text: &str) -> Self {
        text.trim().parse().ok()
    }
}

impl Value for f64 {
    fn cell(&self, format: Format) -> String {
        number_cell(*self, format)
    }
    fn number(&self) -> Option<f64> {
        Some(*self)
    }
    fn read(text: &str) -> Self {
        text.trim().parse().unwrap_or(0.0)
    }
}

impl Value for u64 {
    fn cell(&self, _: Format) -> String {
        self.to_string()
    }
    fn number(&self) -> Option<f64> {
        Some(*self as f64)
    }
    fn read(text: &str) -> Self {
        // Counts written as numbers by older versions (`1e3`) read back too.
        let t = text.trim();
        t.parse()
            .ok()
            .or_else(|| t.parse::<f64>().ok().map(|v| v.max(0.0) as u64))
            .unwrap_or(0)
    }
}

impl Value for String {
    fn cell(&self, _: Format) -> String {
        self.clone()
    }
    fn number(&self) -> Option<f64> {
        None
    }
    fn read(text: &str) -> Self {
        text.to_string()
    }
}

impl Value for Status {
    fn cell(&self, _: Format) -> String {
        self.as_str().to_string()
    }
    fn number(&self) -> Option<f64> {
        None
    }
    /// An unknown word reads as `failed`, so a damaged row never ranks as a good run.
    fn read(text: &str) -> Self {
        Status::parse(text.trim()).unwrap_or(Status::Failed)
    }
}

macro_rules! score_columns {
    ($( $(#[doc = $doc:literal])+ $field:ident : $ty:ty => ($group:ident, $unit:literal, $format:ident), )*) => {
        /// The scores of one run, one field a column of [`COLUMNS`] in table order. `None` is
        /// "not applicable" or "not reached" (an empty cell).
        #[derive(Debug, Clone, PartialEq)]
        pub struct Scores {
            $( $(#[doc = $doc])+ pub $field: $ty, )*
        }

        impl Scores {
            /// Scores of a run that has not started: status ok, nothing measured.
            pub fn empty() -> Self {
                Scores { $( $field: Default::default(), )* }
            }
        }

        /// Every score column in table order: the run's ([`Group::Run`]) first, then the
        /// reference's ([`Group::Reference`]).
        pub const COLUMNS: &[Column] = &[
            $( Column {
                name: stringify!($field),
                group: Group::$group,
                unit: $unit,
                meaning: concat!($($doc, " "),+),
                cell: |s| Value::cell(&s.$field, Format::$format),
                number: |s| Value::number(&s.$field),
                read: |s, text| s.$field = Value::read(text),
            }, )*
        ];
    };
}

score_columns! {
    /// `ok`, `unstable`, `noisy`, `timeout`, `failed` or `pruned` (README, "How each status is decided").
    status: Status => (Run, "text", Plain),
    /// Why the status was given (empty for `ok`).
    status_reason: String => (Run, "text", Plain),
    /// Simulated time at which the status was decided.
    status_time: Option<f64> => (Run, "s", Exp),
    /// A pruned run's least excess over the bound it was stopped on: the floor of that score
    /// past the bound, relative to the bound (a study's constraint margin); it ranks by it
    /// (docs/pruning.md). Empty for every other run.
    pruned_excess: Option<f64> => (Run, "-", Exp),
    /// The time integrator that ran (`numerics.integrator`, `auto` resolved).
    integrator: String => (Run, "text", Plain),
    /// Over the scoring window, the mean of `mean_i |rho_i/rho0 - 1|` over fluid particles.
    density_error_mean: Option<f64> => (Run, "-", Exp),
    /// Over the window, the largest `max_i |rho_i/rho0 - 1|`.
    density_error_max: Option<f64> => (Run, "-", Exp),
    /// Over the whole run, the time average of `mean_i max(rho_i/rho0 - 1, 0)`: compression
    /// only, the density error SPlisHSPlasH reports for DFSPH.
    density_error_compression: Option<f64> => (Run, "-", Exp),
    /// Over the whole run, the time average of `mean_i max(1 - rho_i/rho0, 0)`: expansion
    /// only, what `density_error_compression` does not see.
    density_error_expansion: Option<f64> => (Run, "-", Exp),
    /// Over the whole run, the time average of `mean_i |rho_i/rho0 - 1|`: both signs.
    density_error_run: Option<f64> => (Run, "-", Exp),
    /// Over the window, the mean of `mean_i rho_i/rho0 - 1` (signed).
    mean_density_offset: Option<f64> => (Run, "-", Exp),
    /// Over the window, the mean of the RMS of the velocity divergence (eq. 7).
    div_rms: Option<f64> => (Run, "1/s", Exp),
    /// Over the window, the standard deviation of `mean_i rho_i/rho0`: a case that never
    /// settles shows here.
    density_oscillation: Option<f64> => (Run, "-", Exp),
    /// Over the window, `div_rms h / v_rms`: the velocity field's wave number in units of 1/h
    /// (about 0.01 for a resolved flow, about 1 for grid-scale noise).
    grid_noise: Option<f64> => (Run, "-", Exp),
    /// Over the window, the RMS spread of fluid pressures about their neighbours' linear fit
    /// (core/src/pressure_noise.rs), in units of `rho0 g H`.
    pressure_noise: Option<f64> => (Run, "rho0 g H", Exp),
    /// Hydrostatic: the RMS of `p - rho0 g (H - y)` over fluid particles at the end, over
    /// `rho0 g H`.
    pressure_error: Option<f64> => (Run, "rho0 g H", Exp),
    /// Dam break (H = 2a): the RMS distance of the surge front from Koshizuka & Oka (1996),
    /// over the column width a.
    front_error: Option<f64> => (Run, "a", Exp),
    /// The same against Martin & Moyce (1952).
    front_error_mm: Option<f64> => (Run, "a", Exp),
    /// Against the case's experiment, Lobovsky et al. (2014) in its tank with a probe at its
    /// sensor 1, or SPHERIC test 2 (Kleefsman et al. 2005) with a probe at P1: the run's
    /// arrival there minus the measured (median's) (each's first sample at 0.05 `rho g H`).
    exp_arrival_error: Option<f64> => (Run, "s", Exp),
    /// Against the experiment: the RMS of the probe's moving mean against the measured
    /// (median's) one, from the measured arrival to the end; over 0.0229 `sqrt(H/g)` (4 ms)
    /// in the Lobovsky tank, 20 ms at SPHERIC's P1 (docs/spheric2.md).
    exp_probe_rms: Option<f64> => (Run, "rho0 g H", Exp),
    /// Against the experiment: the probe's first peak over the measured (median's) one, less
    /// 1: the largest moving mean, over the whole run (Lobovsky's impact) or before 1 s
    /// (SPHERIC's P1, the impact on the box).
    exp_peak_error: Option<f64> => (Run, "-", Exp),
    /// Against SPHERIC test 2: P1's mean from 0.7 to 1.7 s over the measured mean there
    /// (3.02 kPa), less 1: the quasi-static load on the box after the impact
    /// (docs/spheric2.md).
    exp_load_error: Option<f64> => (Run, "-", Exp),
    /// Against Lobovsky et al.: the share of that time sensor 1's moving mean lies within the
    /// measured 2.5-97.5% band's.
    exp_band_share: Option<f64> => (Run, "-", Exp),
    /// Against Lobovsky et al.: the RMS distance of the surge front from the measured one (on
    /// the pressure's clock) until the front reaches the downstream wall.
    exp_front_rms: Option<f64> => (Run, "H", Exp),
    /// Against SPHERIC test 2, with a gauge at H2: the run's arrival there minus the
    /// measured (each's first water height at 0.1 H).
    exp_height_arrival_error: Option<f64> => (Run, "s", Exp),
    /// Against SPHERIC test 2: H2's first crest over the measured one, less 1 (the largest
    /// 20 ms moving mean before 2 s: the wave back from the box and the wall behind it).
    exp_height_peak_error: Option<f64> => (Run, "-", Exp),
    /// Against SPHERIC test 2: the RMS of H2's 20 ms moving mean against the measured one's,
    /// from the measured arrival to the end.
    exp_height_rms: Option<f64> => (Run, "H", Exp),
    /// Against SPHERIC test 2: the same RMS for H2's wetted length (the line's length under
    /// water, a splash sheet counted by its thickness, not by the air under it), what the
    /// experiment's wire gauge reads (docs/spheric2.md).
    exp_wetted_rms: Option<f64> => (Run, "H", Exp),
    /// Particles of the run (fluid and wall) at the start.
    particles: u64 => (Run, "-", Plain),
    /// Fluid particles that left the tank over its walls (removed, not scored).
    particles_left: u64 => (Run, "-", Plain),
    /// When the first of them left.
    first_left_time: Option<f64> => (Run, "s", Exp),
    /// Time steps taken.
    steps: u64 => (Run, "-", Plain),
    /// Force evaluations (pair passes of eq. 7-8) taken: one a step under the
    /// kick-drift-kick and the paper's scheme, two under the symplectic one.
    evaluations: u64 => (Run, "-", Plain),
    /// Simulated time over steps.
    mean_dt: f64 => (Run, "s", Exp),
    /// The share of steps whose dt eq. 12's acoustic branch `CFL h / c` set.
    dt_acoustic_share: f64 => (Run, "-", Fixed4),
    /// The share of steps whose dt eq. 12's force branch `CFL sqrt(h / |a|)` set.
    dt_force_share: f64 => (Run, "-", Fixed4),
    /// The share of steps whose dt the diffusive branch (derivative term, viscosity,
    /// diffusion) set.
    dt_diffusive_share: f64 => (Run, "-", Fixed4),
    /// Simulated time reached.
    sim_time: f64 => (Run, "s", Exp),
    /// Wall-clock time of the run.
    wall_s: f64 => (Run, "s", Fixed3),
    /// Against the study's reference run: the RMS difference of the surge fronts over the
    /// column width a, until either front reaches the far wall.
    front_deviation: Option<f64> => (Reference, "a", Exp),
    /// Against the study's reference run: the RMS difference of the first probe's moving means
    /// over `0.0229 sqrt(H/g)` (4 ms in the Lobovsky tank) from the flow's arrival, over `rho0 g H`.
    probe_deviation: Option<f64> => (Reference, "rho0 g H", Exp),
    /// Against the study's reference run, in the Lobovsky tank: its `exp_band_share` less the
    /// run's (at most 0: the run is within the experiment's band at least as often).
    exp_band_share_deficit: Option<f64> => (Reference, "-", Exp),
}

/// A value a study may rank by that is not a column of its own but derived from them.
pub struct Derived {
    pub name: &'static str,
    pub unit: &'static str,
    pub meaning: &'static str,
    value: fn(&Scores) -> Option<f64>,
}

/// The derived rankable values.
pub const DERIVED: &[Derived] = &[
    Derived {
        name: "abs_mean_density_offset",
        unit: "-",
        meaning: "|mean_density_offset|",
        value: |s| s.mean_density_offset.map(f64::abs),
    },
    Derived {
        name: "abs_exp_arrival_error",
        unit: "s",
        meaning: "|exp_arrival_error|",
        value: |s| s.exp_arrival_error.map(f64::abs),
    },
    Derived {
        name: "cost_per_sim_second",
        unit: "1/s",
        meaning:
            "particles x force evaluations per simulated second: the cost, free of timing noise",
        value: |s| {
            (s.sim_time > 0.0 && s.evaluations > 0)
                .then(|| s.particles as f64 * s.evaluations as f64 / s.sim_time)
        },
    },
];

/// The columns of a group, in table order.
pub fn of_group(group: Group) -> impl Iterator<Item = &'static Column> {
    COLUMNS.iter().filter(move |c| c.group == group)
}

/// The names of a group's columns, in table order.
pub fn names(group: Group) -> Vec<&'static str> {
    of_group(group).map(|c| c.name).collect()
}

/// A column by name.
pub fn column(name: &str) -> Option<&'static Column> {
    COLUMNS.iter().find(|c| c.name == name)
}

/// Whether a study may weight or bound `name`: a numeric column or a derived value.
pub fn rankable(name: &str) -> bool {
    DERIVED.iter().any(|d| d.name == name)
        || column(name).is_some_and(|c| !matches!(c.unit, "text"))
}

/// Every rankable name, for messages.
pub fn rankable_names() -> Vec<&'static str> {
    COLUMNS
        .iter()
        .filter(|c| c.unit != "text")
        .map(|c| c.name)
        .chain(DERIVED.iter().map(|d| d.name))
        .collect()
}

/// The value of a rankable name for a run (`None`: not applicable, not reached, or unknown).
pub fn value(scores: &Scores, name: &str) -> Option<f64> {
    match DERIVED.iter().find(|d| d.name == name) {
        Some(d) => (d.value)(scores),
        None => column(name)?.number(scores),
    }
}

/// The unit of a column or derived value, when it is one.
pub fn unit(name: &str) -> Option<&'static str> {
    column(name)
        .map(|c| c.unit)
        .or_else(|| DERIVED.iter().find(|d| d.name == name).map(|d| d.unit))
}

/// The cells of a group's columns for a run, in table order.
pub fn cells(scores: &Scores, group: Group) -> Vec<String> {
    of_group(group).map(|c| c.cell(scores)).collect()
}

/// Scores read back from a table row: every score column the header names (others, such as
/// the varied parameters, are skipped; columns the header lacks keep their empty values).
pub fn from_row(header: &[String], cells: &[String]) -> Scores {
    let mut s = Scores::empty();
    s.status = Status::Failed;
    for (name, text) in header.iter().zip(cells) {
        if let Some(c) = column(name) {
            c.read(&mut s, text);
        }
    }
    s
}

/// The README's table of the score columns (Markdown), generated from [`COLUMNS`] and
/// [`DERIVED`]; a test keeps the README's copy equal to it.
pub fn markdown_table() -> String {
    let mut out = String::from("| column | unit | meaning |\n| --- | --- | --- |\n");
    for c in COLUMNS {
        let table = match c.group {
            Group::Run => "",
            Group::Reference => " (studies with `[reference]` only)",
        };
        out.push_str(&format!(
            "| `{}` | {} | {}{table} |\n",
            c.name,
            c.unit,
            c.meaning()
        ));
    }
    for d in DERIVED {
        out.push_str(&format!(
            "| `{}` | {} | rankable, not a column: {} |\n",
            d.name, d.unit, d.meaning
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The README's list of score columns is this table (`pidsph list --scores` prints it).
    #[test]
    fn the_readme_lists_the_score_columns_of_this_table() {
        let readme = include_str!("../../README.md");
        let start = "<!-- score columns: pidsph list --scores -->\n";
        let block = readme
            .split_once(start)
            .and_then(|(_, rest)| rest.split_once("<!-- end score columns -->"))
            .map(|(block, _)| block);
        assert_eq!(block, Some(markdown_table().as_str()));
    }

    /// Every column reads back what it wrote, through the cells of a row, so a resumed study
    /// ranks its old rows by the values it wrote.
    #[test]
    fn a_row_reads_back_as_the_scores_it_was_written_from() {
        let mut s = Scores::empty();
        s.status = Status::Noisy;
        s.status_reason = "grid-scale noise".into();
        s.integrator = "kick-drift-kick".into();
        s.density_error_mean = Some(1.25e-4);
        s.front_error_mm = Some(0.5);
        s.particles = 20_301;
        s.evaluations = 1234;
        s.mean_dt = 3.5e-5;
        s.dt_force_share = 0.25;
        s.wall_s = 12.5;
        s.probe_deviation = Some(0.125);
        let header: Vec<String> = COLUMNS.iter().map(|c| c.name.to_string()).collect();
        let cells: Vec<String> = COLUMNS.iter().map(|c| c.cell(&s)).collect();
        assert_eq!(from_row(&header, &cells), s);
        // A row without a status column is not mistaken for an ok run.
        assert_eq!(from_row(&[], &[]).status, Status::Failed);
    }

    /// Names are unique, derived values do not shadow columns, text columns are not rankable.
    #[test]
    fn names_are_unique_and_rankable_means_numeric() {
        let mut names: Vec<&str> = COLUMNS.iter().map(|c| c.name).collect();
        names.extend(DERIVED.iter().map(|d| d.name));
        let n = names.len();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), n);
        assert!(!rankable("status") && !rankable("integrator") && !rankable("nonsense"));
        assert!(rankable("density_error_mean") && rankable("cost_per_sim_second"));
        let mut s = Scores::empty();
        s.particles = 100;
        s.evaluations = 50;
        s.sim_time = 0.5;
        assert_eq!(value(&s, "cost_per_sim_second"), Some(1e4));
        s.mean_density_offset = Some(-2e-3);
        assert_eq!(value(&s, "abs_mean_density_offset"), Some(2e-3));
    }
}
