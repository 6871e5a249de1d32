//! How reliably the bundled policy follows paths with chains of one and two cuboids
//! (`cargo bench -p corral-mdp --bench chain_follow`): for each case, 24 starts (headings
//! spread around the circle), the fence docked behind the rear object, the policy following
//! 2.5 cm horizons to the path's end in the noise-free model matching it and in Γ (randomised
//! friction and mass, noisy observations). Prints the pushes that end `Reached`, with the
//! corral follow rules (final step shortened, recentring) and without them.
//!
//! Arguments: `--seeds N` (default 24).

#[path = "../tests/common/mod.rs"]
mod common;

use common::{ahead_of, bending};
use corral_core::math::Pose2;
use corral_mdp::{bundled, model_world_params, FollowEnd, FollowParams};
use corral_sim::WorldParams;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let seeds: u64 = args
        .iter()
        .position(|a| a == "--seeds")
        .and_then(|k| args.get(k + 1))
        .and_then(|s| s.parse().ok())
        .unwrap_or(24);
    let policy = bundled().expect("the bundled policy loads");
    let model = model_world_params(&policy, &WorldParams::default());
    let off = FollowParams {
        recentre_offset: 0.0,
        shorten_final_step: false,
        ..FollowParams::default()
    };
    println!("| m | faces on the fence | path | model, corral rules | model, policy only | Γ, corral rules | Γ, policy only |");
    println!("| --- | --- | --- | --- | --- | --- | --- |");
    let cases: [(usize, f64, f64, f64); 11] = [
        (1, 0.0, 0.5, 0.0),
        (1, 0.0, 1.0, 0.3),
        (2, 0.0, 0.3, 0.0),
        (2, 0.0, 0.6, 0.0),
        (2, 0.0, 1.0, 0.0),
        (2, 0.0, 0.4, 0.5),
        (2, 0.0, 0.4, 1.0),
        (2, std::f64::consts::FRAC_PI_2, 0.3, 0.0),
        (2, std::f64::consts::FRAC_PI_2, 0.6, 0.0),
        (2, std::f64::consts::FRAC_PI_2, 0.4, 0.5),
        (2, std::f64::consts::FRAC_PI_2, 1.0, 0.2),
    ];
    for (m, rot, len, curvature) in cases {
        let run = |world: &WorldParams, follow: &FollowParams| {
            (0..seeds)
                .filter(|&seed| {
                    let heading = -2.5 + 0.43 * seed as f64;
                    let rear = Pose2::new(-0.05, 0.02, heading + rot + 0.03 * (seed % 3) as f64);
                    let mut chain = vec![rear];
                    if m == 2 {
                        chain.push(ahead_of(&rear, heading));
                    }
                    let path = bending(chain.last().expect("a chain"), heading, len, curvature);
                    let t = common::push_chain_with(
                        &policy,
                        &chain,
                        heading,
                        &path,
                        world.clone(),
                        seed,
                        follow,
                    );
                    t.outcome.end == FollowEnd::Reached
                })
                .count()
        };
        let faces = if rot == 0.0 {
            "short (6.5 cm)"
        } else {
            "long (9.5 cm)"
        };
        let gamma = WorldParams::default();
        let on = FollowParams::default();
        println!(
            "| {m} | {faces} | {len} m, curvature {curvature} /m | {}/{seeds} | {}/{seeds} | {}/{seeds} | {}/{seeds} |",
            run(&model, &on),
            run(&model, &off),
            run(&gamma, &on),
            run(&gamma, &off),
        );
    }
}
