//! The built-in models, kept as TOML files under `crates/parafault/models/` (inside the
//! crate, so that it packages; the repository's `models/` holds the same files for users,
//! byte for byte, checked by `tests/model_files.rs`) and loaded by the same code as any
//! model file.

/// (name, TOML text) of every built-in model.
pub const BUILTINS: &[(&str, &str)] = &[
    ("paper-3prpr", include_str!("../../models/paper-3prpr.toml")),
    ("paper-3rpr", include_str!("../../models/paper-3rpr.toml")),
    ("paper-fig2b", include_str!("../../models/paper-fig2b.toml")),
    ("paper-fig2c", include_str!("../../models/paper-fig2c.toml")),
    ("3rrr", include_str!("../../models/3rrr.toml")),
    ("cable-4", include_str!("../../models/cable-4.toml")),
    ("cable-8", include_str!("../../models/cable-8.toml")),
    (
        "stewart-6ups",
        include_str!("../../models/stewart-6ups.toml"),
    ),
    (
        "redundant-6pups",
        include_str!("../../models/redundant-6pups.toml"),
    ),
    (
        "paper-3prpr-in-space",
        include_str!("../../models/paper-3prpr-in-space.toml"),
    ),
];

/// TOML text of the built-in model `name`.
pub fn builtin(name: &str) -> Option<&'static str> {
    BUILTINS.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// Names of the built-in models.
pub fn builtin_names() -> Vec<&'static str> {
    BUILTINS.iter().map(|(n, _)| *n).collect()
}
