//! `corral`: plan and execute pushing rearrangement from the command line.

mod bench;
mod commands;
mod mdp;
mod render;
mod run;
mod serve;

use anyhow::Result;
use clap::{Parser, Subcommand};

/// corral — nonprehensile (pushing) rearrangement planning for many objects on a table.
#[derive(Debug, Parser)]
#[command(name = "corral", version, about, long_about = None, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// List, show and generate tasks.
    #[command(subcommand)]
    Tasks(commands::TasksCommand),
    /// Plan in the physics model Π (Alg. 1 with Π as the world) and report the plan.
    Plan(commands::PlanArgs),
    /// Plan and execute closed loop: a pusher executes each planned motion in the execution
    /// world Γ (friction, mass and sensing differ from Π), the planner replans from what it sees.
    Run(run::RunArgs),
    /// Run a bundled task closed loop, print the summary and write an animation.
    Demo(run::DemoArgs),
    /// The planning service for robot stacks: JSON-RPC 2.0 over stdin/stdout (docs/protocol.md).
    Serve(serve::ServeArgs),
    /// Render a task's initial arrangement or a saved plan (SVG, PNG or GIF).
    Render(commands::RenderArgs),
    /// List the registered planners and their parameters.
    Planners(commands::PlannersArgs),
    /// Benchmark: run a suite of (task x planner) trials in parallel into an SQLite
    /// database (resumable, shardable); `bench merge` joins databases, `bench list` lists suites.
    Bench(bench::BenchArgs),
    /// Write Markdown tables (with the papers' numbers) and plots from a results database.
    Report(bench::ReportArgs),
    /// Paper 000's MDP pushing policy: `train` a lookup table, `show` a policy file's header.
    #[command(subcommand)]
    Mdp(mdp::MdpCommand),
}

fn main() {
    let cli = Cli::parse();
    let result: Result<()> = match cli.command {
        Command::Tasks(c) => commands::tasks(c),
        Command::Plan(a) => commands::plan(a),
        Command::Render(a) => commands::render(a),
        Command::Run(a) => run::run(a),
        Command::Demo(a) => run::demo(a),
        Command::Serve(a) => serve::serve(a),
        Command::Planners(a) => commands::planners(a),
        Command::Bench(a) => bench::bench(a),
        Command::Report(a) => bench::report(a),
        Command::Mdp(c) => mdp::mdp(c),
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(2);
    }
}
