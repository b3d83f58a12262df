//! What may name a study, a probe, a gauge or a trace, and how an error message shows a name.

/// The longest name of a study, a probe, a gauge or a trace: each names a file or a folder (file
/// systems allow 255 bytes, and the names get prefixes and suffixes) and a study's, a column.
pub const MAX_NAME_LEN: usize = 100;

/// Whether `name` can name a file, a folder and a CSV column as it is: 1 to [`MAX_NAME_LEN`]
/// ASCII letters, digits, `_` and, where `dash`, `-`.
pub fn is_plain_name(name: &str, dash: bool) -> bool {
    !name.is_empty()
        && name.len() <= MAX_NAME_LEN
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || (dash && c == '-'))
}

/// A name as an error message shows it: its first 40 characters, then `...` if there are more.
pub(crate) fn shown(name: &str) -> String {
    let mut shown: String = name.chars().take(40).collect();
    if name.chars().count() > 40 {
        shown.push_str("...");
    }
    shown
}
