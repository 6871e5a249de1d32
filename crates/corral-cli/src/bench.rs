//! `corral bench` (run a suite into an SQLite database, resume, shard, merge) and
//! `corral report` (tables and plots from a database).

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use corral_bench::db::{ResultsDb, TrialRecord};
use corral_bench::runner::{run_bench, BenchObserver};
use corral_bench::suite::{self, PlannerConfig, Shard, Suite, SuiteTask};
use serde_json::json;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;

/// `corral bench …`
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct BenchArgs {
    #[command(subcommand)]
    pub command: Option<BenchCommand>,
    #[command(flatten)]
    pub run: BenchRunArgs,
}

/// `corral bench merge|list`
#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Join result databases (e.g. the shards of a sweep) into one.
    Merge(MergeArgs),
    /// List the built-in suites with their tasks and configurations.
    List,
}

/// `corral bench merge --db OUT IN…`
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The database to merge into (created if missing).
    #[arg(long)]
    pub db: PathBuf,
    /// Databases to merge from.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
}

/// Running a suite.
#[derive(Debug, Args)]
pub struct BenchRunArgs {
    /// Built-in suite: smoke, ocp-paper, ocp-params, benchmark-scenes, shapes (`corral bench list`).
    #[arg(long)]
    pub suite: Option<String>,
    /// Tasks, comma separated: restricts a suite to these, or without --suite runs them as
    /// the suite `custom` (random arrangement per trial, each task's planning budget).
    #[arg(long, value_delimiter = ',')]
    pub tasks: Vec<String>,
    /// Planners, comma separated: restricts a suite to configurations of these planners (or
    /// with these exact configuration names); without --suite, the planners to run.
    #[arg(long, value_delimiter = ',')]
    pub planners: Vec<String>,
    /// Trials per (task, configuration) cell (default: the suite's).
    #[arg(long)]
    pub trials: Option<u32>,
    /// Run only this trial index of every cell (to rerun one trial alone).
    #[arg(long)]
    pub trial: Option<u32>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// The results database (created if missing; trials already in it are skipped).
    #[arg(long, default_value = "results.sqlite")]
    pub db: PathBuf,
    /// Run one slice `i/n` (0 <= i < n) of the trials, for cluster array jobs.
    #[arg(long)]
    pub shard: Option<String>,
    /// Wall-clock limit per trial in seconds (default: twice the planning budget + 600).
    #[arg(long)]
    pub trial_timeout: Option<f64>,
    /// Planning budget per trial in seconds for every task (default: the suite's or task's).
    #[arg(long)]
    pub budget: Option<f64>,
    /// Override for every configuration, repeatable: planner parameters (s_max=200) or run
    /// parameters (exec.max_execution_s=600, world.push_speed=0.08). Part of the
    /// configuration's name, so results never mix with the defaults'.
    #[arg(long = "param", value_name = "NAME=VALUE")]
    pub params: Vec<String>,
    /// Print the trials that would run and exit.
    #[arg(long)]
    pub dry_run: bool,
}

/// `corral report DB --out DIR`
#[derive(Debug, Args)]
pub struct ReportArgs {
    /// The results database.
    pub db: PathBuf,
    /// Output directory for report.md and the plots.
    #[arg(long, default_value = "report")]
    pub out: PathBuf,
}

fn build_suite(a: &BenchRunArgs) -> Result<Suite> {
    let mut s = match &a.suite {
        Some(name) => suite::builtin(name)?,
        None => {
            if a.tasks.is_empty() {
                bail!(
                    "give --suite NAME (one of {}) or --tasks a,b,…",
                    suite::SUITE_NAMES.join(", ")
                );
            }
            Suite {
                name: "custom".into(),
                description: "tasks given on the command line".into(),
                tasks: Vec::new(),
                configs: vec![PlannerConfig::plain("ocp")],
                trials: 20,
            }
        }
    };
    if !a.tasks.is_empty() {
        if a.suite.is_some() {
            let unknown: Vec<&String> = a
                .tasks
                .iter()
                .filter(|t| !s.tasks.iter().any(|st| &st.task == *t))
                .collect();
            if !unknown.is_empty() {
                bail!(
                    "--tasks: {} not in suite `{}` (its tasks: {})",
                    unknown
                        .iter()
                        .map(|s| s.as_str())
                        .collect::<Vec<_>>()
                        .join(", "),
                    s.name,
                    s.tasks
                        .iter()
                        .map(|t| t.task.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                );
            }
            s.tasks.retain(|t| a.tasks.contains(&t.task));
        } else {
            s.tasks = a.tasks.iter().map(|t| SuiteTask::per_trial(t)).collect();
        }
    }
    if !a.planners.is_empty() {
        if a.suite.is_some() {
            let kept: Vec<PlannerConfig> = s
                .configs
                .iter()
                .filter(|c| a.planners.iter().any(|p| p == &c.planner || p == &c.name))
                .cloned()
                .collect();
            // planners the suite does not list run with their defaults
            let mut configs = kept;
            for p in &a.planners {
                if !configs.iter().any(|c| &c.planner == p || &c.name == p)
                    && !s.configs.iter().any(|c| &c.name == p)
                {
                    configs.push(PlannerConfig::plain(p));
                }
            }
            s.configs = configs;
        } else {
            s.configs = a.planners.iter().map(|p| PlannerConfig::plain(p)).collect();
        }
    }
    for c in &mut s.configs {
        c.add_overrides(&a.params);
    }
    if let Some(b) = a.budget {
        if !(b.is_finite() && b > 0.0) {
            bail!("--budget must be a positive number of seconds, got {b}");
        }
        for t in &mut s.tasks {
            t.planning_budget_s = Some(b);
        }
    }
    Ok(s)
}

struct Progress {
    bar: bool,
    t0: Instant,
    total: usize,
    ok: usize,
    crashes: usize,
    last_line: usize,
}

fn hms(s: f64) -> String {
    let s = s.max(0.0).round() as u64;
    if s >= 3600 {
        format!("{}h{:02}m", s / 3600, s % 3600 / 60)
    } else if s >= 60 {
        format!("{}m{:02}s", s / 60, s % 60)
    } else {
        format!("{s}s")
    }
}

impl BenchObserver for Progress {
    fn started(&mut self, total: usize, skipped: usize) {
        self.total = total;
        eprintln!("{total} trials to run, {skipped} already in the database");
    }
    fn finished(&mut self, r: &TrialRecord, done: usize, total: usize) {
        self.ok += r.success as usize;
        self.crashes += (r.status == "crash") as usize;
        let elapsed = self.t0.elapsed().as_secs_f64();
        let eta = elapsed / done as f64 * (total - done) as f64;
        let line = format!(
            "{} {done}/{total} trials  ok {}  failed {}  crashed {}  elapsed {}  ETA {}",
            crate::render::progress_bar(done, total),
            self.ok,
            done - self.ok - self.crashes,
            self.crashes,
            hms(elapsed),
            hms(eta)
        );
        if self.bar {
            eprint!("\r{line}   ");
            if done == total {
                eprintln!();
            }
        } else if done * 20 / total.max(1) > self.last_line || done == total {
            // logs (CI, cluster jobs): one line per 5 %
            self.last_line = done * 20 / total.max(1);
            eprintln!("{line}");
        }
        if r.status == "crash" || r.status == "error" {
            let msg = r.crash_message.as_deref().unwrap_or("");
            if self.bar {
                eprintln!();
            }
            eprintln!(
                "  {} {} `{}` trial {}: {}",
                r.status,
                r.task,
                r.config,
                r.trial,
                msg.lines().next().unwrap_or("")
            );
        }
    }
}

/// `corral bench`
pub fn bench(a: BenchArgs) -> Result<()> {
    match a.command {
        Some(BenchCommand::Merge(m)) => merge(m),
        Some(BenchCommand::List) => {
            list();
            Ok(())
        }
        None => run(a.run),
    }
}

fn list() {
    for s in suite::builtins() {
        println!(
            "{}  ({} trials per cell)\n  {}",
            s.name, s.trials, s.description
        );
        for t in &s.tasks {
            let mut extra = vec![t.arrangement.as_str().to_string()];
            if let Some(b) = t.planning_budget_s {
                extra.push(format!("planning budget {b} s"));
            }
            if let Some(e) = t.execution_budget_s {
                extra.push(format!("execution budget {} min", e / 60.0));
            }
            println!("    task {}  ({})", t.task, extra.join(", "));
        }
        let names: Vec<&str> = s.configs.iter().map(|c| c.name.as_str()).collect();
        println!("    configs: {}\n", names.join(" | "));
    }
}

fn run(a: BenchRunArgs) -> Result<()> {
    let suite = build_suite(&a)?;
    let shard = a.shard.as_deref().map(Shard::parse).transpose()?;
    let trials = a.trials.unwrap_or(suite.trials);
    if trials == 0 {
        bail!("--trials must be at least 1");
    }
    if let Some(t) = a.trial {
        if t >= trials {
            bail!("--trial {t} does not exist: trials are numbered 0 to {} (raise --trials to reach it)", trials - 1);
        }
    }
    if let Some(t) = a.trial_timeout {
        if !(t.is_finite() && t > 0.0) {
            bail!("--trial-timeout must be a positive number of seconds, got {t}");
        }
    }
    let jobs = a.jobs.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    if jobs == 0 {
        bail!("--jobs must be at least 1");
    }
    let specs = suite::trial_specs(&suite, trials, shard, a.trial, a.trial_timeout);
    if a.dry_run {
        for s in &specs {
            println!(
                "{}\t{}\t{}\ttrial {}\tseed {}\ttimeout {} s",
                s.suite, s.task.task, s.config.name, s.trial, s.seed, s.timeout_s
            );
        }
        return Ok(());
    }
    let parameters = json!({
        "suite": suite.name, "tasks": suite.tasks.iter().map(|t| &t.task).collect::<Vec<_>>(),
        "configs": suite.configs.iter().map(|c| &c.name).collect::<Vec<_>>(),
        "trials": trials, "trial": a.trial, "jobs": jobs, "shard": shard.map(|s| s.to_string()),
        "trial_timeout_s": a.trial_timeout, "budget_s": a.budget, "params": a.params,
    })
    .to_string();
    let db = ResultsDb::open(&a.db)?;
    eprintln!(
        "suite {}: {} tasks x {} configurations x {trials} trials{}, {jobs} threads, into {}",
        suite.name,
        suite.tasks.len(),
        suite.configs.len(),
        shard.map(|s| format!(" (shard {s})")).unwrap_or_default(),
        a.db.display()
    );
    let mut progress = Progress {
        bar: std::io::stderr().is_terminal(),
        t0: Instant::now(),
        total: 0,
        ok: 0,
        crashes: 0,
        last_line: 0,
    };
    let s = run_bench(&suite, specs, jobs, &db, &parameters, &mut progress)?;
    println!(
        "{} trials run ({} successful, {} crashed, {} hit the time limit), {} skipped as already done; results in {}",
        s.ran,
        s.successes,
        s.crashes,
        s.timeouts,
        s.skipped,
        a.db.display()
    );
    Ok(())
}

fn merge(m: MergeArgs) -> Result<()> {
    let mut db = ResultsDb::open(&m.db)?;
    for input in &m.inputs {
        if input.canonicalize().ok() == m.db.canonicalize().ok() {
            bail!("{}: cannot merge a database into itself", input.display());
        }
        let s = db
            .merge_from(input)
            .with_context(|| format!("merging {}", input.display()))?;
        println!(
            "{}: {} experiments, {} trials merged, {} already present",
            input.display(),
            s.experiments,
            s.trials,
            s.duplicates
        );
    }
    Ok(())
}

/// `corral report`
pub fn report(a: ReportArgs) -> Result<()> {
    let db = ResultsDb::open_existing(&a.db)?;
    let s = corral_bench::report::write_report(&db, &a.out)?;
    println!(
        "{} trials in {} cells; wrote {} files to {} (start with {})",
        s.trials,
        s.cells,
        s.files.len(),
        a.out.display(),
        a.out.join("report.md").display()
    );
    Ok(())
}
