//! `corral report`: Markdown tables shaped like paper 002's Fig. 9, Fig. 10, Fig. 11 and the
//! benchmark-scene table, with the published numbers in adjacent columns, and plots (SVG and
//! PNG) of success, actions, pushes, planning time per action, the Fig. 9 parameter curves
//! and Fig. 14 (bottom): the share of objects at their goals over execution time.
//!
//! Means and standard deviations are over successful trials (the paper's protocol, Sec.
//! VIII); success rates are over all trials, crashes included.

use crate::db::{Experiment, ResultsDb, TrialRecord};
use crate::paper::{self, Published};
use crate::suite::{FIG10_TASKS, FIG11_TASKS, FIG9_P_ASTAR, FIG9_S_MAX};
use crate::BenchError;
use corral_viz::chart::{BarChart, BarSeries, Chart, LineChart, Series};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// Mean and sample standard deviation of some values.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MeanStd {
    /// Mean (0 when `n` = 0).
    pub mean: f64,
    /// Sample standard deviation (0 when `n` < 2).
    pub std: f64,
    /// Number of values.
    pub n: usize,
}

impl MeanStd {
    /// Of the finite values in `v`.
    pub fn of(v: impl IntoIterator<Item = f64>) -> Self {
        let v: Vec<f64> = v.into_iter().filter(|x| x.is_finite()).collect();
        let n = v.len();
        if n == 0 {
            return Self::default();
        }
        let mean = v.iter().sum::<f64>() / n as f64;
        let std = if n > 1 {
            (v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1) as f64).sqrt()
        } else {
            0.0
        };
        Self { mean, std, n }
    }

    /// `mean ± std` with `digits` decimals, or `–` without values.
    pub fn show(&self, digits: usize) -> String {
        if self.n == 0 {
            "–".into()
        } else {
            format!("{:.digits$} ± {:.digits$}", self.mean, self.std)
        }
    }
}

/// Statistics of one (suite, task, configuration) cell.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CellStats {
    /// Trials.
    pub trials: usize,
    /// Successful trials.
    pub successes: usize,
    /// Trials that panicked.
    pub crashes: usize,
    /// Trials that could not be set up.
    pub errors: usize,
    /// Trials stopped by their wall-clock limit.
    pub timeouts: usize,
    /// Object-centric actions (motions), successful trials.
    pub actions: MeanStd,
    /// Robot pushes, successful trials.
    pub pushes: MeanStd,
    /// Planning time per task (s), successful trials.
    pub planning_time_s: MeanStd,
    /// Planning time per action (s), successful trials.
    pub planning_time_per_action_s: MeanStd,
    /// Simulated execution time (s), successful trials.
    pub execution_time_s: MeanStd,
    /// Pusher travel (m), successful trials.
    pub travel_m: MeanStd,
    /// Objects at goal at the end / objects, all trials that ran.
    pub at_goal_share: MeanStd,
    /// Model gap per motion (m), all trials that ran.
    pub model_gap_m: MeanStd,
}

impl CellStats {
    /// Statistics of some trials.
    pub fn of(trials: &[&TrialRecord]) -> Self {
        let ok: Vec<&&TrialRecord> = trials.iter().filter(|t| t.success).collect();
        let pick =
            |f: &dyn Fn(&TrialRecord) -> Option<f64>| MeanStd::of(ok.iter().filter_map(|t| f(t)));
        Self {
            trials: trials.len(),
            successes: ok.len(),
            crashes: trials.iter().filter(|t| t.status == "crash").count(),
            errors: trials.iter().filter(|t| t.status == "error").count(),
            timeouts: trials.iter().filter(|t| t.status == "deadline").count(),
            actions: pick(&|t| t.actions.map(|v| v as f64)),
            pushes: pick(&|t| t.pushes.map(|v| v as f64)),
            planning_time_s: pick(&|t| t.planning_time_s),
            planning_time_per_action_s: pick(&|t| t.planning_time_per_action_s),
            execution_time_s: pick(&|t| t.execution_time_s),
            travel_m: pick(&|t| t.travel_m),
            at_goal_share: MeanStd::of(trials.iter().filter_map(|t| {
                Some(t.objects_at_goal? as f64 / t.objects.filter(|&n| n > 0)? as f64)
            })),
            model_gap_m: MeanStd::of(trials.iter().filter_map(|t| t.model_gap_m)),
        }
    }

    /// Success rate in %.
    pub fn success_pct(&self) -> f64 {
        if self.trials == 0 {
            0.0
        } else {
            100.0 * self.successes as f64 / self.trials as f64
        }
    }
}

/// (suite, task, config) → trials.
type Cells<'a> = BTreeMap<(String, String, String), Vec<&'a TrialRecord>>;

/// What [`write_report`] wrote.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReportSummary {
    /// Trials read.
    pub trials: usize,
    /// Cells (suite, task, configuration).
    pub cells: usize,
    /// Files written, relative to the output directory.
    pub files: Vec<String>,
}

fn pct(s: &CellStats) -> String {
    format!("{:.0} %", s.success_pct())
}

fn short(task: &str) -> String {
    task.rsplit('/').next().unwrap_or(task).to_string()
}

fn slug(s: &str) -> String {
    let mut out = String::new();
    for c in s.chars() {
        if c.is_ascii_alphanumeric() || c == '.' {
            out.push(c.to_ascii_lowercase());
        } else if !out.ends_with('-') {
            out.push('-');
        }
    }
    out.trim_matches('-').to_string()
}

fn published(p: Option<Published>, digits: usize) -> String {
    match p {
        Some(Published::MeanStd(m, s)) => format!("{m:.digits$} ± {s:.digits$}"),
        Some(other) => other.to_string(),
        None => "–".into(),
    }
}

/// The configurations of the cells of `tasks`, each with the suite it came from (labelled
/// `config [suite]` when the suite is not `preferred`).
fn columns(cells: &Cells, tasks: &[&str], preferred: &str) -> Vec<(String, String, String)> {
    let mut cols: Vec<(String, String, String)> = Vec::new();
    for (suite, task, config) in cells.keys() {
        if tasks.contains(&task.as_str()) {
            let label = if suite == preferred {
                config.clone()
            } else {
                format!("{config} [{suite}]")
            };
            let key = (suite.clone(), config.clone(), label);
            if !cols.contains(&key) {
                cols.push(key);
            }
        }
    }
    cols
}

fn cell<'a>(
    cells: &'a Cells,
    suite: &str,
    task: &str,
    config: &str,
) -> Option<&'a Vec<&'a TrialRecord>> {
    cells.get(&(suite.to_string(), task.to_string(), config.to_string()))
}

/// Whether every trial of a cell ended because the planner does not support the task.
fn unsupported(v: &[&TrialRecord]) -> bool {
    !v.is_empty()
        && v.iter()
            .all(|t| t.status == "planner-error" || t.status == "unsupported-task")
}

/// The header of a table with leading columns, the paper's methods, then corral's columns.
fn paper_header(
    md: &mut String,
    lead: &[&str],
    methods: &[&str],
    cols: &[(String, String, String)],
) {
    let mut head = String::from("|");
    let mut rule = String::from("|");
    for l in lead {
        let _ = write!(head, " {l} |");
        rule.push_str(" --- |");
    }
    for m in methods {
        let _ = write!(head, " {m} (paper) |");
        rule.push_str(" --- |");
    }
    for (_, _, label) in cols {
        let _ = write!(head, " corral `{label}` |");
        rule.push_str(" --- |");
    }
    let _ = writeln!(md, "{head}\n{rule}");
}

fn fig10(cells: &Cells, md: &mut String) {
    let cols = columns(cells, &FIG10_TASKS, "ocp-paper");
    if cols.is_empty() {
        return;
    }
    let _ = writeln!(
        md,
        "## Fig. 10: sorting without goal regions\n\nSuccess rate and number of actions \
         (mean ± std over successful trials). Paper columns from paper 002 Fig. 10; corral \
         columns from this database, closed loop in Γ, planning budget 60 s (N = 20) / 300 s \
         (N = 30). Actions are object-centric motions for OCP, robot pushes for the others.\n"
    );
    paper_header(md, &["scene", "trials"], &paper::METHODS_FIG10, &cols);
    for task in FIG10_TASKS {
        let scene = short(task).replace("sort-nogoal-", "");
        let n = cols
            .iter()
            .filter_map(|(s, c, _)| cell(cells, s, task, c).map(|v| v.len()))
            .max()
            .unwrap_or(0);
        let mut row = format!("| {scene} | {n} |");
        for m in paper::METHODS_FIG10 {
            let p = paper::result(task, m);
            let _ = write!(
                row,
                " {} · {} |",
                p.and_then(|p| p.success_pct)
                    .map(|v| format!("{v:.0} %"))
                    .unwrap_or("–".into()),
                published(p.and_then(|p| p.actions), 1)
            );
        }
        for (s, c, _) in &cols {
            match cell(cells, s, task, c) {
                Some(v) if unsupported(v) => row.push_str(" unsupported |"),
                Some(v) => {
                    let st = CellStats::of(v);
                    let _ = write!(row, " {} · {} |", pct(&st), st.actions.show(1));
                }
                None => row.push_str(" – |"),
            }
        }
        let _ = writeln!(md, "{row}");
    }
    // planning time per action, which Sec. VII-C quotes for OCP (0.5 s) and MCTS (2.16 s)
    let _ = writeln!(
        md,
        "\nPlanning time per action (s, successful trials); the paper quotes {} s for OCP \
         (single thread) and {} s for MCTS (8 threads) on these scenes (Sec. VII-C).\n",
        paper::OCP_TIME_PER_ACTION_FIG10_S,
        paper::MCTS_TIME_PER_ACTION_S
    );
    let mut head = String::from("| scene |");
    let mut rule = String::from("| --- |");
    for (_, _, label) in &cols {
        let _ = write!(head, " `{label}` s/action | `{label}` pushes |");
        rule.push_str(" --- | --- |");
    }
    let _ = writeln!(md, "{head}\n{rule}");
    for task in FIG10_TASKS {
        let mut row = format!("| {} |", short(task).replace("sort-nogoal-", ""));
        for (s, c, _) in &cols {
            match cell(cells, s, task, c) {
                Some(v) => {
                    let st = CellStats::of(v);
                    let _ = write!(
                        row,
                        " {} | {} |",
                        st.planning_time_per_action_s.show(3),
                        st.pushes.show(1)
                    );
                }
                None => row.push_str(" – | – |"),
            }
        }
        let _ = writeln!(md, "{row}");
    }
    md.push('\n');
}

/// A Fig. 11 table row: metric name, how to show the paper's value and corral's.
type MetricRow = (
    &'static str,
    Box<dyn Fn(&paper::PaperResult) -> String>,
    Box<dyn Fn(&CellStats) -> String>,
);

/// A per-task (value, error bar) of a bar chart.
type BarValue<'a> = &'a dyn Fn(&str) -> Option<(f64, f64)>;

fn fig11(cells: &Cells, md: &mut String) {
    let cols = columns(cells, &FIG11_TASKS, "ocp-paper");
    if cols.is_empty() {
        return;
    }
    let _ = writeln!(
        md,
        "## Fig. 11: singulate, separate, sorting with goal regions\n\nPaper columns from \
         paper 002 Fig. 11 (ILS's times are the paper's rough lower bounds); corral columns \
         from this database, closed loop in Γ with the paper's budgets (20 s, 20 s, 30 s, \
         600 s), `open-loop` configurations judged in the planner's own model. Planning time \
         is per task; means over successful trials. Actions are object-centric motions for \
         OCP, robot pushes for the robot-centric planners; pushes counts robot pushes for \
         all.\n"
    );
    paper_header(md, &["task", "metric"], &paper::METHODS_FIG11, &cols);
    for task in FIG11_TASKS {
        let stats: Vec<Option<CellStats>> = cols
            .iter()
            .map(|(s, c, _)| cell(cells, s, task, c).map(|v| CellStats::of(v)))
            .collect();
        let rows: [MetricRow; 5] = [
            (
                "success rate",
                Box::new(|p| {
                    p.success_pct
                        .map(|v| format!("{v:.0} %"))
                        .unwrap_or("–".into())
                }),
                Box::new(|s| format!("{} ({}/{})", pct(s), s.successes, s.trials)),
            ),
            (
                "planning time (s)",
                Box::new(|p| published(p.planning_time_s, 1)),
                Box::new(|s| s.planning_time_s.show(2)),
            ),
            (
                "num. actions",
                Box::new(|p| published(p.actions, 1)),
                Box::new(|s| s.actions.show(1)),
            ),
            (
                "planning time per action (s)",
                Box::new(|_| "–".into()),
                Box::new(|s| s.planning_time_per_action_s.show(3)),
            ),
            (
                "pushes",
                Box::new(|_| "–".into()),
                Box::new(|s| s.pushes.show(1)),
            ),
        ];
        for (k, (metric, paper_fmt, ours_fmt)) in rows.iter().enumerate() {
            let name = if k == 0 { short(task) } else { String::new() };
            let mut row = format!("| {name} | {metric} |");
            for m in paper::METHODS_FIG11 {
                let v = paper::result(task, m).map(paper_fmt).unwrap_or("–".into());
                let _ = write!(row, " {v} |");
            }
            for s in &stats {
                let v = s.as_ref().map(ours_fmt).unwrap_or("–".into());
                let _ = write!(row, " {v} |");
            }
            let _ = writeln!(md, "{row}");
        }
    }
    md.push('\n');
}

/// (s_max, p_astar) of a parameter-study configuration name such as `ocp s_max=20 p_astar=0`.
pub fn fig9_point(config: &str) -> Option<(u32, f64)> {
    let mut s = None;
    let mut p = None;
    for tok in config.split_whitespace() {
        if let Some(v) = tok.strip_prefix("s_max=") {
            s = v.parse().ok();
        } else if let Some(v) = tok.strip_prefix("p_astar=") {
            p = v.parse().ok();
        } else if tok != "ocp" {
            return None;
        }
    }
    Some((s?, p?))
}

type Fig9 = BTreeMap<(u32, u64), CellStats>;

fn fig9_cells(cells: &Cells) -> Fig9 {
    let mut out = Fig9::new();
    for ((_, task, config), v) in cells {
        if task != "ocp/params-32" {
            continue;
        }
        if let Some((s, p)) = fig9_point(config) {
            out.insert((s, p.to_bits()), CellStats::of(v));
        }
    }
    out
}

fn fig9(cells: &Cells, md: &mut String) -> Fig9 {
    let f = fig9_cells(cells);
    if f.is_empty() {
        return f;
    }
    let _ = writeln!(
        md,
        "## Fig. 9: parameter study (S_max × p_A*)\n\nocp/params-32, every trial from the same \
         arrangement, closed loop in Γ. Each cell: actions (mean ± std over successful \
         trials) / planning time per action (s) / success. The paper gives these only as \
         curves (Fig. 9): actions fall and time per action rises with S_max and with p_A*.\n"
    );
    let mut head = String::from("| S_max \\ p_A* |");
    let mut rule = String::from("| --- |");
    for p in FIG9_P_ASTAR {
        let _ = write!(head, " {p} |");
        rule.push_str(" --- |");
    }
    let _ = writeln!(md, "{head}\n{rule}");
    for s in FIG9_S_MAX {
        let mut row = format!("| {s} |");
        for p in FIG9_P_ASTAR {
            match f.get(&(s, p.to_bits())) {
                Some(st) => {
                    let _ = write!(
                        row,
                        " {} / {} s / {} ({}) |",
                        st.actions.show(1),
                        if st.planning_time_per_action_s.n > 0 {
                            format!("{:.3}", st.planning_time_per_action_s.mean)
                        } else {
                            "–".into()
                        },
                        pct(st),
                        st.trials
                    );
                }
                None => row.push_str(" – |"),
            }
        }
        let _ = writeln!(md, "{row}");
    }
    md.push('\n');
    f
}

fn scenes(cells: &Cells, md: &mut String, packing: &dyn Fn(&str) -> Option<f64>) {
    let tasks: Vec<&str> = paper::SCENES_TEXT.iter().map(|s| s.0).collect();
    let cols = columns(cells, &tasks, "benchmark-scenes");
    if cols.is_empty() {
        return;
    }
    let _ = writeln!(
        md,
        "## Benchmark scenes I–V (Sec. VIII)\n\nSuccess within the execution-time budget \
         (10, 10, 30, 10, 15 min); planning time, execution time, actions and planning time \
         per action averaged over successful trials. The paper's metrics for these scenes \
         are only in its figures; its text states what is quoted in the last column.\n"
    );
    let _ = writeln!(
        md,
        "| scene | config | packing factor (paper / task) | trials | success | planning time (s) | execution time (s) | actions | pushes | planning time per action (s) | paper (text) |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
    );
    for (task, pct_text, note) in paper::SCENES_TEXT {
        for (s, c, label) in &cols {
            let Some(v) = cell(cells, s, task, c) else {
                continue;
            };
            let st = CellStats::of(v);
            let stated = paper::PACKING_FACTORS
                .iter()
                .find(|p| p.0 == task)
                .map(|p| p.1);
            let pf = format!(
                "{} / {}",
                stated.map(|v| v.to_string()).unwrap_or("–".into()),
                packing(task)
                    .map(|v| format!("{v:.3}"))
                    .unwrap_or("–".into())
            );
            let paper_col = match pct_text {
                Some(p) => format!("{p:.0} %: {note}"),
                None => note.to_string(),
            };
            let _ = writeln!(
                md,
                "| {} | `{label}` | {pf} | {} | {} | {} | {} | {} | {} | {} | {paper_col} |",
                short(task),
                st.trials,
                pct(&st),
                st.planning_time_s.show(2),
                st.execution_time_s.show(0),
                st.actions.show(1),
                st.pushes.show(1),
                st.planning_time_per_action_s.show(3),
            );
        }
    }
    md.push('\n');
}

fn all_cells(cells: &Cells, md: &mut String) {
    let _ = writeln!(
        md,
        "## All cells\n\n| suite | task | config | trials | success | actions | pushes | planning time (s) | per action (s) | execution time (s) | travel (m) | objects at goal | model gap (mm) | crashes / errors / time limit |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
    );
    for ((suite, task, config), v) in cells {
        let st = CellStats::of(v);
        let _ = writeln!(
            md,
            "| {suite} | {task} | `{config}` | {} | {} | {} | {} | {} | {} | {} | {} | {:.0} % | {:.1} | {} / {} / {} |",
            st.trials,
            pct(&st),
            st.actions.show(1),
            st.pushes.show(1),
            st.planning_time_s.show(2),
            st.planning_time_per_action_s.show(3),
            st.execution_time_s.show(0),
            st.travel_m.show(2),
            100.0 * st.at_goal_share.mean,
            1000.0 * st.model_gap_m.mean,
            st.crashes,
            st.errors,
            st.timeouts
        );
    }
    md.push('\n');
}

fn failures(cells: &Cells, md: &mut String) {
    let bad: Vec<&&TrialRecord> = cells
        .values()
        .flatten()
        .filter(|t| t.status == "crash" || t.status == "error")
        .collect();
    if bad.is_empty() {
        return;
    }
    let _ = writeln!(
        md,
        "## Crashes and errors\n\nRerun one alone with the command shown.\n"
    );
    for t in bad {
        let _ = writeln!(
            md,
            "- {} `{}` {} trial {} (seed {}): {} — `corral bench --suite {} --tasks {} --planners '{}' --trial {} --db rerun.sqlite`",
            t.suite,
            t.config,
            t.task,
            t.trial,
            t.seed,
            t.crash_message.as_deref().unwrap_or("").lines().next().unwrap_or(""),
            t.suite,
            t.task,
            t.config,
            t.trial
        );
    }
    md.push('\n');
}

/// Share of objects at goal at time `t` of a trial's series (a step function; after the
/// series ends it holds its last value).
pub fn share_at(series: &[(f64, f64)], t: f64) -> Option<f64> {
    let mut v = series.first()?.1;
    for &(ts, s) in series {
        if ts <= t {
            v = s;
        } else {
            break;
        }
    }
    Some(v)
}

/// A step function's corner points (minutes, %) for drawing: the share changes at a
/// motion's end and holds until the next.
fn steps(series: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(2 * series.len());
    for (k, &(t, s)) in series.iter().enumerate() {
        if k > 0 {
            out.push((t / 60.0, 100.0 * series[k - 1].1));
        }
        out.push((t / 60.0, 100.0 * s));
    }
    out
}

fn write_chart(
    chart: &Chart,
    out: &Path,
    stem: &str,
    md: &mut String,
    files: &mut Vec<String>,
) -> Result<(), BenchError> {
    chart
        .write_files(out, stem, 900, 520)
        .map_err(|e| BenchError::Report {
            path: out.join(format!("{stem}.svg")),
            message: e.to_string(),
        })?;
    let _ = writeln!(md, "![{stem}]({stem}.svg)\n");
    files.push(format!("{stem}.svg"));
    files.push(format!("{stem}.png"));
    Ok(())
}

fn suite_charts(
    suite: &str,
    cells: &Cells,
    out: &Path,
    md: &mut String,
    files: &mut Vec<String>,
) -> Result<(), BenchError> {
    let mut tasks: Vec<String> = Vec::new();
    let mut configs: Vec<String> = Vec::new();
    for (s, t, c) in cells.keys() {
        if s == suite {
            if !tasks.contains(t) {
                tasks.push(t.clone());
            }
            if !configs.contains(c) {
                configs.push(c.clone());
            }
        }
    }
    // a built-in suite's tasks in its own order (the paper's), others alphabetically
    if let Ok(b) = crate::suite::builtin(suite) {
        let pos = |t: &String| {
            b.tasks
                .iter()
                .position(|st| &st.task == t)
                .unwrap_or(usize::MAX)
        };
        tasks.sort_by_key(|t| (pos(t), t.clone()));
    }
    // the parameter study has its own curves; 25 bars per task would be unreadable
    if tasks.is_empty() || configs.len() > 8 {
        return Ok(());
    }
    let stats = |t: &str, c: &str| cell(cells, suite, t, c).map(|v| CellStats::of(v));
    // short enough that the chart does not elide the distinguishing part
    let categories: Vec<String> = tasks
        .iter()
        .map(|t| short(t).replace("sort-nogoal-", "nogoal-"))
        .collect();
    let bars = |title: &str,
                y: &str,
                f: &dyn Fn(&CellStats) -> Option<(f64, f64)>,
                with_paper: Option<BarValue>| {
        let mut series: Vec<BarSeries> = configs
            .iter()
            .map(|c| BarSeries {
                label: format!("corral {c}"),
                color: None,
                values: tasks
                    .iter()
                    .map(|t| stats(t, c).as_ref().and_then(f))
                    .collect(),
            })
            .collect();
        if let Some(p) = with_paper {
            let values: Vec<Option<(f64, f64)>> = tasks.iter().map(|t| p(t)).collect();
            if values.iter().any(Option::is_some) {
                series.push(BarSeries {
                    label: "OCP (paper)".into(),
                    color: Some("#7f7f7f".into()),
                    values,
                });
            }
        }
        Chart::Bar(BarChart {
            title: format!("{suite}: {title}"),
            y_label: y.into(),
            categories: categories.clone(),
            series,
            y_range: None,
        })
    };
    let paper_success = |t: &str| {
        paper::result(t, "OCP")
            .and_then(|p| p.success_pct)
            .map(|v| (v, 0.0))
    };
    let paper_actions = |t: &str| match paper::result(t, "OCP").and_then(|p| p.actions) {
        Some(Published::MeanStd(m, s)) => Some((m, s)),
        _ => None,
    };
    let _ = writeln!(md, "### Plots: {suite}\n");
    let mean_std = |m: &MeanStd| (m.n > 0).then_some((m.mean, m.std));
    write_chart(
        &bars(
            "success rate",
            "success (%)",
            &|s| Some((s.success_pct(), 0.0)),
            Some(&paper_success),
        ),
        out,
        &format!("{}-success", slug(suite)),
        md,
        files,
    )?;
    write_chart(
        &bars(
            "actions (OCP: motions, others: pushes), mean +/- std",
            "actions",
            &|s| mean_std(&s.actions),
            Some(&paper_actions),
        ),
        out,
        &format!("{}-actions", slug(suite)),
        md,
        files,
    )?;
    write_chart(
        &bars(
            "robot pushes, mean +/- std of successes",
            "pushes",
            &|s| mean_std(&s.pushes),
            None,
        ),
        out,
        &format!("{}-pushes", slug(suite)),
        md,
        files,
    )?;
    write_chart(
        &bars(
            "planning time per action, mean +/- std",
            "s per action",
            &|s| mean_std(&s.planning_time_per_action_s),
            None,
        ),
        out,
        &format!("{}-planning-per-action", slug(suite)),
        md,
        files,
    )?;
    // Fig. 14 (bottom): share of objects at goal over execution time, per task and config
    for t in &tasks {
        for c in &configs {
            let Some(v) = cell(cells, suite, t, c) else {
                continue;
            };
            // open-loop trials have no robot time to plot against
            if v.iter().all(|r| r.execution_time_s.is_none()) {
                continue;
            }
            let end = v
                .iter()
                .filter_map(|r| r.at_goal_series.last().map(|p| p.0))
                .fold(0.0f64, f64::max);
            if end <= 0.0 {
                continue;
            }
            let mut series: Vec<Series> = v
                .iter()
                .filter(|r| !r.at_goal_series.is_empty())
                .map(|r| Series {
                    label: format!("trial {}", r.trial),
                    color: Some("#1f77b4".into()),
                    points: steps(&r.at_goal_series),
                    band: Vec::new(),
                    faint: true,
                    markers: false,
                })
                .collect();
            let grid: Vec<f64> = (0..=200).map(|k| end * k as f64 / 200.0).collect();
            let mean: Vec<(f64, f64)> = grid
                .iter()
                .map(|&tt| {
                    let vals: Vec<f64> = v
                        .iter()
                        .filter_map(|r| share_at(&r.at_goal_series, tt))
                        .collect();
                    (
                        tt / 60.0,
                        100.0 * vals.iter().sum::<f64>() / vals.len().max(1) as f64,
                    )
                })
                .collect();
            series.push(Series {
                label: format!("mean of {} trials (faint: each trial)", v.len()),
                color: Some("#1f77b4".into()),
                points: mean,
                band: Vec::new(),
                faint: false,
                markers: false,
            });
            write_chart(
                &Chart::Line(LineChart {
                    title: format!("{}: objects at goal over execution time ({c})", short(t)),
                    x_label: "execution time (min)".into(),
                    y_label: "objects at goal (%)".into(),
                    series,
                    x_range: Some((0.0, end / 60.0)),
                    y_range: Some((0.0, 100.0)),
                    log_y: false,
                }),
                out,
                &format!("at-goal-{}-{}-{}", slug(suite), slug(&short(t)), slug(c)),
                md,
                files,
            )?;
        }
    }
    Ok(())
}

fn fig9_charts(
    f: &Fig9,
    out: &Path,
    md: &mut String,
    files: &mut Vec<String>,
) -> Result<(), BenchError> {
    if f.is_empty() {
        return Ok(());
    }
    let _ = writeln!(md, "### Plots: Fig. 9\n");
    let curves = |metric: &dyn Fn(&CellStats) -> MeanStd, band_scale: f64| -> Vec<Series> {
        FIG9_S_MAX
            .iter()
            .map(|&s| {
                let pts: Vec<(f64, MeanStd)> = FIG9_P_ASTAR
                    .iter()
                    .filter_map(|&p| f.get(&(s, p.to_bits())).map(|st| (p, metric(st))))
                    .filter(|(_, m)| m.n > 0)
                    .collect();
                Series {
                    label: format!("S_max = {s}"),
                    color: None,
                    points: pts.iter().map(|(p, m)| (*p, m.mean)).collect(),
                    band: pts
                        .iter()
                        .map(|(p, m)| {
                            (*p, m.mean - band_scale * m.std, m.mean + band_scale * m.std)
                        })
                        .collect(),
                    faint: false,
                    markers: true,
                }
            })
            .filter(|s| !s.points.is_empty())
            .collect()
    };
    write_chart(
        &Chart::Line(LineChart {
            title: "Fig. 9 (top): actions to complete ocp/params-32 (band: +/- 1/4 std)".into(),
            x_label: "p_A*".into(),
            y_label: "actions".into(),
            series: curves(&|s| s.actions, 0.25),
            x_range: Some((0.0, 1.0)),
            y_range: None,
            log_y: false,
        }),
        out,
        "fig9-actions",
        md,
        files,
    )?;
    write_chart(
        &Chart::Line(LineChart {
            title: "Fig. 9 (bottom): planning time per action (band: +/- 1 std, log scale)".into(),
            x_label: "p_A*".into(),
            y_label: "s per action".into(),
            series: curves(&|s| s.planning_time_per_action_s, 1.0),
            x_range: Some((0.0, 1.0)),
            y_range: None,
            // S_max spans 25×: on a linear axis the small trees are a flat line at zero
            log_y: true,
        }),
        out,
        "fig9-time-per-action",
        md,
        files,
    )
}

fn experiments_table(exps: &[Experiment], trials: &[(i64, i64, TrialRecord)], md: &mut String) {
    let _ = writeln!(
        md,
        "## Experiments\n\n| id | suite | version | commit | host | CPU | threads | date (UTC) | trials | parameters |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
    );
    for e in exps {
        let n = trials.iter().filter(|(id, _, _)| *id == e.id).count();
        let _ = writeln!(
            md,
            "| {} | {} | {} | `{}` | {} | {} | {} | {} | {n} | `{}` |",
            e.id,
            e.suite,
            e.version,
            short_commit(&e.git_commit),
            e.host,
            e.cpu,
            e.threads,
            e.date,
            e.parameters.replace('|', "\\|")
        );
    }
    md.push('\n');
}

/// The first 12 hex digits of a commit, keeping a `-dirty` suffix.
fn short_commit(c: &str) -> String {
    let (hash, dirty) = match c.strip_suffix("-dirty") {
        Some(h) => (h, "-dirty"),
        None => (c, ""),
    };
    format!("{}{dirty}", hash.chars().take(12).collect::<String>())
}

/// Packing factor of a task ([`corral_core::task::Task::packing_factor`]).
pub fn packing_factor(task: &str) -> Option<f64> {
    corral_core::task::Task::load(task, None)
        .ok()
        .map(|t| t.packing_factor())
}

/// Writes `report.md` and the plots into `out` (created if needed).
pub fn write_report(db: &ResultsDb, out: &Path) -> Result<ReportSummary, BenchError> {
    std::fs::create_dir_all(out).map_err(|e| BenchError::Report {
        path: out.to_path_buf(),
        message: e.to_string(),
    })?;
    let trials = db.trials()?;
    let exps = db.experiments()?;
    let mut cells: Cells = BTreeMap::new();
    for (_, _, t) in &trials {
        cells
            .entry((t.suite.clone(), t.task.clone(), t.config.clone()))
            .or_default()
            .push(t);
    }
    let mut md = String::new();
    let mut files = Vec::new();
    let _ = writeln!(
        md,
        "# corral benchmark report\n\nGenerated by `corral report {} --out {}` from {} trials \
         in {} cells. Means ± sample standard deviations are over successful trials; \
         success rates over all trials. Every corral number is from a run in this database; \
         the columns marked (paper) are transcribed from paper 002.\n",
        db.path().display(),
        out.display(),
        trials.len(),
        cells.len()
    );
    experiments_table(&exps, &trials, &mut md);
    fig10(&cells, &mut md);
    fig11(&cells, &mut md);
    let f9 = fig9(&cells, &mut md);
    scenes(&cells, &mut md, &packing_factor);
    all_cells(&cells, &mut md);
    failures(&cells, &mut md);
    let _ = writeln!(md, "## Plots\n");
    let mut suites: Vec<String> = cells.keys().map(|k| k.0.clone()).collect();
    suites.dedup();
    for s in &suites {
        suite_charts(s, &cells, out, &mut md, &mut files)?;
    }
    fig9_charts(&f9, out, &mut md, &mut files)?;
    let path = out.join("report.md");
    std::fs::write(&path, &md).map_err(|e| BenchError::Report {
        path: path.clone(),
        message: e.to_string(),
    })?;
    files.insert(0, "report.md".into());
    Ok(ReportSummary {
        trials: trials.len(),
        cells: cells.len(),
        files,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_and_sample_std() {
        let m = MeanStd::of([1.0, 2.0, 3.0, f64::NAN]);
        assert_eq!(m.n, 3);
        assert!((m.mean - 2.0).abs() < 1e-12 && (m.std - 1.0).abs() < 1e-12);
        assert_eq!(MeanStd::of([]).show(1), "–");
        assert_eq!(MeanStd::of([4.0]).show(1), "4.0 ± 0.0");
    }

    #[test]
    fn step_function_of_a_series() {
        let s = [(0.0, 0.1), (10.0, 0.5), (20.0, 1.0)];
        assert_eq!(share_at(&s, 0.0), Some(0.1));
        assert_eq!(share_at(&s, 9.9), Some(0.1));
        assert_eq!(share_at(&s, 10.0), Some(0.5));
        assert_eq!(share_at(&s, 1e9), Some(1.0));
        assert_eq!(share_at(&[], 1.0), None);
    }

    #[test]
    fn parameter_study_names() {
        assert_eq!(fig9_point("ocp s_max=20 p_astar=0"), Some((20, 0.0)));
        assert_eq!(fig9_point("ocp s_max=500 p_astar=0.8"), Some((500, 0.8)));
        assert_eq!(fig9_point("ocp"), None);
        assert_eq!(fig9_point("ocp s_max=20 p_astar=0 sigma=1"), None);
    }

    #[test]
    fn slugs() {
        assert_eq!(slug("ocp s_max=20 p_astar=0.5"), "ocp-s-max-20-p-astar-0.5");
        assert_eq!(slug("ocp/sort-goals-24"), "ocp-sort-goals-24");
    }
}
