//! `corral bench` and `corral report` end to end on the `smoke` suite: the database's rows,
//! resuming, sharding and merging, and the report's contents (never timings).

use corral_bench::db::{ResultsDb, TrialRecord};
use std::path::{Path, PathBuf};
mod common;

use common::corral;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("corral-bench-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn rows(db: &Path) -> Vec<TrialRecord> {
    ResultsDb::open_existing(db)
        .unwrap()
        .trials()
        .unwrap()
        .into_iter()
        .map(|(_, _, t)| t)
        .collect()
}

#[test]
fn smoke_suite_resume_shards_merge_and_report() {
    let d = dir("smoke");
    let db = d.join("smoke.sqlite");
    // an interrupted bench: only trial 0 of each cell got done
    let (code, out, err) = corral(&[
        "bench",
        "--suite",
        "smoke",
        "--trial",
        "0",
        "--db",
        s(&db),
        "--jobs",
        "2",
    ]);
    assert_eq!(code, 0, "{out}{err}");
    assert_eq!(rows(&db).len(), 2);
    // resuming runs the rest and skips what is there
    let (code, out, err) = corral(&["bench", "--suite", "smoke", "--db", s(&db), "--jobs", "2"]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(
        out.contains("4 trials run") && out.contains("2 skipped"),
        "{out}"
    );
    let (code, out, _) = corral(&["bench", "--suite", "smoke", "--db", s(&db)]);
    assert_eq!(code, 0);
    assert!(
        out.contains("0 trials run") && out.contains("6 skipped"),
        "{out}"
    );

    // a resume under another budget is refused instead of mixing results in one cell
    let (code, _, err) = corral(&["bench", "--suite", "smoke", "--budget", "5", "--db", s(&db)]);
    assert_ne!(code, 0);
    assert!(
        err.contains("planning budget of 10 s") && err.contains("asks for 5 s"),
        "{err}"
    );

    let all = rows(&db);
    assert_eq!(all.len(), 6);
    for t in &all {
        assert_eq!(t.suite, "smoke");
        assert_eq!(t.task, "test/sort-4");
        assert_eq!(t.planner, "ocp");
        assert!(t.success, "smoke trial failed: {t:?}");
        assert_eq!(t.status, "goal");
        assert_eq!(t.objects_at_goal, t.objects);
        assert!(t.actions.unwrap() > 0 && t.pushes.unwrap() >= t.actions.unwrap());
        assert!(t.planning_time_s.unwrap() > 0.0 && t.execution_time_s.unwrap() > 0.0);
        assert!(t.crash_message.is_none());
        // paper 000's columns: filled by every closed-loop run; sort-4's goals are regions,
        // not poses, so there are no placement counts
        assert!(t.model_success.is_some(), "{t:?}");
        let (push, transit) = (t.push_travel_m.unwrap(), t.transit_m.unwrap());
        assert!((push + transit - t.travel_m.unwrap()).abs() < 1e-9, "{t:?}");
        // the Fig. 14 series runs from the start to a complete arrangement
        assert_eq!(t.at_goal_series.first().unwrap().0, 0.0);
        assert_eq!(t.at_goal_series.last().unwrap().1, 1.0);
        assert!(t.at_goal_series.windows(2).all(|w| w[0].0 <= w[1].0));
    }
    let configs: std::collections::BTreeSet<&str> = all.iter().map(|t| t.config.as_str()).collect();
    assert_eq!(configs, ["ocp", "ocp p_astar=1"].into_iter().collect());
    let rdb = ResultsDb::open_existing(&db).unwrap();
    let exps = rdb.experiments().unwrap();
    assert_eq!(exps.len(), 2, "the no-op resume records no experiment");
    assert!(exps
        .iter()
        .all(|e| e.suite == "smoke" && !e.git_commit.is_empty() && e.date.ends_with('Z')));
    let cfgs = rdb.configs().unwrap();
    assert_eq!(cfgs.len(), 2);
    // every resolved parameter is recorded, the override applied
    let tuned = cfgs.iter().find(|c| c.name == "ocp p_astar=1").unwrap();
    assert!(
        tuned.params.contains("\"p_astar\":\"1\"") && tuned.params.contains("\"s_max\":\"60\""),
        "{tuned:?}"
    );
    assert_eq!(tuned.overrides, "[\"p_astar=1\"]");

    // two shards merged give the same trials with the same seeds and outcomes
    let a = d.join("a.sqlite");
    let b = d.join("b.sqlite");
    let m = d.join("merged.sqlite");
    for (shard, file) in [("0/2", &a), ("1/2", &b)] {
        let (code, out, err) = corral(&[
            "bench",
            "--suite",
            "smoke",
            "--shard",
            shard,
            "--db",
            s(file),
            "--jobs",
            "1",
        ]);
        assert_eq!(code, 0, "{out}{err}");
    }
    assert_eq!(rows(&a).len() + rows(&b).len(), 6);
    assert!(!rows(&a).is_empty() && !rows(&b).is_empty());
    let (code, out, err) = corral(&["bench", "merge", "--db", s(&m), s(&a), s(&b)]);
    assert_eq!(code, 0, "{out}{err}");
    let merged = rows(&m);
    assert_eq!(merged.len(), 6);
    for (x, y) in merged.iter().zip(&all) {
        assert_eq!(x.key(), y.key());
        assert_eq!(x.seed, y.seed);
        assert_eq!(x.success, y.success);
        assert_eq!(x.actions, y.actions, "same seed, same plan: {:?}", x.key());
    }
    // merging again adds nothing
    let (code, out, _) = corral(&["bench", "merge", "--db", s(&m), s(&a)]);
    assert_eq!(code, 0);
    assert!(out.contains("0 trials merged"), "{out}");

    // the report
    let rep = d.join("report");
    let (code, out, err) = corral(&["report", s(&db), "--out", s(&rep)]);
    assert_eq!(code, 0, "{out}{err}");
    let md = std::fs::read_to_string(rep.join("report.md")).unwrap();
    for needle in [
        "# corral benchmark report",
        "## Experiments",
        "## All cells",
        "| smoke | test/sort-4 | `ocp` | 3 | 100 % |",
        "| smoke | test/sort-4 | `ocp p_astar=1` | 3 | 100 % |",
        "smoke-success.svg",
        "at-goal-smoke-sort-4-ocp.svg",
    ] {
        assert!(md.contains(needle), "report lacks {needle:?}:\n{md}");
    }
    // no paper tables without their tasks
    assert!(!md.contains("## Fig. 10"));
    for f in [
        "smoke-success",
        "smoke-actions",
        "smoke-pushes",
        "smoke-planning-per-action",
        "at-goal-smoke-sort-4-ocp",
    ] {
        let png = std::fs::read(rep.join(format!("{f}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{f}.png");
        let svg = std::fs::read_to_string(rep.join(format!("{f}.svg"))).unwrap();
        assert!(
            svg.starts_with("<svg") || svg.starts_with("<?xml"),
            "{f}.svg"
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn bench_rejects_bad_requests_with_a_message() {
    let d = dir("bad");
    let db = d.join("x.sqlite");
    let cases: [(&[&str], &str); 8] = [
        (
            &["bench", "--suite", "smoke", "--trial", "3"],
            "trials are numbered 0 to 2",
        ),
        (
            &["bench", "--suite", "nope"],
            "built-in suites: smoke, ocp-paper",
        ),
        (
            &["bench", "--suite", "smoke", "--shard", "2/2"],
            "0 <= i < n",
        ),
        (
            &["bench", "--suite", "smoke", "--tasks", "ocp/sort-goals-24"],
            "not in suite `smoke`",
        ),
        (&["bench"], "give --suite NAME"),
        (
            &["bench", "--tasks", "test/sort-4", "--planners", "nope"],
            "unknown planner `nope`",
        ),
        (
            &["bench", "--tasks", "test/sort-4", "--param", "s_max=banana"],
            "s_max",
        ),
        (
            &["bench", "--suite", "smoke", "--trials", "0"],
            "at least 1",
        ),
    ];
    for (args, needle) in cases {
        let mut a: Vec<&str> = args.to_vec();
        a.extend(["--db", s(&db)]);
        let (code, out, err) = corral(&a);
        assert_ne!(code, 0, "{a:?} should fail:\n{out}");
        assert!(
            err.contains(needle),
            "{a:?}: expected {needle:?} in:\n{err}"
        );
    }
    // nothing was recorded for the refused runs
    if db.exists() {
        assert!(rows(&db).is_empty());
    }
    let (code, _, err) = corral(&["report", s(&d.join("missing.sqlite"))]);
    assert_ne!(code, 0);
    assert!(err.contains("no such file"), "{err}");
    let junk = d.join("junk.sqlite");
    std::fs::write(&junk, "not a database").unwrap();
    let (code, _, err) = corral(&["report", s(&junk)]);
    assert_ne!(code, 0);
    assert!(err.contains("junk.sqlite"), "{err}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn bench_list_and_dry_run() {
    let (code, out, _) = corral(&["bench", "list"]);
    assert_eq!(code, 0);
    for n in [
        "smoke",
        "ocp-paper",
        "ocp-params",
        "benchmark-scenes",
        "ocp s_max=500 p_astar=1",
        "bench/scene-3",
        "nrs-paper",
        "nrs/inside-box-7",
        "mono-nrs",
    ] {
        assert!(out.contains(n), "{n} missing:\n{out}");
    }
    let (code, out, _) = corral(&[
        "bench",
        "--suite",
        "ocp-params",
        "--trials",
        "2",
        "--dry-run",
        "--shard",
        "1/5",
    ]);
    assert_eq!(code, 0);
    assert_eq!(out.lines().count(), 10, "{out}");
    // paper 000: 8 + 5 + 6 sizes × NRS, mono-NRS, plRS, kinodynamic RRT
    let (code, out, err) = corral(&[
        "bench",
        "--suite",
        "nrs-paper",
        "--trials",
        "1",
        "--dry-run",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(out.lines().count(), 16 * 4, "{out}");
    assert!(
        out.contains("nrs/open-space-10") && out.contains("krrt"),
        "{out}"
    );
}
