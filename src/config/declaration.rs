//! The words a parameter is declared in ([`Param`]: its path, unit, default, bound, readers and
//! meaning), shared by the table of every parameter (`config/params.rs`) and the equations of
//! state that declare their own (`config/eos_models.rs`).

use super::types::Config;
use crate::error::Result;
use crate::input_error;

/// One parameter.
#[derive(Debug, Clone, Copy)]
pub struct Param {
    pub path: &'static str,
    pub unit: &'static str,
    pub default: Default,
    pub bound: Bound,
    /// Which runs read it.
    pub reader: Reader,
    pub meaning: &'static str,
}

/// A parameter's default, as TOML text (`0.2`, `"pid"`, `[0.8]`).
#[derive(Debug, Clone, Copy)]
pub enum Default {
    /// The same for every case.
    Same(&'static str),
    /// The column's and the dam break's (the dam break's shipped configurations start from it).
    PerCase {
        hydrostatic: &'static str,
        dambreak: &'static str,
    },
}

impl Default {
    /// The default's text for `case` (`hydrostatic` or a dam break).
    pub fn text(self, case: &str) -> &'static str {
        match self {
            Default::Same(text) => text,
            Default::PerCase { hydrostatic, .. } if case == "hydrostatic" => hydrostatic,
            Default::PerCase { dambreak, .. } => dambreak,
        }
    }

    /// The default as a value.
    pub fn value(self, case: &str) -> toml::Value {
        let text = self.text(case);
        match format!("v = {text}").parse::<toml::Table>() {
            Ok(mut t) => t
                .remove("v")
                .unwrap_or_else(|| unreachable!("default {text}")),
            Err(e) => unreachable!("the default {text} is TOML: {e}"),
        }
    }
}

/// The range a number must lie in; `note` is said after it in a message.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bound {
    /// The lowest value and whether it is allowed.
    low: Option<(f64, bool)>,
    /// The highest value and whether it is allowed.
    high: Option<(f64, bool)>,
    note: &'static str,
}

impl Bound {
    /// No range of its own: any value of its type (or checked in `validate.rs` against others).
    pub const FREE: Bound = Bound {
        low: None,
        high: None,
        note: "",
    };

    /// Whether `v` is finite and in range (a free bound takes any finite number).
    pub fn contains(&self, v: f64) -> bool {
        let low = self
            .low
            .is_none_or(|(l, closed)| v > l || (closed && v == l));
        let high = self
            .high
            .is_none_or(|(h, closed)| v < h || (closed && v == h));
        v.is_finite() && low && high
    }

    /// The range in words: `> 0`, `>= 1`, `in (0, 1]`, then the note; empty when free.
    pub fn words(&self) -> String {
        let range = match (self.low, self.high) {
            (Some((l, false)), None) => format!("> {l}"),
            (Some((l, true)), None) => format!(">= {l}"),
            (None, Some((h, false))) => format!("< {h}"),
            (None, Some((h, true))) => format!("<= {h}"),
            (Some((l, lc)), Some((h, hc))) => format!(
                "in {}{l}, {h}{}",
                if lc { '[' } else { '(' },
                if hc { ']' } else { ')' }
            ),
            (None, None) => return String::new(),
        };
        format!("{range}{}", self.note)
    }

    /// Refuses `v` outside the range, naming `path` and what is valid.
    pub fn check(&self, path: &str, v: f64) -> Result<()> {
        if self.contains(v) {
            return Ok(());
        }
        Err(input_error!(
            "parameter `{path}` = {} is invalid: must be {}",
            short(v),
            self.words()
        ))
    }

    /// The same range with `note` said after it.
    pub(super) const fn noted(self, note: &'static str) -> Self {
        Bound { note, ..self }
    }
}

/// A number as written, or in scientific notation when that is long (1e300 has 301 digits).
pub(crate) fn short(v: f64) -> String {
    let plain = v.to_string();
    if plain.len() > 12 {
        format!("{v:e}")
    } else {
        plain
    }
}

pub(super) const fn above(low: f64) -> Bound {
    Bound {
        low: Some((low, false)),
        ..Bound::FREE
    }
}

pub(super) const fn at_least(low: f64) -> Bound {
    Bound {
        low: Some((low, true)),
        ..Bound::FREE
    }
}

pub(super) const fn closed(low: f64, high: f64) -> Bound {
    Bound {
        low: Some((low, true)),
        high: Some((high, true)),
        note: "",
    }
}

pub(super) const fn open_closed(low: f64, high: f64) -> Bound {
    Bound {
        low: Some((low, false)),
        high: Some((high, true)),
        note: "",
    }
}

pub(super) const fn open(low: f64, high: f64) -> Bound {
    Bound {
        low: Some((low, false)),
        high: Some((high, false)),
        note: "",
    }
}

/// Which runs read a parameter; the others ignore it, whatever its value.
#[derive(Clone, Copy)]
pub enum Reader {
    /// A run whose configuration `reads` it (`words`: those runs in words, empty for every run).
    Runs {
        words: &'static str,
        reads: fn(&Config) -> bool,
    },
    /// The runs of the equation of state that declares it among its own parameters
    /// (`config/eos_models.rs`).
    EosModel,
}

impl std::fmt::Debug for Reader {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Reader::Runs { words, .. } => write!(f, "Reader({words})"),
            Reader::EosModel => write!(f, "Reader(its equation of state)"),
        }
    }
}

#[allow(clippy::too_many_arguments)]
pub(super) const fn param(
    path: &'static str,
    unit: &'static str,
    default: Default,
    bound: Bound,
    reader: Reader,
    meaning: &'static str,
) -> Param {
    Param {
        path,
        unit,
        default,
        bound,
        reader,
        meaning,
    }
}

pub(super) const fn same(text: &'static str) -> Default {
    Default::Same(text)
}

pub(super) const fn per_case(hydrostatic: &'static str, dambreak: &'static str) -> Default {
    Default::PerCase {
        hydrostatic,
        dambreak,
    }
}
