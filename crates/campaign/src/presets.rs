//! The campaigns shipped with the program, embedded from
//! `crates/campaign/presets/*.ron`.

use crate::error::CampaignError;
use crate::spec::Campaign;

/// `(name, RON text)` of every preset.
pub const PRESETS: &[(&str, &str)] = &[
    ("paper-quick", include_str!("../presets/paper-quick.ron")),
    ("paper-full", include_str!("../presets/paper-full.ron")),
    ("paper-fig1a", include_str!("../presets/paper-fig1a.ron")),
    (
        "paper-validate",
        include_str!("../presets/paper-validate.ron"),
    ),
    (
        "rheometer-quick",
        include_str!("../presets/rheometer-quick.ron"),
    ),
    (
        "rheometer-sweeps",
        include_str!("../presets/rheometer-sweeps.ron"),
    ),
];

/// The RON text of preset `name`.
pub fn preset_text(name: &str) -> Option<&'static str> {
    PRESETS.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// The preset called `name`, parsed.
pub fn preset(name: &str) -> Result<Campaign, CampaignError> {
    let text = preset_text(name).ok_or_else(|| CampaignError::UnknownPreset {
        name: name.to_owned(),
        known: PRESETS
            .iter()
            .map(|(n, _)| *n)
            .collect::<Vec<_>>()
            .join(", "),
    })?;
    Campaign::from_ron(text)
}
