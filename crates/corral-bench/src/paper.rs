//! The published numbers of paper 002 (Ren et al., Object-Centric Kinodynamic Planning),
//! transcribed from its Fig. 10, Fig. 11 and Sec. VII-C / VII-D text, for the report's
//! "paper" columns. Methods: `MCTS [20]`, `kdRRF [26]`, `ILS [22]`, `OCP`.
//!
//! And those of paper 000 (Song and Boularias, nested rearrangement search, NRS): Table I
//! and what Sec. V-C states about Fig. 5 and Fig. 6 (whose values are only plotted), in
//! [`nrs`].

use std::fmt;

/// A published value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Published {
    /// Mean ± standard deviation.
    MeanStd(f64, f64),
    /// A lower bound ("> x"), as Fig. 11 gives for ILS and for kdRRF on Separate.
    AtLeast(f64),
    /// A plain value (a rate in %, or a time).
    Value(f64),
}

impl fmt::Display for Published {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Published::MeanStd(m, s) => write!(f, "{m} ± {s}"),
            Published::AtLeast(v) => write!(f, "> {v}"),
            Published::Value(v) => write!(f, "{v}"),
        }
    }
}

/// One method's published result on one task.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperResult {
    /// Catalog task name.
    pub task: &'static str,
    /// Method.
    pub method: &'static str,
    /// Success rate (%).
    pub success_pct: Option<f64>,
    /// Number of (object-centric for OCP, robot for the others) actions.
    pub actions: Option<Published>,
    /// Planning time per task (s).
    pub planning_time_s: Option<Published>,
}

const fn r(
    task: &'static str,
    method: &'static str,
    success_pct: f64,
    actions: Option<Published>,
    planning_time_s: Option<Published>,
) -> PaperResult {
    PaperResult {
        task,
        method,
        success_pct: Some(success_pct),
        actions,
        planning_time_s,
    }
}

use Published::{AtLeast, MeanStd};

/// Methods in the order the paper's tables use.
pub const METHODS_FIG10: [&str; 3] = ["MCTS [20]", "kdRRF [26]", "OCP"];
/// Methods of Fig. 11.
pub const METHODS_FIG11: [&str; 3] = ["ILS [22]", "kdRRF [26]", "OCP"];

/// Fig. 10 (sorting without goal regions; success and actions) and Fig. 11 (singulate,
/// separate, sorting with goal regions; success, planning time, actions).
pub const RESULTS: &[PaperResult] = &[
    r(
        "ocp/sort-nogoal-L2-N20",
        "MCTS [20]",
        100.0,
        Some(MeanStd(36.1, 1.3)),
        None,
    ),
    r(
        "ocp/sort-nogoal-L2-N20",
        "kdRRF [26]",
        100.0,
        Some(MeanStd(31.1, 9.1)),
        None,
    ),
    r(
        "ocp/sort-nogoal-L2-N20",
        "OCP",
        100.0,
        Some(MeanStd(28.7, 9.1)),
        None,
    ),
    r(
        "ocp/sort-nogoal-L2-N30",
        "MCTS [20]",
        96.0,
        Some(MeanStd(77.5, 3.6)),
        None,
    ),
    r(
        "ocp/sort-nogoal-L2-N30",
        "kdRRF [26]",
        100.0,
        Some(MeanStd(58.7, 20.4)),
        None,
    ),
    r(
        "ocp/sort-nogoal-L2-N30",
        "OCP",
        98.0,
        Some(MeanStd(69.0, 24.2)),
        None,
    ),
    r(
        "ocp/sort-nogoal-L3-N20",
        "MCTS [20]",
        98.0,
        Some(MeanStd(66.6, 2.3)),
        None,
    ),
    r(
        "ocp/sort-nogoal-L3-N20",
        "kdRRF [26]",
        99.0,
        Some(MeanStd(60.7, 16.3)),
        None,
    ),
    r(
        "ocp/sort-nogoal-L3-N20",
        "OCP",
        100.0,
        Some(MeanStd(41.4, 13.6)),
        None,
    ),
    r(
        "ocp/sort-nogoal-L3-N30",
        "MCTS [20]",
        91.0,
        Some(MeanStd(131.5, 5.1)),
        None,
    ),
    r(
        "ocp/sort-nogoal-L3-N30",
        "kdRRF [26]",
        100.0,
        Some(MeanStd(128.0, 53.9)),
        None,
    ),
    r(
        "ocp/sort-nogoal-L3-N30",
        "OCP",
        100.0,
        Some(MeanStd(99.7, 33.6)),
        None,
    ),
    r(
        "ocp/sort-nogoal-L4-N20",
        "MCTS [20]",
        97.0,
        Some(MeanStd(80.1, 2.3)),
        None,
    ),
    r(
        "ocp/sort-nogoal-L4-N20",
        "kdRRF [26]",
        30.0,
        Some(MeanStd(77.0, 12.5)),
        None,
    ),
    r(
        "ocp/sort-nogoal-L4-N20",
        "OCP",
        100.0,
        Some(MeanStd(63.9, 24.0)),
        None,
    ),
    r(
        "ocp/sort-nogoal-L4-N30",
        "MCTS [20]",
        89.0,
        Some(MeanStd(162.6, 4.6)),
        None,
    ),
    r(
        "ocp/sort-nogoal-L4-N30",
        "kdRRF [26]",
        28.0,
        Some(MeanStd(253.9, 72.6)),
        None,
    ),
    r(
        "ocp/sort-nogoal-L4-N30",
        "OCP",
        98.0,
        Some(MeanStd(167.8, 51.5)),
        None,
    ),
    r(
        "ocp/singulate-33",
        "ILS [22]",
        95.0,
        None,
        Some(AtLeast(4.0)),
    ),
    r(
        "ocp/singulate-33",
        "kdRRF [26]",
        71.0,
        Some(MeanStd(128.9, 85.5)),
        Some(MeanStd(8.0, 5.4)),
    ),
    r(
        "ocp/singulate-33",
        "OCP",
        97.0,
        Some(MeanStd(26.5, 14.4)),
        Some(MeanStd(2.4, 3.2)),
    ),
    r(
        "ocp/separate-25",
        "ILS [22]",
        100.0,
        None,
        Some(AtLeast(4.6)),
    ),
    r(
        "ocp/separate-25",
        "kdRRF [26]",
        0.0,
        Some(AtLeast(904.0)),
        Some(AtLeast(20.0)),
    ),
    r(
        "ocp/separate-25",
        "OCP",
        98.0,
        Some(MeanStd(72.4, 47.0)),
        Some(MeanStd(4.5, 4.2)),
    ),
    r(
        "ocp/sort-goals-24",
        "ILS [22]",
        97.0,
        None,
        Some(AtLeast(18.0)),
    ),
    r(
        "ocp/sort-goals-24",
        "kdRRF [26]",
        99.0,
        Some(MeanStd(304.5, 105.7)),
        Some(MeanStd(13.5, 4.7)),
    ),
    r(
        "ocp/sort-goals-24",
        "OCP",
        100.0,
        Some(MeanStd(117.5, 26.1)),
        Some(MeanStd(4.3, 1.5)),
    ),
    r(
        "ocp/sort-goals-100",
        "ILS [22]",
        100.0,
        None,
        Some(AtLeast(400.0)),
    ),
    r(
        "ocp/sort-goals-100",
        "kdRRF [26]",
        93.0,
        Some(MeanStd(1091.4, 185.4)),
        Some(MeanStd(126.2, 22.4)),
    ),
    r(
        "ocp/sort-goals-100",
        "OCP",
        100.0,
        Some(MeanStd(374.1, 94.4)),
        Some(MeanStd(100.8, 40.5)),
    ),
];

/// OCP's mean planning time per action on sorting without goals (Sec. VII-C: "an average of
/// 0.5 s on a single thread"; MCTS needed 2.16 s with 8 threads).
pub const OCP_TIME_PER_ACTION_FIG10_S: f64 = 0.5;
/// MCTS's planning time per action (Sec. VII-C).
pub const MCTS_TIME_PER_ACTION_S: f64 = 2.16;

/// What the text says about OCP on the benchmark scenes (the numbers themselves are only in
/// Fig. 13, 14 and 16, which the text does not reproduce). (task, success %, note)
pub const SCENES_TEXT: [(&str, Option<f64>, &str); 5] = [
    ("bench/scene-1", Some(100.0), "always succeeded within 5 min of execution (Sec. VII-D, Fig. 13a)"),
    ("bench/scene-2", Some(100.0), "always succeeded within 5 min of execution (Sec. VII-D, Fig. 13b)"),
    ("bench/scene-3", Some(100.0), "always sorted all objects within roughly 25 min (Sec. VII-D, Fig. 14); kdRRF never succeeded in 30 min"),
    ("bench/scene-4", None, "metrics only in Fig. 16"),
    ("bench/scene-5", None, "metrics only in Fig. 16"),
];

/// The packing factors Sec. VIII states for scenes I–V.
pub const PACKING_FACTORS: [(&str, f64); 5] = [
    ("bench/scene-1", 0.10),
    ("bench/scene-2", 0.13),
    ("bench/scene-3", 0.20),
    ("bench/scene-4", 0.095),
    ("bench/scene-5", 0.15),
];

/// A method's published result on a task.
pub fn result(task: &str, method: &str) -> Option<&'static PaperResult> {
    RESULTS
        .iter()
        .find(|p| p.task == task && p.method == method)
}

/// Paper 000 (NRS, Song and Boularias): Sec. V's thresholds, Table I and the text's claims.
pub mod nrs {
    /// Table I's position threshold of a successful placement on the real robot (m): "2cm
    /// for translation errors".
    pub const TABLE1_POSITION_M: f64 = 0.02;
    /// Table I's rotation threshold (rad): "15° for rotation errors".
    pub const TABLE1_ROTATION_RAD: f64 = 15.0 * std::f64::consts::PI / 180.0;
    /// Position threshold of a successful placement in simulation (m): "within 1cm and 10°
    /// of the final desired pose" (Sec. V-C).
    pub const SIM_POSITION_M: f64 = 0.01;
    /// Rotation threshold of a successful placement in simulation (rad).
    pub const SIM_ROTATION_RAD: f64 = 10.0 * std::f64::consts::PI / 180.0;

    /// One row of Table I ("Success rates in the real robot experiment", inside-box with two
    /// to seven objects, 96 real scenes): the share of objects placed within 2 cm
    /// (position) and within 15° (rotation), mean and standard deviation in %.
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct Table1Row {
        /// corral's planner name.
        pub planner: &'static str,
        /// The paper's method name.
        pub method: &'static str,
        /// Position: mean, std (%).
        pub position_pct: (f64, f64),
        /// Rotation: mean, std (%).
        pub rotation_pct: (f64, f64),
    }

    /// Table I in the paper's row order. mono-NRS's standard deviations are printed
    /// "(±03)" and "(±06)".
    pub const TABLE1: [Table1Row; 4] = [
        Table1Row {
            planner: "plrs",
            method: "plRS [2]",
            position_pct: (85.2, 10.9),
            rotation_pct: (82.4, 12.2),
        },
        Table1Row {
            planner: "krrt",
            method: "Kinodynamic RRT [25]",
            position_pct: (85.2, 10.9),
            rotation_pct: (76.9, 14.3),
        },
        Table1Row {
            planner: "mono-nrs",
            method: "mono-NRS",
            position_pct: (85.2, 3.0),
            rotation_pct: (81.5, 6.0),
        },
        Table1Row {
            planner: "nrs",
            method: "NRS",
            position_pct: (88.0, 5.6),
            rotation_pct: (86.1, 8.2),
        },
    ];

    /// The paper's name of one of corral's NRS-family planners.
    pub fn method(planner: &str) -> Option<&'static str> {
        TABLE1
            .iter()
            .find(|r| r.planner == planner)
            .map(|r| r.method)
    }

    /// Table I's row of a planner.
    pub fn table1(planner: &str) -> Option<&'static Table1Row> {
        TABLE1.iter().find(|r| r.planner == planner)
    }

    /// What Sec. V-C says of Fig. 5 (travelled end-effector distance; values only plotted).
    pub const FIG5_CLAIM: &str = "nested pushes reduce the end-effector's travel: NRS travels \
        less than mono-NRS and plRS, the advantage grows with the number of objects, and it is \
        clearest in open-space (in the cramped inside-box, pushing several objects at once is \
        harder, and mono-NRS's collisions sometimes place objects by accident)";
    /// What Sec. V-C says of success in simulation.
    pub const SIM_SUCCESS_CLAIM: &str =
        "within the 10-minute limit all methods achieved a 100 % success rate in simulation";
    /// What Sec. V-C says of Fig. 6 (execution time on the real robot, inside-box with 2–7
    /// objects; values only plotted).
    pub const FIG6_CLAIM: &str =
        "execution time is significantly smaller when NRS is used, which confirms the simulation results";
    /// What Sec. V-C says of Table I.
    pub const TABLE1_CLAIM: &str = "all methods achieved a reasonable success rate, with no \
        significant difference between the methods";
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_table_cell_is_there_once() {
        for t in crate::suite::FIG10_TASKS {
            for m in METHODS_FIG10 {
                assert_eq!(
                    RESULTS
                        .iter()
                        .filter(|p| p.task == t && p.method == m)
                        .count(),
                    1
                );
            }
        }
        for t in crate::suite::FIG11_TASKS {
            for m in METHODS_FIG11 {
                assert!(result(t, m).is_some(), "{t} {m}");
            }
        }
        assert_eq!(
            result("ocp/sort-goals-24", "OCP").unwrap().actions,
            Some(MeanStd(117.5, 26.1))
        );
        assert_eq!(format!("{}", AtLeast(904.0)), "> 904");
    }

    #[test]
    fn nrs_table1_has_every_planner_of_the_suite() {
        for p in crate::suite::NRS_PLANNERS {
            assert!(nrs::table1(p).is_some(), "{p}");
        }
        assert_eq!(nrs::table1("nrs").unwrap().rotation_pct, (86.1, 8.2));
        assert_eq!(nrs::method("krrt"), Some("Kinodynamic RRT [25]"));
        assert!((nrs::TABLE1_ROTATION_RAD.to_degrees() - 15.0).abs() < 1e-12);
    }
}
