//! The one error type of the tools: what the reproduction, the examples and the binding report.

/// What can stop a reproduction or a tool built on this crate.
#[derive(Debug, thiserror::Error)]
pub enum ToolError {
    /// A bad option or setting: the message names it and what it expects (exit code 2).
    #[error("{0}")]
    Usage(String),
    /// A file could not be read, written or removed.
    #[error("{path}: {source}")]
    Io {
        /// The file or directory.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A result that cannot be computed from the records (a bug or an inconsistent run).
    #[error("{0}")]
    Inconsistent(String),
    /// A stage failed; the stage's name, then the cause.
    #[error("stage '{stage}': {source}")]
    Stage {
        /// The stage.
        stage: String,
        /// What went wrong.
        #[source]
        source: Box<ToolError>,
    },
    /// From the simulator (a world file, a scenario).
    #[error(transparent)]
    Sim(#[from] aerotrack_sim::SimError),
    /// From the state recognition model.
    #[error("SRM: {0}")]
    Srm(#[from] aerotrack_recognition::SrmError),
    /// From the agent's training or checkpoints.
    #[error("PPO: {0}")]
    Ppo(#[from] aerotrack_ppo::PpoError),
    /// From the evaluation.
    #[error("evaluation: {0}")]
    Eval(#[from] aerotrack_eval::EvalError),
}

impl ToolError {
    /// Whether it is a usage or configuration error (exit code 2) rather than a failure of
    /// the work (exit code 1).
    pub fn is_usage(&self) -> bool {
        use aerotrack_ppo::PpoError as P;
        use aerotrack_recognition::SrmError as S;
        use aerotrack_sim::SimError as W;
        match self {
            ToolError::Usage(_) => true,
            ToolError::Sim(e) => matches!(
                e,
                W::Invalid { .. } | W::UnknownScenario { .. } | W::Parse { .. } | W::Model(_)
            ),
            // a folder holding another SRM: the options point at the wrong folder
            ToolError::Srm(e) => matches!(e, S::Invalid { .. } | S::OtherSrm { .. }),
            // a folder holding another run than the options ask for (another seed, envs or
            // config on a rerun): the options contradict the folder
            ToolError::Ppo(e) => {
                matches!(e, P::Invalid { .. } | P::Parse { .. } | P::OtherRun { .. })
            }
            ToolError::Eval(e) => matches!(
                e,
                aerotrack_eval::EvalError::InvalidParameter { .. }
                    | aerotrack_eval::EvalError::OutputDir { .. }
            ),
            ToolError::Stage { source, .. } => source.is_usage(),
            _ => false,
        }
    }
}

impl ToolError {
    /// The error with the option that named its folder, for an error about what the
    /// folder holds (another SRM, another run): one line, `OPTION PATH holds another …`,
    /// with what to do; a usage error (exit code 2). Any other error is returned as it is.
    pub fn naming_folder(self, option: &str) -> Self {
        use aerotrack_ppo::PpoError as P;
        use aerotrack_recognition::SrmError as S;
        let (path, what, message) = match self {
            ToolError::Srm(S::OtherSrm { path, message })
            | ToolError::Ppo(P::Srm(S::OtherSrm { path, message })) => (path, "SRM", message),
            ToolError::Ppo(P::OtherRun { path, message }) => (path, "run", message),
            ToolError::Stage { stage, source } => {
                return ToolError::Stage {
                    stage,
                    source: Box::new(source.naming_folder(option)),
                };
            }
            other => return other,
        };
        ToolError::Usage(format!(
            "{option}: {path} holds another {what}: {message}; choose another {option}, or \
             pass --fresh to train afresh over it"
        ))
    }
}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, ToolError>;

/// An I/O error naming `path`.
pub fn io(path: &std::path::Path, source: std::io::Error) -> ToolError {
    ToolError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// [`aerotrack_files::write_atomic`], its error naming `path`.
pub fn write_atomic(path: &std::path::Path, bytes: &[u8]) -> Result<()> {
    aerotrack_files::write_atomic(path, bytes).map_err(|e| io(path, e))
}
