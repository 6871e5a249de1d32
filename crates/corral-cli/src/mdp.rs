//! `corral mdp train|show`: paper 000's MDP pushing policy (corral-mdp).

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use corral_mdp::{train, Policy, TrainParams, TrainProgress, TrainSetup};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;

/// `corral mdp …`
#[derive(Debug, Subcommand)]
pub enum MdpCommand {
    /// Train a policy: fit the model to the execution world, estimate transitions from
    /// physics rollouts, solve by value iteration, write the table file.
    Train(TrainArgs),
    /// Print a policy file's header (setup, grid, actions, fitted model, statistics) as JSON.
    Show(ShowArgs),
}

/// `corral mdp train`
#[derive(Debug, Args)]
pub struct TrainArgs {
    /// The policy file to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Seed of every random draw.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// A small policy in seconds (chains of one, coarse grid; for tests).
    #[arg(long)]
    pub quick: bool,
    /// Longest chain to train a table for (default 2; 1 with --quick).
    #[arg(long)]
    pub max_chain: Option<usize>,
    /// Rollouts per (configuration, action) pair.
    #[arg(long)]
    pub samples: Option<u32>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Train for this task's pusher and first object (file or catalog name) instead of the
    /// default 9.5 × 6.5 cm cuboids and 12 cm fence.
    #[arg(long)]
    pub task: Option<String>,
}

/// `corral mdp show FILE`
#[derive(Debug, Args)]
pub struct ShowArgs {
    /// The policy file.
    pub file: PathBuf,
}

/// A progress line on stderr: a bar on a terminal, a line per 10 % otherwise.
struct Progress {
    bar: bool,
    name: String,
    total: u64,
    done: u64,
    last_tenth: u64,
    t0: Instant,
}

impl Progress {
    fn line(&self) -> String {
        format!(
            "{} {:<28} {}/{}  {:.0}s",
            crate::render::progress_bar(self.done as usize, self.total as usize),
            self.name,
            self.done,
            self.total,
            self.t0.elapsed().as_secs_f64()
        )
    }
    fn finish_stage(&mut self) {
        if self.total > 0 && self.bar {
            eprintln!();
        }
    }
}

impl TrainProgress for Progress {
    fn stage(&mut self, name: &str, total: u64) {
        self.finish_stage();
        self.name = name.to_string();
        self.total = total;
        self.done = 0;
        self.last_tenth = 0;
        if !self.bar {
            eprintln!("{name} ({total})");
        }
    }
    fn advance(&mut self, n: u64) {
        if n == 0 {
            return;
        }
        self.done = (self.done + n).min(self.total);
        if self.bar {
            eprint!("\r{}   ", self.line());
        } else {
            let tenth = self.done * 10 / self.total.max(1);
            if tenth > self.last_tenth {
                self.last_tenth = tenth;
                eprintln!("{}", self.line());
            }
        }
    }
}

/// `corral mdp`
pub fn mdp(c: MdpCommand) -> Result<()> {
    match c {
        MdpCommand::Train(a) => train_cmd(a),
        MdpCommand::Show(a) => {
            let p = Policy::load(&a.file)?;
            println!("{}", serde_json::to_string_pretty(p.header())?);
            Ok(())
        }
    }
}

fn train_cmd(a: TrainArgs) -> Result<()> {
    let setup = match &a.task {
        Some(t) => {
            let task = corral_core::task::Task::load(t, None)?;
            TrainSetup::from_task(&task)?
        }
        None => TrainSetup::default(),
    };
    let mut params = if a.quick {
        TrainParams::quick()
    } else {
        TrainParams::default()
    };
    params.seed = a.seed;
    if let Some(m) = a.max_chain {
        params.max_chain = m;
    }
    if let Some(s) = a.samples {
        params.samples_per_pair = s;
    }
    if let Some(t) = a.threads {
        params.threads = t;
    }
    let mut progress = Progress {
        bar: std::io::stderr().is_terminal(),
        name: String::new(),
        total: 0,
        done: 0,
        last_tenth: 0,
        t0: Instant::now(),
    };
    let t0 = Instant::now();
    let policy = train(&setup, &params, &mut progress)?;
    progress.finish_stage();
    policy
        .save(&a.out)
        .with_context(|| format!("writing {}", a.out.display()))?;
    let size = std::fs::metadata(&a.out).map(|m| m.len()).unwrap_or(0);
    let h = policy.header();
    let f = &h.fitted;
    println!(
        "policy written to {} ({:.2} MB)",
        a.out.display(),
        size as f64 / 1e6
    );
    println!(
        "fitted model: table friction {:.3}, contact friction x{:.2}, mass x{:.2} (probe error {:.2} mm; nominal {:.2} mm; Γ's own spread {:.2} mm; {} probes x {} episodes, {} candidates)",
        f.table_friction,
        f.contact_friction_scale,
        f.mass_scale,
        f.probe_error_m * 1e3,
        f.nominal_error_m * 1e3,
        f.gamma_spread_m * 1e3,
        f.probes,
        f.episodes,
        f.candidates
    );
    println!("actions: {}", h.actions.len());
    for s in &h.stats {
        println!(
            "chains of {}: {} configurations, {} states, {} rollouts ({:.1} % lost) in {:.1} s, value iteration {} sweeps (residual {:.3}) in {:.1} s, {:.1} % of states can reach the goal",
            s.m,
            s.configs,
            s.states,
            s.rollouts,
            100.0 * s.lost_samples as f64 / s.rollouts.max(1) as f64,
            s.rollout_seconds,
            s.sweeps,
            s.residual,
            s.value_iteration_seconds,
            100.0 * s.solvable_fraction
        );
    }
    println!("training time {:.1} s", t0.elapsed().as_secs_f64());
    Ok(())
}
