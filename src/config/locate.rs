//! Where in the `case` section a type error is, for the error message: serde buffers the
//! section to read its `name` tag, which loses the spans.

use super::names::shown;
use super::paths;
use super::types::{DambreakCase, Gauge, HydrostaticCase, Obstacle, Probe};

/// Where a type error inside the `case` section is: its parameter path, the entry it is in
/// when it is inside a list (`probe `p1``, `box 2`), and the entry's own message.
pub(super) struct CaseError {
    pub(super) path: String,
    pub(super) entry: Option<String>,
    pub(super) message: Option<String>,
}

/// Finds a type error inside the `case` section. serde buffers the section to read its `name`
/// tag, which loses the spans, so the section is read again as its concrete struct; an error
/// inside an entry of a list (`case.probes`, `case.boxes`, `case.gauges`) is found by reading
/// each entry alone, and named by its index, its name and the field.
pub(super) fn case_error(table: &toml::Table) -> Option<CaseError> {
    let mut case = table.get("case")?.as_table()?.clone();
    let name = case.remove("name")?;
    let text = toml::to_string(&case).ok()?;
    let error = match name.as_str()? {
        "hydrostatic" => toml::from_str::<HydrostaticCase>(&text).err(),
        "dambreak" => {
            if let Some(found) = list_entry_error(&case) {
                return Some(found);
            }
            toml::from_str::<DambreakCase>(&text).err()
        }
        _ => None,
    }?;
    let key = error
        .span()
        .and_then(|span| paths::path_at(&text, span.start))?;
    // In a list of numbers (`case.field_times`), the first entry that is not one.
    let not_a_number = case
        .get(&key)
        .and_then(toml::Value::as_array)
        .and_then(|list| {
            list.iter()
                .position(|v| !matches!(v, toml::Value::Float(_) | toml::Value::Integer(_)))
        });
    Some(CaseError {
        path: match not_a_number {
            Some(i) => format!("case.{key}[{i}]"),
            None => format!("case.{key}"),
        },
        entry: None,
        message: None,
    })
}

/// The first entry of a dam break's lists that does not read as its type.
fn list_entry_error(case: &toml::Table) -> Option<CaseError> {
    /// The field at fault (`None`: a missing field or not a table) and the message.
    fn entry_error<T: serde::de::DeserializeOwned>(
        entry: &toml::Value,
    ) -> Option<(Option<String>, String)> {
        let Some(table) = entry.as_table() else {
            return Some((
                None,
                format!("expected a table of the entry's keys ({{ x = ..., ... }}), got {entry}"),
            ));
        };
        let text = toml::to_string(table).ok()?;
        let error = toml::from_str::<T>(&text).err()?;
        let message = error.message().trim().to_string();
        // A missing field's span is the whole entry's, not a field's.
        let field = error
            .span()
            .filter(|_| !message.starts_with("missing field"))
            .and_then(|span| paths::path_at(&text, span.start));
        Some((field, message))
    }
    for (key, what) in [("probes", "probe"), ("boxes", "box"), ("gauges", "gauge")] {
        let Some(entries) = case.get(key).and_then(toml::Value::as_array) else {
            continue;
        };
        for (i, entry) in entries.iter().enumerate() {
            let error = match key {
                "probes" => entry_error::<Probe>(entry),
                "boxes" => entry_error::<Obstacle>(entry),
                _ => entry_error::<Gauge>(entry),
            };
            let Some((field, message)) = error else {
                continue;
            };
            let label = match entry.get("name").and_then(toml::Value::as_str) {
                Some(name) => format!("{what} `{}`", shown(name)),
                None => format!("{what} {}", i + 1),
            };
            let path = match field {
                Some(field) => format!("case.{key}[{i}].{field}"),
                None => format!("case.{key}[{i}]"),
            };
            return Some(CaseError {
                path,
                entry: Some(label),
                message: Some(message),
            });
        }
    }
    None
}
