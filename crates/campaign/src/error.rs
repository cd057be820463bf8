use std::path::PathBuf;

/// Anything that stops a campaign from being planned or run.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// The campaign file is not valid RON for a campaign.
    #[error("campaign file does not parse: {message}")]
    Parse {
        /// The parser's message, with position.
        message: String,
    },
    /// A field of the campaign has a value that is not allowed.
    #[error("{field} = {value}: allowed is {allowed}")]
    Invalid {
        /// Path of the field in the campaign file, e.g. `grids[0].gammadot[2]`.
        field: String,
        /// The value given.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// The run file of one state point is invalid (from the base run file).
    #[error("state point {point}: {source}")]
    Point {
        /// Id of the state point.
        point: String,
        /// The run file's complaint.
        source: rheodisk::config::ConfigError,
    },
    /// There is no preset of that name.
    #[error("no preset called {name:?}; presets are {known}")]
    UnknownPreset {
        /// The name asked for.
        name: String,
        /// The preset names.
        known: String,
    },
    /// The output folder holds another campaign.
    #[error(
        "{dir} holds a different campaign ({existing:?}); choose another --out, or continue that one with `rheodisk sweep {dir}`"
    )]
    DifferentCampaign {
        /// The folder.
        dir: PathBuf,
        /// Name of the campaign already there.
        existing: String,
    },
    /// A name given to `sweep-point` is not a point of the campaign.
    #[error("{id} is not a state point of the campaign in {dir}")]
    UnknownPoint {
        /// The name.
        id: String,
        /// The campaign folder.
        dir: PathBuf,
    },
    /// A chained point's predecessor has not finished.
    #[error(
        "state point {id} starts from {previous}, which has not finished; run {previous} first (row orders them by the chain)"
    )]
    PreviousUnfinished {
        /// The point.
        id: String,
        /// Its predecessor.
        previous: String,
    },
    /// A run of the engine failed.
    #[error("state point {point}: {source}")]
    Run {
        /// Id of the state point.
        point: String,
        /// The engine's error.
        source: rheodisk::Error,
    },
    /// Some chains failed (the others ran to the end).
    #[error("{} of the campaign's chains failed:\n{}", .failures.len(), .failures.join("\n"))]
    ChainsFailed {
        /// One line per failed chain.
        failures: Vec<String>,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// File concerned.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// A table could not be read or written.
    #[error(transparent)]
    Table(#[from] rheodisk_table::TableError),
    /// A file's content is not what it should be.
    #[error("{path}: {message}")]
    Format {
        /// File concerned.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

impl CampaignError {
    /// A field with a value that is not allowed.
    pub fn invalid(
        field: impl Into<String>,
        value: impl std::fmt::Display,
        allowed: impl Into<String>,
    ) -> Self {
        CampaignError::Invalid {
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }

    pub(crate) fn io(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> Self + '_ {
        move |source| CampaignError::Io {
            path: path.to_owned(),
            source,
        }
    }
}
