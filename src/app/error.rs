//! How a command fails, and the one map from a command's result to its exit code.
//!
//! Exit codes: **0** success; **1** more runs failed than `study.max_failed_fraction` allows
//! (the tables are still written), an I/O error, or threads the machine would not start;
//! **2** a bad command line, config or results directory (nothing is run or written), or a
//! study the machine's memory or disk cannot hold; **3** a `[[check]]` violated (in a study or
//! in any cell of a sweep), or `verify-step` not converged; **130** stopped by SIGINT/SIGTERM at a chunk boundary (resumable).

use crate::config::ConfigError;
use crate::output::write::LockError;
use crate::output::OutputError;
use crate::report::ReportError;
use crate::shard::ShardError;

/// Why a command did not succeed; [`CommandError::exit_code`] gives its exit code.
#[derive(Debug, thiserror::Error)]
pub enum CommandError {
    /// A study file that does not load (exit 2).
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A command line, results directory or study the command refuses before running or
    /// writing anything (exit 2): its text says what and how to fix it.
    #[error("{0}")]
    BadInput(String),
    /// Shards and chunk files: a directory that does not fit is exit 2, a corrupt or unreadable
    /// file exit 1.
    #[error(transparent)]
    Shard(#[from] ShardError),
    /// Writing into the results directory: one gyromc will not write is exit 2, an I/O error
    /// exit 1.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The results directory's lock: busy or not a lock is exit 2, an I/O error exit 1.
    #[error(transparent)]
    Lock(#[from] LockError),
    /// Writing the tables of a finished run (exit 1).
    #[error("writing results: {0}")]
    Writing(OutputError),
    /// Reading results for `report` or `compare`: two studies that cannot be compared are
    /// exit 2, a missing or unreadable directory exit 1.
    #[error(transparent)]
    Report(#[from] ReportError),
    /// The machine would not start the worker threads: not bad input, a failure of the
    /// environment, like an I/O error (exit 1).
    #[error("cannot start threads: {0}")]
    Threads(String),
    /// Any other I/O failure, with what was being done (exit 1).
    #[error("{0}")]
    Io(String),
    /// More runs failed than `study.max_failed_fraction` allows; the tables are written (exit 1).
    #[error("{failed} of {runs} runs failed; {allowance}")]
    RunsFailed {
        failed: usize,
        runs: usize,
        /// "study.max_failed_fraction = 0.01 allows 2".
        allowance: String,
    },
    /// A `[[check]]` fails its gate; the tables are written (exit 3).
    #[error("{violated} of {checks} checks violated{strict}{cells}")]
    ChecksViolated {
        violated: usize,
        checks: usize,
        /// " (2 passed but not conclusively, and are strict)", or empty.
        strict: String,
        /// For a sweep: " in 3 of 8 cells"; empty for a study.
        cells: String,
    },
    /// `gyromc verify-step`: a quantity's numerical error at the study's step is above its
    /// tolerance (exit 3, like a violated check: the study's answers are not yet converged).
    #[error("not converged at the study's step: a quantity's step_s vs step_s/2 difference is above its tolerance (see the table above)")]
    NotConverged,
    /// Stopped by a signal at a chunk boundary; the finished chunks are kept (exit 130).
    #[error("stopped: {kept}\nresume with: {resume_command}")]
    Interrupted {
        /// "3 of 8 chunks of runs 0..200 finished and kept in DIR".
        kept: String,
        resume_command: String,
    },
}

impl CommandError {
    /// The process exit code of this error (0 is success, which is no error).
    pub fn exit_code(&self) -> u8 {
        match self {
            CommandError::Config(_) | CommandError::BadInput(_) => 2,
            CommandError::Shard(ShardError::Refused(_)) => 2,
            CommandError::Shard(ShardError::Output(e)) | CommandError::Output(e) => output_code(e),
            CommandError::Shard(_) => 1,
            CommandError::Lock(LockError::Output(e)) => output_code(e),
            CommandError::Lock(_) => 2,
            CommandError::Report(ReportError::Incomparable(_)) => 2,
            CommandError::Report(_) => 1,
            CommandError::Writing(_)
            | CommandError::Threads(_)
            | CommandError::Io(_)
            | CommandError::RunsFailed { .. } => 1,
            CommandError::ChecksViolated { .. } | CommandError::NotConverged => 3,
            CommandError::Interrupted { .. } => 130,
        }
    }

    /// What the command prints on stderr: `error: …`, or for a stopped run what was kept and
    /// the command that resumes it.
    pub fn message(&self) -> String {
        match self {
            CommandError::Interrupted { .. } => self.to_string(),
            _ => format!("error: {self}"),
        }
    }
}

/// A directory gyromc will not write is bad input (exit 2), anything else an I/O failure.
fn output_code(e: &OutputError) -> u8 {
    match e {
        OutputError::Refused { .. } => 2,
        _ => 1,
    }
}

/// The exit code of a command's result: 0 for success, else [`CommandError::exit_code`].
pub fn exit_code<T>(result: &Result<T, CommandError>) -> u8 {
    match result {
        Ok(_) => 0,
        Err(e) => e.exit_code(),
    }
}
