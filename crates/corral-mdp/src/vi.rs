//! Value iteration over (configuration × target) states, composing per-(configuration,
//! action) rollout samples with every target cell.

use crate::grid::GridSpec;

/// A sample's next configuration when the chain was lost.
pub(crate) const LOST: u32 = u32::MAX;

/// One rollout sample of a (configuration, action) pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Sample {
    /// Next configuration index, or [`LOST`].
    pub(crate) next: u32,
    /// Shift of the target, in target cells, in the end-effector frame after the action:
    /// `τ' = R(−ψ) τ − (dx, dy)` (dithered by a sub-cell offset).
    pub(crate) dx: f32,
    /// See `dx`.
    pub(crate) dy: f32,
    /// Heading bin shift (dithered): `h' = h + dh`.
    pub(crate) dh: i32,
    /// Probability of this sample (identical samples are merged).
    pub(crate) w: f32,
}

/// Merges the samples of one pair: identical ones add their weights. For an action without
/// rotation the target shift is rounded first, which changes nothing (the rotated cell
/// centres are then whole cells, so only the rounded shift decides the next cell).
pub(crate) fn merge(mut v: Vec<Sample>, rotates: bool) -> Vec<Sample> {
    let n = v.len().max(1) as f32;
    for s in &mut v {
        s.w = 1.0 / n;
        if s.next == LOST {
            (s.dx, s.dy, s.dh) = (0.0, 0.0, 0);
        } else if !rotates {
            s.dx = (s.dx - 0.5).ceil();
            s.dy = (s.dy - 0.5).ceil();
        }
    }
    let mut out: Vec<Sample> = Vec::with_capacity(v.len());
    for s in v {
        match out
            .iter_mut()
            .find(|o| o.next == s.next && o.dx == s.dx && o.dy == s.dy && o.dh == s.dh)
        {
            Some(o) => o.w += s.w,
            None => out.push(s),
        }
    }
    out
}

/// All samples of one chain length: pair `(config, action)` owns
/// `samples[start[pair]..start[pair + 1]]`.
pub(crate) struct Transitions {
    pub(crate) configs: usize,
    pub(crate) actions: usize,
    pub(crate) start: Vec<u32>,
    pub(crate) samples: Vec<Sample>,
    /// The end-effector rotation of each action (rad).
    pub(crate) rotation: Vec<f64>,
}

/// Value iteration settings.
pub(crate) struct ViParams {
    pub(crate) discount: f64,
    pub(crate) tolerance: f64,
    pub(crate) max_sweeps: u32,
    pub(crate) step_reward: f64,
    pub(crate) failure_value: f64,
    pub(crate) threads: usize,
}

/// The solved table and its convergence.
pub(crate) struct ViResult {
    pub(crate) table: Vec<u8>,
    pub(crate) sweeps: u32,
    pub(crate) residual: f64,
    /// Table entries the last sweep changed.
    pub(crate) changed_last_sweep: u64,
    /// Fraction of non-goal states whose value is above 90 % of the value of acting forever.
    pub(crate) solvable_fraction: f64,
}

struct Consts<'a> {
    n: i32,
    half: f32,
    p: usize,
    h: usize,
    t: usize,
    goal: Vec<bool>,
    rot: Vec<Vec<(f32, f32)>>,
    rot_of: Vec<usize>,
    tr: &'a Transitions,
    gamma: f32,
    step: f32,
    fail: f32,
}

fn update_config(
    c: usize,
    k: &Consts,
    v: &[f32],
    out_v: &mut [f32],
    out_a: &mut [u8],
    q: &mut [f32],
    arg: &mut [u8],
) -> (f32, usize) {
    let (t_all, h) = (k.t, k.h);
    let tr = k.tr;
    let mut best = vec![f32::NEG_INFINITY; t_all];
    for a in 0..tr.actions {
        q.fill(0.0);
        let rot = &k.rot[k.rot_of[a]];
        let pair = c * tr.actions + a;
        let range = tr.start[pair] as usize..tr.start[pair + 1] as usize;
        for s in &tr.samples[range] {
            let w = s.w;
            if s.next == LOST {
                for x in q.iter_mut() {
                    *x += w * k.fail;
                }
                continue;
            }
            let base = s.next as usize * t_all;
            let shift = s.dh.rem_euclid(h as i32) as usize;
            for (pc, r) in rot.iter().enumerate().take(k.p) {
                let fx = r.0 - s.dx + k.half + 0.5;
                let fy = r.1 - s.dy + k.half + 0.5;
                let qs = &mut q[pc * h..(pc + 1) * h];
                if fx < 0.0 || fy < 0.0 || fx >= k.n as f32 || fy >= k.n as f32 {
                    for x in qs.iter_mut() {
                        *x += w * k.fail;
                    }
                    continue;
                }
                let src = base + ((fx as usize) * k.n as usize + fy as usize) * h;
                let vs = &v[src..src + h];
                let (lo, hi) = vs.split_at(shift);
                let (q1, q2) = qs.split_at_mut(h - shift);
                for (x, y) in q1.iter_mut().zip(hi) {
                    *x += w * *y;
                }
                for (x, y) in q2.iter_mut().zip(lo) {
                    *x += w * *y;
                }
            }
        }
        for ti in 0..t_all {
            let val = k.step + k.gamma * q[ti];
            if val > best[ti] {
                best[ti] = val;
                arg[ti] = a as u8;
            }
        }
    }
    let mut res = 0.0f32;
    let mut changed = 0;
    let old = &v[c * t_all..(c + 1) * t_all];
    for ti in 0..t_all {
        let nv = if k.goal[ti] { 0.0 } else { best[ti] };
        res = res.max((nv - old[ti]).abs());
        out_v[ti] = nv;
        changed += (out_a[ti] != arg[ti]) as usize;
        out_a[ti] = arg[ti];
    }
    (res, changed)
}

/// Solves the MDP of one chain length.
pub(crate) fn solve(
    spec: &GridSpec,
    tr: &Transitions,
    p: &ViParams,
    progress: &mut dyn crate::TrainProgress,
) -> ViResult {
    let n = spec.target_cells as i32;
    let half = (n / 2) as f32;
    let h = spec.heading_bins as usize;
    let pcount = (n * n) as usize;
    let t_all = pcount * h;
    let mut goal = vec![false; t_all];
    for x in 0..n as u32 {
        for y in 0..n as u32 {
            for hb in 0..h as u32 {
                goal[spec.target_index(x, y, hb)] = spec.is_goal(x, y, hb);
            }
        }
    }
    let mut rots: Vec<f64> = Vec::new();
    let rot_of: Vec<usize> = tr
        .rotation
        .iter()
        .map(|r| match rots.iter().position(|x| x == r) {
            Some(i) => i,
            None => {
                rots.push(*r);
                rots.len() - 1
            }
        })
        .collect();
    let rot: Vec<Vec<(f32, f32)>> = rots
        .iter()
        .map(|psi| {
            let (s, c) = (-psi).sin_cos();
            let mut t = Vec::with_capacity(pcount);
            for x in 0..n {
                for y in 0..n {
                    let (fx, fy) = ((x - n / 2) as f64, (y - n / 2) as f64);
                    t.push(((c * fx - s * fy) as f32, (s * fx + c * fy) as f32));
                }
            }
            t
        })
        .collect();
    let consts = Consts {
        n,
        half,
        p: pcount,
        h,
        t: t_all,
        goal,
        rot,
        rot_of,
        tr,
        gamma: p.discount as f32,
        step: p.step_reward as f32,
        fail: p.failure_value as f32,
    };
    let states = tr.configs * t_all;
    let init = (p.step_reward / (1.0 - p.discount)).max(p.failure_value) as f32;
    let mut v: Vec<f32> = (0..states)
        .map(|i| if consts.goal[i % t_all] { 0.0 } else { init })
        .collect();
    let mut vn = v.clone();
    let mut table = vec![0u8; states];
    let threads = p.threads.max(1).min(tr.configs.max(1));
    let per = tr.configs.div_ceil(threads);
    progress.stage("value iteration", p.max_sweeps as u64);
    let mut sweeps = 0;
    let mut residual = f64::INFINITY;
    let mut last_changed = 0u64;
    while sweeps < p.max_sweeps {
        let (res, changed) = std::thread::scope(|sc| {
            let handles: Vec<_> = vn
                .chunks_mut(per * t_all)
                .zip(table.chunks_mut(per * t_all))
                .enumerate()
                .map(|(ti, (vchunk, achunk))| {
                    let (v, consts) = (&v, &consts);
                    sc.spawn(move || {
                        let mut q = vec![0.0f32; t_all];
                        let mut arg = vec![0u8; t_all];
                        let (mut r, mut ch) = (0.0f32, 0usize);
                        for (j, (ov, oa)) in vchunk
                            .chunks_mut(t_all)
                            .zip(achunk.chunks_mut(t_all))
                            .enumerate()
                        {
                            let c = ti * per + j;
                            let (a, b) = update_config(c, consts, v, ov, oa, &mut q, &mut arg);
                            r = r.max(a);
                            ch += b;
                        }
                        (r, ch)
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().expect("value iteration worker panicked"))
                .fold((0.0f32, 0usize), |a, b| (a.0.max(b.0), a.1 + b.1))
        });
        std::mem::swap(&mut v, &mut vn);
        sweeps += 1;
        progress.advance(1);
        residual = res as f64;
        last_changed = changed as u64;
        if residual < p.tolerance {
            break;
        }
    }
    progress.advance((p.max_sweeps - sweeps) as u64);
    // the value of acting forever without reaching the goal is step / (1 − γ); a state is
    // "solvable" when its value is clearly above it
    let threshold = (0.9 * p.step_reward / (1.0 - p.discount)) as f32;
    let (mut solvable, mut non_goal) = (0usize, 0usize);
    for (i, x) in v.iter().enumerate() {
        if !consts.goal[i % t_all] {
            non_goal += 1;
            solvable += (*x > threshold) as usize;
        }
    }
    ViResult {
        table,
        sweeps,
        residual,
        changed_last_sweep: last_changed,
        solvable_fraction: solvable as f64 / non_goal.max(1) as f64,
    }
}
