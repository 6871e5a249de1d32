//! `corral report`: Markdown tables shaped like paper 002's Fig. 9, Fig. 10, Fig. 11 and the
//! benchmark-scene table, with the published numbers in adjacent columns, and plots (SVG and
//! PNG) of success, actions, pushes, planning time per action, the Fig. 9 parameter curves
//! and Fig. 14 (bottom): the share of objects at their goals over execution time. For the
//! `nrs/…` tasks, the "Paper 000 (NRS)" section: Fig. 5 (end-effector travel over the number
//! of objects, per task family), success in Γ and in the model, Table I (placement by
//! position and rotation, beside the paper's), Fig. 6 (execution time) and planning time.
//!
//! Means and standard deviations are over successful trials (the paper's protocol, Sec.
//! VIII); success rates are over all trials, crashes included.

use crate::db::{Experiment, ResultsDb, TrialRecord};
use crate::paper::{self, Published};
use crate::suite::{
    nrs_task, FIG10_TASKS, FIG11_TASKS, FIG9_P_ASTAR, FIG9_S_MAX, NRS_FAMILIES,
    NRS_INSIDE_BOX_SIZES, NRS_PLANNERS,
};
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

// ---------------------------------------------------------------------------------------
// Paper 000 (NRS): Fig. 5, success rates, Table I, Fig. 6, planning time

/// The median of values sorted ascending (the mean of the middle two for an even count);
/// `None` for none.
fn median_of_sorted(v: &[f64]) -> Option<f64> {
    let k = v.len();
    match k {
        0 => None,
        _ if k % 2 == 1 => Some(v[k / 2]),
        _ => Some(0.5 * (v[k / 2 - 1] + v[k / 2])),
    }
}

/// (family, number of objects) of a paper 000 task name: `nrs/open-space-12` →
/// `("open-space", 12)`; `None` for other tasks.
pub fn nrs_point(task: &str) -> Option<(&'static str, u32)> {
    let rest = task.strip_prefix("nrs/")?;
    let (family, n) = rest.rsplit_once('-')?;
    let family = NRS_FAMILIES.iter().find(|f| f.0 == family)?.0;
    Some((family, n.parse().ok()?))
}

/// Paper 000's metrics of one cell.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct NrsStats {
    /// The usual statistics (travel, execution and planning time over successful trials).
    pub cell: CellStats,
    /// Pusher travel while pushing (m), successful trials.
    pub push_travel_m: MeanStd,
    /// Transit above the table (m), successful trials.
    pub transit_m: MeanStd,
    /// Trials whose first plan reached the goal in the planner's model.
    pub model_successes: usize,
    /// Trials that recorded model success (closed loop, schema 2).
    pub model_trials: usize,
    /// Share of objects within 1 cm and 10° (%), every trial with goal poses.
    pub placed_sim_pct: MeanStd,
    /// Share of objects within 2 cm (%), every trial with goal poses.
    pub position_pct: MeanStd,
    /// Share of objects within 15° (%), every trial with goal poses.
    pub rotation_pct: MeanStd,
    /// Trials that recorded the execution world's contact counts (closed loop, schema 3).
    pub contact_trials: usize,
    /// Of those, the trials with at least one squeeze (two objects pressed deeper than
    /// `corral_sim::SQUEEZE_DEPTH` into each other).
    pub squeezed: usize,
    /// Of the squeezed trials, the successful ones.
    pub squeezed_successes: usize,
    /// Motions the contact reflex stopped per trial, every trial with counts.
    pub jams: MeanStd,
    /// Each trial's strongest contact force of the pusher on the objects (N), ascending.
    pub peak_forces_n: Vec<f64>,
}

impl NrsStats {
    /// Of some trials.
    pub fn of(trials: &[&TrialRecord]) -> Self {
        let ok = || trials.iter().filter(|t| t.success);
        let share = |f: &dyn Fn(&TrialRecord) -> Option<u64>| {
            MeanStd::of(trials.iter().filter_map(|t| {
                let n = t.goal_pose_objects.filter(|&n| n > 0)?;
                Some(100.0 * f(t)? as f64 / n as f64)
            }))
        };
        Self {
            cell: CellStats::of(trials),
            push_travel_m: MeanStd::of(ok().filter_map(|t| t.push_travel_m)),
            transit_m: MeanStd::of(ok().filter_map(|t| t.transit_m)),
            model_successes: trials
                .iter()
                .filter(|t| t.model_success == Some(true))
                .count(),
            model_trials: trials.iter().filter(|t| t.model_success.is_some()).count(),
            placed_sim_pct: share(&|t| t.placed_1cm_10deg),
            position_pct: share(&|t| t.placed_position_2cm),
            rotation_pct: share(&|t| t.placed_rotation_15deg),
            contact_trials: trials.iter().filter(|t| t.squeezes.is_some()).count(),
            squeezed: trials.iter().filter(|t| t.squeezes > Some(0)).count(),
            squeezed_successes: ok().filter(|t| t.squeezes > Some(0)).count(),
            jams: MeanStd::of(trials.iter().filter_map(|t| t.jams.map(|j| j as f64))),
            peak_forces_n: {
                let mut f: Vec<f64> = trials.iter().filter_map(|t| t.peak_force_n).collect();
                f.sort_by(f64::total_cmp);
                f
            },
        }
    }

    /// Success in the model in %, if recorded.
    pub fn model_pct(&self) -> Option<f64> {
        (self.model_trials > 0)
            .then(|| 100.0 * self.model_successes as f64 / self.model_trials as f64)
    }
}

/// `mean % (± std)` as Table I prints it, or `–`.
fn pct_pm(m: &MeanStd) -> String {
    if m.n == 0 {
        "–".into()
    } else {
        format!("{:.1} % (± {:.1})", m.mean, m.std)
    }
}

/// `mean ± std (n = k)`, or `–`.
fn with_n(m: &MeanStd, digits: usize) -> String {
    if m.n == 0 {
        "–".into()
    } else {
        format!("{} (n = {})", m.show(digits), m.n)
    }
}

/// The paper 000 cells of a database: its columns (suite, configuration, label), planners
/// first in the paper's order, and the sizes of every family present.
struct NrsView<'a> {
    cells: &'a Cells<'a>,
    cols: Vec<(String, String, String)>,
    /// The planner of each column.
    planners: Vec<String>,
    families: Vec<(&'static str, Vec<u32>)>,
}

impl<'a> NrsView<'a> {
    fn new(cells: &'a Cells<'a>) -> Option<Self> {
        let tasks: Vec<&str> = cells
            .keys()
            .filter(|k| nrs_point(&k.1).is_some())
            .map(|k| k.1.as_str())
            .collect();
        let mut cols = columns(cells, &tasks, "nrs-paper");
        if cols.is_empty() {
            return None;
        }
        let planner_of = |suite: &str, config: &str| {
            cells
                .iter()
                .find(|(k, _)| k.0 == suite && k.2 == config && nrs_point(&k.1).is_some())
                .and_then(|(_, v)| v.first())
                .map(|t| t.planner.clone())
                .unwrap_or_default()
        };
        let rank = |p: &str| {
            NRS_PLANNERS
                .iter()
                .position(|q| *q == p)
                .unwrap_or(NRS_PLANNERS.len())
        };
        cols.sort_by_key(|(s, c, label)| {
            (rank(&planner_of(s, c)), s != "nrs-paper", label.clone())
        });
        let planners = cols.iter().map(|(s, c, _)| planner_of(s, c)).collect();
        let mut families = Vec::new();
        for (family, _) in NRS_FAMILIES {
            let mut sizes: Vec<u32> = tasks
                .iter()
                .filter_map(|t| nrs_point(t))
                .filter(|(f, _)| *f == family)
                .map(|(_, n)| n)
                .collect();
            sizes.sort_unstable();
            sizes.dedup();
            if !sizes.is_empty() {
                families.push((family, sizes));
            }
        }
        Some(Self {
            cells,
            cols,
            planners,
            families,
        })
    }

    fn trials(&self, col: usize, family: &str, n: u32) -> Option<&'a Vec<&'a TrialRecord>> {
        let (s, c, _) = &self.cols[col];
        cell(self.cells, s, &nrs_task(family, n), c)
    }

    fn stats(&self, col: usize, family: &str, n: u32) -> Option<NrsStats> {
        self.trials(col, family, n).map(|v| NrsStats::of(v))
    }

    /// A column's cell text, `–` without trials, `unsupported` when the planner refused.
    fn show(&self, col: usize, family: &str, n: u32, f: &dyn Fn(&NrsStats) -> String) -> String {
        match self.trials(col, family, n) {
            None => "–".into(),
            Some(v) if unsupported(v) => "unsupported".into(),
            Some(v) => f(&NrsStats::of(v)),
        }
    }

    /// Scene by scene: the median of `a`'s travel over `b`'s on the trials of (family, n)
    /// both solved on the same seed (the same scene, in a per-scene suite), and how many.
    fn paired_travel(&self, a: usize, b: usize, family: &str, n: u32) -> Option<(f64, usize)> {
        let (ta, tb) = (self.trials(a, family, n)?, self.trials(b, family, n)?);
        let mut ratios: Vec<f64> = ta
            .iter()
            .filter(|x| x.success && x.travel_m.is_some_and(|t| t > 0.0))
            .filter_map(|x| {
                tb.iter()
                    .find(|y| y.seed == x.seed && y.success)
                    .and_then(|y| Some(x.travel_m? / y.travel_m.filter(|t| *t > 0.0)?))
            })
            .collect();
        if ratios.is_empty() {
            return None;
        }
        ratios.sort_by(f64::total_cmp);
        Some((median_of_sorted(&ratios)?, ratios.len()))
    }

    /// The columns of a planner.
    fn of_planner(&self, planner: &str) -> Vec<usize> {
        (0..self.cols.len())
            .filter(|&k| self.planners[k] == planner)
            .collect()
    }

    /// A table with one row per (family, size) and one column per configuration.
    fn size_table(
        &self,
        md: &mut String,
        families: &[(&'static str, Vec<u32>)],
        what: &str,
        f: &dyn Fn(&NrsStats) -> String,
    ) {
        let mut head = String::from("| task | objects |");
        let mut rule = String::from("| --- | --- |");
        for (_, _, label) in &self.cols {
            let _ = write!(head, " `{label}` {what} |");
            rule.push_str(" --- |");
        }
        let _ = writeln!(md, "{head}\n{rule}");
        for (family, sizes) in families {
            for &n in sizes {
                let mut row = format!("| {family} | {n} |");
                for k in 0..self.cols.len() {
                    let _ = write!(row, " {} |", self.show(k, family, n, f));
                }
                let _ = writeln!(md, "{row}");
            }
        }
        md.push('\n');
    }

    /// A line chart over the number of objects, one line (± std band) per configuration.
    fn size_chart(
        &self,
        family: &str,
        sizes: &[u32],
        title: &str,
        y_label: &str,
        metric: &dyn Fn(&NrsStats) -> MeanStd,
    ) -> Chart {
        let series = (0..self.cols.len())
            .filter_map(|k| {
                let pts: Vec<(f64, MeanStd)> = sizes
                    .iter()
                    .filter_map(|&n| self.stats(k, family, n).map(|s| (n as f64, metric(&s))))
                    .filter(|(_, m)| m.n > 0)
                    .collect();
                (!pts.is_empty()).then(|| Series {
                    label: self.cols[k].2.clone(),
                    color: None,
                    points: pts.iter().map(|(x, m)| (*x, m.mean)).collect(),
                    band: pts
                        .iter()
                        .map(|(x, m)| (*x, m.mean - m.std, m.mean + m.std))
                        .collect(),
                    faint: false,
                    markers: true,
                })
            })
            .collect();
        Chart::Line(LineChart {
            title: title.into(),
            x_label: "number of objects".into(),
            y_label: y_label.into(),
            series,
            x_range: None,
            y_range: None,
            log_y: false,
        })
    }

    /// At how many sizes of `family` the mean of planner `a`'s first column is below `b`'s
    /// (sizes where both have successful trials): (below, compared).
    fn below(
        &self,
        family: &str,
        sizes: &[u32],
        a: &str,
        b: &str,
        metric: &dyn Fn(&NrsStats) -> MeanStd,
    ) -> Option<(usize, usize)> {
        let (&ka, &kb) = (self.of_planner(a).first()?, self.of_planner(b).first()?);
        let mut below = 0;
        let mut compared = 0;
        for &n in sizes {
            let (Some(x), Some(y)) = (self.stats(ka, family, n), self.stats(kb, family, n)) else {
                continue;
            };
            let (x, y) = (metric(&x), metric(&y));
            if x.n > 0 && y.n > 0 {
                compared += 1;
                below += (x.mean < y.mean) as usize;
            }
        }
        (compared > 0).then_some((below, compared))
    }
}

fn nrs_section(
    cells: &Cells,
    out: &Path,
    md: &mut String,
    files: &mut Vec<String>,
) -> Result<(), BenchError> {
    let Some(v) = NrsView::new(cells) else {
        return Ok(());
    };
    let _ = writeln!(
        md,
        "## Paper 000 (NRS)\n\nNested rearrangement search (Song and Boularias, paper 000 \
         Sec. V) on the `nrs/open-space-N`, `nrs/tabletop-N` and `nrs/inside-box-N` tasks of \
         this database (suite `nrs-paper`: a random scene per trial, the same for every \
         planner, 10 min planning limit), \
         closed loop in Γ unless a configuration says `open-loop`. Planners: `nrs` (NRS), \
         `mono-nrs` (one object per push), `plrs` (plRS [2] extended to pushing), `krrt` \
         (NRS with kinodynamic RRT [25] as PUSH). Means ± sample std over successful trials \
         unless stated; rates over all trials. Fig. 5 and Fig. 6 of the paper are plots \
         without numbers, so those tables have no paper columns.\n"
    );
    let travel = |s: &NrsStats| s.cell.travel_m;
    // Fig. 5
    let _ = writeln!(
        md,
        "### Fig. 5: end-effector travel\n\nPusher path length, pushes plus transits (m), \
         per planner and number of objects; `push / transit` splits the mean. The paper \
         (Sec. V-C): {}.\n",
        paper::nrs::FIG5_CLAIM
    );
    for (family, sizes) in &v.families {
        let _ = writeln!(md, "#### Fig. 5: {family}\n");
        let mut head = String::from("| objects |");
        let mut rule = String::from("| --- |");
        for (_, _, label) in &v.cols {
            let _ = write!(
                head,
                " `{label}` travel (m) | `{label}` push / transit (m) |"
            );
            rule.push_str(" --- | --- |");
        }
        let _ = writeln!(md, "{head}\n{rule}");
        for &n in sizes {
            let mut row = format!("| {n} |");
            for k in 0..v.cols.len() {
                let t = v.show(k, family, n, &|s| with_n(&s.cell.travel_m, 2));
                let split = v.show(k, family, n, &|s| {
                    if s.push_travel_m.n == 0 {
                        "–".into()
                    } else {
                        format!("{:.2} / {:.2}", s.push_travel_m.mean, s.transit_m.mean)
                    }
                });
                let _ = write!(row, " {t} | {split} |");
            }
            let _ = writeln!(md, "{row}");
        }
        md.push('\n');
        let checks: Vec<String> = ["mono-nrs", "plrs", "krrt"]
            .iter()
            .filter_map(|b| {
                v.below(family, sizes, "nrs", b, &travel)
                    .map(|(k, m)| format!("below `{b}`'s at {k} of {m} sizes"))
            })
            .collect();
        if !checks.is_empty() {
            let _ = writeln!(
                md,
                "corral: `nrs`'s mean travel is {}.\n",
                checks.join(", ")
            );
        }
        // the same scenes side by side: the ratio is free of the scene-to-scene spread
        let nrs_cols = v.of_planner("nrs");
        let others: Vec<(usize, &str)> = ["mono-nrs", "plrs", "krrt"]
            .iter()
            .flat_map(|b| v.of_planner(b).into_iter().map(move |k| (k, *b)))
            .collect();
        if let (Some(&a), false) = (nrs_cols.first(), others.is_empty()) {
            let rows: Vec<String> = sizes
                .iter()
                .map(|&n| {
                    let mut row = format!("| {n} |");
                    for &(b, _) in &others {
                        let cell = v
                            .paired_travel(a, b, family, n)
                            .map(|(r, k)| format!("{r:.2} (n = {k})"))
                            .unwrap_or_else(|| "–".into());
                        let _ = write!(row, " {cell} |");
                    }
                    row
                })
                .collect();
            let mut head = String::from("| objects |");
            let mut rule = String::from("| --- |");
            for &(b, _) in &others {
                let _ = write!(head, " `nrs` / `{}` |", v.cols[b].2);
                rule.push_str(" --- |");
            }
            let _ = writeln!(
                md,
                "Scene by scene (trials with the same seed that both planners solved): median \
                 ratio of `nrs`'s travel to the other planner's; below 1, NRS travelled less.\n\n\
                 {head}\n{rule}\n{}\n",
                rows.join("\n")
            );
        }
        write_chart(
            &v.size_chart(
                family,
                sizes,
                &format!("Fig. 5: end-effector travel, {family} (band: +/- 1 std)"),
                "travel (m)",
                &travel,
            ),
            out,
            &format!("nrs-fig5-travel-{family}"),
            md,
            files,
        )?;
    }
    // success in Γ and in the model
    let _ = writeln!(
        md,
        "### Success rates\n\nEach cell: success in Γ (the goal holds on the true final \
         arrangement and the robot observed it; successes / trials) / success in the model \
         (the first planning cycle's plan reached the goal in the planner's own model; NRS \
         plans open loop) / objects placed within 1 cm and 10° of their goal pose (the \
         paper's simulation criterion, mean share over all trials). The paper: {}.\n",
        paper::nrs::SIM_SUCCESS_CLAIM
    );
    v.size_table(md, &v.families, "Γ / model / placed", &|s| {
        format!(
            "{} ({}/{}) / {} / {}",
            pct(&s.cell),
            s.cell.successes,
            s.cell.trials,
            s.model_pct()
                .map(|p| format!("{p:.0} %"))
                .unwrap_or("–".into()),
            if s.placed_sim_pct.n > 0 {
                format!("{:.0} %", s.placed_sim_pct.mean)
            } else {
                "–".into()
            }
        )
    });
    // the contact counts: how often a run relied on what a rigid world would not allow
    let _ = writeln!(
        md,
        "### Contact in Γ\n\nEach cell: trials in which a motion pressed two objects more \
         than {:.0} mm into each other (a squeeze: Γ's fence is kinematic and its contacts \
         with moving objects are soft, so a wall can hold one object while the fence drives \
         another into it), of the trials with counts, and how many of those succeeded / the \
         mean number of motions per trial that the contact reflex stopped (jams: an object \
         pressed into a static obstacle, or the pusher past its force limit where one is \
         set) / the median and the largest of the trials' peak pushing force \
         (the strongest contact force of the pusher on the objects: what an arm would \
         have to push with). Older databases have no counts (–).\n",
        corral_sim::SQUEEZE_DEPTH * 1000.0
    );
    v.size_table(
        md,
        &v.families,
        "squeezed (successes) / jams / peak force",
        &|s| {
            if s.contact_trials == 0 {
                return "–".into();
            }
            let f = &s.peak_forces_n;
            let force = match (median_of_sorted(f), f.last()) {
                (Some(median), Some(x)) => format!("{median:.0} N, {x:.0} N"),
                _ => "–".into(),
            };
            format!(
                "{}/{} ({}) / {:.1} / {force}",
                s.squeezed, s.contact_trials, s.squeezed_successes, s.jams.mean
            )
        },
    );
    // Table I
    let box_sizes: Vec<u32> = v
        .families
        .iter()
        .find(|f| f.0 == "inside-box")
        .map(|f| {
            f.1.iter()
                .copied()
                .filter(|n| NRS_INSIDE_BOX_SIZES.contains(n))
                .collect()
        })
        .unwrap_or_default();
    if !box_sizes.is_empty() {
        let _ = writeln!(
            md,
            "### Table I: placement by position and rotation (inside-box, 2–7 objects)\n\n\
             Share of objects whose true final pose is within 2 cm (position) and within 15° \
             (rotation) of its goal pose, mean ± std over all trials of inside-box with {} \
             objects pooled. The paper's values are from the real robot (96 scenes, its \
             vision's pose errors); corral's come from Γ's randomised friction and mass and \
             observation noise. The paper: {}.\n",
            box_sizes
                .iter()
                .map(|n| n.to_string())
                .collect::<Vec<_>>()
                .join(", "),
            paper::nrs::TABLE1_CLAIM
        );
        let _ = writeln!(
            md,
            "| method | config | trials | position (paper, real robot) | rotation (paper, real robot) | position (corral, Γ) | rotation (corral, Γ) |\n| --- | --- | --- | --- | --- | --- | --- |"
        );
        let pooled = |k: usize| -> Vec<&TrialRecord> {
            box_sizes
                .iter()
                .filter_map(|&n| v.trials(k, "inside-box", n))
                .flatten()
                .copied()
                .collect()
        };
        let paper_pct = |p: (f64, f64)| format!("{:.1} % (± {:.1})", p.0, p.1);
        for (k, (_, _, label)) in v.cols.iter().enumerate() {
            let trials = pooled(k);
            if trials.is_empty() {
                continue;
            }
            let s = NrsStats::of(&trials);
            let row = paper::nrs::table1(&v.planners[k]);
            let _ = writeln!(
                md,
                "| {} | `{label}` | {} | {} | {} | {} | {} |",
                row.map(|r| r.method).unwrap_or("–"),
                trials.len(),
                row.map(|r| paper_pct(r.position_pct)).unwrap_or("–".into()),
                row.map(|r| paper_pct(r.rotation_pct)).unwrap_or("–".into()),
                pct_pm(&s.position_pct),
                pct_pm(&s.rotation_pct),
            );
        }
        md.push('\n');
        let _ = writeln!(md, "Per size (corral, Γ): position / rotation.\n");
        v.size_table(
            md,
            &[("inside-box", box_sizes.clone())],
            "position / rotation",
            &|s| {
                if s.position_pct.n == 0 {
                    "–".into()
                } else {
                    format!(
                        "{:.1} % / {:.1} %",
                        s.position_pct.mean, s.rotation_pct.mean
                    )
                }
            },
        );
    }
    // Fig. 6
    let exec = |s: &NrsStats| s.cell.execution_time_s;
    let _ = writeln!(
        md,
        "### Fig. 6: execution time\n\nSimulated robot time (s: pushing, transit, lifting) \
         per planner and number of objects. The paper (Fig. 6: the real robot on inside-box \
         with 2–7 objects): {}.\n",
        paper::nrs::FIG6_CLAIM
    );
    v.size_table(md, &v.families, "execution (s)", &|s| {
        with_n(&s.cell.execution_time_s, 1)
    });
    for (family, sizes) in &v.families {
        write_chart(
            &v.size_chart(
                family,
                sizes,
                &format!("Fig. 6: execution time, {family} (band: +/- 1 std)"),
                "execution time (s)",
                &exec,
            ),
            out,
            &format!("nrs-fig6-execution-{family}"),
            md,
            files,
        )?;
    }
    // planning time
    let _ = writeln!(
        md,
        "### Planning time\n\nTotal planner wall time per trial (s), per planner and number \
         of objects (the paper does not report it; its limit is 10 minutes per task).\n"
    );
    v.size_table(md, &v.families, "planning (s)", &|s| {
        with_n(&s.cell.planning_time_s, 2)
    });
    Ok(())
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
    nrs_section(&cells, out, &mut md, &mut files)?;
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

    #[allow(clippy::too_many_arguments)]
    fn nrs_trial(
        task: &str,
        planner: &str,
        trial: u32,
        success: bool,
        travel: (f64, f64),
        exec_s: f64,
        plan_s: f64,
        placed: (u64, u64, u64, u64),
        model: Option<bool>,
    ) -> TrialRecord {
        TrialRecord {
            suite: "nrs-paper".into(),
            task: task.into(),
            config: planner.into(),
            planner: planner.into(),
            trial,
            seed: trial as u64,
            arrangement: "per-trial".into(),
            success,
            status: if success { "goal" } else { "planning-budget" }.into(),
            planning_budget_s: Some(600.0),
            execution_budget_s: Some(900.0),
            planning_time_s: Some(plan_s),
            planning_time_per_action_s: Some(plan_s / 4.0),
            execution_time_s: Some(exec_s),
            actions: Some(4),
            pushes: Some(4),
            travel_m: Some(travel.0 + travel.1),
            objects_at_goal: Some(placed.3),
            objects: Some(placed.0),
            cycles: Some(1),
            model_gap_m: Some(0.005),
            final_heuristic: Some(0.0),
            wall_time_s: plan_s + 1.0,
            crash_message: None,
            at_goal_series: Vec::new(),
            model_success: model,
            goal_pose_objects: Some(placed.0),
            placed_position_2cm: Some(placed.1),
            placed_rotation_15deg: Some(placed.2),
            placed_1cm_10deg: Some(placed.3),
            push_travel_m: Some(travel.0),
            transit_m: Some(travel.1),
            jams: Some(0),
            squeezes: Some(0),
            transit_bumps: Some(0),
            peak_force_n: Some(2.0),
        }
    }

    #[test]
    fn nrs_task_names() {
        assert_eq!(nrs_point("nrs/open-space-12"), Some(("open-space", 12)));
        assert_eq!(nrs_point("nrs/inside-box-7"), Some(("inside-box", 7)));
        assert_eq!(nrs_point("nrs/tabletop-x"), None);
        assert_eq!(nrs_point("nrs/elsewhere-3"), None);
        assert_eq!(nrs_point("test/nrs-2"), None);
        assert_eq!(nrs_point(&nrs_task("tabletop", 4)), Some(("tabletop", 4)));
    }

    #[test]
    fn paper_000_section_from_a_synthetic_database() {
        let dir = std::env::temp_dir().join(format!("corral-nrs-report-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let db = ResultsDb::open(&dir.join("r.sqlite")).unwrap();
        let e = db
            .insert_experiment(&crate::db::test_experiment("nrs-paper"))
            .unwrap();
        let os = "nrs/open-space-2";
        let ib = "nrs/inside-box-3";
        let mut trials = [
            // open-space, 2 objects: NRS travels 1 and 3 m, mono-NRS 4 m (and fails once)
            nrs_trial(
                os,
                "nrs",
                0,
                true,
                (0.4, 0.6),
                30.0,
                1.0,
                (2, 2, 2, 2),
                Some(true),
            ),
            nrs_trial(
                os,
                "nrs",
                1,
                true,
                (1.0, 2.0),
                50.0,
                3.0,
                (2, 2, 2, 1),
                Some(false),
            ),
            nrs_trial(
                os,
                "mono-nrs",
                0,
                true,
                (2.5, 1.5),
                70.0,
                2.0,
                (2, 2, 2, 2),
                Some(true),
            ),
            nrs_trial(
                os,
                "mono-nrs",
                1,
                false,
                (9.0, 1.0),
                99.0,
                600.0,
                (2, 0, 0, 0),
                None,
            ),
            // inside-box, 3 objects: Table I shares
            nrs_trial(
                ib,
                "nrs",
                0,
                true,
                (1.0, 1.0),
                40.0,
                5.0,
                (3, 3, 3, 3),
                Some(true),
            ),
            nrs_trial(
                ib,
                "nrs",
                1,
                true,
                (1.0, 2.0),
                60.0,
                7.0,
                (3, 2, 3, 2),
                Some(true),
            ),
            nrs_trial(
                ib,
                "plrs",
                0,
                false,
                (3.0, 3.0),
                90.0,
                9.0,
                (3, 1, 0, 0),
                Some(false),
            ),
        ];
        // contact counts: mono-NRS's failure from an older database (none), one squeezed
        // success of NRS in the bin and plRS's squeezed failure there
        (trials[3].jams, trials[3].squeezes, trials[3].transit_bumps) = (None, None, None);
        trials[3].peak_force_n = None;
        (trials[5].peak_force_n, trials[6].peak_force_n) = (Some(40.0), Some(80.0));
        (trials[4].jams, trials[5].jams, trials[6].jams) = (Some(1), Some(3), Some(1));
        (trials[5].squeezes, trials[6].squeezes) = (Some(2), Some(1));
        for t in &trials {
            let c = db.config_id(&t.config, &t.planner, "[]", "{}").unwrap();
            db.insert_trial(e, c, t).unwrap();
        }
        let out = dir.join("report");
        let summary = write_report(&db, &out).unwrap();
        let md = std::fs::read_to_string(out.join("report.md")).unwrap();
        for needle in [
            "## Paper 000 (NRS)",
            "### Fig. 5: end-effector travel",
            "#### Fig. 5: open-space",
            // NRS first, then mono-NRS, then plRS (no open-space trials: –)
            "| objects | `nrs` travel (m) | `nrs` push / transit (m) | `mono-nrs` travel (m) |",
            "| 2 | 2.00 ± 1.41 (n = 2) | 0.70 / 1.30 | 4.00 ± 0.00 (n = 1) | 2.50 / 1.50 | – | – |",
            "corral: `nrs`'s mean travel is below `mono-nrs`'s at 1 of 1 sizes.",
            // scene by scene: only scene 0 was solved by both, 1 m against 4 m
            "| objects | `nrs` / `mono-nrs` | `nrs` / `plrs` |",
            "| 2 | 0.25 (n = 1) | – |",
            "![nrs-fig5-travel-open-space](nrs-fig5-travel-open-space.svg)",
            "NRS travels less than mono-NRS and plRS",
            "### Success rates",
            "| open-space | 2 | 100 % (2/2) / 50 % / 75 % | 50 % (1/2) / 100 % / 50 % | – |",
            "| inside-box | 3 | 100 % (2/2) / 100 % / 83 % | – | 0 % (0/1) / 0 % / 0 % |",
            "### Contact in Γ",
            "| open-space | 2 | 0/2 (0) / 0.0 / 2 N, 2 N | 0/1 (0) / 0.0 / 2 N, 2 N | – |",
            "| inside-box | 3 | 1/2 (1) / 2.0 / 21 N, 40 N | – | 1/1 (0) / 1.0 / 80 N, 80 N |",
            "### Table I: placement by position and rotation (inside-box, 2–7 objects)",
            "| NRS | `nrs` | 2 | 88.0 % (± 5.6) | 86.1 % (± 8.2) | 83.3 % (± 23.6) | 100.0 % (± 0.0) |",
            "| plRS [2] | `plrs` | 1 | 85.2 % (± 10.9) | 82.4 % (± 12.2) | 33.3 % (± 0.0) | 0.0 % (± 0.0) |",
            "| inside-box | 3 | 83.3 % / 100.0 % | – | 33.3 % / 0.0 % |",
            "### Fig. 6: execution time",
            "| open-space | 2 | 40.0 ± 14.1 (n = 2) | 70.0 ± 0.0 (n = 1) | – |",
            "| inside-box | 3 | 50.0 ± 14.1 (n = 2) | – | – |",
            "![nrs-fig6-execution-inside-box](nrs-fig6-execution-inside-box.svg)",
            "### Planning time",
            "| open-space | 2 | 2.00 ± 1.41 (n = 2) | 2.00 ± 0.00 (n = 1) | – |",
            "| inside-box | 3 | 6.00 ± 1.41 (n = 2) | – | – |",
        ] {
            assert!(md.contains(needle), "report lacks {needle:?}:\n{md}");
        }
        // mono-NRS has no inside-box trials, so no Table I row; no tabletop trials, no plot
        assert!(!md.contains("| mono-NRS |"), "{md}");
        assert!(!md.contains("Kinodynamic RRT"), "{md}");
        assert!(!md.contains("#### Fig. 5: tabletop"), "{md}");
        for f in [
            "nrs-fig5-travel-open-space",
            "nrs-fig5-travel-inside-box",
            "nrs-fig6-execution-open-space",
            "nrs-fig6-execution-inside-box",
        ] {
            assert!(summary.files.contains(&format!("{f}.svg")), "{f}");
            let png = std::fs::read(out.join(format!("{f}.png"))).unwrap();
            assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{f}.png");
            let svg = std::fs::read_to_string(out.join(format!("{f}.svg"))).unwrap();
            assert!(svg.contains("nrs"), "{f}.svg");
            // one line per planner with successes there
            assert_eq!(
                svg.contains("mono-nrs"),
                f.ends_with("open-space"),
                "{f}.svg"
            );
        }
        assert!(!out.join("nrs-fig5-travel-tabletop.svg").exists());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn no_paper_000_section_without_its_tasks() {
        let t = nrs_trial(
            "test/sort-4",
            "ocp",
            0,
            true,
            (1.0, 1.0),
            1.0,
            1.0,
            (0, 0, 0, 0),
            None,
        );
        let mut cells: Cells = BTreeMap::new();
        cells
            .entry((t.suite.clone(), t.task.clone(), t.config.clone()))
            .or_default()
            .push(&t);
        let mut md = String::new();
        let mut files = Vec::new();
        nrs_section(&cells, Path::new("/nonexistent"), &mut md, &mut files).unwrap();
        assert!(md.is_empty() && files.is_empty());
    }

    #[test]
    fn slugs() {
        assert_eq!(slug("ocp s_max=20 p_astar=0.5"), "ocp-s-max-20-p-astar-0.5");
        assert_eq!(slug("ocp/sort-goals-24"), "ocp-sort-goals-24");
    }
}
