//! The policy file (round trip, bad files), the discretisation, training determinism and the
//! docking pose.

mod common;

use corral_core::math::{symmetric_angle_diff, Pose2, Vec2};
use corral_mdp::{
    bundled, train, MdpError, OffGrid, Policy, TrainParams, TrainSetup, FORMAT_VERSION, MAGIC,
};
use std::sync::OnceLock;

fn quick() -> &'static Policy {
    static P: OnceLock<Policy> = OnceLock::new();
    P.get_or_init(|| train(&TrainSetup::default(), &TrainParams::quick(), &mut ()).unwrap())
}

fn reason(e: MdpError) -> String {
    match e {
        MdpError::BadFile { reason, .. } => reason,
        e => panic!("expected BadFile, got {e:?}"),
    }
}

#[test]
fn binary_round_trip() {
    let p = quick();
    let bytes = p.to_bytes();
    assert_eq!(&bytes[..8], &MAGIC);
    let q = Policy::from_bytes(&bytes).unwrap();
    assert_eq!(&q, p);
    assert_eq!(q.to_bytes(), bytes);
    let dir = std::env::temp_dir().join(format!("corral-mdp-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("q.policy");
    p.save(&f).unwrap();
    assert_eq!(&Policy::load(&f).unwrap(), p);
    std::fs::remove_dir_all(&dir).ok();
    // the bundled policy loads and re-encodes to the same bytes
    let b = bundled().unwrap();
    assert_eq!(b.max_chain(), 2);
    assert_eq!(Policy::from_bytes(&b.to_bytes()).unwrap(), b);
    assert_eq!(b.header().version, FORMAT_VERSION);
    assert!(b.to_bytes().len() < 5_000_000);
}

#[test]
fn bad_files_are_explained() {
    let bytes = quick().to_bytes();
    // wrong magic
    let mut b = bytes.clone();
    b[0] = b'X';
    assert!(reason(Policy::from_bytes(&b).unwrap_err()).contains("wrong magic"));
    // wrong version
    let mut b = bytes.clone();
    b[8..12].copy_from_slice(&(FORMAT_VERSION + 1).to_le_bytes());
    let r = reason(Policy::from_bytes(&b).unwrap_err());
    assert!(r.contains("format version") && r.contains("retrain"), "{r}");
    // truncated anywhere
    for cut in [
        0,
        5,
        10,
        14,
        100,
        bytes.len() / 2,
        bytes.len() - 9,
        bytes.len() - 1,
    ] {
        let r = reason(Policy::from_bytes(&bytes[..cut]).unwrap_err());
        assert!(
            r.contains("truncated") || r.contains("magic") || r.contains("checksum"),
            "cut {cut}: {r}"
        );
    }
    // a flipped byte in the tables
    let mut b = bytes.clone();
    let k = b.len() - 20;
    b[k] ^= 0x55;
    let r = reason(Policy::from_bytes(&b).unwrap_err());
    assert!(r.contains("checksum") || r.contains("table"), "{r}");
    // trailing garbage
    let mut b = bytes.clone();
    b.extend_from_slice(b"more");
    assert!(Policy::from_bytes(&b).is_err());
    // errors name the file
    let dir = std::env::temp_dir().join(format!("corral-mdp-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("broken.policy");
    std::fs::write(&f, &bytes[..bytes.len() / 3]).unwrap();
    let e = Policy::load(&f).unwrap_err().to_string();
    assert!(
        e.contains("broken.policy") && e.contains("truncated"),
        "{e}"
    );
    let e = Policy::load(&dir.join("missing.policy"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("missing.policy") && e.contains("cannot read"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn discretisation_maps_poses_to_their_cells() {
    let p = bundled().unwrap();
    let g = p.grid().clone();
    assert_eq!(g.symmetry, 2);
    assert_eq!(g.heading_bins, 18);
    let c1 = &g.chains[0];
    assert_eq!((c1.lateral_cells, c1.angle_bins), (13, 18));
    // an arbitrary end-effector frame: everything is relative to it
    let ee = Pose2::new(0.31, -0.12, 2.2);
    let at = |x: f64, y: f64, th: f64| ee.compose(&Pose2::new(x, y, th));
    // object flush with the fence, 1 cm to its left, turned 20°; its near corner 1 mm ahead
    let th = 20f64.to_radians();
    let mut pts = Vec::new();
    corral_core::scene::Shape::cuboid(0.095, 0.065)
        .hull_points(&Pose2::new(0.0, 0.0, th), &mut pts);
    let min_x = pts.iter().map(|v| v.x).fold(f64::INFINITY, f64::min);
    let obj = at(0.005 + 0.001 - min_x, 0.01, th);
    // target 2 cm ahead, 0.5 cm right of the object, heading 30° less
    let target = Pose2::from_parts(
        obj.position() + Vec2::new(0.02, -0.005).rotated(ee.theta),
        obj.theta - 30f64.to_radians(),
    );
    let cell = p.cell(&ee, &[obj], &target).unwrap();
    assert_eq!(cell.m, 1);
    assert_eq!(
        cell.config.lateral,
        6 + 2,
        "1 cm = 2 cells left of the centre"
    );
    assert_eq!(cell.config.angle, 2, "20° = bin 2");
    assert_eq!(cell.config.gap, 0, "in contact");
    assert_eq!(cell.target, [6 + 4, 6 - 1]);
    assert_eq!(cell.heading, 18 - 3, "−30° = bin 15");
    assert!(!g.is_goal_cell(&cell));
    // θ + π is the same cell (symmetry 2)
    let flipped = Pose2::from_parts(obj.position(), obj.theta + std::f64::consts::PI);
    assert_eq!(p.cell(&ee, &[flipped], &target).unwrap(), cell);
    // the same object 8 mm ahead of the fence is "a little ahead"
    let ahead = Pose2::from_parts(
        obj.position() + Vec2::from_angle(ee.theta) * 0.007,
        obj.theta,
    );
    assert_eq!(p.cell(&ee, &[ahead], &target).unwrap().config.gap, 1);
    // the object itself as target is a goal
    let here = p.cell(&ee, &[obj], &obj).unwrap();
    assert!(g.is_goal_cell(&here));
    // off the grid: too far sideways, too far ahead, target too far
    let side = at(0.06, 0.05, 0.0);
    assert_eq!(p.cell(&ee, &[side], &side), Err(OffGrid::Lateral));
    let far = at(0.1, 0.0, 0.0);
    assert_eq!(p.cell(&ee, &[far], &far), Err(OffGrid::Gap));
    let t_far = Pose2::from_parts(
        obj.position() + Vec2::from_angle(ee.theta) * 0.05,
        obj.theta,
    );
    assert_eq!(p.cell(&ee, &[obj], &t_far), Err(OffGrid::Target));
    assert!(p.act(&ee, &[obj], &t_far).is_none());
    assert!(p.act(&ee, &[obj], &target).is_some());
    assert_eq!(p.cell(&ee, &[], &target), Err(OffGrid::ChainLength));
    assert_eq!(
        p.cell(&ee, &[obj, obj, obj], &target),
        Err(OffGrid::ChainLength)
    );
    // chains of two: the front object 1 cm across the rear one's pushing face
    let rear = at(0.005 + 0.001 + 0.0475, 0.0, 0.0);
    let front = at(0.005 + 0.001 + 0.0475 + 0.096, 0.01, 0.0);
    let c = p.cell(&ee, &[rear, front], &front).unwrap();
    assert_eq!(c.m, 2);
    assert_eq!(c.config.lateral, g.chains[1].lateral_cells / 2);
    // one 1 cm cell off the centre cell, the angle bin centred
    assert_eq!(
        c.config.links,
        vec![[g.chains[1].link_lateral_cells / 2 + 1, 1]]
    );
}

#[test]
fn training_is_deterministic_whatever_the_thread_count() {
    let one = train(
        &TrainSetup::default(),
        &TrainParams {
            threads: 1,
            ..TrainParams::quick()
        },
        &mut (),
    )
    .unwrap();
    let two = quick();
    assert_eq!(one.table(1), two.table(1));
    assert_eq!(one.header().fitted, two.header().fitted);
    let other_seed = train(
        &TrainSetup::default(),
        &TrainParams {
            seed: 9,
            ..TrainParams::quick()
        },
        &mut (),
    )
    .unwrap();
    assert_ne!(other_seed.table(1), two.table(1));
}

#[test]
fn dock_pose_is_behind_the_object_facing_the_heading() {
    let p = bundled().unwrap();
    for (theta, heading) in [
        (0.0, 0.0),
        (0.4, 0.4),
        (std::f64::consts::FRAC_PI_2, 0.0),
        (-2.0, 1.0),
    ] {
        let obj = Pose2::new(0.1, 0.2, theta);
        let d = p.dock_pose(&obj, heading);
        assert!((symmetric_angle_diff(d.theta, heading, 1)).abs() < 1e-12);
        let local = d.relative(&obj);
        assert!(local.y.abs() < 1e-9, "centred on the object: {local:?}");
        assert!(local.x > 0.0, "object ahead");
        // the fence does not touch the object, and is no more than the dock gap away
        let cell = p.cell(&d, &[obj], &obj).unwrap();
        assert_eq!(cell.config.gap, 0);
        let task = common::cuboid_task(&[obj]);
        let mut w = corral_sim::ExecutionWorld::new(&task, &task.initial, Default::default(), 0);
        w.transit_to(d);
        assert!(w.lower().is_ok());
    }
}

#[test]
fn setup_from_a_task() {
    let task = common::cuboid_task(&[Pose2::new(0.0, 0.0, 0.0)]);
    let s = TrainSetup::from_task(&task).unwrap();
    assert_eq!(s, TrainSetup::default());
    let mut empty = task.clone();
    empty.objects.clear();
    assert!(matches!(
        TrainSetup::from_task(&empty),
        Err(MdpError::InvalidSetup { .. })
    ));
    let bad = TrainParams {
        discount: 1.5,
        ..TrainParams::quick()
    };
    let e = train(&TrainSetup::default(), &bad, &mut ()).unwrap_err();
    assert!(e.to_string().contains("discount"), "{e}");
}
