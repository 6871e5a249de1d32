//! Π is deterministic and branches exactly: the same input gives bit-identical output,
//! whichever model instance runs it and whatever ran before.

use corral_core::math::Pose2;
use corral_core::scene::State;
use corral_core::task::Task;
use corral_sim::{ObjectCentricModel, PhysicsParams, RapierObjectModel};

fn chain(model: &RapierObjectModel, task: &Task) -> Vec<State> {
    let mut s = task.initial.clone();
    let mut out = Vec::new();
    for k in 0..8 {
        let i = (k * 5) % task.len();
        let p = s.position(i);
        let target = p + (-p).normalized() * 0.08;
        let r = model.simulate(
            &s,
            i,
            &[Pose2::from_parts(target, s.poses[i].theta + 0.3)],
            None,
        );
        if r.valid() {
            s = r.state;
        }
        out.push(s.clone());
    }
    out
}

fn bits(s: &State) -> Vec<u64> {
    s.poses
        .iter()
        .flat_map(|p| [p.x.to_bits(), p.y.to_bits(), p.theta.to_bits()])
        .collect()
}

#[test]
fn branching_is_exact_across_instances_and_histories() {
    let task = Task::load("ocp/sort-goals-24", Some(11)).unwrap();
    let a = RapierObjectModel::new(&task, PhysicsParams::default());
    let b = RapierObjectModel::new(&task, PhysicsParams::default());
    let ra = chain(&a, &task);
    // b first runs unrelated rollouts, then the same chain
    for i in 0..task.len() {
        let _ = b.simulate(&task.initial, i, &[Pose2::new(0.0, 0.0, 0.0)], None);
    }
    let rb = chain(&b, &task);
    assert_eq!(ra.len(), rb.len());
    for (x, y) in ra.iter().zip(&rb) {
        assert_eq!(bits(x), bits(y));
    }
    // branching from a stored intermediate state repeats the continuation exactly
    let mid = &ra[3];
    let i = 2;
    let w = [Pose2::new(0.05, 0.05, 0.0)];
    assert_eq!(
        bits(&a.simulate(mid, i, &w, None).state),
        bits(&b.simulate(mid, i, &w, None).state)
    );
}

#[test]
fn threads_give_the_same_result() {
    let task = Task::load("ocp/separate-25", Some(3)).unwrap();
    let model = std::sync::Arc::new(RapierObjectModel::new(&task, PhysicsParams::default()));
    let reference = bits(&chain(&model, &task)[7]);
    let handles: Vec<_> = (0..2)
        .map(|_| {
            let m = model.clone();
            let t = task.clone();
            std::thread::spawn(move || bits(&chain(&m, &t)[7]))
        })
        .collect();
    for h in handles {
        assert_eq!(h.join().unwrap(), reference);
    }
}
