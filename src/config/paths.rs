//! Dotted parameter paths into the configuration table, and `path=value` settings.

use crate::error::Result;
use crate::input_error;

/// One `path = value` setting, from `--set` or from a study axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Setting {
    pub path: String,
    pub value: toml::Value,
}

impl Setting {
    pub fn new(path: impl Into<String>, value: impl Into<toml::Value>) -> Self {
        Self {
            path: path.into(),
            value: value.into(),
        }
    }
}

/// Parses `path=value`. The value is TOML (`0.02`, `true`, `[1, 2]`, `{ x = 1 }`, `"text"`);
/// anything that does not parse as TOML is taken as a bare string (`eos.model=pid`).
pub fn parse_setting(text: &str) -> Result<Setting> {
    let Some((path, raw)) = text.split_once('=') else {
        return Err(input_error!(
            "setting `{text}`: expected `path=value`, for example `case.dp=0.02`"
        ));
    };
    let path = path.trim();
    if path.is_empty() || path.split('.').any(|s| s.is_empty()) {
        return Err(input_error!(
            "setting `{text}`: `{path}` is not a parameter path (dotted names, e.g. `eos.ki_factor`)"
        ));
    }
    let raw = raw.trim();
    let value = match format!("v = {raw}").parse::<toml::Table>() {
        Ok(mut t) if t.len() == 1 => t.remove("v").unwrap_or_else(|| raw.into()),
        _ => toml::Value::String(raw.to_string()),
    };
    Ok(Setting::new(path, value))
}

/// Every leaf path of a table, with its value, in order.
pub fn leaf_paths(table: &toml::Table) -> Vec<(String, toml::Value)> {
    fn walk(prefix: &str, table: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
        for (key, value) in table {
            let path = if prefix.is_empty() {
                key.clone()
            } else {
                format!("{prefix}.{key}")
            };
            match value {
                toml::Value::Table(t) => walk(&path, t, out),
                v => out.push((path, v.clone())),
            }
        }
    }
    let mut out = Vec::new();
    walk("", table, &mut out);
    out
}

/// The dotted path of the `key = value` line at byte `offset` of a TOML text written by
/// `toml::to_string` (sections as `[a.b]` headers, one key per line).
pub(crate) fn path_at(text: &str, offset: usize) -> Option<String> {
    let before = text.get(..offset)?;
    let line_start = before.rfind('\n').map_or(0, |k| k + 1);
    let line = &text[line_start..];
    let key = line.split('=').next()?.trim();
    let section = before[..line_start].lines().rev().find_map(|l| {
        let l = l.trim();
        (l.starts_with('[') && l.ends_with(']')).then(|| l.trim_matches(['[', ']']).to_string())
    });
    if key.is_empty() || key.starts_with('[') {
        return section;
    }
    Some(match section {
        Some(s) => format!("{s}.{key}"),
        None => key.to_string(),
    })
}

fn type_name(v: &toml::Value) -> &'static str {
    match v {
        toml::Value::String(_) => "a string",
        toml::Value::Integer(_) => "an integer",
        toml::Value::Float(_) => "a number",
        toml::Value::Boolean(_) => "true or false",
        toml::Value::Datetime(_) => "a date",
        toml::Value::Array(_) => "a list",
        toml::Value::Table(_) => "a table",
    }
}

/// Sets an existing leaf of `table`. Unknown paths and values of the wrong type are refused with
/// a message naming the path and what is valid; an integer is accepted where a number is due.
pub(crate) fn set(table: &mut toml::Table, setting: &Setting) -> Result<()> {
    let path = &setting.path;
    let mut node = table;
    let mut segments = path.split('.').peekable();
    let mut walked = String::new();
    while let Some(key) = segments.next() {
        let known: Vec<String> = node.keys().cloned().collect();
        let where_ = if walked.is_empty() {
            "sections".to_string()
        } else {
            format!("parameters under `{walked}`")
        };
        let Some(entry) = node.get_mut(key) else {
            return Err(input_error!(
                "unknown parameter `{path}`: no `{key}`; valid {where_}: {}",
                known.join(", ")
            ));
        };
        if !walked.is_empty() {
            walked.push('.');
        }
        walked.push_str(key);
        if segments.peek().is_none() {
            let value = match (&*entry, &setting.value) {
                (toml::Value::Table(_), _) => {
                    return Err(input_error!(
                        "parameter `{path}` is a section, not a value; give one of its parameters"
                    ))
                }
                (toml::Value::Float(_), toml::Value::Integer(i)) => toml::Value::Float(*i as f64),
                (old, new) if std::mem::discriminant(old) == std::mem::discriminant(new) => {
                    new.clone()
                }
                (old, new) => {
                    return Err(input_error!(
                        "parameter `{path}`: expected {}, got {} ({new})",
                        type_name(old),
                        type_name(new)
                    ))
                }
            };
            *entry = value;
            return Ok(());
        }
        match entry {
            toml::Value::Table(t) => node = t,
            _ => {
                return Err(input_error!(
                    "unknown parameter `{path}`: `{walked}` is a value, not a section"
                ))
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_values() {
        assert_eq!(
            parse_setting("case.dp=0.02").unwrap().value,
            toml::Value::Float(0.02)
        );
        assert_eq!(
            parse_setting("eos.model=pid").unwrap().value,
            toml::Value::String("pid".into())
        );
        assert_eq!(
            parse_setting("eos.model=\"pid\"").unwrap().value,
            toml::Value::String("pid".into())
        );
        assert!(parse_setting("nothing").is_err());
        assert!(parse_setting("a..b=1").is_err());
    }
}
