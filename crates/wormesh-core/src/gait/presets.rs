//! The paper's gaits (docs/model.md, "2. The gait"), kept as TOML files a user can copy.

use super::GaitSpec;
use crate::error::SpecError;

/// `(name, TOML text)` of every preset.
pub const PRESETS: &[(&str, &str)] = &[
    ("fig9a", include_str!("presets/fig9a.toml")),
    ("fig9d", include_str!("presets/fig9d.toml")),
    ("fig9e", include_str!("presets/fig9e.toml")),
    ("pedal", include_str!("presets/pedal.toml")),
    ("table2", include_str!("presets/table2.toml")),
    ("table3", include_str!("presets/table3.toml")),
    ("table4", include_str!("presets/table4.toml")),
];

/// The names of the presets.
pub fn names() -> Vec<&'static str> {
    PRESETS.iter().map(|p| p.0).collect()
}

/// The TOML text of a preset.
pub fn text(name: &str) -> Option<&'static str> {
    PRESETS.iter().find(|p| p.0 == name).map(|p| p.1)
}

/// The spec of a preset; `field` names where the name was given.
pub fn spec(field: &str, name: &str) -> Result<GaitSpec, SpecError> {
    let text = text(name).ok_or_else(|| SpecError::unknown("preset", field, name, &names()))?;
    GaitSpec::from_toml(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_parses_and_names_itself() {
        for (name, _) in PRESETS {
            let s = spec("gait", name).unwrap();
            assert_eq!(s.name.as_deref(), Some(*name));
            assert!(s.description.is_some());
        }
        assert!(spec("gait", "fig10")
            .unwrap_err()
            .to_string()
            .contains("fig10"));
    }
}
