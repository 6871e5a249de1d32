//! The task catalog: the bundled task files of `tasks/`, by catalog name.

/// (catalog name, TOML source).
pub static CATALOG: &[(&str, &str)] = &[
    (
        "ocp/sort-goals-24",
        include_str!("../../../tasks/ocp/sort-goals-24.toml"),
    ),
    (
        "ocp/sort-goals-100",
        include_str!("../../../tasks/ocp/sort-goals-100.toml"),
    ),
    (
        "ocp/singulate-33",
        include_str!("../../../tasks/ocp/singulate-33.toml"),
    ),
    (
        "ocp/separate-25",
        include_str!("../../../tasks/ocp/separate-25.toml"),
    ),
    (
        "ocp/sort-nogoal-L2-N20",
        include_str!("../../../tasks/ocp/sort-nogoal-L2-N20.toml"),
    ),
    (
        "ocp/sort-nogoal-L2-N30",
        include_str!("../../../tasks/ocp/sort-nogoal-L2-N30.toml"),
    ),
    (
        "ocp/sort-nogoal-L3-N20",
        include_str!("../../../tasks/ocp/sort-nogoal-L3-N20.toml"),
    ),
    (
        "ocp/sort-nogoal-L3-N30",
        include_str!("../../../tasks/ocp/sort-nogoal-L3-N30.toml"),
    ),
    (
        "ocp/sort-nogoal-L4-N20",
        include_str!("../../../tasks/ocp/sort-nogoal-L4-N20.toml"),
    ),
    (
        "ocp/sort-nogoal-L4-N30",
        include_str!("../../../tasks/ocp/sort-nogoal-L4-N30.toml"),
    ),
    (
        "ocp/params-32",
        include_str!("../../../tasks/ocp/params-32.toml"),
    ),
    (
        "bench/scene-1",
        include_str!("../../../tasks/bench/scene-1.toml"),
    ),
    (
        "bench/scene-2",
        include_str!("../../../tasks/bench/scene-2.toml"),
    ),
    (
        "bench/scene-3",
        include_str!("../../../tasks/bench/scene-3.toml"),
    ),
    (
        "bench/scene-4",
        include_str!("../../../tasks/bench/scene-4.toml"),
    ),
    (
        "bench/scene-5",
        include_str!("../../../tasks/bench/scene-5.toml"),
    ),
    ("shapes/tro", include_str!("../../../tasks/shapes/tro.toml")),
    (
        "shapes/mixed",
        include_str!("../../../tasks/shapes/mixed.toml"),
    ),
    (
        "test/sort-4",
        include_str!("../../../tasks/test/sort-4.toml"),
    ),
];

/// The TOML source of a catalog task.
pub fn source(name: &str) -> Option<&'static str> {
    CATALOG.iter().find(|(n, _)| *n == name).map(|(_, s)| *s)
}

/// All catalog names.
pub fn names() -> Vec<String> {
    CATALOG.iter().map(|(n, _)| n.to_string()).collect()
}
