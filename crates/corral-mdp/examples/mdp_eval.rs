//! Trains (or loads) a policy and measures how often it brings cuboids to their waypoints,
//! in the noise-free model and in Γ.
//!
//! `cargo run --release -p corral-mdp --example mdp_eval -- [quick|default|m1|FILE] [SEEDS] [OUT]`
//!
//! Scenarios per chain length: a waypoint 10 cm ahead, and three waypoints 4 cm apart on a
//! gently curved path; start orientations random (chains of two: flush or turned 90°, ±10°),
//! final heading changes up to ±17° / ±29°. Success: the front object's TRUE pose within
//! 1 cm and 10° of the final waypoint. Knobs (environment): `EVAL_DTH` scales the heading
//! change, `EVAL_NOISE` / `EVAL_SAMPLES` override training values for `default`, `EVAL_SEED`,
//! `EVAL_M`, `EVAL_KIND` select trials, `EVAL_TRIALS` / `EVAL_DEBUG` print per-trial details,
//! `CORRAL_MDP_TRACE` prints every action.

use corral_core::math::{symmetric_angle_diff, Pose2, Vec2};
use corral_core::task::{Task, TaskSpec};
use corral_mdp::{
    follow_path, model_world_params, train, FollowEnd, FollowParams, Policy, TrainParams,
    TrainProgress, TrainSetup,
};
use corral_sim::{ExecutionWorld, WorldParams};
use rand::{Rng, SeedableRng};

struct Stderr;
impl TrainProgress for Stderr {
    fn stage(&mut self, name: &str, total: u64) {
        eprintln!("stage {name} ({total})");
    }
}

fn task(poses: &[Pose2]) -> Task {
    let mut t = String::from(
        "name = \"eval\"\npusher = { type = \"fence\", width = 0.12, thickness = 0.01 }\n[workspace]\nsize = [2.0, 2.0]\n[[classes]]\nname = \"o\"\n",
    );
    for (k, p) in poses.iter().enumerate() {
        t.push_str(&format!("[[objects]]\nid = {k}\nclass = \"o\"\nshape = {{ type = \"box\", size = [0.095, 0.065] }}\npose = [{}, {}, {}]\nmass = 0.2\nfriction = 0.5\n", p.x, p.y, p.theta));
    }
    t.push_str(
        "[[goal.regions]]\nclass = \"o\"\ncircles = [{ center = [0.0, 0.0], radius = 0.9 }]\n",
    );
    TaskSpec::from_toml(&t, "eval")
        .unwrap()
        .validate(None)
        .unwrap()
}

/// One trial: returns (reached, true pos err, true ang err, actions, end)
fn trial(
    policy: &Policy,
    m: usize,
    kind: u32,
    seed: u64,
    noisy: bool,
) -> (bool, f64, f64, u32, FollowEnd) {
    let mut rng = corral_core::rng::Rng::seed_from_u64(seed * 7 + kind as u64);
    let psi: f64 = rng.random_range(-3.1..3.1);
    let mut th0: f64 = psi + rng.random_range(-1.6..1.6);
    if m == 2 {
        th0 =
            psi + if rng.random::<bool>() {
                0.0
            } else {
                std::f64::consts::FRAC_PI_2
            } + rng.random_range(-0.17..0.17);
    }
    let dir = Vec2::from_angle(psi);
    let rear = Pose2::new(0.0, 0.0, th0);
    let mut poses = vec![rear];
    if m == 2 {
        // second object ahead along the push direction, just touching, same orientation
        let s = corral_core::scene::Shape::cuboid(0.095, 0.065);
        let (mut a, mut b) = (0.0, 0.3);
        for _ in 0..40 {
            let mid = 0.5 * (a + b);
            if s.overlaps(&rear, &s, &Pose2::from_parts(dir * mid, th0), 0.0) {
                a = mid
            } else {
                b = mid
            }
        }
        poses.push(Pose2::from_parts(dir * (b + 0.002), th0));
    }
    let t = task(&poses);
    let front = *poses.last().unwrap();
    let scale: f64 = std::env::var("EVAL_DTH")
        .ok()
        .map(|s| s.parse().unwrap())
        .unwrap_or(1.0);
    let dth_final: f64 = scale
        * if kind == 0 {
            rng.random_range(-0.3..0.3)
        } else {
            rng.random_range(-0.5..0.5)
        };
    let path: Vec<Pose2> = match kind {
        0 => vec![Pose2::from_parts(
            front.position() + dir * 0.10,
            front.theta + dth_final,
        )],
        _ => {
            // gently curved: 3 waypoints 4 cm apart turning by dth_final in total
            let mut p = front.position();
            let mut h = psi;
            (1..=3)
                .map(|k| {
                    h += dth_final / 3.0;
                    p += Vec2::from_angle(h) * 0.04;
                    Pose2::from_parts(p, front.theta + dth_final * k as f64 / 3.0)
                })
                .collect()
        }
    };
    let params = if noisy {
        WorldParams::default()
    } else {
        model_world_params(policy, &WorldParams::default())
    };
    let mut w = ExecutionWorld::new(&t, &t.initial, params, seed);
    w.transit_to(policy.dock_pose(&rear, psi));
    w.lower().unwrap();
    let chain: Vec<usize> = (0..m).collect();
    let out = follow_path(&mut w, policy, &chain, &path, &FollowParams::default());
    let truth = w.true_state().poses[m - 1];
    if std::env::var("EVAL_TRIALS").is_ok() && m == 2 {
        let st = w.true_state();
        let ee = w.pusher_pose();
        let local: Vec<Pose2> = st.poses.iter().map(|p| ee.relative(p)).collect();
        eprintln!("trial m={m} kind={kind} seed={seed} noisy={noisy} phi0={:.0} dth={:.0} end={:?} acts={} true err {:.1}mm {:.1}deg local {:?}", (th0-psi).to_degrees(), dth_final.to_degrees(), out.end, out.actions,
            truth.position().dist(path.last().unwrap().position())*1e3, symmetric_angle_diff(truth.theta, path.last().unwrap().theta, 2).abs().to_degrees(), local);
    }
    if std::env::var("EVAL_DEBUG").is_ok() {
        if let FollowEnd::Lost { waypoint } = out.end {
            let st = w.true_state();
            let ch: Vec<Pose2> = (0..m).map(|i| st.poses[i]).collect();
            let ee = w.pusher_pose();
            let local: Vec<Pose2> = ch.iter().map(|p| ee.relative(p)).collect();
            eprintln!(
                "lost at wp {waypoint} after {} actions: {:?} local {:?}",
                out.actions,
                policy.cell(&ee, &ch, &ch[m - 1]),
                local
            );
        }
    }
    let goal = path.last().unwrap();
    let pe = truth.position().dist(goal.position());
    let ae = symmetric_angle_diff(truth.theta, goal.theta, 2).abs();
    (
        pe <= 0.01 && ae <= 10f64.to_radians(),
        pe,
        ae,
        out.actions,
        out.end,
    )
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let what = args.get(1).map(String::as_str).unwrap_or("quick");
    let seeds: u64 = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(20);
    let t0 = std::time::Instant::now();
    let policy = match what {
        "quick" => train(&TrainSetup::default(), &TrainParams::quick(), &mut Stderr).unwrap(),
        "default" => {
            let mut p = TrainParams::default();
            if let Ok(v) = std::env::var("EVAL_NOISE") {
                p.material_noise = v.parse().unwrap();
            }
            if let Ok(v) = std::env::var("EVAL_SAMPLES") {
                p.samples_per_pair = v.parse().unwrap();
            }
            train(&TrainSetup::default(), &p, &mut Stderr).unwrap()
        }
        "m1" => train(
            &TrainSetup::default(),
            &TrainParams {
                max_chain: 1,
                ..TrainParams::default()
            },
            &mut Stderr,
        )
        .unwrap(),
        f => Policy::load(std::path::Path::new(f)).unwrap(),
    };
    eprintln!("policy ready in {:.1}s", t0.elapsed().as_secs_f64());
    let h = policy.header();
    println!("fitted {:?}", h.fitted);
    for s in &h.stats {
        println!("{s:?}");
    }
    println!("bytes {}", policy.to_bytes().len());
    if let Some(out) = args.get(3) {
        policy.save(std::path::Path::new(out)).unwrap();
    }
    for m in 1..=policy.max_chain() {
        for kind in 0..2 {
            for noisy in [false, true] {
                let mut ok = 0;
                let mut acts = 0;
                let mut ends = std::collections::BTreeMap::new();
                let mut pes = 0.0;
                let mut aes = 0.0;
                let only: Option<u64> = std::env::var("EVAL_SEED").ok().map(|s| s.parse().unwrap());
                for seed in 0..seeds {
                    if only.is_some_and(|o| o != seed)
                        || std::env::var("EVAL_M").is_ok_and(|v| v != m.to_string())
                        || std::env::var("EVAL_KIND").is_ok_and(|v| v != kind.to_string())
                    {
                        continue;
                    }
                    let (r, pe, ae, a, e) = trial(&policy, m, kind, seed, noisy);
                    ok += r as u32;
                    acts += a;
                    pes += pe;
                    aes += ae;
                    let key = match e {
                        FollowEnd::Reached => "reached",
                        FollowEnd::Diverged { .. } => "diverged",
                        FollowEnd::Lost { .. } => "lost",
                        FollowEnd::Blocked { .. } => "blocked",
                        FollowEnd::NotLowered => "notlowered",
                        FollowEnd::Stopped { .. } => "stopped",
                        FollowEnd::Disturbed { .. } => "disturbed",
                    };
                    *ends.entry(key).or_insert(0) += 1;
                }
                println!("m={m} {} {}: {ok}/{seeds} true-success, mean actions {:.1}, mean err {:.1} mm {:.1} deg, ends {ends:?}",
                    if kind == 0 { "10cm" } else { "curve3" }, if noisy { "Γ" } else { "model" },
                    acts as f64 / seeds as f64, pes / seeds as f64 * 1e3, (aes / seeds as f64).to_degrees());
            }
        }
    }
}
