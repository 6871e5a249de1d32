//! Training: fit the model to Γ, estimate transitions from rollouts, solve by value iteration.

use crate::actions::default_actions;
use crate::fit::fit;
use crate::grid::{Geometry, GridParams};
use crate::physics::{chain_task, model_params, rollout, Material};
use crate::policy::{ChainStats, Policy, PolicyHeader, SetupSummary, FORMAT_VERSION};
use crate::vi::{merge, solve, Sample, Transitions, ViParams, LOST};
use crate::{MdpError, TrainSetup};
use corral_core::math::{symmetric_angle_diff, wrap_angle};
use corral_core::rng::{stream_with, Stream};
use rand::Rng as _;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// Training parameters. [`Default`] gives the bundled policy's values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainParams {
    /// Seed of every random draw (rollout starts, materials, dithers, Γ's probe episodes).
    pub seed: u64,
    /// Longest chain a table is trained for (one table per `m = 1 …= max_chain`).
    pub max_chain: usize,
    /// Rollouts per (configuration, action) pair.
    pub samples_per_pair: u32,
    /// Discount factor of value iteration.
    pub discount: f64,
    /// Value iteration stops when no state's value changes by more than this.
    pub tolerance: f64,
    /// Worker threads (0: all available cores).
    pub threads: usize,
    /// Most value-iteration sweeps.
    pub max_sweeps: u32,
    /// Reward of every action.
    pub step_reward: f64,
    /// Value of the absorbing failure (chain lost, target off the grid).
    pub failure_value: f64,
    /// Γ episodes per probe push when fitting the model.
    pub fit_episodes: u32,
    /// Relative spread (±) of the training model's materials around the fitted values.
    pub material_noise: f64,
    /// The discretisation.
    pub grid: GridParams,
}

impl Default for TrainParams {
    fn default() -> Self {
        Self {
            seed: 0,
            max_chain: 2,
            samples_per_pair: 12,
            discount: 0.98,
            tolerance: 0.05,
            threads: 0,
            max_sweeps: 400,
            step_reward: -1.0,
            failure_value: -100.0,
            fit_episodes: 8,
            material_noise: 0.25,
            grid: GridParams::default(),
        }
    }
}

impl TrainParams {
    /// Small enough for a test to train in seconds: chains of one object only, a coarse
    /// configuration grid, 4 rollouts per pair, a looser tolerance.
    pub fn quick() -> Self {
        Self {
            max_chain: 1,
            samples_per_pair: 4,
            fit_episodes: 2,
            grid: GridParams::coarse(),
            ..Self::default()
        }
    }

    /// Checks the values.
    pub fn validate(&self) -> Result<(), MdpError> {
        let bad = |name: &str, message: &str| {
            Err(MdpError::InvalidParams {
                name: name.into(),
                message: message.into(),
            })
        };
        if !(1..=4).contains(&self.max_chain) {
            return bad("max_chain", "train chains of 1 to 4 objects");
        }
        if self.samples_per_pair == 0 || self.samples_per_pair > 1000 {
            return bad("samples_per_pair", "must be 1 to 1000");
        }
        if !(self.discount > 0.0 && self.discount < 1.0) {
            return bad("discount", "must be in (0, 1)");
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return bad("tolerance", "must be positive");
        }
        if self.max_sweeps == 0 {
            return bad("max_sweeps", "must be at least 1");
        }
        if !(self.step_reward.is_finite() && self.step_reward < 0.0) {
            return bad("step_reward", "must be negative (a cost per action)");
        }
        if !(self.failure_value.is_finite() && self.failure_value < self.step_reward) {
            return bad("failure_value", "must be below step_reward");
        }
        if !(self.material_noise.is_finite() && (0.0..0.9).contains(&self.material_noise)) {
            return bad("material_noise", "must be in [0, 0.9)");
        }
        if let Err((field, message)) = self.grid.validate() {
            return bad(&field, &message);
        }
        Ok(())
    }

    fn worker_threads(&self) -> usize {
        if self.threads > 0 {
            self.threads
        } else {
            std::thread::available_parallelism().map_or(1, |n| n.get())
        }
    }
}

/// Receives training progress; every method has a no-op default.
pub trait TrainProgress {
    /// A stage begins with `total` units of work.
    fn stage(&mut self, _name: &str, _total: u64) {}
    /// `n` more units are done.
    fn advance(&mut self, _n: u64) {}
}

impl TrainProgress for () {}

/// `f(0..n)` on `threads` threads, in order.
pub(crate) fn parallel_map<T: Send>(
    n: usize,
    threads: usize,
    f: impl Fn(usize) -> T + Sync,
) -> Vec<T> {
    let threads = threads.max(1).min(n.max(1));
    let per = n.div_ceil(threads);
    std::thread::scope(|s| {
        let hs: Vec<_> = (0..threads)
            .map(|t| {
                let f = &f;
                s.spawn(move || (t * per..((t + 1) * per).min(n)).map(f).collect::<Vec<T>>())
            })
            .collect();
        hs.into_iter()
            .flat_map(|h| h.join().expect("training worker panicked"))
            .collect()
    })
}

/// Trains a policy: fits the model to `setup.world`, collects rollouts for every
/// (configuration, action) pair of every chain length, and solves each MDP by value
/// iteration. Deterministic for a given seed, whatever the thread count.
pub fn train(
    setup: &TrainSetup,
    params: &TrainParams,
    progress: &mut dyn TrainProgress,
) -> Result<Policy, MdpError> {
    setup.validate()?;
    params.validate()?;
    let t0 = Instant::now();
    let threads = params.worker_threads();
    let spec = params.grid.resolve(setup.object.symmetry, params.max_chain);
    let geo = Geometry::new(&setup.object, &setup.pusher);
    let actions = default_actions();
    let tasks = (1..=params.max_chain)
        .map(|m| chain_task(setup, m))
        .collect::<Result<Vec<_>, _>>()?;
    let fitted = fit(
        setup,
        &spec,
        &geo,
        &tasks,
        params.seed,
        params.fit_episodes,
        threads,
        progress,
    )?;
    let material = Material {
        table_friction: fitted.table_friction,
        contact_friction_scale: fitted.contact_friction_scale,
        mass_scale: fitted.mass_scale,
    };
    let world = model_params(&setup.world, &material, params.material_noise);
    let mut tables = Vec::new();
    let mut stats = Vec::new();
    let step = spec.target_step;
    let hw = spec.period() / spec.heading_bins as f64;
    for m in 1..=params.max_chain {
        let g = &spec.chains[m - 1];
        let configs = g.configs();
        let na = actions.len();
        let k = params.samples_per_pair as usize;
        let pairs = configs * na;
        let t_roll = Instant::now();
        progress.stage(&format!("rollouts, chains of {m}"), (pairs * k) as u64);
        let done = AtomicU64::new(0);
        let task = &tasks[m - 1];
        let per_pair = |pair: usize| -> Vec<Sample> {
            let (c, a) = (pair / na, pair % na);
            let cell = g.config_cell(c);
            let act = &actions[a];
            let mut rng = stream_with(
                params.seed.wrapping_add((m as u64) << 40),
                Stream::Planner,
                pair as u64,
            );
            let out = (0..k)
                .map(|_| {
                    let chain = spec.sample_chain(&geo, m, &cell, &mut rng);
                    let seed: u64 = rng.random();
                    let u: [f64; 3] = [
                        rng.random_range(-0.5..0.5),
                        rng.random_range(-0.5..0.5),
                        rng.random_range(-0.5..0.5),
                    ];
                    let Some(o) =
                        rollout(task, &world, seed, &chain, std::slice::from_ref(act), false)
                    else {
                        return Sample {
                            next: LOST,
                            dx: 0.0,
                            dy: 0.0,
                            dh: 0,
                            w: 1.0,
                        };
                    };
                    let local: Vec<_> = o.chain.iter().map(|p| o.ee.relative(p)).collect();
                    let next = spec
                        .config_of(&geo, &local)
                        .map_or(LOST, |cc| g.config_index(&cc) as u32);
                    let (f0, f1) = (chain[m - 1], o.chain[m - 1]);
                    // target shift in cells, E0 axes, dithered; then into E1's axes
                    let d = (f1.position() - f0.position()) / step
                        - corral_core::math::Vec2::new(u[0], u[1]);
                    let d = d.rotated(-o.ee.theta);
                    let dtheta = symmetric_angle_diff(f0.theta, f1.theta, spec.symmetry);
                    let dh = if spec.heading_bins > 1 {
                        (u[2] - dtheta / hw).round() as i32
                    } else {
                        0
                    };
                    Sample {
                        next,
                        dx: d.x as f32,
                        dy: d.y as f32,
                        dh,
                        w: 1.0,
                    }
                })
                .collect();
            done.fetch_add(k as u64, Ordering::Relaxed);
            merge(out, act.rotation != 0.0)
        };
        // run the pairs on worker threads while this thread reports progress
        let per_pair_samples: Vec<Vec<Sample>> = std::thread::scope(|s| {
            let h = s.spawn(|| parallel_map(pairs, threads, per_pair));
            let mut reported = 0;
            while !h.is_finished() {
                std::thread::sleep(std::time::Duration::from_millis(50));
                let d = done.load(Ordering::Relaxed);
                progress.advance(d - reported);
                reported = d;
            }
            let d = done.load(Ordering::Relaxed);
            progress.advance(d - reported);
            h.join().expect("rollout workers panicked")
        });
        let mut start = Vec::with_capacity(pairs + 1);
        let mut samples = Vec::new();
        let mut lost = 0.0;
        for v in per_pair_samples {
            start.push(samples.len() as u32);
            lost += v
                .iter()
                .filter(|s| s.next == LOST)
                .map(|s| s.w as f64)
                .sum::<f64>();
            samples.extend(v);
        }
        start.push(samples.len() as u32);
        let lost = (lost * k as f64).round() as u64;
        let merged = samples.len();
        let rollout_s = t_roll.elapsed().as_secs_f64();
        let tr = Transitions {
            configs,
            actions: na,
            start,
            samples,
            rotation: actions.iter().map(|a| wrap_angle(a.rotation)).collect(),
        };
        let t_vi = Instant::now();
        let vi = solve(
            &spec,
            &tr,
            &ViParams {
                discount: params.discount,
                tolerance: params.tolerance,
                max_sweeps: params.max_sweeps,
                step_reward: params.step_reward,
                failure_value: params.failure_value,
                threads,
            },
            progress,
        );
        stats.push(ChainStats {
            m,
            configs,
            states: spec.states(m),
            actions: na,
            rollouts: (pairs * k) as u64,
            lost_samples: lost,
            distinct_samples: merged as u64,
            sweeps: vi.sweeps,
            residual: vi.residual,
            actions_changed_last_sweep: vi.changed_last_sweep,
            solvable_fraction: vi.solvable_fraction,
            rollout_seconds: rollout_s,
            value_iteration_seconds: t_vi.elapsed().as_secs_f64(),
        });
        tables.push(vi.table);
    }
    let header = PolicyHeader {
        format: "corral-mdp policy".into(),
        version: FORMAT_VERSION,
        setup: SetupSummary::of(setup),
        grid: spec,
        actions,
        fitted,
        train: params.clone(),
        stats,
        train_seconds: t0.elapsed().as_secs_f64(),
    };
    Policy::new(header, tables)
}
