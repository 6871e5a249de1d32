//! The task catalog: the bundled task files of `tasks/`, by catalog name.
//!
//! Most entries are one file each ([`CATALOG`]). The task families of paper 000 are sized by
//! their name ([`FAMILIES`]): `nrs/open-space-12` is the template `tasks/nrs/open-space.toml`
//! with 12 objects. [`names`] lists the fixed entries and a few sizes of each family; any
//! size in a family's range loads ([`lookup`], [`source`]).

use crate::error::TaskError;
use crate::task::TaskSpec;
use std::sync::LazyLock;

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
    ("test/nrs-2", include_str!("../../../tasks/test/nrs-2.toml")),
];

/// A catalog family whose object count N is part of the name: `{name}-{N}`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Family {
    /// The name without the size, e.g. `nrs/open-space`.
    pub name: &'static str,
    /// Smallest N.
    pub min: u32,
    /// Largest N.
    pub max: u32,
    /// The sizes [`names`] lists (the benchmark sizes).
    pub listed: &'static [u32],
    /// The template file. Its single `[[generate]]` section gets `count = N`, a
    /// `[goal.slots]` list keeps its first N slots (the slots are in fill order), `name`
    /// becomes the catalog name and `{N}` in `description` the number.
    pub template: &'static str,
}

impl Family {
    /// The concrete catalog name for `n` objects.
    pub fn name_for(&self, n: u32) -> String {
        format!("{}-{n}", self.name)
    }

    /// The task file for `n` objects (`None` outside the range or for a broken template,
    /// which the tests rule out).
    pub fn instantiate(&self, n: u32) -> Option<String> {
        if !(self.min..=self.max).contains(&n) {
            return None;
        }
        let mut spec = TaskSpec::from_toml(self.template, self.name).ok()?;
        spec.name = self.name_for(n);
        spec.description = spec.description.replace("{N}", &n.to_string());
        if spec.generate.len() != 1 {
            return None;
        }
        spec.generate[0].count = n;
        if let Some(sl) = &mut spec.goal.slots {
            sl.poses.truncate(n as usize);
        }
        Some(spec.to_toml())
    }
}

/// The sized families: the three task types of paper 000 (Sec. V-B).
pub static FAMILIES: &[Family] = &[
    Family {
        name: "nrs/open-space",
        min: 1,
        max: 30,
        listed: &[2, 4, 6, 8, 10, 15, 20, 30],
        template: include_str!("../../../tasks/nrs/open-space.toml"),
    },
    Family {
        name: "nrs/tabletop",
        min: 1,
        max: 10,
        listed: &[2, 4, 6, 8, 10],
        template: include_str!("../../../tasks/nrs/tabletop.toml"),
    },
    Family {
        name: "nrs/inside-box",
        min: 1,
        max: 7,
        listed: &[2, 3, 4, 5, 6, 7],
        template: include_str!("../../../tasks/nrs/inside-box.toml"),
    },
];

/// Every size of every family, built once: (family index, N, TOML source).
static SIZED: LazyLock<Vec<(usize, u32, String)>> = LazyLock::new(|| {
    let mut v = Vec::new();
    for (k, f) in FAMILIES.iter().enumerate() {
        for n in f.min..=f.max {
            if let Some(text) = f.instantiate(n) {
                v.push((k, n, text));
            }
        }
    }
    v
});

/// The family a name belongs to and the size it asks for (`None` when the suffix is not a
/// plain number such as `12`).
fn parse_sized(name: &str) -> Option<(usize, &'static Family, Option<u32>)> {
    FAMILIES.iter().enumerate().find_map(|(k, f)| {
        let rest = name.strip_prefix(f.name)?;
        if rest.is_empty() {
            return Some((k, f, None));
        }
        let digits = rest.strip_prefix('-')?;
        let canonical = !digits.is_empty()
            && digits.bytes().all(|b| b.is_ascii_digit())
            && !(digits.len() > 1 && digits.starts_with('0'));
        Some((k, f, canonical.then(|| digits.parse().ok()).flatten()))
    })
}

/// The TOML source of a catalog task, or why there is none: [`TaskError::CatalogSize`]
/// for a family name with a size outside its range, else [`TaskError::NotFound`].
pub fn lookup(name: &str) -> Result<&'static str, TaskError> {
    if let Some((_, s)) = CATALOG.iter().find(|(n, _)| *n == name) {
        return Ok(s);
    }
    if let Some((k, f, n)) = parse_sized(name) {
        let found = n.and_then(|n| {
            SIZED
                .iter()
                .find(|(fk, fnn, _)| *fk == k && *fnn == n)
                .map(|(_, _, t)| t.as_str())
        });
        return found.ok_or_else(|| TaskError::CatalogSize {
            name: name.to_string(),
            family: f.name.to_string(),
            min: f.min,
            max: f.max,
        });
    }
    Err(TaskError::NotFound {
        name: name.to_string(),
        known: names(),
    })
}

/// The TOML source of a catalog task (a fixed entry or a family size in range).
pub fn source(name: &str) -> Option<&'static str> {
    lookup(name).ok()
}

/// The catalog names to list: every fixed entry, then the listed sizes of each family
/// (every other size in a family's range loads too).
pub fn names() -> Vec<String> {
    CATALOG
        .iter()
        .map(|(n, _)| n.to_string())
        .chain(
            FAMILIES
                .iter()
                .flat_map(|f| f.listed.iter().map(|n| f.name_for(*n))),
        )
        .collect()
}
