//! Fitting the training model to the execution world Γ (paper 000: "first fine-tuning the
//! friction and mass coefficients of the object models inside a physics engine").
//!
//! A fixed set of probe pushes runs in Γ over several randomised episodes; their mean
//! observed outcome is the reference. A grid search over the model's table friction,
//! contact-friction factor and mass factor (each over Γ's span) then minimises the mean pose
//! error of the model's (deterministic) outcome of the same probes. Candidates within 2 % of
//! the best error count as ties, broken toward the middle of Γ's spans, because a
//! parameter the probes cannot see (mass, when a kinematic fence pushes objects of equal mass)
//! should stay nominal.

use crate::actions::EeAction;
use crate::grid::{ConfigCell, Geometry, GridSpec};
use crate::physics::{model_params, rollout, Material};
use crate::{MdpError, TrainSetup};
use corral_core::math::{symmetric_angle_diff, Pose2, Vec2};
use corral_core::rng::{stream_with, Stream};
use corral_core::task::Task;
use corral_sim::Span;
use rand::Rng as _;
use serde::{Deserialize, Serialize};

/// The fitted material of the training model and how well it matches Γ.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FittedParams {
    /// Table friction coefficient.
    pub table_friction: f64,
    /// Factor on the nominal contact friction.
    pub contact_friction_scale: f64,
    /// Factor on the nominal mass.
    pub mass_scale: f64,
    /// Mean pose error (m; position plus half the object size times the angle error) of the
    /// fitted model's probe outcomes against Γ's mean outcomes.
    pub probe_error_m: f64,
    /// The same for the nominal model (the middle of Γ's spans).
    pub nominal_error_m: f64,
    /// Spread of Γ itself: mean pose error of single episodes against Γ's mean.
    pub gamma_spread_m: f64,
    /// Probe pushes.
    pub probes: usize,
    /// Γ episodes per probe.
    pub episodes: u32,
    /// Candidates evaluated.
    pub candidates: usize,
}

struct Probe {
    m: usize,
    chain: Vec<Pose2>,
    actions: Vec<EeAction>,
}

fn probes(spec: &GridSpec, geo: &Geometry) -> Vec<Probe> {
    let a = EeAction::cm_deg;
    let mut out = Vec::new();
    let g1 = &spec.chains[0];
    let half = g1.lateral_cells / 2;
    let lat = |cm: f64| {
        ((half as f64 + cm / 100.0 / g1.lateral_step).round() as u32).min(g1.lateral_cells - 1)
    };
    let bin = |deg: f64| crate::grid::angle_bin(deg.to_radians(), g1.angle_bins, spec.period());
    let cell1 = |l: f64, deg: f64| ConfigCell {
        lateral: lat(l),
        angle: bin(deg),
        gap: 0,
        links: vec![],
    };
    let mut add = |m: usize, c: ConfigCell, acts: Vec<EeAction>| {
        out.push(Probe {
            m,
            chain: spec.centre_chain(geo, m, &c),
            actions: acts,
        })
    };
    add(1, cell1(0.0, 0.0), vec![a(2.0, 0.0, 0.0); 3]);
    add(1, cell1(0.0, 0.0), vec![a(2.0, 0.0, 10.0); 3]);
    add(1, cell1(2.0, 0.0), vec![a(2.0, 0.0, 0.0); 3]);
    add(1, cell1(-1.0, 20.0), vec![a(2.0, 0.0, 0.0); 2]);
    add(1, cell1(1.0, 90.0), vec![a(2.0, 1.0, 0.0); 2]);
    add(
        1,
        cell1(0.0, 0.0),
        vec![a(0.0, 0.0, 10.0), a(1.0, 0.0, -10.0)],
    );
    if spec.chains.len() >= 2 {
        let g2 = &spec.chains[1];
        let c = |l: u32, link: u32| ConfigCell {
            lateral: g2.lateral_cells / 2,
            angle: 0,
            gap: 0,
            links: vec![[l, link]],
        };
        let mid = g2.link_lateral_cells / 2;
        add(2, c(mid, 0), vec![a(2.0, 0.0, 5.0); 3]);
        add(2, c(mid + 1, 0), vec![a(2.0, 0.0, -5.0); 3]);
    }
    out
}

/// Mean of chains: positions averaged, angles averaged as differences from the first.
fn mean_chain(chains: &[Vec<Pose2>], symmetry: u32) -> Vec<Pose2> {
    let n = chains.len() as f64;
    (0..chains[0].len())
        .map(|k| {
            let t0 = chains[0][k].theta;
            let (mut p, mut d) = (Vec2::ZERO, 0.0);
            for c in chains {
                p += c[k].position();
                d += symmetric_angle_diff(t0, c[k].theta, symmetry);
            }
            Pose2::from_parts(p * (1.0 / n), t0 + d / n)
        })
        .collect()
}

fn chain_error(a: &[Pose2], b: &[Pose2], symmetry: u32, r: f64) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| {
            p.position().dist(q.position())
                + r * symmetric_angle_diff(p.theta, q.theta, symmetry).abs()
        })
        .sum::<f64>()
        / a.len().max(1) as f64
}

fn grid(s: &Span, n: usize) -> Vec<f64> {
    if s.hi <= s.lo || n <= 1 {
        return vec![s.lo];
    }
    (0..n)
        .map(|k| s.lo + (s.hi - s.lo) * k as f64 / (n - 1) as f64)
        .collect()
}

/// Fits the training model's material to Γ (`setup.world`).
#[allow(clippy::too_many_arguments)]
pub(crate) fn fit(
    setup: &TrainSetup,
    spec: &GridSpec,
    geo: &Geometry,
    tasks: &[Task],
    seed: u64,
    episodes: u32,
    threads: usize,
    progress: &mut dyn crate::TrainProgress,
) -> Result<FittedParams, MdpError> {
    let probes = probes(spec, geo);
    let sym = spec.symmetry;
    let r = 0.5 * geo.shape.size();
    let episodes = episodes.max(1);
    let w = &setup.world;
    let tf = grid(&w.table_friction, 6);
    let cf = grid(&w.contact_friction_scale, 5);
    let ms = grid(&w.mass_scale, 5);
    let mut cands = Vec::new();
    for &a in &tf {
        for &b in &cf {
            for &c in &ms {
                cands.push(Material {
                    table_friction: a,
                    contact_friction_scale: b,
                    mass_scale: c,
                });
            }
        }
    }
    let mid = Material {
        table_friction: 0.5 * (w.table_friction.lo + w.table_friction.hi),
        contact_friction_scale: 0.5 * (w.contact_friction_scale.lo + w.contact_friction_scale.hi),
        mass_scale: 0.5 * (w.mass_scale.lo + w.mass_scale.hi),
    };
    progress.stage(
        "fit model to Γ",
        (probes.len() as u64) * episodes as u64 + cands.len() as u64,
    );
    // Γ's mean outcome of each probe
    let mut rng = stream_with(seed, Stream::WorldParameters, 0xF17);
    let mut reference = Vec::with_capacity(probes.len());
    let mut spread = 0.0;
    for p in &probes {
        let mut outs = Vec::with_capacity(episodes as usize);
        for _ in 0..episodes {
            let s: u64 = rng.random();
            let o =
                rollout(&tasks[p.m - 1], w, s, &p.chain, &p.actions, true).ok_or_else(|| {
                    MdpError::InvalidSetup {
                        field: "pusher".into(),
                        message:
                            "the fence cannot be lowered behind a probe object; is the pusher \
                              far larger than the objects?"
                                .into(),
                    }
                })?;
            outs.push(o.chain);
        }
        progress.advance(episodes as u64);
        let mean = mean_chain(&outs, sym);
        spread += outs
            .iter()
            .map(|o| chain_error(o, &mean, sym, r))
            .sum::<f64>()
            / outs.len() as f64;
        reference.push(mean);
    }
    spread /= probes.len() as f64;
    let eval = |m: &Material| -> f64 {
        let params = model_params(w, m, 0.0);
        probes
            .iter()
            .zip(&reference)
            .map(|(p, refc)| {
                rollout(&tasks[p.m - 1], &params, 0, &p.chain, &p.actions, false)
                    .map(|o| chain_error(&o.chain, refc, sym, r))
                    .unwrap_or(1.0)
            })
            .sum::<f64>()
            / probes.len() as f64
    };
    let errors = crate::train::parallel_map(cands.len(), threads, |k| eval(&cands[k]));
    progress.advance(cands.len() as u64);
    let best = errors.iter().cloned().fold(f64::INFINITY, f64::min);
    let norm = |s: &Span, v: f64, c: f64| {
        if s.hi > s.lo {
            (v - c) / (s.hi - s.lo)
        } else {
            0.0
        }
    };
    let off_mid = |m: &Material| {
        norm(&w.table_friction, m.table_friction, mid.table_friction).powi(2)
            + norm(
                &w.contact_friction_scale,
                m.contact_friction_scale,
                mid.contact_friction_scale,
            )
            .powi(2)
            + norm(&w.mass_scale, m.mass_scale, mid.mass_scale).powi(2)
    };
    let chosen = (0..cands.len())
        .filter(|&k| errors[k] <= best * 1.02 + 1e-9)
        .min_by(|&a, &b| off_mid(&cands[a]).total_cmp(&off_mid(&cands[b])))
        .unwrap_or(0);
    let m = cands[chosen];
    Ok(FittedParams {
        table_friction: m.table_friction,
        contact_friction_scale: m.contact_friction_scale,
        mass_scale: m.mass_scale,
        probe_error_m: errors[chosen],
        nominal_error_m: eval(&mid),
        gamma_spread_m: spread,
        probes: probes.len(),
        episodes,
        candidates: cands.len(),
    })
}
