//! The records built into the binary, so that the built-in default scenario runs from any
//! working directory: a path `builtin:assets/ground_motions/NAME` names one of them.

use std::path::Path;

/// The prefix of a built-in record's path.
pub const PREFIX: &str = "builtin:";

/// The built-in records: `(path after the prefix, text)`.
pub const RECORDS: [(&str, &str); 2] = [
    (
        "assets/ground_motions/CHICHI_TCU084_271.csv",
        include_str!("../../../assets/ground_motions/CHICHI_TCU084_271.csv"),
    ),
    (
        "assets/ground_motions/CHICHI_TCU084_001.csv",
        include_str!("../../../assets/ground_motions/CHICHI_TCU084_001.csv"),
    ),
];

/// The name after [`PREFIX`], if `path` names a built-in record.
pub fn name(path: &Path) -> Option<&str> {
    path.to_str().and_then(|p| p.strip_prefix(PREFIX))
}

/// The text of the built-in record `name` (without the prefix).
pub fn text(name: &str) -> Option<&'static str> {
    RECORDS.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}
