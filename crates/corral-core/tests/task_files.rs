//! Task files: every error names the field that is wrong and says how to fix it, and no
//! task file — however broken — makes parsing or validation panic.

use corral_core::catalog::CATALOG;
use corral_core::task::{Task, TaskSpec};
use corral_core::TaskError;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Workspace (inner rectangle [-0.15, 0.15]²) and two classes; top-level keys must come
/// before it.
const HEADER: &str = r#"
[workspace]
size = [0.40, 0.40]
out_of_bounds = 0.05

[[classes]]
name = "red"

[[classes]]
name = "blue"
"#;

/// Two well-separated objects.
const OBJECTS: &str = r#"
[[objects]]
id = 1
class = "red"
shape = { type = "box", size = [0.04, 0.04] }
pose = [-0.08, 0.0, 0.0]

[[objects]]
id = 2
class = "blue"
shape = { type = "circle", radius = 0.02 }
pose = [0.08, 0.0, 0.0]
"#;

const GOAL: &str = r#"
[[goal.regions]]
class = "red"
circles = [{ center = [-0.1, 0.1], radius = 0.04 }]
"#;

fn text(parts: &[&str]) -> String {
    parts.concat()
}

fn check(text: &str) -> Result<Task, TaskError> {
    TaskSpec::from_toml(text, "test.toml").and_then(|s| s.validate(None))
}

/// The Display text of the error `text` must produce.
fn error_of(text: &str) -> String {
    match check(text) {
        Ok(t) => panic!(
            "expected an error, but the task validated ({} objects):\n{text}",
            t.len()
        ),
        Err(e) => e.to_string(),
    }
}

#[track_caller]
fn assert_mentions(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(
            msg.contains(p),
            "error message does not mention `{p}`:\n  {msg}"
        );
    }
}

#[track_caller]
fn assert_field(text: &str, field: &str, parts: &[&str]) -> String {
    let err = check(text).expect_err("expected a validation error");
    match &err {
        TaskError::Invalid { field: f, .. } => assert_eq!(f, field, "wrong field in: {err}"),
        other => panic!("expected TaskError::Invalid for `{field}`, got {other:?}"),
    }
    let msg = err.to_string();
    assert_mentions(&msg, &[field]);
    assert_mentions(&msg, parts);
    msg
}

#[test]
fn base_task_is_valid() {
    let t = check(&text(&[HEADER, OBJECTS, GOAL])).unwrap();
    assert_eq!(t.len(), 2);
    assert_eq!(t.classes.len(), 2);
}

#[test]
fn overlapping_objects_name_both_ids() {
    let objs = OBJECTS.replace("pose = [0.08, 0.0, 0.0]", "pose = [-0.06, 0.01, 0.0]");
    let msg = assert_field(
        &text(&[HEADER, &objs, GOAL]),
        "objects[1].pose",
        &["object 2 overlaps object 1", "objects[0]", "move one"],
    );
    assert!(
        !msg.starts_with("test.toml"),
        "no file name before Task::load attaches it: {msg}"
    );
}

#[test]
fn overlap_with_an_obstacle() {
    let obstacle =
        "\n[[obstacles]]\npolygon = [[-0.1, -0.03], [-0.06, -0.03], [-0.06, 0.03], [-0.1, 0.03]]\n";
    assert_field(
        &text(&[HEADER, obstacle, OBJECTS, GOAL]),
        "objects[0].pose",
        &["overlaps obstacles[0]", "move it"],
    );
}

#[test]
fn object_in_the_out_of_bounds_band_is_off_the_table() {
    // 0.17 is on the table (|x| ≤ 0.2) but in the 0.05 m band (inner |x| ≤ 0.15).
    let objs = OBJECTS.replace("pose = [0.08, 0.0, 0.0]", "pose = [0.17, 0.0, 0.0]");
    assert_field(
        &text(&[HEADER, &objs, GOAL]),
        "objects[1].pose",
        &["off the table", "[-0.150, 0.150]", "out-of-bounds band"],
    );
    // exactly on the inner boundary is fine
    let objs = OBJECTS.replace("pose = [0.08, 0.0, 0.0]", "pose = [0.15, 0.0, 0.0]");
    check(&text(&[HEADER, &objs, GOAL])).unwrap();
    // far away as well
    let objs = OBJECTS.replace("pose = [-0.08, 0.0, 0.0]", "pose = [-3.0, 0.0, 0.0]");
    assert_field(
        &text(&[HEADER, &objs, GOAL]),
        "objects[0].pose",
        &["off the table"],
    );
}

#[test]
fn unknown_class_in_objects_and_goal() {
    let objs = OBJECTS.replace("class = \"blue\"", "class = \"bleu\"");
    assert_field(
        &text(&[HEADER, &objs, GOAL]),
        "objects[1].class",
        &[
            "unknown class `bleu`",
            "\"red\"",
            "\"blue\"",
            "add a [[classes]] entry",
        ],
    );
    let goal = GOAL.replace("class = \"red\"", "class = \"green\"");
    assert_field(
        &text(&[HEADER, OBJECTS, &goal]),
        "goal.regions[0].class",
        &["unknown class `green`", "add a [[classes]] entry"],
    );
    let generate = "\n[[generate]]\nclass = \"purple\"\ncount = 1\nshape = { type = \"circle\", radius = 0.01 }\n";
    assert_field(
        &text(&[HEADER, OBJECTS, generate, GOAL]),
        "generate[0].class",
        &["unknown class `purple`"],
    );
}

#[test]
fn empty_goals() {
    // no goal section at all
    assert_field(
        &text(&[HEADER, OBJECTS]),
        "goal",
        &["empty goal", "add [[goal.regions]]"],
    );
    // a region group without regions
    let goal = "\n[[goal.regions]]\nclass = \"red\"\n";
    assert_field(
        &text(&[HEADER, OBJECTS, goal]),
        "goal.regions[0]",
        &["empty goal", "`circles` or `polygons`"],
    );
    // a class without objects
    let objs = OBJECTS.replace("class = \"red\"", "class = \"blue\"");
    assert_field(
        &text(&[HEADER, &objs, GOAL]),
        "goal.regions[0]",
        &["constrains no objects", "check its class"],
    );
    // both class and objects, or neither
    let goal = "\n[[goal.regions]]\nclass = \"red\"\nobjects = [1]\ncircles = [{ center = [0.0, 0.0], radius = 0.1 }]\n";
    assert_field(
        &text(&[HEADER, OBJECTS, goal]),
        "goal.regions[0]",
        &["exactly one of"],
    );
    let goal = "\n[[goal.regions]]\ncircles = [{ center = [0.0, 0.0], radius = 0.1 }]\n";
    assert_field(
        &text(&[HEADER, OBJECTS, goal]),
        "goal.regions[0]",
        &["exactly one of"],
    );
    // no objects at all
    assert_field(
        &text(&[HEADER, GOAL]),
        "objects",
        &["no objects", "add [[objects]]"],
    );
}

#[test]
fn unknown_shape_type_is_a_parse_error_with_line() {
    let objs = OBJECTS.replace("type = \"circle\"", "type = \"hexagon\"");
    let t = text(&[HEADER, &objs, GOAL]);
    let line = t.lines().position(|l| l.contains("hexagon")).unwrap() + 1;
    let err = check(&t).unwrap_err();
    assert!(matches!(err, TaskError::Parse { .. }), "{err:?}");
    let msg = err.to_string();
    assert_mentions(
        &msg,
        &[
            "test.toml",
            "hexagon",
            "box",
            "compound",
            &format!("line {line}"),
        ],
    );
}

#[test]
fn non_convex_polygon_shape() {
    let l_shape = "shape = { type = \"polygon\", points = [[0.0, 0.0], [0.04, 0.0], [0.04, 0.01], [0.01, 0.01], [0.01, 0.04], [0.0, 0.04]] }";
    let objs = OBJECTS.replace("shape = { type = \"box\", size = [0.04, 0.04] }", l_shape);
    assert_field(
        &text(&[HEADER, &objs, GOAL]),
        "objects[0].shape.points",
        &["convex", "type = \"compound\""],
    );
    // too few vertices
    let objs = OBJECTS.replace(
        "shape = { type = \"box\", size = [0.04, 0.04] }",
        "shape = { type = \"polygon\", points = [[0.0, 0.0], [0.04, 0.0]] }",
    );
    assert_field(
        &text(&[HEADER, &objs, GOAL]),
        "objects[0].shape.points",
        &["at least 3 vertices"],
    );
    // and inside a compound
    let compound = "shape = { type = \"compound\", parts = [{ type = \"box\", size = [0.02, 0.02] }, { type = \"polygon\", points = [[0.0, 0.0], [0.02, 0.02], [0.02, 0.0], [0.0, 0.02]], offset = [0.02, 0.0, 0.0] }] }";
    let objs = OBJECTS.replace("shape = { type = \"box\", size = [0.04, 0.04] }", compound);
    assert_field(
        &text(&[HEADER, &objs, GOAL]),
        "objects[0].shape.parts[1].points",
        &["convex"],
    );
    // an empty compound
    let objs = OBJECTS.replace(
        "shape = { type = \"box\", size = [0.04, 0.04] }",
        "shape = { type = \"compound\", parts = [] }",
    );
    assert_field(
        &text(&[HEADER, &objs, GOAL]),
        "objects[0].shape.parts",
        &["at least one part"],
    );
}

#[test]
fn negative_sizes() {
    let objs = OBJECTS.replace("size = [0.04, 0.04]", "size = [0.04, -0.04]");
    assert_field(
        &text(&[HEADER, &objs, GOAL]),
        "objects[0].shape.size",
        &["must be positive", "-0.04"],
    );
    let objs = OBJECTS.replace("radius = 0.02", "radius = 0.0");
    assert_field(
        &text(&[HEADER, &objs, GOAL]),
        "objects[1].shape.radius",
        &["must be positive"],
    );
    let goal = GOAL.replace("radius = 0.04", "radius = -0.04");
    assert_field(
        &text(&[HEADER, OBJECTS, &goal]),
        "goal.regions[0].circles[0].radius",
        &["must be positive"],
    );
    let ws = HEADER.replace("out_of_bounds = 0.05", "out_of_bounds = -0.05");
    assert_field(
        &text(&[&ws, OBJECTS, GOAL]),
        "workspace.out_of_bounds",
        &["≥ 0"],
    );
    let ws = HEADER.replace("size = [0.40, 0.40]", "size = [0.40, -0.40]");
    assert_field(
        &text(&[&ws, OBJECTS, GOAL]),
        "workspace",
        &["positive width and height"],
    );
    let objs = OBJECTS.replace(
        "pose = [0.08, 0.0, 0.0]",
        "pose = [0.08, 0.0, 0.0]\nmass = -1.0",
    );
    assert_field(
        &text(&[HEADER, &objs, GOAL]),
        "objects[1].mass",
        &["positive number of kilograms"],
    );
    let objs = OBJECTS.replace(
        "pose = [0.08, 0.0, 0.0]",
        "pose = [0.08, 0.0, 0.0]\nfriction = -0.1",
    );
    assert_field(
        &text(&[HEADER, &objs, GOAL]),
        "objects[1].friction",
        &["≥ 0"],
    );
    let generate = "\n[[generate]]\nclass = \"red\"\ncount = 2\ngap = -0.01\nshape = { type = \"circle\", radius = 0.01 }\n";
    assert_field(
        &text(&[HEADER, OBJECTS, generate, GOAL]),
        "generate[0].gap",
        &["≥ 0"],
    );
}

#[test]
fn duplicate_id() {
    let objs = OBJECTS.replace("id = 2", "id = 1");
    assert_field(
        &text(&[HEADER, &objs, GOAL]),
        "objects[1].id",
        &["id 1 is used twice", "unique"],
    );
}

#[test]
fn nan_and_infinity() {
    let objs = OBJECTS.replace("pose = [0.08, 0.0, 0.0]", "pose = [0.08, nan, 0.0]");
    assert_field(
        &text(&[HEADER, &objs, GOAL]),
        "objects[1].pose",
        &["NaN", "finite value"],
    );
    let objs = OBJECTS.replace("pose = [0.08, 0.0, 0.0]", "pose = [0.08, 0.0, inf]");
    assert_field(
        &text(&[HEADER, &objs, GOAL]),
        "objects[1].pose",
        &["infinite"],
    );
    let ws = HEADER.replace("size = [0.40, 0.40]", "size = [nan, 0.40]");
    assert_field(&text(&[&ws, OBJECTS, GOAL]), "workspace.size", &["NaN"]);
    let goal = GOAL.replace("center = [-0.1, 0.1]", "center = [-0.1, -inf]");
    assert_field(
        &text(&[HEADER, OBJECTS, &goal]),
        "goal.regions[0].circles[0]",
        &["infinite"],
    );
    let budget = format!("budget_s = nan\n{HEADER}");
    assert_field(
        &text(&[&budget, OBJECTS, GOAL]),
        "budget_s",
        &["positive number of seconds"],
    );
}

#[test]
fn assign_needs_a_region_per_object() {
    let objs = OBJECTS.replace("class = \"blue\"", "class = \"red\"");
    let goal = GOAL.replace("class = \"red\"", "class = \"red\"\nmode = \"assign\"");
    assert_field(
        &text(&[HEADER, &objs, &goal]),
        "goal.regions[0].mode",
        &["one region per object", "2 objects but 1 regions"],
    );
    // any-mode may share a region
    check(&text(&[HEADER, &objs, GOAL])).unwrap();
    let err = error_of(&text(&[
        HEADER,
        &objs,
        &GOAL.replace("class = \"red\"", "class = \"red\"\nmode = \"all\""),
    ]));
    assert_mentions(
        &err,
        &["test.toml", "unknown variant `all`", "any", "assign"],
    );
}

#[test]
fn unknown_object_ids_in_goals() {
    let goal = "\n[[goal.poses]]\nobject = 7\npose = [0.0, 0.0, 0.0]\n";
    assert_field(
        &text(&[HEADER, OBJECTS, goal]),
        "goal.poses[0].object",
        &["unknown object id 7"],
    );
    let goal =
        "\n[[goal.regions]]\nobjects = [1, 9]\ncircles = [{ center = [0.0, 0.0], radius = 0.1 }]\n";
    assert_field(
        &text(&[HEADER, OBJECTS, goal]),
        "goal.regions[0].objects",
        &["unknown object id 9"],
    );
    let goal = "\n[[goal.poses]]\nobject = 1\npose = [0.0, 0.0, 0.0]\nposition_tolerance = 0.0\n";
    assert_field(
        &text(&[HEADER, OBJECTS, goal]),
        "goal.poses[0]",
        &["tolerances must be positive"],
    );
}

#[test]
fn generator_that_cannot_place_its_objects() {
    let generate = "\n[[generate]]\nclass = \"blue\"\ncount = 200\nshape = { type = \"box\", size = [0.04, 0.04] }\n";
    assert_field(
        &text(&[HEADER, OBJECTS, generate, GOAL]),
        "generate[0].count",
        &[
            "could only place",
            "of 200 objects",
            "seed 0",
            "lower `count`",
        ],
    );
    let generate = "\n[[generate]]\nclass = \"blue\"\ncount = 2\nregion = [[0.1, 0.1], [0.12, 0.12]]\nshape = { type = \"box\", size = [0.04, 0.04] }\n";
    assert_field(
        &text(&[HEADER, OBJECTS, generate, GOAL]),
        "generate[0].region",
        &["smaller than one object", "enlarge"],
    );
}

#[test]
fn generated_ids_do_not_overflow() {
    // An explicit id of u32::MAX used to overflow `max + 1` when choosing generated ids.
    let objs = OBJECTS.replace("id = 2", "id = 4294967295");
    let generate = "\n[[generate]]\nclass = \"blue\"\ncount = 3\nshape = { type = \"circle\", radius = 0.01 }\n";
    let t = check(&text(&[HEADER, &objs, generate, GOAL])).unwrap();
    let mut ids: Vec<u32> = t.objects.iter().map(|o| o.id.0).collect();
    assert_eq!(ids.len(), 5);
    ids.sort();
    ids.dedup();
    assert_eq!(ids.len(), 5, "generated ids must be unique");
}

#[test]
fn generated_objects_keep_their_gap() {
    let generate = "\n[[generate]]\nclass = \"blue\"\ncount = 12\ngap = 0.01\nshape = { type = \"box\", size = [0.03, 0.03] }\n";
    let t = check(&text(&[HEADER, OBJECTS, generate, GOAL])).unwrap();
    for a in 0..t.len() {
        for b in (a + 1)..t.len() {
            let (sa, sb) = (&t.objects[a].shape, &t.objects[b].shape);
            assert!(
                !sa.overlaps(&t.initial.poses[a], sb, &t.initial.poses[b], 0.0),
                "objects {a} and {b} overlap"
            );
        }
        // generated footprints stay on the inner table
        if a >= 2 {
            let (lo, hi) = t.workspace.inner();
            let mut pts = Vec::new();
            t.objects[a]
                .shape
                .hull_points(&t.initial.poses[a], &mut pts);
            assert!(pts.iter().all(|p| p.x >= lo.x - 1e-12
                && p.x <= hi.x + 1e-12
                && p.y >= lo.y - 1e-12
                && p.y <= hi.y + 1e-12));
        }
    }
}

#[test]
fn unknown_keys_are_rejected() {
    let t = format!("colour = \"red\"\n{HEADER}{OBJECTS}{GOAL}");
    let err = check(&t).unwrap_err();
    assert!(matches!(err, TaskError::Parse { .. }), "{err:?}");
    assert_mentions(
        &err.to_string(),
        &["test.toml", "unknown field `colour`", "line 1", "`name`"],
    );
    let objs = OBJECTS.replace("id = 2", "id = 2\nweight = 0.1");
    assert_mentions(
        &error_of(&text(&[HEADER, &objs, GOAL])),
        &["unknown field `weight`", "`mass`"],
    );
    let goal = GOAL.replace("radius = 0.04", "radius = 0.04, centre = [0.0, 0.0]");
    assert_mentions(
        &error_of(&text(&[HEADER, OBJECTS, &goal])),
        &["unknown field `centre`"],
    );
}

#[test]
fn missing_workspace() {
    let ws = HEADER.replace("size = [0.40, 0.40]\n", "");
    assert_field(
        &text(&[&ws, OBJECTS, GOAL]),
        "workspace",
        &["give either `size = [width, height]`", "`min` and `max`"],
    );
    let ws = HEADER.replace("size = [0.40, 0.40]", "min = [-0.2, -0.2]");
    assert_field(
        &text(&[&ws, OBJECTS, GOAL]),
        "workspace",
        &["both `min` and `max`"],
    );
    let ws = HEADER.replace(
        "size = [0.40, 0.40]",
        "min = [-0.2, -0.2]\nmax = [0.2, 0.2]",
    );
    check(&text(&[&ws, OBJECTS, GOAL])).unwrap();
    let no_ws = HEADER.replace(
        "[workspace]\nsize = [0.40, 0.40]\nout_of_bounds = 0.05\n",
        "",
    );
    assert_mentions(
        &error_of(&text(&[&no_ws, OBJECTS, GOAL])),
        &["test.toml", "missing field `workspace`"],
    );
    let ws = HEADER.replace("out_of_bounds = 0.05", "out_of_bounds = 0.2");
    assert_field(
        &text(&[&ws, OBJECTS, GOAL]),
        "workspace.out_of_bounds",
        &["non-empty inner rectangle"],
    );
}

#[test]
fn other_field_errors() {
    let cls = HEADER.replace("name = \"blue\"", "name = \"red\"");
    assert_field(
        &text(&[&cls, OBJECTS, GOAL]),
        "classes[1].name",
        &["declared twice"],
    );
    let cls = HEADER.replace("name = \"blue\"", "name = \"blue\"\ncolor = \"blue\"");
    assert_field(
        &text(&[&cls, OBJECTS, GOAL]),
        "classes[1].color",
        &["#rrggbb"],
    );
    let obstacle = "\n[[obstacles]]\npolygon = [[0.0, 0.1], [0.05, 0.1]]\n";
    assert_field(
        &text(&[HEADER, obstacle, OBJECTS, GOAL]),
        "obstacles[0].polygon",
        &["convex polygon"],
    );
    let goal = "\n[[goal.regions]]\nclass = \"red\"\npolygons = [[[0.0, 0.0], [0.1, 0.0], [0.1, 0.1], [0.05, 0.02], [0.0, 0.1]]]\n";
    assert_field(
        &text(&[HEADER, OBJECTS, goal]),
        "goal.regions[0].polygons[0]",
        &["convex"],
    );
    let pusher = "\n[pusher]\ntype = \"disk\"\nradius = -0.01\n";
    assert_field(
        &text(&[HEADER, OBJECTS, GOAL, pusher]),
        "pusher",
        &["positive"],
    );
    let clusters = "\n[goal.clusters]\nepsilon = 0.0\n";
    assert_field(
        &text(&[HEADER, OBJECTS, clusters]),
        "goal.clusters.epsilon",
        &["positive"],
    );
    let one_class = HEADER.replace("\n[[classes]]\nname = \"blue\"\n", "");
    let objs = OBJECTS.replace("class = \"blue\"", "class = \"red\"");
    assert_field(
        &text(&[&one_class, &objs, clusters.replace("0.0", "0.02").as_str()]),
        "goal.clusters",
        &["at least two classes"],
    );
}

fn temp_file(name: &str, contents: &str) -> std::path::PathBuf {
    let path = std::env::temp_dir().join(format!("corral-core-test-{}-{name}", std::process::id()));
    std::fs::write(&path, contents).unwrap();
    path
}

#[test]
fn task_load_names_the_file() {
    let objs = OBJECTS.replace("pose = [0.08, 0.0, 0.0]", "pose = [-0.06, 0.01, 0.0]");
    let path = temp_file("overlap.toml", &text(&[HEADER, &objs, GOAL]));
    let p = path.to_str().unwrap();
    let msg = Task::load(p, None).unwrap_err().to_string();
    std::fs::remove_file(&path).ok();
    assert!(msg.starts_with(&format!("{p}: objects[1].pose: ")), "{msg}");
    assert_mentions(&msg, &["object 2 overlaps object 1"]);

    let path = temp_file(
        "parse.toml",
        &text(&[
            HEADER,
            &OBJECTS.replace("type = \"circle\"", "type = \"hexagon\""),
            GOAL,
        ]),
    );
    let p = path.to_str().unwrap();
    let msg = Task::load(p, None).unwrap_err().to_string();
    std::fs::remove_file(&path).ok();
    assert!(msg.starts_with(&format!("{p}: ")), "{msg}");
    assert_mentions(&msg, &["hexagon"]);

    let path = temp_file("ok.toml", &text(&[HEADER, OBJECTS, GOAL]));
    let t = Task::load(path.to_str().unwrap(), Some(3));
    std::fs::remove_file(&path).ok();
    assert_eq!(t.unwrap().len(), 2);
}

#[test]
fn catalog_errors_name_the_catalog_entry_and_unknown_names_list_the_catalog() {
    let err = Task::load("ocp/sort-goals-25", None).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, TaskError::NotFound { .. }));
    assert_mentions(
        &msg,
        &["`ocp/sort-goals-25` is neither a task file nor a catalog name"],
    );
    for (name, _) in CATALOG {
        assert_mentions(&msg, &[name]);
    }
    // catalog names load, with the seed
    let t = Task::load("test/sort-4", Some(1)).unwrap();
    assert_eq!((t.len(), t.seed), (4, 1));
}

fn assert_same_instance(a: &Task, b: &Task, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: object count");
    for (i, (oa, ob)) in a.objects.iter().zip(&b.objects).enumerate() {
        assert_eq!(oa.id, ob.id, "{what}: object {i} id");
        assert_eq!(
            a.classes[oa.class.0 as usize].name, b.classes[ob.class.0 as usize].name,
            "{what}: object {i} class"
        );
        assert_eq!(oa.shape.parts, ob.shape.parts, "{what}: object {i} shape");
        assert_eq!(
            oa.shape.symmetry, ob.shape.symmetry,
            "{what}: object {i} symmetry"
        );
        assert_eq!(
            (oa.mass, oa.friction),
            (ob.mass, ob.friction),
            "{what}: object {i} mass/friction"
        );
        let (pa, pb) = (a.initial.poses[i], b.initial.poses[i]);
        assert!(
            (pa.x - pb.x).abs() <= 1e-6
                && (pa.y - pb.y).abs() <= 1e-6
                && (pa.theta - pb.theta).abs() <= 1e-6,
            "{what}: object {i} pose {pa:?} vs {pb:?}"
        );
    }
    assert_eq!(a.goal.terms.len(), b.goal.terms.len(), "{what}: goal terms");
    assert_eq!(a.workspace, b.workspace, "{what}: workspace");
    assert_eq!(a.pusher, b.pusher, "{what}: pusher");
    assert_eq!(a.obstacles, b.obstacles, "{what}: obstacles");
}

#[test]
fn catalog_validates_and_round_trips() {
    for (name, src) in CATALOG {
        let spec = TaskSpec::from_toml(src, name).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(spec.name, *name, "catalog name and `name` field differ");
        for seed in 0..5 {
            let t = spec
                .validate(Some(seed))
                .unwrap_or_else(|e| panic!("{name} seed {seed}: {e}"));
            assert_eq!(t.seed, seed);
            assert!(
                t.valid(&t.initial),
                "{name} seed {seed}: initial state leaves the workspace"
            );
            let inst = t.instance_spec();
            assert!(inst.generate.is_empty() && inst.seed.is_none());
            let toml = inst.to_toml();
            let back = TaskSpec::from_toml(&toml, "instance.toml")
                .unwrap_or_else(|e| panic!("{name} seed {seed}: {e}\n{toml}"));
            assert_eq!(
                back, inst,
                "{name} seed {seed}: to_toml/from_toml changed the spec"
            );
            // the instance does not depend on the seed any more
            for s2 in [None, Some(seed + 17)] {
                let t2 = back.validate(s2).unwrap_or_else(|e| {
                    panic!("{name} seed {seed}: instance does not validate: {e}")
                });
                assert_same_instance(&t, &t2, &format!("{name} seed {seed}"));
            }
        }
        // same seed ⇒ same instance; the file's seed is the default
        let a = spec.validate(Some(3)).unwrap();
        let b = spec.validate(Some(3)).unwrap();
        assert_eq!(a.initial, b.initial, "{name}: seed 3 is not reproducible");
        assert_eq!(
            spec.validate(None).unwrap().initial,
            spec.validate(Some(spec.seed.unwrap_or(0))).unwrap().initial
        );
    }
}

#[test]
fn seeds_change_generated_instances() {
    let spec = TaskSpec::from_toml(
        corral_core::catalog::source("ocp/sort-goals-24").unwrap(),
        "x",
    )
    .unwrap();
    let a = spec.validate(Some(0)).unwrap();
    let b = spec.validate(Some(1)).unwrap();
    assert_ne!(a.initial, b.initial);
}

// ---------------------------------------------------------------------------------------
// The documentation's example.

const DOC: &str = include_str!("../../../docs/task-format.md");

fn first_toml_block(md: &str) -> &str {
    let start = md
        .find("```toml\n")
        .expect("docs/task-format.md has no ```toml block")
        + "```toml\n".len();
    let len = md[start..]
        .find("\n```")
        .expect("unterminated ```toml block");
    &md[start..start + len + 1]
}

#[test]
fn documented_example_validates_and_uses_every_feature() {
    use corral_core::goal::{GoalTerm, RegionMode};
    use corral_core::scene::Pusher;
    let src = first_toml_block(DOC);
    let spec = TaskSpec::from_toml(src, "docs/task-format.md").unwrap_or_else(|e| panic!("{e}"));
    let t = spec
        .validate(None)
        .unwrap_or_else(|e| panic!("docs/task-format.md: {e}"));
    assert!(
        spec.classes.len() >= 2
            && !spec.obstacles.is_empty()
            && !spec.objects.is_empty()
            && !spec.generate.is_empty()
    );
    assert!(
        spec.objects
            .iter()
            .any(|o| matches!(o.shape, corral_core::task::ShapeSpec::Compound { .. })),
        "a compound shape"
    );
    assert!(
        t.objects.iter().any(|o| o.shape.parts.len() >= 2),
        "a non-convex compound object"
    );
    let modes: Vec<RegionMode> = t
        .goal
        .terms
        .iter()
        .filter_map(|g| {
            if let GoalTerm::Regions(r) = g {
                Some(r.mode)
            } else {
                None
            }
        })
        .collect();
    assert!(
        modes.contains(&RegionMode::Any) && modes.contains(&RegionMode::Assign),
        "both region modes"
    );
    assert!(
        t.goal
            .terms
            .iter()
            .any(|g| matches!(g, GoalTerm::Poses { .. })),
        "a pose goal"
    );
    assert!(
        matches!(t.pusher, Pusher::Fence { .. } | Pusher::Disk { .. }) && spec.pusher.is_some(),
        "a pusher"
    );
    // the example's instance is reproducible and round-trips
    let back = TaskSpec::from_toml(&t.instance_spec().to_toml(), "instance.toml")
        .unwrap()
        .validate(None)
        .unwrap();
    assert_same_instance(&t, &back, "doc example");
    // every catalog name is documented
    for (name, _) in CATALOG {
        assert!(
            DOC.contains(name),
            "docs/task-format.md does not list catalog task {name}"
        );
    }
}

// ---------------------------------------------------------------------------------------
// No panic on any task file.

/// A small hand-written task exercising every section.
const EVERYTHING: &str = r##"
name = "everything"
seed = 4
budget_s = 10.0

[workspace]
min = [-0.25, -0.2]
max = [0.25, 0.2]
out_of_bounds = 0.03

[[classes]]
name = "a"
color = "#102030"

[[classes]]
name = "b"

[[obstacles]]
polygon = [[0.15, 0.1], [0.2, 0.1], [0.2, 0.15], [0.15, 0.15]]

[[objects]]
id = 10
class = "a"
shape = { type = "compound", symmetry = 1, parts = [
    { type = "box", size = [0.06, 0.015], offset = [0.0, 0.0225, 0.0] },
    { type = "box", size = [0.015, 0.045], offset = [0.0, -0.0075, 0.0] },
] }
pose = [-0.1, 0.05, 0.3]
mass = 0.08
friction = 0.3

[[objects]]
id = 4294967295
class = "b"
shape = { type = "polygon", points = [[0.0, 0.0], [0.03, 0.0], [0.0, 0.03]] }
pose = [0.0, -0.1, 0.0]

[[generate]]
class = "b"
count = 5
shape = { type = "circle", radius = 0.012 }
region = [[-0.2, -0.17], [0.1, 0.0]]
gap = 0.002
rotate = false

[[goal.regions]]
class = "b"
mode = "assign"
circles = [{ center = [0.1, -0.1], radius = 0.02 }, { center = [0.14, -0.1], radius = 0.02 }, { center = [0.1, -0.14], radius = 0.02 }]
polygons = [[[-0.2, -0.17], [-0.15, -0.17], [-0.15, -0.12], [-0.2, -0.12]], [[0.0, 0.1], [0.05, 0.1], [0.05, 0.15]], [[-0.05, 0.1], [-0.03, 0.1], [-0.03, 0.12]]]

[[goal.regions]]
objects = [10]
polygons = [[[0.0, 0.0], [0.1, 0.0], [0.1, 0.1], [0.0, 0.1]]]

[[goal.poses]]
object = 10
pose = [0.05, 0.05, 1.5707963]
position_tolerance = 0.01
rotation_tolerance = 0.1
symmetry = 1

[goal.clusters]
epsilon = 0.02
rho = 0.05
lambda = 0.5

[pusher]
type = "fence"
width = 0.05
thickness = 0.01
"##;

fn number_spans(s: &str) -> Vec<(usize, usize)> {
    let b = s.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts =
            b[i].is_ascii_digit() || (b[i] == b'-' && i + 1 < b.len() && b[i + 1].is_ascii_digit());
        let glued =
            i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_' || b[i - 1] == b'.');
        if starts && !glued {
            let mut j = i + 1;
            while j < b.len()
                && (b[j].is_ascii_digit()
                    || b[j] == b'.'
                    || b[j] == b'e'
                    || b[j] == b'E'
                    || ((b[j] == b'-' || b[j] == b'+') && (b[j - 1] == b'e' || b[j - 1] == b'E')))
            {
                j += 1;
            }
            out.push((i, j));
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

const REPLACEMENTS: &[&str] = &[
    "-1",
    "0",
    "1",
    "1e300",
    "-1e300",
    "1e308",
    "nan",
    "inf",
    "-inf",
    "-0.0",
    "4294967295",
    "0.5",
    "2",
    "1e-300",
];

fn mutate(src: &str, rng: &mut ChaCha8Rng) -> String {
    let mut s = src.to_string();
    let n = rng.random_range(1..=3);
    for _ in 0..n {
        match rng.random_range(0..6) {
            0 => {
                // delete a line
                let lines: Vec<&str> = s.lines().collect();
                if !lines.is_empty() {
                    let k = rng.random_range(0..lines.len());
                    s = lines
                        .iter()
                        .enumerate()
                        .filter(|(i, _)| *i != k)
                        .map(|(_, l)| *l)
                        .collect::<Vec<_>>()
                        .join("\n");
                }
            }
            1 | 2 => {
                // replace a number
                let spans = number_spans(&s);
                if !spans.is_empty() {
                    let (a, b) = spans[rng.random_range(0..spans.len())];
                    let r = REPLACEMENTS[rng.random_range(0..REPLACEMENTS.len())];
                    s.replace_range(a..b, r);
                }
            }
            3 => {
                // swap two neighbouring characters
                let chars: Vec<char> = s.chars().collect();
                if chars.len() >= 2 {
                    let k = rng.random_range(0..chars.len() - 1);
                    let mut c = chars;
                    c.swap(k, k + 1);
                    s = c.into_iter().collect();
                }
            }
            4 => {
                // truncate
                let chars: Vec<char> = s.chars().collect();
                let k = rng.random_range(0..=chars.len());
                s = chars[..k].iter().collect();
            }
            _ => {
                // duplicate a line
                let lines: Vec<&str> = s.lines().collect();
                if !lines.is_empty() {
                    let k = rng.random_range(0..lines.len());
                    let mut v: Vec<&str> = lines.clone();
                    v.insert(k, lines[k]);
                    s = v.join("\n");
                }
            }
        }
    }
    s
}

/// Parses, validates and, when valid, evaluates the goal on the initial arrangement.
fn exercise(text: &str) -> Result<(), String> {
    let r = catch_unwind(AssertUnwindSafe(|| {
        match TaskSpec::from_toml(text, "fuzz.toml").and_then(|s| s.validate(Some(0))) {
            Ok(t) => {
                let report = t.goal.report(&t, &t.initial);
                let mut grad = Vec::new();
                let h = t.goal.heuristic_and_gradient(&t, &t.initial, &mut grad);
                assert_eq!(report.at_goal.len(), t.len());
                assert!(h >= 0.0 || h.is_nan());
                true
            }
            Err(e) => {
                let _ = e.to_string();
                false
            }
        }
    }));
    match r {
        Ok(_) => Ok(()),
        Err(p) => Err(p
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default()),
    }
}

#[test]
fn no_panic_on_any_task_file() {
    let mut sources: Vec<&str> = CATALOG.iter().map(|(_, s)| *s).collect();
    let base = text(&[HEADER, OBJECTS, GOAL]);
    sources.push(EVERYTHING);
    sources.push(&base);
    sources.push(first_toml_block(DOC));
    sources.push("");
    sources.push("[workspace]\nsize = [0.1, 0.1]\n[[classes]]\nname = \"x\"\n[[generate]]\nclass = \"x\"\ncount = 0\nshape = { type = \"circle\", radius = 0.01 }\n");
    for s in &sources {
        exercise(s).unwrap_or_else(|m| panic!("panic `{m}` on unmodified source:\n{s}"));
    }
    // the hand-written task is itself valid
    check(EVERYTHING).unwrap();

    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let mut failures = Vec::new();
    let mut valid = 0;
    let per_source = 400 / sources.len() + 1;
    for s in &sources {
        for _ in 0..per_source {
            let m = mutate(s, &mut rng);
            match exercise(&m) {
                Ok(()) => {
                    if check(&m).is_ok() {
                        valid += 1;
                    }
                }
                Err(msg) => failures.push((msg, m)),
            }
        }
    }
    if let Some((msg, text)) = failures.first() {
        panic!(
            "{} of the mutated task files panicked; first: `{msg}` on\n{text}",
            failures.len()
        );
    }
    assert!(
        valid > 20,
        "the mutations should leave some tasks valid ({valid})"
    );
}

#[test]
fn hand_written_task_round_trips() {
    let t = check(EVERYTHING).unwrap();
    assert_eq!(t.seed, 4, "the file's seed is the default");
    assert_eq!(t.len(), 7);
    assert!(t.objects.iter().any(|o| o.id.0 == u32::MAX));
    let toml = t.instance_spec().to_toml();
    let back =
        TaskSpec::from_toml(&toml, "instance.toml").unwrap_or_else(|e| panic!("{e}\n{toml}"));
    assert_same_instance(&t, &back.validate(None).unwrap(), "hand-written");
}

#[test]
fn unknown_keys_in_shapes_and_parts_are_rejected() {
    // These used to be ignored silently (a misspelt `offset` put the part at the origin).
    let cases = [
        ("shape = { type = \"box\", size = [0.04, 0.04], radius = 3.0 }", "unknown field `radius`"),
        ("shape = { type = \"polygon\", points = [[0.0, 0.0], [0.04, 0.0], [0.0, 0.04]], symetry = 2 }", "unknown field `symetry`"),
        ("shape = { type = \"compound\", parts = [{ type = \"box\", size = [0.04, 0.04], ofset = [0.01, 0.0, 0.0] }] }", "unknown field `ofset`"),
        ("shape = { type = \"compound\", parts = [{ type = \"circle\", radius = 0.01, size = [0.04, 0.04] }] }", "unknown field `size`"),
        ("shape = { type = \"compound\", parts = [{ type = \"hexagon\", size = [0.04, 0.04] }] }", "unknown variant `hexagon`"),
        ("shape = { type = \"compound\", parts = [{ size = [0.04, 0.04] }] }", "missing field `type`"),
    ];
    for (shape, expect) in cases {
        let objs = OBJECTS.replace("shape = { type = \"box\", size = [0.04, 0.04] }", shape);
        let t = text(&[HEADER, &objs, GOAL]);
        let err = check(&t).unwrap_err();
        assert!(matches!(err, TaskError::Parse { .. }), "{err:?}");
        let line = t
            .lines()
            .position(|l| {
                l.starts_with("shape = { type = \"")
                    && l != "shape = { type = \"circle\", radius = 0.02 }"
            })
            .unwrap()
            + 1;
        assert_mentions(
            &err.to_string(),
            &["test.toml", expect, &format!("line {line}")],
        );
    }
    // offsets are read
    let objs = OBJECTS.replace(
        "shape = { type = \"box\", size = [0.04, 0.04] }",
        "shape = { type = \"compound\", parts = [{ type = \"box\", size = [0.02, 0.02], offset = [0.01, 0.0, 0.5] }, { type = \"circle\", radius = 0.01 }] }",
    );
    let t = check(&text(&[HEADER, &objs, GOAL])).unwrap();
    assert_eq!(
        t.objects[0].shape.parts[0].offset,
        corral_core::Pose2::new(0.01, 0.0, 0.5)
    );
    assert_eq!(
        t.objects[0].shape.parts[1].offset,
        corral_core::Pose2::default()
    );
}

/// Regression: sequential random placement jammed for some seeds of a dense catalog task
/// (31 of 32 singulate corner cubes placed), so a benchmark trial failed before it started.
/// Placement now restarts from fresh streams of the same seed.
#[test]
fn singulate_33_instantiates_for_seeds_whose_placement_jammed() {
    for seed in [
        2_078_113_493_803_017u64,
        4_573_314_206_073_210,
        2_706_078_599_848_008,
    ] {
        let t = corral_core::task::Task::load("ocp/singulate-33", Some(seed))
            .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        assert_eq!(t.len(), 33);
    }
    // an instance that placed at the first try is unchanged by the restarts
    let a = corral_core::task::Task::load("ocp/singulate-33", Some(0)).unwrap();
    let spec = corral_core::task::TaskSpec::from_toml(
        corral_core::catalog::source("ocp/singulate-33").unwrap(),
        "catalog",
    )
    .unwrap();
    assert_eq!(spec.validate(Some(0)).unwrap().initial, a.initial);
}

#[test]
fn the_three_finger_pusher_is_a_task_option_and_a_task_file_field() {
    use corral_core::scene::Pusher;
    let mut t = Task::load("test/sort-4", Some(0)).unwrap();
    let rest = t
        .apply_options(&[
            "task.pusher={ type = \"three-finger\", radius = 0.005, spacing = 0.025 }".into(),
            "iterations=10".into(),
        ])
        .unwrap();
    assert_eq!(
        t.pusher,
        Pusher::ThreeFinger {
            radius: 0.005,
            spacing: 0.025
        }
    );
    assert_eq!(rest, vec!["iterations=10".to_string()]);
    t.apply_options(&["task.pusher=disk".into()]).unwrap();
    assert_eq!(t.pusher, Pusher::default());
    // bad values name the option and the fix
    for (bad, needle) in [
        ("task.pusher=trident", "three-finger"),
        (
            "task.pusher={ type = \"three-finger\", radius = 0.02, spacing = 0.03 }",
            "two radii",
        ),
        ("task.colour=red", "task.pusher"),
    ] {
        let e = t.apply_options(&[bad.to_string()]).unwrap_err().to_string();
        assert!(e.contains(needle), "{bad}: {e}");
    }
    // and the same pusher in a task file
    let src = corral_core::catalog::source("test/sort-4").unwrap();
    let with =
        format!("pusher = {{ type = \"three-finger\", radius = 0.006, spacing = 0.03 }}\n{src}");
    let t2 = TaskSpec::from_toml(&with, "inline")
        .unwrap()
        .validate(Some(0))
        .unwrap();
    assert_eq!(t2.pusher, Pusher::THREE_FINGER);
}
