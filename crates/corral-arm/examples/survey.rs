//! Reachability and manipulability survey behind the numbers in the crate docs:
//! `cargo run --release -p corral-arm --example survey`.
//!
//! For each table size: the base from `default_base_for`, IK (seeded along grid columns,
//! default restarts and monitors) on a 2 cm grid over the whole table at push height
//! (1 cm) and transit height (10 cm), for pusher yaws 0, ±π/2, π; prints the unreachable
//! share and the manipulability of the solutions at push height.
use corral_arm::*;
use corral_core::math::Pose2;
use std::f64::consts::{FRAC_PI_2, PI};

fn main() {
    let ik = IkParams::default();
    let mon = MonitorParams::default();
    let sizes = [
        (0.40, 0.40),
        (0.42, 0.42),
        (0.45, 0.42),
        (0.45, 0.45),
        (0.40, 0.60),
        (0.50, 0.50),
        (0.514, 0.45),
        (0.59, 0.43),
        (0.60, 0.60),
    ];
    for (w, d) in sizes {
        let base = default_base_for(w, d);
        let m = ArmModel::panda(base);
        let mut fails = Vec::new();
        let mut manips = Vec::new();
        let mut total = 0;
        for &h in &[0.01, 0.10] {
            for &yaw in &[0.0, FRAC_PI_2, PI, -FRAC_PI_2] {
                let nx = (w / 0.02f64).round() as usize;
                let ny = (d / 0.02f64).round() as usize;
                for ix in 0..=nx {
                    let mut seed = panda_ready();
                    for iy in 0..=ny {
                        let x = -0.5 * w + w * ix as f64 / nx as f64;
                        let y = -0.5 * d + d * iy as f64 / ny as f64;
                        let t = m.pusher_target(&Pose2::new(x, y, yaw), h);
                        total += 1;
                        match m.ik_with(&t, &seed, &ik, &mon) {
                            Ok(q) => {
                                seed = q;
                                if h == 0.01 {
                                    manips.push(m.manipulability(&q));
                                }
                            }
                            Err(_) => fails.push((x, y, h, yaw)),
                        }
                    }
                }
            }
        }
        manips.sort_by(|a, b| a.total_cmp(b));
        let pct = |p: f64| {
            manips
                .get(((manips.len() as f64 - 1.0) * p) as usize)
                .copied()
                .unwrap_or(f64::NAN)
        };
        println!(
            "table {w:.3} x {d:.2} (base x {:.3}): {} / {total} unreachable ({:.1} %); \
             manipulability at 1 cm: min {:.4} p5 {:.4} median {:.4} max {:.4}",
            base.x,
            fails.len(),
            100.0 * fails.len() as f64 / total as f64,
            pct(0.0),
            pct(0.05),
            pct(0.5),
            pct(1.0)
        );
        for yaw in [0.0, FRAC_PI_2, PI, -FRAC_PI_2] {
            let at: Vec<_> = fails.iter().filter(|f| f.3 == yaw).collect();
            if at.is_empty() {
                continue;
            }
            let near = at.iter().filter(|f| f.0 - base.x < 0.5).count();
            let high = at.iter().filter(|f| f.2 > 0.05).count();
            println!(
                "    yaw {yaw:5.2}: {} unreachable ({near} nearer than 0.5 m to the base, {high} at transit height)",
                at.len()
            );
        }
    }
}
