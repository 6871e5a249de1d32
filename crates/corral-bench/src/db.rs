//! The SQLite results database: experiments, planner configurations and one typed row per
//! trial (schema in `docs/benchmarks.md`).

use crate::suite::TrialKey;
use crate::BenchError;
use rusqlite::{params, Connection};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Schema version stored in SQLite's `user_version`; a database with a newer version is
/// refused with a message instead of being misread. Older databases (version 1 without the
/// [`V2_COLUMNS`], version 2 without the [`V3_COLUMNS`]) are migrated when opened for
/// writing and read with the missing columns NULL when opened read-only.
pub const SCHEMA_VERSION: i64 = 3;

/// The oldest schema version this build still reads.
pub const OLDEST_READABLE_VERSION: i64 = 1;

/// Trial columns added by schema version 2 (paper 000's metrics), with their SQL types; all
/// nullable, NULL in rows of older databases.
pub const V2_COLUMNS: [(&str, &str); 7] = [
    ("model_success", "INTEGER"),
    ("goal_pose_objects", "INTEGER"),
    ("placed_position_2cm", "INTEGER"),
    ("placed_rotation_15deg", "INTEGER"),
    ("placed_1cm_10deg", "INTEGER"),
    ("push_travel_m", "REAL"),
    ("transit_m", "REAL"),
];

/// Trial columns added by schema version 3 (the execution world's contact counts and the
/// pusher's peak force), with their SQL types; all nullable, NULL in rows of older
/// databases and of open-loop trials.
pub const V3_COLUMNS: [(&str, &str); 4] = [
    ("jams", "INTEGER"),
    ("squeezes", "INTEGER"),
    ("transit_bumps", "INTEGER"),
    ("peak_force_n", "REAL"),
];

/// Every column added after schema version 1, in table order.
fn later_columns() -> impl Iterator<Item = &'static (&'static str, &'static str)> {
    V2_COLUMNS.iter().chain(V3_COLUMNS.iter())
}

const SCHEMA: &str = "
CREATE TABLE IF NOT EXISTS experiments (
    id          INTEGER PRIMARY KEY,
    suite       TEXT NOT NULL,
    version     TEXT NOT NULL,
    git_commit  TEXT NOT NULL,
    host        TEXT NOT NULL,
    cpu         TEXT NOT NULL,
    threads     INTEGER NOT NULL,
    date        TEXT NOT NULL,
    parameters  TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS planner_configs (
    id         INTEGER PRIMARY KEY,
    name       TEXT NOT NULL,
    planner    TEXT NOT NULL,
    overrides  TEXT NOT NULL,
    params     TEXT NOT NULL,
    UNIQUE (name, params)
);
CREATE TABLE IF NOT EXISTS trials (
    id                          INTEGER PRIMARY KEY,
    experiment_id               INTEGER NOT NULL REFERENCES experiments(id),
    config_id                   INTEGER NOT NULL REFERENCES planner_configs(id),
    suite                       TEXT NOT NULL,
    task                        TEXT NOT NULL,
    config                      TEXT NOT NULL,
    planner                     TEXT NOT NULL,
    trial                       INTEGER NOT NULL,
    seed                        INTEGER NOT NULL,
    arrangement                 TEXT NOT NULL,
    success                     INTEGER NOT NULL,
    status                      TEXT NOT NULL,
    planning_budget_s           REAL,
    execution_budget_s          REAL,
    planning_time_s             REAL,
    planning_time_per_action_s  REAL,
    execution_time_s            REAL,
    actions                     INTEGER,
    pushes                      INTEGER,
    travel_m                    REAL,
    objects_at_goal             INTEGER,
    objects                     INTEGER,
    cycles                      INTEGER,
    model_gap_m                 REAL,
    final_heuristic             REAL,
    wall_time_s                 REAL NOT NULL,
    crash_message               TEXT,
    at_goal_series              TEXT NOT NULL,
    model_success               INTEGER,
    goal_pose_objects           INTEGER,
    placed_position_2cm         INTEGER,
    placed_rotation_15deg       INTEGER,
    placed_1cm_10deg            INTEGER,
    push_travel_m               REAL,
    transit_m                   REAL,
    jams                        INTEGER,
    squeezes                    INTEGER,
    transit_bumps               INTEGER,
    peak_force_n                REAL,
    UNIQUE (suite, task, config, trial)
);
";

/// Metadata of one `corral bench` invocation.
#[derive(Debug, Clone, PartialEq)]
pub struct Experiment {
    /// Row id (0 before insertion).
    pub id: i64,
    /// Suite name.
    pub suite: String,
    /// corral's version.
    pub version: String,
    /// Git commit of the source (or `unknown`), `-dirty` when the tree had changes.
    pub git_commit: String,
    /// Host name.
    pub host: String,
    /// CPU model.
    pub cpu: String,
    /// Worker threads used.
    pub threads: u32,
    /// Start, UTC, ISO 8601.
    pub date: String,
    /// The invocation's parameters as JSON (trials, jobs, shard, overrides, …).
    pub parameters: String,
}

/// One trial's result: the typed row of the `trials` table.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialRecord {
    /// Suite.
    pub suite: String,
    /// Task (catalog name or path).
    pub task: String,
    /// Configuration name.
    pub config: String,
    /// Planner name.
    pub planner: String,
    /// Trial index within the cell.
    pub trial: u32,
    /// The trial's seed.
    pub seed: u64,
    /// `per-trial` or `fixed` arrangement.
    pub arrangement: String,
    /// The goal holds on the true final arrangement and the run stopped because the robot
    /// observed it, within every budget.
    pub success: bool,
    /// Why the trial ended: a run's stop reason (`goal`, `planning-budget`,
    /// `execution-limit`, `motion-limit`, `stuck`, `planner-error`, `planner-gave-up`, `deadline`), `crash` (a
    /// panic, message in `crash_message`) or `error` (the trial could not be set up).
    pub status: String,
    /// Planning budget (s).
    pub planning_budget_s: Option<f64>,
    /// Execution-time budget (simulated robot s).
    pub execution_budget_s: Option<f64>,
    /// Total planning wall time (s).
    pub planning_time_s: Option<f64>,
    /// Planning time per executed action (s).
    pub planning_time_per_action_s: Option<f64>,
    /// Simulated robot execution time (s).
    pub execution_time_s: Option<f64>,
    /// The planner's actions executed: object-centric motions (OCP) or the robot pushes a
    /// robot-centric planner planned (boundary-guard motions included).
    pub actions: Option<u64>,
    /// Robot pushes.
    pub pushes: Option<u64>,
    /// Pusher travel, pushes plus transits (m).
    pub travel_m: Option<f64>,
    /// Objects at their goal at the end.
    pub objects_at_goal: Option<u64>,
    /// Objects in the task.
    pub objects: Option<u64>,
    /// Planning cycles.
    pub cycles: Option<u64>,
    /// Mean Π-vs-Γ error per motion (m).
    pub model_gap_m: Option<f64>,
    /// h of the final arrangement.
    pub final_heuristic: Option<f64>,
    /// Wall time of the whole trial (s).
    pub wall_time_s: f64,
    /// Panic or setup message.
    pub crash_message: Option<String>,
    /// (execution time s, share of objects at goal), from the start to the end; stored as
    /// its corners ([`compact_series`]).
    pub at_goal_series: Vec<(f64, f64)>,
    /// Whether the first planning cycle's plan reached the goal in the planner's own model
    /// (paper 000's "success in the model"); `None` for open-loop trials and older rows.
    pub model_success: Option<bool>,
    /// Objects with a goal pose (those the `placed_*` counts are out of); `None` when the
    /// task has no goal poses, for open-loop trials and older rows.
    pub goal_pose_objects: Option<u64>,
    /// Objects whose true final position is within 2 cm of their goal pose (paper 000
    /// Table I, "position").
    pub placed_position_2cm: Option<u64>,
    /// Objects whose true final rotation is within 15° of their goal pose (Table I,
    /// "rotation").
    pub placed_rotation_15deg: Option<u64>,
    /// Objects within 1 cm and 10° of their goal pose (paper 000's simulation criterion of a
    /// successful placement).
    pub placed_1cm_10deg: Option<u64>,
    /// Pusher path length while pushing (m).
    pub push_travel_m: Option<f64>,
    /// Pusher transit length above the table (m).
    pub transit_m: Option<f64>,
    /// Motions that the execution world's contact reflex stopped with the fence pressed
    /// into a static obstacle (`corral_exec::RunReport::jams`).
    pub jams: Option<u64>,
    /// Motions that pressed two objects deeper than `corral_sim::SQUEEZE_DEPTH` into each
    /// other (`RunReport::squeezes`).
    pub squeezes: Option<u64>,
    /// Planar transits that moved an object (`RunReport::transit_bumps`).
    pub transit_bumps: Option<u64>,
    /// The strongest contact force of the pusher on the objects (N,
    /// `RunReport::peak_force_n`).
    pub peak_force_n: Option<f64>,
}

impl TrialRecord {
    /// The trial's identity.
    pub fn key(&self) -> TrialKey {
        TrialKey {
            suite: self.suite.clone(),
            task: self.task.clone(),
            config: self.config.clone(),
            trial: self.trial,
        }
    }
}

/// A planner configuration row.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigRow {
    /// Row id.
    pub id: i64,
    /// Configuration name.
    pub name: String,
    /// Planner.
    pub planner: String,
    /// The overrides as given (JSON array).
    pub overrides: String,
    /// Every resolved planner parameter (JSON object).
    pub params: String,
}

/// What [`ResultsDb::merge_from`] did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MergeStats {
    /// Experiments copied.
    pub experiments: usize,
    /// Trials copied.
    pub trials: usize,
    /// Trials skipped because the target already had that (suite, task, config, trial).
    pub duplicates: usize,
}

/// (planning, execution) budget (s) of each stored trial.
pub type StoredBudgets = HashMap<TrialKey, (Option<f64>, Option<f64>)>;

/// An open results database.
pub struct ResultsDb {
    conn: Connection,
    path: PathBuf,
}

fn sql_err(path: &Path) -> impl Fn(rusqlite::Error) -> BenchError + '_ {
    move |e| BenchError::Db {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

impl ResultsDb {
    /// Opens (creating if needed) the database at `path`.
    pub fn open(path: &Path) -> Result<Self, BenchError> {
        let conn = Connection::open(path).map_err(sql_err(path))?;
        Self::init(conn, path)
    }

    /// Opens an existing database read-only (for reports); a missing file is an error.
    pub fn open_existing(path: &Path) -> Result<Self, BenchError> {
        if !path.is_file() {
            return Err(BenchError::Db {
                path: path.to_path_buf(),
                message: "no such file; run `corral bench --db FILE …` first".into(),
            });
        }
        let conn = Connection::open_with_flags(path, rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY)
            .map_err(sql_err(path))?;
        let db = Self {
            conn,
            path: path.to_path_buf(),
        };
        db.check_version()?;
        Ok(db)
    }

    fn init(conn: Connection, path: &Path) -> Result<Self, BenchError> {
        let db = Self {
            conn,
            path: path.to_path_buf(),
        };
        let err = sql_err(path);
        db.conn
            .busy_timeout(std::time::Duration::from_secs(30))
            .map_err(&err)?;
        let version: i64 = db
            .conn
            .query_row("PRAGMA user_version", [], |r| r.get(0))
            .map_err(&err)?;
        let tables: i64 = db
            .conn
            .query_row(
                "SELECT count(*) FROM sqlite_master WHERE type = 'table'",
                [],
                |r| r.get(0),
            )
            .map_err(&err)?;
        if version == 0 && tables == 0 {
            db.conn.execute_batch(SCHEMA).map_err(&err)?;
            db.conn
                .execute_batch(&format!("PRAGMA user_version = {SCHEMA_VERSION}"))
                .map_err(&err)?;
        } else if (OLDEST_READABLE_VERSION..SCHEMA_VERSION).contains(&version) {
            db.migrate()?;
        }
        let version = db.check_version()?;
        if version != SCHEMA_VERSION {
            return Err(BenchError::Db {
                path: path.to_path_buf(),
                message: format!("still at schema version {version} after migrating"),
            });
        }
        Ok(db)
    }

    /// Brings an older database to [`SCHEMA_VERSION`]: adds the missing nullable trial
    /// columns (older rows read NULL there), in one transaction so that two processes
    /// opening the same file do not both migrate it.
    fn migrate(&self) -> Result<(), BenchError> {
        let err = sql_err(&self.path);
        self.conn.execute_batch("BEGIN IMMEDIATE").map_err(&err)?;
        let out = (|| -> Result<(), BenchError> {
            let version: i64 = self
                .conn
                .query_row("PRAGMA user_version", [], |r| r.get(0))
                .map_err(&err)?;
            if version >= SCHEMA_VERSION {
                return Ok(());
            }
            let have = self.trial_columns()?;
            for (name, ty) in later_columns() {
                if !have.iter().any(|c| c == name) {
                    self.conn
                        .execute_batch(&format!("ALTER TABLE trials ADD COLUMN {name} {ty}"))
                        .map_err(&err)?;
                }
            }
            self.conn
                .execute_batch(&format!("PRAGMA user_version = {SCHEMA_VERSION}"))
                .map_err(&err)
        })();
        let end = if out.is_ok() { "COMMIT" } else { "ROLLBACK" };
        let ended = self.conn.execute_batch(end).map_err(&err);
        out.and(ended)
    }

    /// The columns of the `trials` table.
    fn trial_columns(&self) -> Result<Vec<String>, BenchError> {
        let err = sql_err(&self.path);
        let mut st = self
            .conn
            .prepare("SELECT name FROM pragma_table_info('trials')")
            .map_err(&err)?;
        let rows = st.query_map([], |r| r.get(0)).map_err(&err)?;
        rows.collect::<Result<_, _>>().map_err(&err)
    }

    /// The database's schema version, if this build reads it.
    fn check_version(&self) -> Result<i64, BenchError> {
        let version: i64 = self
            .conn
            .query_row("PRAGMA user_version", [], |r| r.get(0))
            .map_err(sql_err(&self.path))?;
        if !(OLDEST_READABLE_VERSION..=SCHEMA_VERSION).contains(&version) {
            return Err(BenchError::Db {
                path: self.path.clone(),
                message: format!(
                    "not a corral results database of schema version {OLDEST_READABLE_VERSION} \
                     to {SCHEMA_VERSION} (found user_version {version}); use a new file for --db"
                ),
            });
        }
        Ok(version)
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Records an experiment and returns its id.
    pub fn insert_experiment(&self, e: &Experiment) -> Result<i64, BenchError> {
        insert_experiment(&self.conn, &self.path, e)
    }

    /// The id of a configuration, inserting it the first time.
    pub fn config_id(
        &self,
        name: &str,
        planner: &str,
        overrides: &str,
        params_json: &str,
    ) -> Result<i64, BenchError> {
        config_id(
            &self.conn,
            &self.path,
            name,
            planner,
            overrides,
            params_json,
        )
    }

    /// Every trial already stored for a suite (what a resumed bench skips), with the planning
    /// and execution budgets it ran under (so a resume can refuse to mix budgets in a cell).
    pub fn done_budgets(&self, suite: &str) -> Result<StoredBudgets, BenchError> {
        let err = sql_err(&self.path);
        let mut st = self
            .conn
            .prepare(
                "SELECT suite, task, config, trial, planning_budget_s, execution_budget_s
                 FROM trials WHERE suite = ?1",
            )
            .map_err(&err)?;
        let rows = st
            .query_map([suite], |r| {
                Ok((
                    TrialKey {
                        suite: r.get(0)?,
                        task: r.get(1)?,
                        config: r.get(2)?,
                        trial: r.get(3)?,
                    },
                    (r.get(4)?, r.get(5)?),
                ))
            })
            .map_err(&err)?;
        rows.collect::<Result<_, _>>().map_err(&err)
    }

    /// Stores a trial; `false` if that trial was already stored (it is left as it was).
    pub fn insert_trial(
        &self,
        experiment_id: i64,
        config_id: i64,
        t: &TrialRecord,
    ) -> Result<bool, BenchError> {
        insert_trial(&self.conn, &self.path, experiment_id, config_id, t)
    }

    /// Every experiment, oldest first.
    pub fn experiments(&self) -> Result<Vec<Experiment>, BenchError> {
        let err = sql_err(&self.path);
        let mut st = self
            .conn
            .prepare("SELECT id, suite, version, git_commit, host, cpu, threads, date, parameters FROM experiments ORDER BY id")
            .map_err(&err)?;
        let rows = st
            .query_map([], |r| {
                Ok(Experiment {
                    id: r.get(0)?,
                    suite: r.get(1)?,
                    version: r.get(2)?,
                    git_commit: r.get(3)?,
                    host: r.get(4)?,
                    cpu: r.get(5)?,
                    threads: r.get(6)?,
                    date: r.get(7)?,
                    parameters: r.get(8)?,
                })
            })
            .map_err(&err)?;
        rows.collect::<Result<_, _>>().map_err(&err)
    }

    /// Every planner configuration.
    pub fn configs(&self) -> Result<Vec<ConfigRow>, BenchError> {
        let err = sql_err(&self.path);
        let mut st = self
            .conn
            .prepare("SELECT id, name, planner, overrides, params FROM planner_configs ORDER BY id")
            .map_err(&err)?;
        let rows = st
            .query_map([], |r| {
                Ok(ConfigRow {
                    id: r.get(0)?,
                    name: r.get(1)?,
                    planner: r.get(2)?,
                    overrides: r.get(3)?,
                    params: r.get(4)?,
                })
            })
            .map_err(&err)?;
        rows.collect::<Result<_, _>>().map_err(&err)
    }

    /// Every trial with its experiment and configuration ids, in (suite, task, config,
    /// trial) order.
    pub fn trials(&self) -> Result<Vec<(i64, i64, TrialRecord)>, BenchError> {
        let err = sql_err(&self.path);
        // an older database opened read-only lacks the newer columns: read them as NULL
        let have = self.trial_columns()?;
        let later = later_columns()
            .map(|(c, _)| {
                if have.iter().any(|h| h == c) {
                    c.to_string()
                } else {
                    format!("NULL AS {c}")
                }
            })
            .collect::<Vec<_>>()
            .join(", ");
        let mut st = self
            .conn
            .prepare(&format!(
                "SELECT experiment_id, config_id, suite, task, config, planner, trial, seed, arrangement,
                    success, status, planning_budget_s, execution_budget_s, planning_time_s,
                    planning_time_per_action_s, execution_time_s, actions, pushes, travel_m,
                    objects_at_goal, objects, cycles, model_gap_m, final_heuristic, wall_time_s,
                    crash_message, at_goal_series, {later}
                 FROM trials ORDER BY suite, task, config, trial"
            ))
            .map_err(&err)?;
        let u = |v: Option<i64>| v.map(|x| x.max(0) as u64);
        let rows = st
            .query_map([], |r| {
                let series: String = r.get(26)?;
                Ok((
                    r.get(0)?,
                    r.get(1)?,
                    TrialRecord {
                        suite: r.get(2)?,
                        task: r.get(3)?,
                        config: r.get(4)?,
                        planner: r.get(5)?,
                        trial: r.get(6)?,
                        seed: r.get::<_, i64>(7)? as u64,
                        arrangement: r.get(8)?,
                        success: r.get(9)?,
                        status: r.get(10)?,
                        planning_budget_s: r.get(11)?,
                        execution_budget_s: r.get(12)?,
                        planning_time_s: r.get(13)?,
                        planning_time_per_action_s: r.get(14)?,
                        execution_time_s: r.get(15)?,
                        actions: u(r.get(16)?),
                        pushes: u(r.get(17)?),
                        travel_m: r.get(18)?,
                        objects_at_goal: u(r.get(19)?),
                        objects: u(r.get(20)?),
                        cycles: u(r.get(21)?),
                        model_gap_m: r.get(22)?,
                        final_heuristic: r.get(23)?,
                        wall_time_s: r.get(24)?,
                        crash_message: r.get(25)?,
                        at_goal_series: serde_json::from_str(&series).unwrap_or_default(),
                        model_success: r.get(27)?,
                        goal_pose_objects: u(r.get(28)?),
                        placed_position_2cm: u(r.get(29)?),
                        placed_rotation_15deg: u(r.get(30)?),
                        placed_1cm_10deg: u(r.get(31)?),
                        push_travel_m: r.get(32)?,
                        transit_m: r.get(33)?,
                        jams: u(r.get(34)?),
                        squeezes: u(r.get(35)?),
                        transit_bumps: u(r.get(36)?),
                        peak_force_n: r.get(37)?,
                    },
                ))
            })
            .map_err(&err)?;
        rows.collect::<Result<_, _>>().map_err(&err)
    }

    /// Copies every experiment, configuration and trial of `other` into this database
    /// (`corral bench merge`). Trials this database already has are skipped and counted.
    pub fn merge_from(&mut self, other: &Path) -> Result<MergeStats, BenchError> {
        let src = ResultsDb::open_existing(other)?;
        let mut stats = MergeStats::default();
        let configs = src.configs()?;
        let experiments = src.experiments()?;
        let trials = src.trials()?;
        let tx = self.conn.transaction().map_err(sql_err(&self.path))?;
        let mut exp_map = std::collections::HashMap::new();
        for e in &experiments {
            let new_id = insert_experiment(&tx, &self.path, e)?;
            exp_map.insert(e.id, new_id);
            stats.experiments += 1;
        }
        let mut cfg_map = std::collections::HashMap::new();
        for c in &configs {
            cfg_map.insert(
                c.id,
                config_id(
                    &tx,
                    &self.path,
                    &c.name,
                    &c.planner,
                    &c.overrides,
                    &c.params,
                )?,
            );
        }
        for (e, c, t) in &trials {
            let (Some(&e), Some(&c)) = (exp_map.get(e), cfg_map.get(c)) else {
                return Err(BenchError::Db {
                    path: other.to_path_buf(),
                    message: format!(
                        "trial {:?} refers to a missing experiment or configuration",
                        t.key()
                    ),
                });
            };
            if insert_trial(&tx, &self.path, e, c, t)? {
                stats.trials += 1;
            } else {
                stats.duplicates += 1;
            }
        }
        tx.commit().map_err(sql_err(&self.path))?;
        Ok(stats)
    }
}

/// The corners of a share-at-goal step function: the first point, every point where the share
/// changes, and the last; times rounded to 10 ms and shares to 1e-6. The same step function
/// in a fraction of the space (most motions leave the share unchanged).
pub fn compact_series(series: &[(f64, f64)]) -> Vec<(f64, f64)> {
    // (v · m).round() / m is the double nearest k / m, which prints short
    let round = |v: f64, m: f64| (v * m).round() / m;
    let mut out: Vec<(f64, f64)> = Vec::new();
    for (k, &(t, s)) in series.iter().enumerate() {
        let p = (round(t, 100.0), round(s, 1e6));
        let last = k + 1 == series.len();
        match out.last() {
            Some(&(_, prev)) if prev == p.1 && !last => {}
            _ => out.push(p),
        }
    }
    out
}

fn insert_experiment(conn: &Connection, path: &Path, e: &Experiment) -> Result<i64, BenchError> {
    conn.execute(
        "INSERT INTO experiments (suite, version, git_commit, host, cpu, threads, date, parameters)
         VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)",
        params![
            e.suite,
            e.version,
            e.git_commit,
            e.host,
            e.cpu,
            e.threads,
            e.date,
            e.parameters
        ],
    )
    .map_err(sql_err(path))?;
    Ok(conn.last_insert_rowid())
}

fn config_id(
    conn: &Connection,
    path: &Path,
    name: &str,
    planner: &str,
    overrides: &str,
    params_json: &str,
) -> Result<i64, BenchError> {
    let err = sql_err(path);
    conn.execute(
        "INSERT OR IGNORE INTO planner_configs (name, planner, overrides, params) VALUES (?1, ?2, ?3, ?4)",
        params![name, planner, overrides, params_json],
    )
    .map_err(&err)?;
    conn.query_row(
        "SELECT id FROM planner_configs WHERE name = ?1 AND params = ?2",
        params![name, params_json],
        |r| r.get(0),
    )
    .map_err(&err)
}

fn insert_trial(
    conn: &Connection,
    path: &Path,
    experiment_id: i64,
    config_id: i64,
    t: &TrialRecord,
) -> Result<bool, BenchError> {
    let series =
        serde_json::to_string(&compact_series(&t.at_goal_series)).unwrap_or_else(|_| "[]".into());
    let n = conn
            .execute(
                "INSERT OR IGNORE INTO trials (experiment_id, config_id, suite, task, config, planner, trial, seed,
                    arrangement, success, status, planning_budget_s, execution_budget_s, planning_time_s,
                    planning_time_per_action_s, execution_time_s, actions, pushes, travel_m, objects_at_goal,
                    objects, cycles, model_gap_m, final_heuristic, wall_time_s, crash_message, at_goal_series,
                    model_success, goal_pose_objects, placed_position_2cm, placed_rotation_15deg,
                    placed_1cm_10deg, push_travel_m, transit_m, jams, squeezes, transit_bumps,
                    peak_force_n)
                 VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, ?19,
                    ?20, ?21, ?22, ?23, ?24, ?25, ?26, ?27, ?28, ?29, ?30, ?31, ?32, ?33, ?34, ?35, ?36, ?37, ?38)",
                params![
                    experiment_id,
                    config_id,
                    t.suite,
                    t.task,
                    t.config,
                    t.planner,
                    t.trial,
                    t.seed as i64,
                    t.arrangement,
                    t.success,
                    t.status,
                    t.planning_budget_s,
                    t.execution_budget_s,
                    t.planning_time_s,
                    t.planning_time_per_action_s,
                    t.execution_time_s,
                    t.actions.map(|v| v as i64),
                    t.pushes.map(|v| v as i64),
                    t.travel_m,
                    t.objects_at_goal.map(|v| v as i64),
                    t.objects.map(|v| v as i64),
                    t.cycles.map(|v| v as i64),
                    t.model_gap_m,
                    t.final_heuristic,
                    t.wall_time_s,
                    t.crash_message,
                    series,
                    t.model_success,
                    t.goal_pose_objects.map(|v| v as i64),
                    t.placed_position_2cm.map(|v| v as i64),
                    t.placed_rotation_15deg.map(|v| v as i64),
                    t.placed_1cm_10deg.map(|v| v as i64),
                    t.push_travel_m,
                    t.transit_m,
                    t.jams.map(|v| v as i64),
                    t.squeezes.map(|v| v as i64),
                    t.transit_bumps.map(|v| v as i64),
                    t.peak_force_n,
                ],
            )
            .map_err(sql_err(path))?;
    Ok(n == 1)
}

/// A fixed experiment row of suite `suite`, for tests that build databases by hand.
#[cfg(test)]
pub(crate) fn test_experiment(suite: &str) -> Experiment {
    Experiment {
        id: 0,
        suite: suite.into(),
        version: "0".into(),
        git_commit: "unknown".into(),
        host: "h".into(),
        cpu: "c".into(),
        threads: 1,
        date: "2026-01-01T00:00:00Z".into(),
        parameters: "{}".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let p = std::env::temp_dir().join(format!(
            "corral-bench-db-{}-{name}.sqlite",
            std::process::id()
        ));
        let _ = std::fs::remove_file(&p);
        p
    }

    fn experiment() -> Experiment {
        test_experiment("nrs-paper")
    }

    fn record(trial: u32) -> TrialRecord {
        TrialRecord {
            suite: "nrs-paper".into(),
            task: "nrs/inside-box-3".into(),
            config: "nrs".into(),
            planner: "nrs".into(),
            trial,
            seed: 42 + trial as u64,
            arrangement: "per-trial".into(),
            success: true,
            status: "goal".into(),
            planning_budget_s: Some(600.0),
            execution_budget_s: Some(900.0),
            planning_time_s: Some(3.5),
            planning_time_per_action_s: Some(0.5),
            execution_time_s: Some(80.0),
            actions: Some(7),
            pushes: Some(7),
            travel_m: Some(2.5),
            objects_at_goal: Some(3),
            objects: Some(3),
            cycles: Some(1),
            model_gap_m: Some(0.004),
            final_heuristic: Some(0.0),
            wall_time_s: 4.0,
            crash_message: None,
            at_goal_series: vec![(0.0, 0.0), (80.0, 1.0)],
            model_success: Some(true),
            goal_pose_objects: Some(3),
            placed_position_2cm: Some(3),
            placed_rotation_15deg: Some(2),
            placed_1cm_10deg: Some(2),
            push_travel_m: Some(1.0),
            transit_m: Some(1.5),
            jams: Some(2),
            squeezes: Some(1),
            transit_bumps: Some(0),
            peak_force_n: Some(12.5),
        }
    }

    /// `t` without the [`V3_COLUMNS`] (what an open-loop trial, or a version 2 database,
    /// has).
    fn without_contact(t: TrialRecord) -> TrialRecord {
        TrialRecord {
            jams: None,
            squeezes: None,
            transit_bumps: None,
            peak_force_n: None,
            ..t
        }
    }

    fn write(path: &Path, trials: &[TrialRecord]) {
        let db = ResultsDb::open(path).unwrap();
        let e = db.insert_experiment(&experiment()).unwrap();
        let c = db.config_id("nrs", "nrs", "[]", "{}").unwrap();
        for t in trials {
            assert!(db.insert_trial(e, c, t).unwrap());
        }
    }

    /// Turns a database into what schema version 1 wrote: no paper-000 columns, no
    /// contact counts.
    fn downgrade_to_v1(path: &Path) {
        downgrade(path, 1, later_columns());
    }

    /// Turns a database into what schema version `version` wrote, without `columns`.
    fn downgrade<'a>(
        path: &Path,
        version: i64,
        columns: impl Iterator<Item = &'a (&'a str, &'a str)>,
    ) {
        let conn = Connection::open(path).unwrap();
        for (c, _) in columns {
            conn.execute_batch(&format!("ALTER TABLE trials DROP COLUMN {c}"))
                .unwrap();
        }
        conn.execute_batch(&format!("PRAGMA user_version = {version}"))
            .unwrap();
    }

    fn stored(path: &Path) -> Vec<TrialRecord> {
        ResultsDb::open_existing(path)
            .unwrap()
            .trials()
            .unwrap()
            .into_iter()
            .map(|t| t.2)
            .collect()
    }

    #[test]
    fn paper_000_columns_round_trip() {
        let p = tmp("roundtrip");
        let mut open_loop = record(1);
        open_loop.model_success = None;
        open_loop.goal_pose_objects = None;
        open_loop.placed_position_2cm = None;
        open_loop.placed_rotation_15deg = None;
        open_loop.placed_1cm_10deg = None;
        open_loop.push_travel_m = None;
        open_loop.transit_m = None;
        let open_loop = without_contact(open_loop);
        write(&p, &[record(0), open_loop.clone()]);
        assert_eq!(stored(&p), vec![record(0), open_loop]);
        let _ = std::fs::remove_file(&p);
    }

    #[test]
    fn version_1_databases_stay_readable_mergeable_and_resumable() {
        let old = tmp("v1");
        write(&old, &[record(0)]);
        downgrade_to_v1(&old);
        let blank = TrialRecord {
            model_success: None,
            goal_pose_objects: None,
            placed_position_2cm: None,
            placed_rotation_15deg: None,
            placed_1cm_10deg: None,
            push_travel_m: None,
            transit_m: None,
            ..without_contact(record(0))
        };
        // read-only (corral report): the new columns read NULL, the file is unchanged
        assert_eq!(stored(&old), vec![blank.clone()]);
        let version = |p: &Path| -> i64 {
            Connection::open(p)
                .unwrap()
                .query_row("PRAGMA user_version", [], |r| r.get(0))
                .unwrap()
        };
        assert_eq!(version(&old), 1);
        // merged into a new database (corral bench merge): NULL there too
        let merged = tmp("merged");
        let stats = ResultsDb::open(&merged).unwrap().merge_from(&old).unwrap();
        assert_eq!(stats.trials, 1);
        assert_eq!(stored(&merged), vec![blank.clone()]);
        // opened for writing (a resumed bench): migrated in place, old rows NULL, new rows full
        let db = ResultsDb::open(&old).unwrap();
        assert_eq!(version(&old), SCHEMA_VERSION);
        assert_eq!(db.done_budgets("nrs-paper").unwrap().len(), 1);
        let c = db.config_id("nrs", "nrs", "[]", "{}").unwrap();
        assert!(!db.insert_trial(1, c, &record(0)).unwrap(), "already there");
        assert!(db.insert_trial(1, c, &record(1)).unwrap());
        drop(db);
        // a second open finds nothing to migrate
        drop(ResultsDb::open(&old).unwrap());
        assert_eq!(stored(&old), vec![blank, record(1)]);
        // a newer schema is refused, not misread
        Connection::open(&merged)
            .unwrap()
            .execute_batch("PRAGMA user_version = 99")
            .unwrap();
        for r in [
            ResultsDb::open_existing(&merged).err(),
            ResultsDb::open(&merged).err(),
        ] {
            let msg = r.expect("refused").to_string();
            assert!(msg.contains("found user_version 99"), "{msg}");
        }
        let _ = std::fs::remove_file(&old);
        let _ = std::fs::remove_file(&merged);
    }

    #[test]
    fn version_2_databases_gain_the_contact_counts_null_for_their_old_rows() {
        let old = tmp("v2");
        write(&old, &[record(0)]);
        downgrade(&old, 2, V3_COLUMNS.iter());
        let blank = without_contact(record(0));
        // read-only: the paper-000 columns as stored, the contact counts NULL
        assert_eq!(stored(&old), vec![blank.clone()]);
        // opened for writing: migrated, and a new row keeps its counts
        let db = ResultsDb::open(&old).unwrap();
        let c = db.config_id("nrs", "nrs", "[]", "{}").unwrap();
        assert!(db.insert_trial(1, c, &record(1)).unwrap());
        drop(db);
        let version: i64 = Connection::open(&old)
            .unwrap()
            .query_row("PRAGMA user_version", [], |r| r.get(0))
            .unwrap();
        assert_eq!(version, SCHEMA_VERSION);
        assert_eq!(stored(&old), vec![blank, record(1)]);
        let _ = std::fs::remove_file(&old);
    }

    #[test]
    fn series_keep_their_corners() {
        let s = [
            (0.0, 0.25),
            (1.004, 0.25),
            (2.0, 0.5),
            (3.0, 0.5),
            (4.0, 0.5),
        ];
        assert_eq!(
            compact_series(&s),
            vec![(0.0, 0.25), (2.0, 0.5), (4.0, 0.5)]
        );
        assert_eq!(compact_series(&[]), vec![]);
        assert_eq!(compact_series(&[(0.0, 1.0 / 3.0)]), vec![(0.0, 0.333333)]);
        assert_eq!(
            serde_json::to_string(&compact_series(&[(0.07, 0.1), (1.234567, 7.0 / 24.0)])).unwrap(),
            "[[0.07,0.1],[1.23,0.291667]]"
        );
        // the step function is unchanged at every time
        let c = compact_series(&s);
        for t in [0.0, 0.5, 1.5, 2.0, 2.5, 3.5, 10.0] {
            assert_eq!(
                crate::report::share_at(&s, t),
                crate::report::share_at(&c, t),
                "{t}"
            );
        }
    }
}
