use crate::config::ConfigError;

/// Anything that stops a simulation from being built or run.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The run configuration is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A potential parameter is invalid.
    #[error(transparent)]
    Potential(#[from] rheodisk_potential::PotentialError),
    /// A box parameter is invalid.
    #[error(transparent)]
    Boundary(#[from] rheodisk_boundary::BoundaryError),
    /// The dynamics failed.
    #[error(transparent)]
    Integrate(#[from] rheodisk_integrate::IntegrateError),
    /// Reading or writing run files failed.
    #[error("{path}: {source}")]
    Io {
        /// File concerned.
        path: std::path::PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// A checkpoint or state file could not be read.
    #[error("{path}: {message}")]
    Format {
        /// File concerned.
        path: std::path::PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The run was asked to stop (see [`crate::run::start_until`]); its
    /// checkpoint holds the state at `step`.
    #[error(
        "{}: interrupted at step {step} of {total}; the checkpoint holds this state and resuming the folder continues it bit for bit",
        dir.display()
    )]
    Interrupted {
        /// The run folder.
        dir: std::path::PathBuf,
        /// Steps done.
        step: u64,
        /// Steps of the whole run.
        total: u64,
    },
    /// The builder was not given something it needs.
    #[error("simulation builder: {what} not set")]
    Missing {
        /// What was missing.
        what: &'static str,
    },
}
