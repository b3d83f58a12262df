//! A run's id: the FNV-1a hash of its configuration's canonical text, the keys added since
//! results were first committed left out at their defaults, so old results keep their ids.

use super::types::Config;

/// Keys added since results were first committed, with their default: `(section, key,
/// default)`; [`Config::run_id`] leaves them out at their default.
/// The default is the key's TOML text (`"tait"` with its quotes, `2`, `0.0`).
const ADDED_KEYS: &[(&str, &str, &str)] = &[
    ("eos", "start", "\"tait\""),
    ("output", "vtk_format", "\"binary\""),
    ("case", "dimensions", "2"),
    ("case", "depth", "0.0"),
    ("case", "tank_width", "0.0"),
    ("case", "boxes", "[]"),
    ("case", "gauges", "[]"),
    ("scoring", "prune", "[]"),
];

/// Whether `text` has the form of a run id ([`Config::run_id`]: 16 lower-case hex digits).
pub fn is_run_id(text: &str) -> bool {
    text.len() == 16
        && text
            .bytes()
            .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
}

/// FNV-1a hash of a text as 16 hex digits: stable across runs, platforms and versions.
pub fn fnv_hex(text: &str) -> String {
    let mut hash: u64 = 0xcbf29ce484222325;
    for b in text.bytes() {
        hash ^= b as u64;
        hash = hash.wrapping_mul(0x100000001b3);
    }
    format!("{hash:016x}")
}

impl Config {
    /// A stable identifier of the configuration: 16 hex digits of the FNV-1a hash of its
    /// canonical TOML text.
    pub fn run_id(&self) -> String {
        let mut table = self.to_table();
        // Keys added after results were committed leave, at their default, the run id as it
        // was, so those results stay reusable (a resumed study, a reference run).
        for (section, key, default) in ADDED_KEYS {
            if let Some(toml::Value::Table(t)) = table.get_mut(*section) {
                if t.get(*key).map(toml::Value::to_string).as_deref() == Some(*default) {
                    t.remove(*key);
                }
            }
        }
        fnv_hex(&toml::to_string(&table).unwrap_or_default())
    }
}
