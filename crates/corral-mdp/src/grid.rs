//! The discretisation: contact configurations of the chain and targets, both in the
//! end-effector frame `E`, and the inverse (a pose drawn uniformly inside a cell) used to
//! start training rollouts.

use corral_core::math::{symmetric_angle_diff, Pose2, Vec2};
use corral_core::rng::Rng;
use corral_core::scene::{Pusher, Shape};
use rand::Rng as _;
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// Grid of one chain length (parameters, before the shape's symmetry resolves the bins).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChainGridParams {
    /// Cells of the rear object's lateral offset from the fence centre (odd).
    pub lateral_cells: u32,
    /// Their size (m).
    pub lateral_step: f64,
    /// Bin width of the rear object's angle relative to the fence (degrees).
    pub angle_bin_deg: f64,
    /// Upper edges of the gap bins between fence face and rear object (m, increasing);
    /// beyond the last the chain is lost.
    pub gap_edges: Vec<f64>,
    /// Cells of each further object's lateral offset from the one behind it (odd).
    pub link_lateral_cells: u32,
    /// Their size (m).
    pub link_lateral_step: f64,
    /// Bin width of each further object's angle relative to the one behind it (degrees).
    pub link_angle_bin_deg: f64,
    /// Number of those bins (odd, centred on 0); beyond them the chain is lost (objects of
    /// a chain share their orientation: Alg. 4 and 5 keep the frontal object's rotation).
    pub link_angle_bins: u32,
    /// Largest gap between neighbouring objects of the chain (m); beyond it the chain is lost.
    pub link_max_gap: f64,
}

/// The discretisation parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GridParams {
    /// Cells of the target grid along each axis of `E` (odd).
    pub target_cells: u32,
    /// Their size (m).
    pub target_step: f64,
    /// Bin width of the target heading (degrees; the paper's 36 arcs are 10°).
    pub heading_bin_deg: f64,
    /// Goal cells: target cells within this L1 distance (in cells) of the centre.
    pub goal_cells: u32,
    /// Gap between fence face and object at the docking pose (m).
    pub dock_gap: f64,
    /// Smallest gap a training rollout starts with (m; the fence must lower clear).
    pub min_gap: f64,
    /// Grids for `m = 1, 2, …`; the last one is used for longer chains.
    pub chains: Vec<ChainGridParams>,
}

impl Default for GridParams {
    fn default() -> Self {
        Self {
            target_cells: 13,
            target_step: 0.005,
            heading_bin_deg: 10.0,
            goal_cells: 1,
            dock_gap: 0.002,
            min_gap: 0.0003,
            chains: vec![
                ChainGridParams {
                    lateral_cells: 13,
                    lateral_step: 0.005,
                    angle_bin_deg: 10.0,
                    gap_edges: vec![0.004, 0.015],
                    link_lateral_cells: 3,
                    link_lateral_step: 0.01,
                    link_angle_bin_deg: 10.0,
                    link_angle_bins: 3,
                    link_max_gap: 0.015,
                },
                ChainGridParams {
                    lateral_cells: 9,
                    lateral_step: 0.005,
                    angle_bin_deg: 10.0,
                    gap_edges: vec![0.015],
                    link_lateral_cells: 5,
                    link_lateral_step: 0.01,
                    link_angle_bin_deg: 10.0,
                    link_angle_bins: 3,
                    link_max_gap: 0.015,
                },
            ],
        }
    }
}

impl GridParams {
    /// A coarse grid for quick tests: 1 cm lateral cells, 20° angle bins, one gap bin.
    pub fn coarse() -> Self {
        let mut g = Self::default();
        for c in &mut g.chains {
            c.lateral_cells = 7;
            c.lateral_step = 0.01;
            c.angle_bin_deg = 20.0;
            c.gap_edges = vec![0.015];
        }
        g
    }

    /// Checks the values; `Err((field, message))`.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let odd = |n: u32| n % 2 == 1 && n < 200;
        let pos = |x: f64| x.is_finite() && x > 0.0;
        if !odd(self.target_cells) || !pos(self.target_step) {
            return Err((
                "grid.target".into(),
                "target_cells must be odd (< 200), target_step positive".into(),
            ));
        }
        if !pos(self.heading_bin_deg) || !pos(self.dock_gap) || !pos(self.min_gap) {
            return Err((
                "grid".into(),
                "heading_bin_deg, dock_gap and min_gap must be positive".into(),
            ));
        }
        if self.chains.is_empty() {
            return Err(("grid.chains".into(), "give at least one chain grid".into()));
        }
        for (k, c) in self.chains.iter().enumerate() {
            let ok = odd(c.lateral_cells)
                && odd(c.link_lateral_cells)
                && odd(c.link_angle_bins)
                && pos(c.lateral_step)
                && pos(c.link_lateral_step)
                && pos(c.angle_bin_deg)
                && pos(c.link_angle_bin_deg)
                && pos(c.link_max_gap)
                && !c.gap_edges.is_empty()
                && c.gap_edges.len() < 16
                && c.gap_edges[0] > self.min_gap
                && c.gap_edges.windows(2).all(|w| w[1] > w[0])
                && c.gap_edges.iter().all(|g| g.is_finite());
            if !ok {
                return Err((
                    format!("grid.chains[{k}]"),
                    "cell counts must be odd, steps and bin widths positive, gap edges increasing \
                     and above min_gap"
                        .into(),
                ));
            }
        }
        Ok(())
    }

    /// The grid for objects of symmetry order `symmetry`, chains up to `max_chain`.
    pub fn resolve(&self, symmetry: u32, max_chain: usize) -> GridSpec {
        let period = period_of(symmetry);
        let bins = |deg: f64| -> u32 {
            if symmetry == 0 {
                1
            } else {
                ((period / deg.to_radians()).round() as u32).max(1)
            }
        };
        let chains = (1..=max_chain)
            .map(|m| {
                let c = &self.chains[(m - 1).min(self.chains.len() - 1)];
                ChainGrid {
                    m,
                    lateral_cells: c.lateral_cells,
                    lateral_step: c.lateral_step,
                    angle_bins: bins(c.angle_bin_deg),
                    gap_edges: c.gap_edges.clone(),
                    link_lateral_cells: c.link_lateral_cells,
                    link_lateral_step: c.link_lateral_step,
                    link_angle_bins: if symmetry == 0 { 1 } else { c.link_angle_bins },
                    link_angle_step: c.link_angle_bin_deg.to_radians(),
                    link_max_gap: c.link_max_gap,
                }
            })
            .collect();
        GridSpec {
            symmetry,
            target_cells: self.target_cells,
            target_step: self.target_step,
            heading_bins: bins(self.heading_bin_deg),
            goal_cells: self.goal_cells,
            dock_gap: self.dock_gap,
            min_gap: self.min_gap,
            chains,
        }
    }
}

/// The angular period of a shape with rotational symmetry `order` (0: a disk).
pub fn period_of(order: u32) -> f64 {
    if order == 0 {
        TAU
    } else {
        TAU / order as f64
    }
}

/// The resolved grid of one chain length.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChainGrid {
    /// Chain length.
    pub m: usize,
    /// Rear object lateral cells.
    pub lateral_cells: u32,
    /// Their size (m).
    pub lateral_step: f64,
    /// Rear object angle bins over the symmetry period.
    pub angle_bins: u32,
    /// Upper edges of the gap bins (m).
    pub gap_edges: Vec<f64>,
    /// Lateral cells of each further object relative to the one behind it.
    pub link_lateral_cells: u32,
    /// Their size (m).
    pub link_lateral_step: f64,
    /// Angle bins of each further object relative to the one behind it (odd, centred).
    pub link_angle_bins: u32,
    /// Their width (rad).
    pub link_angle_step: f64,
    /// Largest gap between neighbours (m).
    pub link_max_gap: f64,
}

impl ChainGrid {
    /// Number of contact configurations.
    pub fn configs(&self) -> usize {
        let link = (self.link_lateral_cells * self.link_angle_bins) as usize;
        (self.lateral_cells * self.angle_bins) as usize
            * self.gap_edges.len()
            * link.pow(self.m as u32 - 1)
    }

    /// Index of a configuration.
    pub fn config_index(&self, c: &ConfigCell) -> usize {
        let mut i = (c.lateral as usize * self.angle_bins as usize + c.angle as usize)
            * self.gap_edges.len()
            + c.gap as usize;
        for l in &c.links {
            i = (i * self.link_lateral_cells as usize + l[0] as usize)
                * self.link_angle_bins as usize
                + l[1] as usize;
        }
        i
    }

    /// The configuration of an index.
    pub fn config_cell(&self, mut i: usize) -> ConfigCell {
        let mut links = vec![[0u32; 2]; self.m - 1];
        for l in links.iter_mut().rev() {
            l[1] = (i % self.link_angle_bins as usize) as u32;
            i /= self.link_angle_bins as usize;
            l[0] = (i % self.link_lateral_cells as usize) as u32;
            i /= self.link_lateral_cells as usize;
        }
        let gap = (i % self.gap_edges.len()) as u32;
        i /= self.gap_edges.len();
        let angle = (i % self.angle_bins as usize) as u32;
        i /= self.angle_bins as usize;
        ConfigCell {
            lateral: i as u32,
            angle,
            gap,
            links,
        }
    }
}

/// The resolved grid: target part and one configuration grid per chain length.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GridSpec {
    /// Rotational symmetry order of the objects.
    pub symmetry: u32,
    /// Target cells per axis.
    pub target_cells: u32,
    /// Target cell size (m).
    pub target_step: f64,
    /// Target heading bins over the symmetry period.
    pub heading_bins: u32,
    /// L1 radius (cells) of the goal cells around the centre.
    pub goal_cells: u32,
    /// Gap at the docking pose (m).
    pub dock_gap: f64,
    /// Smallest gap of a training start (m).
    pub min_gap: f64,
    /// Grids for `m = 1 …`.
    pub chains: Vec<ChainGrid>,
}

/// A contact configuration cell.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ConfigCell {
    /// Rear object lateral cell (centre = `lateral_cells / 2`).
    pub lateral: u32,
    /// Rear object angle bin (0 = aligned with the fence).
    pub angle: u32,
    /// Gap bin (0 = in contact).
    pub gap: u32,
    /// Per further object: `[lateral cell, angle bin]` relative to the one behind it.
    pub links: Vec<[u32; 2]>,
}

/// A full state cell.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Cell {
    /// Chain length.
    pub m: usize,
    /// The chain's configuration.
    pub config: ConfigCell,
    /// Target cell `[x, y]` in `E` relative to the front object (centre = `target_cells / 2`).
    pub target: [u32; 2],
    /// Target heading bin relative to the front object (0 = same heading).
    pub heading: u32,
}

/// Why a situation is off the grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum OffGrid {
    /// No table for this chain length (or an empty chain).
    ChainLength,
    /// The rear object is too far sideways on the fence.
    Lateral,
    /// The rear object is too far ahead of the fence (or behind it).
    Gap,
    /// Object `k` of the chain is too far sideways from the one behind it.
    LinkLateral(usize),
    /// Object `k` of the chain has lost contact with the one behind it.
    LinkGap(usize),
    /// Object `k` of the chain is turned too far from the one behind it.
    LinkAngle(usize),
    /// The target is beyond the target grid.
    Target,
    /// A pose is not finite.
    NotFinite,
}

/// Round to the nearest cell of an odd grid, `None` off the grid.
fn cell_of(v: f64, step: f64, cells: u32) -> Option<u32> {
    let half = (cells / 2) as i64;
    let k = (v / step).round();
    if !k.is_finite() || k.abs() > half as f64 {
        return None;
    }
    Some((k as i64 + half) as u32)
}

/// Cells beyond the edge of a chain grid that still count as the edge cell: observation noise
/// and the last millimetres before an object slips off should not lose the chain, and the
/// training rollouts use the same rule, so the edge cell's dynamics include them.
pub const EDGE_MARGIN_CELLS: i64 = 1;

/// Like [`cell_of`], but values up to [`EDGE_MARGIN_CELLS`] beyond the edge map to the edge.
fn clamped_cell(v: f64, step: f64, cells: u32) -> Option<u32> {
    let half = (cells / 2) as i64;
    let k = (v / step).round();
    if !k.is_finite() || k.abs() > (half + EDGE_MARGIN_CELLS) as f64 {
        return None;
    }
    Some(((k as i64).clamp(-half, half) + half) as u32)
}

/// The bin of angle `a` (rad) among `n` bins over `period`; bin 0 is centred on 0.
pub fn angle_bin(a: f64, n: u32, period: f64) -> u32 {
    if n <= 1 {
        return 0;
    }
    let w = period / n as f64;
    let k = (a.rem_euclid(period) / w).round() as i64;
    k.rem_euclid(n as i64) as u32
}

/// The centre angle of bin `k` among `n` bins over `period`, in `(−period/2, period/2]`.
pub fn angle_centre(k: u32, n: u32, period: f64) -> f64 {
    if n <= 1 {
        return 0.0;
    }
    let w = period / n as f64;
    let a = k as f64 * w;
    if a > period / 2.0 + 1e-12 {
        a - period
    } else {
        a
    }
}

/// Geometry the discretisation needs: the object's hull and the pusher's depth.
#[derive(Debug, Clone)]
pub(crate) struct Geometry {
    pub(crate) shape: Shape,
    /// Hull points of the shape in its body frame.
    pub(crate) hull: Vec<Vec2>,
    /// Fence half-thickness: the face is at `x = depth` in `E`.
    pub(crate) depth: f64,
}

impl Geometry {
    pub(crate) fn new(shape: &Shape, pusher: &Pusher) -> Self {
        let shape = Shape::new(shape.parts.clone(), shape.symmetry);
        let mut hull = Vec::new();
        shape.hull_points(&Pose2::default(), &mut hull);
        Self {
            shape,
            hull,
            depth: pusher.depth(),
        }
    }

    /// Smallest `x` of the shape at `pose` (in the frame of `pose`'s coordinates).
    pub(crate) fn min_x(&self, pose: &Pose2) -> f64 {
        self.hull
            .iter()
            .map(|p| pose.transform_point(*p).x)
            .fold(f64::INFINITY, f64::min)
    }

    /// How far the shape reaches from its centre in world direction `dir` (unit).
    pub(crate) fn support(&self, theta: f64, dir: Vec2) -> f64 {
        let d = dir.rotated(-theta);
        self.hull
            .iter()
            .map(|p| p.dot(d))
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Gap between the two placed shapes (0 when touching or overlapping).
    pub(crate) fn distance(&self, a: &Pose2, b: &Pose2) -> f64 {
        let pa = self.shape.world_parts(a);
        let pb = self.shape.world_parts(b);
        let mut d = f64::INFINITY;
        for x in &pa {
            for y in &pb {
                d = d.min(x.distance(y));
            }
        }
        d
    }
}

impl GridSpec {
    /// The symmetry period (rad).
    pub fn period(&self) -> f64 {
        period_of(self.symmetry)
    }

    /// Target cells (positions × headings) per configuration.
    pub fn targets(&self) -> usize {
        (self.target_cells * self.target_cells * self.heading_bins) as usize
    }

    /// States of the chain length `m` table.
    pub fn states(&self, m: usize) -> usize {
        self.chains[m - 1].configs() * self.targets()
    }

    /// Index of a target cell within a configuration.
    pub fn target_index(&self, x: u32, y: u32, h: u32) -> usize {
        ((x * self.target_cells + y) * self.heading_bins + h) as usize
    }

    /// Whether a target cell is a goal (near the centre, heading bin 0).
    pub fn is_goal(&self, x: u32, y: u32, h: u32) -> bool {
        let c = (self.target_cells / 2) as i64;
        h == 0 && (x as i64 - c).abs() + (y as i64 - c).abs() <= self.goal_cells as i64
    }

    /// Whether a full cell is a goal state.
    pub fn is_goal_cell(&self, cell: &Cell) -> bool {
        self.is_goal(cell.target[0], cell.target[1], cell.heading)
    }

    /// Index of a full cell in its chain length's table.
    pub fn state_index(&self, cell: &Cell) -> usize {
        self.chains[cell.m - 1].config_index(&cell.config) * self.targets()
            + self.target_index(cell.target[0], cell.target[1], cell.heading)
    }

    /// The link axis of an object at `prev` (in `E`): the one of its body axes (±x, ±y) that
    /// points most along the pushing direction — the outward normal of the face a box
    /// pushes the next object with. The next object's lateral offset is measured across it,
    /// so a chain that turns as a whole keeps its link cell. A disk's axis is `+x` of `E`.
    pub(crate) fn link_axis(&self, prev: &Pose2) -> Vec2 {
        if self.symmetry == 0 {
            return Vec2::new(1.0, 0.0);
        }
        let u = Vec2::from_angle(prev.theta);
        [u, -u, u.perp(), -u.perp()]
            .into_iter()
            .fold(u, |b, c| if c.x > b.x { c } else { b })
    }

    /// The configuration of a chain given in `E` (rear first).
    pub(crate) fn config_of(&self, geo: &Geometry, chain: &[Pose2]) -> Result<ConfigCell, OffGrid> {
        let m = chain.len();
        if m == 0 || m > self.chains.len() {
            return Err(OffGrid::ChainLength);
        }
        if chain.iter().any(|p| !p.is_finite()) {
            return Err(OffGrid::NotFinite);
        }
        let g = &self.chains[m - 1];
        let period = self.period();
        let rear = chain[0];
        let lateral =
            clamped_cell(rear.y, g.lateral_step, g.lateral_cells).ok_or(OffGrid::Lateral)?;
        let angle = angle_bin(rear.theta, g.angle_bins, period);
        let gap_m = geo.min_x(&rear) - geo.depth;
        let gap = g
            .gap_edges
            .iter()
            .position(|e| gap_m < *e)
            .ok_or(OffGrid::Gap)? as u32;
        if rear.x < 0.0 {
            return Err(OffGrid::Gap);
        }
        let mut links = Vec::with_capacity(m - 1);
        for k in 1..m {
            let (prev, cur) = (chain[k - 1], chain[k]);
            let n = self.link_axis(&prev);
            let d = cur.position() - prev.position();
            if d.dot(n) <= 0.0 || geo.distance(&prev, &cur) > g.link_max_gap {
                return Err(OffGrid::LinkGap(k));
            }
            let l = clamped_cell(d.dot(n.perp()), g.link_lateral_step, g.link_lateral_cells)
                .ok_or(OffGrid::LinkLateral(k))?;
            let d = symmetric_angle_diff(prev.theta, cur.theta, self.symmetry);
            let a = if g.link_angle_bins > 1 {
                clamped_cell(d, g.link_angle_step, g.link_angle_bins)
                    .ok_or(OffGrid::LinkAngle(k))?
            } else {
                0
            };
            links.push([l, a]);
        }
        Ok(ConfigCell {
            lateral,
            angle,
            gap,
            links,
        })
    }

    /// The target cell of `target` relative to `front` (both in `E`).
    pub(crate) fn target_of(&self, front: &Pose2, target: &Pose2) -> Result<[u32; 3], OffGrid> {
        if !front.is_finite() || !target.is_finite() {
            return Err(OffGrid::NotFinite);
        }
        let x = cell_of(target.x - front.x, self.target_step, self.target_cells)
            .ok_or(OffGrid::Target)?;
        let y = cell_of(target.y - front.y, self.target_step, self.target_cells)
            .ok_or(OffGrid::Target)?;
        let d = symmetric_angle_diff(front.theta, target.theta, self.symmetry);
        Ok([x, y, angle_bin(d, self.heading_bins, self.period())])
    }

    /// The cell of end-effector pose `ee`, chain poses (rear first) and the front object's
    /// target, all in the world frame.
    pub(crate) fn cell_of(
        &self,
        geo: &Geometry,
        ee: &Pose2,
        chain: &[Pose2],
        target: &Pose2,
    ) -> Result<Cell, OffGrid> {
        if !ee.is_finite() {
            return Err(OffGrid::NotFinite);
        }
        let local: Vec<Pose2> = chain.iter().map(|p| ee.relative(p)).collect();
        let config = self.config_of(geo, &local)?;
        let t = self.target_of(
            local.last().ok_or(OffGrid::ChainLength)?,
            &ee.relative(target),
        )?;
        Ok(Cell {
            m: chain.len(),
            config,
            target: [t[0], t[1]],
            heading: t[2],
        })
    }

    /// A chain in `E` drawn uniformly inside configuration `c` of chain length `m` (gaps
    /// inside the gap bin, at least `min_gap`).
    pub(crate) fn sample_chain(
        &self,
        geo: &Geometry,
        m: usize,
        c: &ConfigCell,
        rng: &mut Rng,
    ) -> Vec<Pose2> {
        let mut u = || rng.random_range(-0.5..0.5);
        self.place_chain(geo, m, c, &mut u)
    }

    /// The chain at the centre of configuration `c` (gap: the middle of its bin).
    pub(crate) fn centre_chain(&self, geo: &Geometry, m: usize, c: &ConfigCell) -> Vec<Pose2> {
        self.place_chain(geo, m, c, &mut || 0.0)
    }

    fn place_chain(
        &self,
        geo: &Geometry,
        m: usize,
        c: &ConfigCell,
        u: &mut dyn FnMut() -> f64,
    ) -> Vec<Pose2> {
        let g = &self.chains[m - 1];
        let period = self.period();
        let half = (g.lateral_cells / 2) as f64;
        let y = (c.lateral as f64 - half + u()) * g.lateral_step;
        let w = period / g.angle_bins as f64;
        let theta = if g.angle_bins > 1 {
            angle_centre(c.angle, g.angle_bins, period) + u() * w
        } else {
            (u() + 0.5) * TAU
        };
        let lo = if c.gap == 0 {
            self.min_gap
        } else {
            g.gap_edges[c.gap as usize - 1]
        };
        let hi = g.gap_edges[c.gap as usize].min(lo + 0.02);
        let gap = lo + (u() + 0.5) * (hi - lo) * 0.95;
        let mut rear = Pose2::new(0.0, y, theta);
        rear.x = geo.depth + gap - geo.min_x(&rear);
        let mut chain = vec![rear];
        let lw = g.link_angle_step;
        let ahalf = (g.link_angle_bins / 2) as f64;
        let lhalf = (g.link_lateral_cells / 2) as f64;
        for l in &c.links {
            let prev = *chain.last().expect("chain has its rear object");
            let n = self.link_axis(&prev);
            let side = n.perp() * ((l[0] as f64 - lhalf + u()) * g.link_lateral_step);
            let lt = prev.theta
                + if g.link_angle_bins > 1 {
                    (l[1] as f64 - ahalf + u()) * lw
                } else {
                    0.0
                };
            let gap = self.min_gap + (u() + 0.5) * (0.003 - self.min_gap).max(0.0);
            // bisection for the distance along the link axis where the new object just
            // touches the previous one
            let at = |s: f64| Pose2::from_parts(prev.position() + side + n * s, lt);
            let r = geo.shape.bounding_radius();
            let (mut a, mut b) = (0.0, 2.0 * r + 0.01);
            for _ in 0..40 {
                let mid = 0.5 * (a + b);
                if geo.shape.overlaps(&prev, &geo.shape, &at(mid), 0.0) {
                    a = mid;
                } else {
                    b = mid;
                }
            }
            chain.push(at(b + gap));
        }
        chain
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> (GridSpec, Geometry) {
        let shape = Shape::cuboid(0.095, 0.065);
        let geo = Geometry::new(&shape, &crate::PAPER_FENCE);
        (GridParams::default().resolve(2, 2), geo)
    }

    #[test]
    fn bins_and_centres() {
        let p = std::f64::consts::PI;
        assert_eq!(angle_bin(0.0, 18, p), 0);
        assert_eq!(angle_bin(4f64.to_radians(), 18, p), 0);
        assert_eq!(angle_bin(6f64.to_radians(), 18, p), 1);
        assert_eq!(angle_bin(-6f64.to_radians(), 18, p), 17);
        assert_eq!(angle_bin(90f64.to_radians(), 18, p), 9);
        assert_eq!(angle_bin(-88f64.to_radians(), 18, p), 9);
        // θ + π is the same bin for symmetry 2
        assert_eq!(angle_bin(0.3 + p, 18, p), angle_bin(0.3, 18, p));
        assert!((angle_centre(17, 18, p) + 10f64.to_radians()).abs() < 1e-12);
        assert!((angle_centre(9, 18, p) - 90f64.to_radians()).abs() < 1e-12);
        for k in 0..18 {
            assert_eq!(angle_bin(angle_centre(k, 18, p), 18, p), k);
        }
    }

    #[test]
    fn config_index_round_trip() {
        let (s, _) = spec();
        for g in &s.chains {
            for i in (0..g.configs()).step_by(7) {
                assert_eq!(g.config_index(&g.config_cell(i)), i);
            }
        }
        assert_eq!(s.chains[0].configs(), 13 * 18 * 2);
        assert_eq!(s.chains[1].configs(), 9 * 18 * 5 * 3);
        assert_eq!(s.targets(), 13 * 13 * 18);
    }

    #[test]
    fn sampled_chains_fall_in_their_cell() {
        let (s, geo) = spec();
        let mut rng = corral_core::rng::stream(1, corral_core::rng::Stream::Planner);
        for m in 1..=2 {
            let g = &s.chains[m - 1];
            for i in (0..g.configs()).step_by(5) {
                let c = g.config_cell(i);
                let centre = s.centre_chain(&geo, m, &c);
                assert_eq!(s.config_of(&geo, &centre), Ok(c.clone()), "m={m} {c:?}");
                let chain = s.sample_chain(&geo, m, &c, &mut rng);
                // jittered starts stay within a cell of the centre (rounding at edges)
                let got = s.config_of(&geo, &chain).unwrap();
                assert!((got.lateral as i64 - c.lateral as i64).abs() <= 1);
                assert_eq!(got.gap, c.gap, "{chain:?}");
            }
        }
    }
}
