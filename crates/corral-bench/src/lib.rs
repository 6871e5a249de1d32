//! The benchmark harness of corral, in the spirit of OMPL's benchmarking: named suites of
//! (task × planner configuration) cells, trials run in parallel with a seed each, typed
//! results in an SQLite database, and reports shaped like the papers' tables and figures.
//!
//! - [`suite`]: suites, planner configurations, seeds and shards;
//! - [`runner`]: runs trials in parallel (one world per worker), catches panics, enforces a
//!   per-trial wall-clock limit, resumes from a database;
//! - [`db`]: the SQLite schema (`docs/benchmarks.md`), resume keys and merging of shards;
//! - [`report`]: Markdown tables with the published numbers beside corral's, and plots;
//! - [`paper`]: the published numbers of paper 002 (OCP) and paper 000 (NRS).
//!
//! ```no_run
//! use corral_bench::{db::ResultsDb, runner, suite};
//! let suite = suite::builtin("smoke").unwrap();
//! let specs = suite::trial_specs(&suite, suite.trials, None, None, None);
//! let db = ResultsDb::open(std::path::Path::new("results.sqlite")).unwrap();
//! let summary = runner::run_bench(&suite, specs, 2, &db, "{}", &mut ()).unwrap();
//! println!("{} trials run, {} skipped", summary.ran, summary.skipped);
//! corral_bench::report::write_report(&db, std::path::Path::new("report")).unwrap();
//! ```

pub mod db;
pub mod meta;
pub mod paper;
pub mod report;
pub mod runner;
pub mod suite;

use std::path::PathBuf;

/// Errors of the harness.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// `--suite` names no built-in suite.
    #[error("unknown suite `{name}`; built-in suites: {}; or give --tasks a,b,… instead", suite::SUITE_NAMES.join(", "))]
    UnknownSuite {
        /// Name given.
        name: String,
    },
    /// A malformed `--shard`.
    #[error("--shard `{given}`: expected i/n with 0 <= i < n, e.g. --shard 0/4 (for a Slurm array use --shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT with --array=0-3)")]
    BadShard {
        /// Text given.
        given: String,
    },
    /// The database could not be read or written.
    #[error("results database {}: {message}", path.display())]
    Db {
        /// File.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A suite cell cannot run (bad task, unknown planner, bad parameter).
    #[error("{task} with {config}: {message}")]
    Cell {
        /// Task.
        task: String,
        /// Configuration.
        config: String,
        /// What is wrong.
        message: String,
    },
    /// The worker pool could not start.
    #[error("{message}")]
    Threads {
        /// What went wrong.
        message: String,
    },
    /// Writing the report failed.
    #[error("writing the report to {}: {message}", path.display())]
    Report {
        /// File or directory.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}
