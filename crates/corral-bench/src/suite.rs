//! Suites: which tasks, which planner configurations, how many trials, and how every trial is
//! seeded.
//!
//! A suite is a list of [`SuiteTask`]s crossed with a list of [`PlannerConfig`]s; a *cell* is
//! one (task, configuration) pair and runs `trials` independent trials. Trial `k` of a cell
//! gets the seed [`trial_seed`]`(suite, task, config, k)`, so any trial can be rerun alone,
//! on any machine, in any order, and a sharded or resumed run computes exactly the trials an
//! uninterrupted one would.

use crate::BenchError;
use std::fmt;

/// Where a trial's initial arrangement comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Arrangement {
    /// Every trial draws a fresh arrangement: the task is instantiated with the trial's seed
    /// (paper 002 Sec. VII-C: "objects were randomly placed at the beginning of each trial").
    PerTrial,
    /// Like [`Arrangement::PerTrial`], but trial `k` draws the same scene — and the same
    /// planner and execution-world seed — for every configuration, so the planners are
    /// compared scene by scene (paper 000 Sec. V-B: "20 scenes per size").
    PerScene,
    /// Every trial starts from the task file's own arrangement (its explicit objects, or its
    /// generator with the file's `seed`), as Sec. VII-B and Sec. VIII prescribe; only the
    /// planner and the execution world's friction, mass and noise vary with the trial seed.
    Fixed,
}

impl Arrangement {
    /// Stable name stored with the trial.
    pub fn as_str(&self) -> &'static str {
        match self {
            Arrangement::PerTrial => "per-trial",
            Arrangement::PerScene => "per-scene",
            Arrangement::Fixed => "fixed",
        }
    }
}

/// One task of a suite.
#[derive(Debug, Clone, PartialEq)]
pub struct SuiteTask {
    /// Catalog name or task-file path.
    pub task: String,
    /// Where the initial arrangement comes from.
    pub arrangement: Arrangement,
    /// Total planning budget of a trial (s); `None`: the task file's `budget_s`, else 30 s.
    pub planning_budget_s: Option<f64>,
    /// Robot execution-time budget of a trial (simulated s; sets `exec.max_execution_s`);
    /// `None`: the execution parameters' default.
    pub execution_budget_s: Option<f64>,
}

impl SuiteTask {
    /// A task whose arrangement is drawn per trial, with the task's own planning budget.
    pub fn per_trial(task: &str) -> Self {
        Self {
            task: task.to_string(),
            arrangement: Arrangement::PerTrial,
            planning_budget_s: None,
            execution_budget_s: None,
        }
    }

    /// A task whose trial `k` draws the same scene for every configuration.
    pub fn per_scene(task: &str) -> Self {
        Self {
            arrangement: Arrangement::PerScene,
            ..Self::per_trial(task)
        }
    }

    /// A task every trial of which starts from the file's arrangement.
    pub fn fixed(task: &str) -> Self {
        Self {
            arrangement: Arrangement::Fixed,
            ..Self::per_trial(task)
        }
    }

    /// Sets the planning budget (s).
    pub fn planning_budget(mut self, s: f64) -> Self {
        self.planning_budget_s = Some(s);
        self
    }

    /// Sets the execution-time budget (simulated robot s).
    pub fn execution_budget(mut self, s: f64) -> Self {
        self.execution_budget_s = Some(s);
        self
    }
}

/// A planner with parameter overrides, under a name that identifies it in the database.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct PlannerConfig {
    /// Label in tables and plots and part of the trial key, e.g. `ocp` or
    /// `ocp s_max=20 p_astar=0`.
    pub name: String,
    /// Registered planner name.
    pub planner: String,
    /// `name=value` overrides: planner parameters and run parameters (`exec.*`, `world.*`, …).
    pub overrides: Vec<String>,
    /// Where trials are judged.
    pub world: TrialWorld,
}

/// Where a trial's plan is executed and judged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub enum TrialWorld {
    /// Closed loop in the execution world Γ (plan, execute, observe, replan).
    #[default]
    ClosedLoop,
    /// Open loop in the planner's own model (the model stands in for the world, as in
    /// `corral plan`): how \[22\] measured ILS, without execution uncertainty.
    Model,
}

impl PlannerConfig {
    /// A planner with its defaults; the name is the planner's.
    pub fn plain(planner: &str) -> Self {
        Self {
            name: planner.to_string(),
            planner: planner.to_string(),
            overrides: Vec::new(),
            world: TrialWorld::ClosedLoop,
        }
    }

    /// A planner judged open loop in its own model; the name is `<planner> open-loop`.
    pub fn open_loop(planner: &str) -> Self {
        Self {
            name: format!("{planner} open-loop"),
            world: TrialWorld::Model,
            ..Self::plain(planner)
        }
    }

    /// A planner with overrides; the name is the planner's followed by the overrides.
    pub fn with(planner: &str, overrides: &[String]) -> Self {
        let mut c = Self::plain(planner);
        c.add_overrides(overrides);
        c
    }

    /// Appends overrides and records them in the name, so results of a changed configuration
    /// never mix with the default's in one cell.
    pub fn add_overrides(&mut self, overrides: &[String]) {
        for o in overrides {
            self.name.push(' ');
            self.name.push_str(o.trim());
            self.overrides.push(o.trim().to_string());
        }
    }
}

impl fmt::Display for PlannerConfig {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name)
    }
}

/// A named benchmark suite.
#[derive(Debug, Clone, PartialEq)]
pub struct Suite {
    /// Name (`--suite`).
    pub name: String,
    /// One line for `corral bench list`.
    pub description: String,
    /// Tasks.
    pub tasks: Vec<SuiteTask>,
    /// Planner configurations run on every task.
    pub configs: Vec<PlannerConfig>,
    /// Default number of trials per cell (`--trials` overrides).
    pub trials: u32,
}

/// The S_max values of the parameter study (paper 002 Sec. VII-B, Fig. 9).
pub const FIG9_S_MAX: [u32; 5] = [20, 50, 100, 200, 500];
/// The p_A* values of the parameter study.
pub const FIG9_P_ASTAR: [f64; 5] = [0.0, 0.2, 0.5, 0.8, 1.0];
/// The sorting-without-goals tasks of Fig. 10.
pub const FIG10_TASKS: [&str; 6] = [
    "ocp/sort-nogoal-L2-N20",
    "ocp/sort-nogoal-L2-N30",
    "ocp/sort-nogoal-L3-N20",
    "ocp/sort-nogoal-L3-N30",
    "ocp/sort-nogoal-L4-N20",
    "ocp/sort-nogoal-L4-N30",
];
/// The tasks of Fig. 11.
pub const FIG11_TASKS: [&str; 4] = [
    "ocp/singulate-33",
    "ocp/separate-25",
    "ocp/sort-goals-24",
    "ocp/sort-goals-100",
];
/// Benchmark scenes I–V with their execution-time budgets (paper 002 Sec. VIII: 10, 10, 30,
/// 10 and 15 minutes).
pub const SCENES: [(&str, f64); 5] = [
    ("bench/scene-1", 600.0),
    ("bench/scene-2", 600.0),
    ("bench/scene-3", 1800.0),
    ("bench/scene-4", 600.0),
    ("bench/scene-5", 900.0),
];
/// Planning budget of a parameter-study trial (s). Fig. 9 measures actions and planning time
/// per action, not success within a budget, so the budget only has to be generous: S_max =
/// 500 plans for about ten times longer per action than the default.
pub const PARAMS_PLANNING_BUDGET_S: f64 = 600.0;
/// Planning budget of a benchmark-scene trial (s): Sec. VIII budgets execution time only.
pub const SCENES_PLANNING_BUDGET_S: f64 = 600.0;

/// Numbers of objects of the `nrs/open-space-N` tasks of the `nrs-paper` suite (paper 000,
/// Fig. 5: a 2 m × 2 m workspace without obstacles). The catalog has open-space tasks up to
/// 30 objects; the suite stops at 10, the sizes `docs/benchmarks.md` reports.
pub const NRS_OPEN_SPACE_SIZES: [u32; 5] = [2, 4, 6, 8, 10];
/// Numbers of objects of the `nrs/tabletop-N` tasks (paper 000, Fig. 5).
pub const NRS_TABLETOP_SIZES: [u32; 5] = [2, 4, 6, 8, 10];
/// Numbers of objects of the `nrs/inside-box-N` tasks (paper 000, Fig. 5, Fig. 6 and
/// Table I: bins with two to seven objects).
pub const NRS_INSIDE_BOX_SIZES: [u32; 6] = [2, 3, 4, 5, 6, 7];
/// The task families of paper 000 with their sizes, in the paper's order.
pub const NRS_FAMILIES: [(&str, &[u32]); 3] = [
    ("open-space", &NRS_OPEN_SPACE_SIZES),
    ("tabletop", &NRS_TABLETOP_SIZES),
    ("inside-box", &NRS_INSIDE_BOX_SIZES),
];
/// The planners paper 000 compares (Sec. V-A): NRS, its one-object-per-push variant
/// mono-NRS, plRS \[2\] extended to pushing, and NRS with kinodynamic RRT \[25\] as PUSH.
pub const NRS_PLANNERS: [&str; 4] = ["nrs", "mono-nrs", "plrs", "krrt"];
/// Planning budget of an `nrs-paper` trial (s): "The time limit for all methods is set to
/// 10 minutes per task" (paper 000 Sec. V-C).
pub const NRS_PLANNING_BUDGET_S: f64 = 600.0;

/// The catalog name of an `nrs-paper` task, e.g. `nrs/open-space-12`.
pub fn nrs_task(family: &str, n: u32) -> String {
    format!("nrs/{family}-{n}")
}

/// The configuration name of one parameter-study cell.
pub fn fig9_config(s_max: u32, p_astar: f64) -> PlannerConfig {
    PlannerConfig::with(
        "ocp",
        &[format!("s_max={s_max}"), format!("p_astar={p_astar}")],
    )
}

/// Names of the built-in suites.
pub const SUITE_NAMES: [&str; 6] = [
    "smoke",
    "ocp-paper",
    "ocp-params",
    "benchmark-scenes",
    "shapes",
    "nrs-paper",
];

/// A built-in suite by name.
pub fn builtin(name: &str) -> Result<Suite, BenchError> {
    let ocp = vec![PlannerConfig::plain("ocp")];
    let s = match name {
        "smoke" => Suite {
            name: name.into(),
            description: "Two tiny cells for CI: test/sort-4 with OCP's defaults and with \
                          p_astar=1 (seconds in total)."
                .into(),
            tasks: vec![SuiteTask::per_trial("test/sort-4").planning_budget(10.0)],
            configs: vec![
                PlannerConfig::plain("ocp"),
                PlannerConfig::with("ocp", &["p_astar=1".to_string()]),
            ],
            trials: 3,
        },
        "ocp-paper" => Suite {
            name: name.into(),
            description: "Paper 002 Fig. 10 (sorting without goals, L x N) and Fig. 11 \
                          (singulate, separate, sorting with goals N=24 and 100), random \
                          arrangement per trial, the paper's planning budgets; OCP, the \
                          baselines kdRRF, MCTS (disk and three-finger pusher) and ILS closed \
                          loop, and ILS open loop (judged in its model, as [22] did)."
                .into(),
            tasks: FIG10_TASKS
                .iter()
                .chain(FIG11_TASKS.iter())
                .map(|t| SuiteTask::per_trial(t))
                .collect(),
            configs: vec![
                PlannerConfig::plain("ocp"),
                PlannerConfig::plain("ils"),
                PlannerConfig::open_loop("ils"),
                PlannerConfig::plain("kdrrf"),
                PlannerConfig::plain("mcts"),
                PlannerConfig::with("mcts", &["task.pusher=three-finger".to_string()]),
            ],
            trials: 100,
        },
        "ocp-params" => Suite {
            name: name.into(),
            description: "Paper 002 Fig. 9: S_max x p_A* on ocp/params-32, every trial from \
                          the same arrangement."
                .into(),
            tasks: vec![SuiteTask::fixed("ocp/params-32").planning_budget(PARAMS_PLANNING_BUDGET_S)],
            configs: FIG9_S_MAX
                .iter()
                .flat_map(|&s| FIG9_P_ASTAR.iter().map(move |&p| fig9_config(s, p)))
                .collect(),
            trials: 100,
        },
        "benchmark-scenes" => Suite {
            name: name.into(),
            description: "Paper 002 Sec. VIII benchmark scenes I-V, fixed arrangements, \
                          execution-time budgets 10, 10, 30, 10, 15 min."
                .into(),
            tasks: SCENES
                .iter()
                .map(|&(t, e)| {
                    SuiteTask::fixed(t)
                        .planning_budget(SCENES_PLANNING_BUDGET_S)
                        .execution_budget(e)
                })
                .collect(),
            configs: ocp,
            trials: 10,
        },
        "shapes" => Suite {
            name: name.into(),
            description: "Paper 002 Sec. VII-E (Fig. 15): non-convex letters spelling TRO at \
                          exact poses, and hearts, stars, squares and triangles clustered by \
                          colour; random start per trial."
                .into(),
            tasks: vec![
                SuiteTask::per_trial("shapes/tro"),
                SuiteTask::per_trial("shapes/mixed"),
            ],
            configs: ocp,
            trials: 20,
        },
        "nrs-paper" => Suite {
            name: name.into(),
            description: "Paper 000 Sec. V (Song and Boularias, nested rearrangement search): \
                          open-space N in {2..30}, tabletop N in {2..10}, inside-box N in \
                          {2..7}, a random scene per trial (the same for every planner), 10 min planning limit; NRS, \
                          mono-NRS, plRS and kinodynamic RRT (Fig. 5 travel, Fig. 6 \
                          execution time, Table I placement)."
                .into(),
            tasks: NRS_FAMILIES
                .iter()
                .flat_map(|&(family, sizes)| {
                    sizes.iter().map(move |&n| {
                        SuiteTask::per_scene(&nrs_task(family, n))
                            .planning_budget(NRS_PLANNING_BUDGET_S)
                    })
                })
                .collect(),
            configs: NRS_PLANNERS
                .iter()
                .map(|p| PlannerConfig::plain(p))
                .collect(),
            trials: 20,
        },
        other => {
            return Err(BenchError::UnknownSuite {
                name: other.to_string(),
            })
        }
    };
    Ok(s)
}

/// Every built-in suite.
pub fn builtins() -> Vec<Suite> {
    SUITE_NAMES.iter().filter_map(|n| builtin(n).ok()).collect()
}

/// One slice of a sweep: trials whose index in the suite's canonical order is `index` modulo
/// `count` (round robin, so every shard gets a share of every cell).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 0-based shard index.
    pub index: u32,
    /// Number of shards.
    pub count: u32,
}

impl Shard {
    /// Parses `i/n` with `0 <= i < n`.
    pub fn parse(s: &str) -> Result<Self, BenchError> {
        let bad = || BenchError::BadShard {
            given: s.to_string(),
        };
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: u32 = i.trim().parse().map_err(|_| bad())?;
        let count: u32 = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }

    /// Whether the trial at canonical position `k` belongs to this shard.
    pub fn contains(&self, k: usize) -> bool {
        k % self.count as usize == self.index as usize
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// Everything one trial needs; the unit of work of the runner.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialSpec {
    /// Suite name.
    pub suite: String,
    /// The task.
    pub task: SuiteTask,
    /// The planner configuration.
    pub config: PlannerConfig,
    /// Trial index within the cell.
    pub trial: u32,
    /// The trial's seed (planner, execution world; the arrangement too when
    /// [`Arrangement::PerTrial`]).
    pub seed: u64,
    /// Wall-clock limit of the trial (s).
    pub timeout_s: f64,
}

impl TrialSpec {
    /// The key that identifies the trial in a database.
    pub fn key(&self) -> TrialKey {
        TrialKey {
            suite: self.suite.clone(),
            task: self.task.task.clone(),
            config: self.config.name.clone(),
            trial: self.trial,
        }
    }
}

/// Identity of a trial: (suite, task, configuration, trial index).
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct TrialKey {
    /// Suite.
    pub suite: String,
    /// Task.
    pub task: String,
    /// Configuration name.
    pub config: String,
    /// Trial index.
    pub trial: u32,
}

/// The seed of trial `trial` of (suite, task, config): FNV-1a (64 bit) of the four fields,
/// shifted to 53 bits so it survives JSON and SQLite integers unchanged.
///
/// ```
/// use corral_bench::suite::trial_seed;
/// assert_eq!(trial_seed("smoke", "test/sort-4", "ocp", 0), trial_seed("smoke", "test/sort-4", "ocp", 0));
/// assert_ne!(trial_seed("smoke", "test/sort-4", "ocp", 0), trial_seed("smoke", "test/sort-4", "ocp", 1));
/// ```
pub fn trial_seed(suite: &str, task: &str, config: &str, trial: u32) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for &b in bytes {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
        // a separator that no UTF-8 text contains
        h ^= 0xff;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    };
    eat(suite.as_bytes());
    eat(task.as_bytes());
    eat(config.as_bytes());
    eat(&trial.to_le_bytes());
    h >> 11
}

/// Default wall-clock limit of a trial with the given planning budget (s): twice the budget
/// plus ten minutes for execution in Γ.
pub fn default_timeout_s(planning_budget_s: f64) -> f64 {
    2.0 * planning_budget_s + 600.0
}

/// The trials of a suite in canonical order (task, then configuration, then trial index),
/// restricted to one shard and optionally to one trial index.
pub fn trial_specs(
    suite: &Suite,
    trials: u32,
    shard: Option<Shard>,
    only_trial: Option<u32>,
    timeout_s: Option<f64>,
) -> Vec<TrialSpec> {
    let mut out = Vec::new();
    let mut k = 0usize;
    for task in &suite.tasks {
        for config in &suite.configs {
            for trial in 0..trials {
                let here = k;
                k += 1;
                if shard.is_some_and(|s| !s.contains(here)) {
                    continue;
                }
                if only_trial.is_some_and(|t| t != trial) {
                    continue;
                }
                let budget = task.planning_budget_s.unwrap_or(30.0);
                out.push(TrialSpec {
                    suite: suite.name.clone(),
                    task: task.clone(),
                    config: config.clone(),
                    trial,
                    seed: match task.arrangement {
                        // one scene per trial index, whatever the configuration
                        Arrangement::PerScene => trial_seed(&suite.name, &task.task, "", trial),
                        _ => trial_seed(&suite.name, &task.task, &config.name, trial),
                    },
                    timeout_s: timeout_s.unwrap_or_else(|| default_timeout_s(budget)),
                });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_are_stable_and_distinct() {
        // a fixed value (computed independently in Python): changing the seed function
        // silently changes every stored result, so it must fail loudly here
        assert_eq!(
            trial_seed("ocp-paper", "ocp/sort-goals-24", "ocp", 7),
            3_656_810_101_568_974
        );
        let mut seen = std::collections::HashSet::new();
        for s in ["a", "b"] {
            for t in ["x", "xy"] {
                for c in ["ocp", "ocp s_max=20"] {
                    for k in 0..50 {
                        assert!(seen.insert(trial_seed(s, t, c, k)));
                    }
                }
            }
        }
        // field boundaries matter: ("ab", "c") is not ("a", "bc")
        assert_ne!(trial_seed("ab", "c", "o", 0), trial_seed("a", "bc", "o", 0));
        assert!(trial_seed("ocp-paper", "t", "c", 3) < (1u64 << 53));
    }

    #[test]
    fn per_scene_trials_give_every_planner_the_same_scene() {
        let suite = builtin("nrs-paper").unwrap();
        let specs = trial_specs(&suite, 3, None, None, None);
        let seed = |planner: &str, trial: u32| {
            specs
                .iter()
                .find(|t| {
                    t.task.task == "nrs/open-space-4"
                        && t.config.name == planner
                        && t.trial == trial
                })
                .map(|t| t.seed)
                .unwrap()
        };
        for trial in 0..3 {
            assert_eq!(seed("nrs", trial), seed("plrs", trial));
            assert_eq!(seed("nrs", trial), seed("krrt", trial));
        }
        assert_ne!(seed("nrs", 0), seed("nrs", 1));
        // per-trial suites keep a seed per configuration
        let ocp = builtin("ocp-paper").unwrap();
        let specs = trial_specs(&ocp, 1, None, None, None);
        assert_ne!(specs[0].seed, specs[1].seed);
    }

    #[test]
    fn shards_partition_the_trials() {
        let suite = builtin("ocp-paper").unwrap();
        let all = trial_specs(&suite, 7, None, None, None);
        assert_eq!(all.len(), 10 * 6 * 7);
        let mut joined: Vec<TrialKey> = (0..3)
            .flat_map(|i| {
                trial_specs(&suite, 7, Some(Shard { index: i, count: 3 }), None, None)
                    .into_iter()
                    .map(|t| t.key())
            })
            .collect();
        joined.sort();
        let mut keys: Vec<TrialKey> = all.iter().map(|t| t.key()).collect();
        keys.sort();
        assert_eq!(joined, keys);
        // a shard's trial has the same seed as in the whole sweep
        let one = &trial_specs(&suite, 7, Some(Shard { index: 2, count: 3 }), None, None)[0];
        assert_eq!(
            all.iter().find(|t| t.key() == one.key()).unwrap().seed,
            one.seed
        );
    }

    #[test]
    fn shard_syntax() {
        assert_eq!(Shard::parse("0/4").unwrap(), Shard { index: 0, count: 4 });
        assert_eq!(
            Shard::parse(" 3 / 4 ").unwrap(),
            Shard { index: 3, count: 4 }
        );
        for bad in ["4/4", "1/0", "x/2", "1", "-1/2", ""] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn builtin_suites() {
        for n in SUITE_NAMES {
            let s = builtin(n).unwrap();
            assert!(!s.tasks.is_empty() && !s.configs.is_empty() && s.trials > 0);
        }
        assert_eq!(builtin("ocp-params").unwrap().configs.len(), 25);
        let nrs = builtin("nrs-paper").unwrap();
        assert_eq!(nrs.tasks.len(), 5 + 5 + 6);
        assert_eq!(nrs.trials, 20);
        assert!(nrs
            .tasks
            .iter()
            .all(|t| t.arrangement == Arrangement::PerScene
                && t.planning_budget_s == Some(600.0)
                && t.execution_budget_s.is_none()));
        assert_eq!(nrs.tasks[0].task, "nrs/open-space-2");
        assert_eq!(nrs.tasks[4].task, "nrs/open-space-10");
        assert_eq!(nrs.tasks[5].task, "nrs/tabletop-2");
        assert_eq!(nrs.tasks[15].task, "nrs/inside-box-7");
        let names: Vec<&str> = nrs.configs.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["nrs", "mono-nrs", "plrs", "krrt"]);
        assert!(nrs
            .configs
            .iter()
            .all(|c| c.world == TrialWorld::ClosedLoop));
        assert!(matches!(
            builtin("nope"),
            Err(BenchError::UnknownSuite { .. })
        ));
        let only = trial_specs(&builtin("smoke").unwrap(), 3, None, Some(1), None);
        assert!(only.iter().all(|t| t.trial == 1) && only.len() == 2);
    }

    #[test]
    fn nrs_paper_tasks_are_in_the_catalog() {
        for t in builtin("nrs-paper").unwrap().tasks {
            let task = corral_core::task::Task::load(&t.task, Some(1))
                .unwrap_or_else(|e| panic!("{}: {e}", t.task));
            let n: usize = t.task.rsplit('-').next().unwrap().parse().unwrap();
            assert_eq!(task.len(), n, "{}", t.task);
        }
    }

    #[test]
    fn overrides_are_part_of_the_name() {
        let mut c = PlannerConfig::plain("ocp");
        c.add_overrides(&["s_max=20".into(), " p_astar=0 ".into()]);
        assert_eq!(c.name, "ocp s_max=20 p_astar=0");
        assert_eq!(c.overrides, vec!["s_max=20", "p_astar=0"]);
        assert_eq!(fig9_config(20, 0.0).name, "ocp s_max=20 p_astar=0");
    }
}
