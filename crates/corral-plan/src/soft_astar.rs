//! Soft-A* (paper 002, Sec. V-D): a grid A* whose cost trades path length against potential
//! collisions with the other objects (Eq. 6–7), toward the optimal cell g* that minimises
//! the heuristic for the activated object.

use corral_core::geometry::polygon_contains;
use corral_core::math::{Pose2, Vec2};
use corral_core::scene::State;
use corral_core::task::Task;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Grid parameters, in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridParams {
    /// Cell size Δ.
    pub cell: f64,
    /// C_min: below this distance to another object a cell is unacceptable (value 1).
    pub c_min: f64,
    /// C_max: above this distance a cell is free (value 0).
    pub c_max: f64,
}

/// The grid map 𝓘^i for one activated object.
#[derive(Debug, Clone)]
pub struct Grid {
    /// Cells along x.
    pub nx: usize,
    /// Cells along y.
    pub ny: usize,
    /// Actual cell width (the inner workspace divided evenly; ≈ Δ).
    pub dx: f64,
    /// Actual cell height.
    pub dy: f64,
    origin: Vec2,
    /// Cell values g.v ∈ [0, 1], row-major (`y * nx + x`).
    pub values: Vec<f64>,
}

/// Grid value of Eq. 6a for a distance d_g.
#[inline]
pub fn cell_value(d: f64, c_min: f64, c_max: f64) -> f64 {
    if d < c_min {
        1.0
    } else if d > c_max {
        0.0
    } else {
        (c_max - d) / (c_max - c_min)
    }
}

impl Grid {
    /// Builds the grid over the task's inner workspace with values for activated object `i`
    /// in arrangement `s` (Eq. 6: distance to the nearest other object's position; cells
    /// inside or near a static obstacle are unacceptable).
    pub fn build(task: &Task, s: &State, i: usize, p: &GridParams) -> Grid {
        let (lo, hi) = task.workspace.inner();
        let nx = (((hi.x - lo.x) / p.cell).round() as usize).max(1);
        let ny = (((hi.y - lo.y) / p.cell).round() as usize).max(1);
        let dx = (hi.x - lo.x) / nx as f64;
        let dy = (hi.y - lo.y) / ny as f64;
        let mut g = Grid {
            nx,
            ny,
            dx,
            dy,
            origin: lo,
            values: vec![0.0; nx * ny],
        };
        let half = task.objects[i].shape.size() / 2.0;
        for cy in 0..ny {
            for cx in 0..nx {
                let c = g.center(cx, cy);
                let mut d = f64::INFINITY;
                for (j, pose) in s.poses.iter().enumerate() {
                    if j != i {
                        d = d.min(c.dist(pose.position()));
                    }
                }
                let mut v = cell_value(d, p.c_min, p.c_max);
                for ob in &task.obstacles {
                    if polygon_contains(&ob.polygon, c)
                        || corral_core::geometry::polygon_boundary_distance(&ob.polygon, c) < half
                    {
                        v = 1.0;
                    }
                }
                g.values[cy * nx + cx] = v;
            }
        }
        g
    }

    /// Centre of cell `(cx, cy)`.
    #[inline]
    pub fn center(&self, cx: usize, cy: usize) -> Vec2 {
        Vec2::new(
            self.origin.x + (cx as f64 + 0.5) * self.dx,
            self.origin.y + (cy as f64 + 0.5) * self.dy,
        )
    }

    /// Cell containing a point (clamped to the grid).
    pub fn cell_of(&self, p: Vec2) -> (usize, usize) {
        let cx = ((p.x - self.origin.x) / self.dx)
            .floor()
            .clamp(0.0, (self.nx - 1) as f64) as usize;
        let cy = ((p.y - self.origin.y) / self.dy)
            .floor()
            .clamp(0.0, (self.ny - 1) as f64) as usize;
        (cx, cy)
    }

    /// Value of a cell.
    #[inline]
    pub fn value(&self, cx: usize, cy: usize) -> f64 {
        self.values[cy * self.nx + cx]
    }

    /// The optimal position g*: among cell centres and the goal's analytic optima
    /// (`extra`, e.g. region centres that need not be cell centres) whose value g.v < 1, the
    /// one minimising `h_at(position)`; ties (equal h up to 1e-9, e.g. every cell inside a
    /// goal region scores 0 under Eq. 11) are broken by lower g.v, then by distance to
    /// `attractor`. `value_at` gives g.v of an arbitrary point (Eq. 6). With `restrict`, only
    /// the cells it accepts are searched (the `extra` points always are).
    pub fn optimal_position(
        &self,
        mut h_at: impl FnMut(Vec2) -> f64,
        extra: &[Vec2],
        value_at: impl Fn(Vec2) -> f64,
        attractor: Option<Vec2>,
        restrict: Option<&dyn Fn(Vec2) -> bool>,
    ) -> Option<Vec2> {
        let mut best: Option<(Vec2, f64, f64, f64)> = None;
        let mut consider = |c: Vec2, v: f64, best: &mut Option<(Vec2, f64, f64, f64)>| {
            if v >= 1.0 {
                return;
            }
            let h = h_at(c);
            let d = attractor.map_or(0.0, |a| a.dist(c));
            let better = match *best {
                None => true,
                Some((_, bh, bv, bd)) => {
                    if (h - bh).abs() > 1e-9 * (1.0 + bh.abs()) {
                        h < bh
                    } else if (v - bv).abs() > 1e-12 {
                        v < bv
                    } else {
                        d < bd
                    }
                }
            };
            if better {
                *best = Some((c, h, v, d));
            }
        };
        for cy in 0..self.ny {
            for cx in 0..self.nx {
                let c = self.center(cx, cy);
                if restrict.is_none_or(|r| r(c)) {
                    consider(c, self.value(cx, cy), &mut best);
                }
            }
        }
        for &p in extra {
            if self.contains(p) {
                let (cx, cy) = self.cell_of(p);
                // a point inside a blocked cell is blocked as well: A* cannot enter it
                let v = if self.value(cx, cy) >= 1.0 {
                    1.0
                } else {
                    value_at(p)
                };
                consider(p, v, &mut best);
            }
        }
        best.map(|b| b.0)
    }

    /// Whether a point lies on the grid.
    pub fn contains(&self, p: Vec2) -> bool {
        p.x >= self.origin.x
            && p.y >= self.origin.y
            && p.x <= self.origin.x + self.nx as f64 * self.dx
            && p.y <= self.origin.y + self.ny as f64 * self.dy
    }

    /// A* from `start` to `goal` with the cost of Eq. 7:
    /// c(g, g') = |g − g'| + Δ·g'.v, infinite when g'.v = 1; the A* heuristic is the
    /// straight-line distance (admissible). Returns the cells of the path (start first) and
    /// its total cost, or `None` when every path has infinite cost.
    pub fn soft_astar(
        &self,
        start: (usize, usize),
        goal: (usize, usize),
    ) -> Option<(Vec<(usize, usize)>, f64)> {
        #[derive(PartialEq)]
        struct Item {
            f: f64,
            g: f64,
            cell: usize,
        }
        impl Eq for Item {}
        impl Ord for Item {
            fn cmp(&self, o: &Self) -> Ordering {
                // min-heap on f, then prefer larger g (deeper) for determinism on ties
                o.f.total_cmp(&self.f)
                    .then(self.g.total_cmp(&o.g))
                    .then(o.cell.cmp(&self.cell))
            }
        }
        impl PartialOrd for Item {
            fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
                Some(self.cmp(o))
            }
        }
        let n = self.nx * self.ny;
        let idx = |c: (usize, usize)| c.1 * self.nx + c.0;
        let delta = self.dx.min(self.dy);
        let goal_p = self.center(goal.0, goal.1);
        let mut gcost = vec![f64::INFINITY; n];
        let mut came = vec![usize::MAX; n];
        let mut closed = vec![false; n];
        let s = idx(start);
        let t = idx(goal);
        gcost[s] = 0.0;
        let mut heap = BinaryHeap::new();
        heap.push(Item {
            f: self.center(start.0, start.1).dist(goal_p),
            g: 0.0,
            cell: s,
        });
        while let Some(Item { g, cell, .. }) = heap.pop() {
            if closed[cell] {
                continue;
            }
            closed[cell] = true;
            if cell == t {
                let mut path = vec![cell];
                let mut c = cell;
                while came[c] != usize::MAX {
                    c = came[c];
                    path.push(c);
                }
                path.reverse();
                return Some((
                    path.into_iter()
                        .map(|k| (k % self.nx, k / self.nx))
                        .collect(),
                    g,
                ));
            }
            let (cx, cy) = ((cell % self.nx) as i64, (cell / self.nx) as i64);
            let pc = self.center(cx as usize, cy as usize);
            for (ox, oy) in [
                (-1i64, -1i64),
                (0, -1),
                (1, -1),
                (-1, 0),
                (1, 0),
                (-1, 1),
                (0, 1),
                (1, 1),
            ] {
                let (nx_, ny_) = (cx + ox, cy + oy);
                if nx_ < 0 || ny_ < 0 || nx_ >= self.nx as i64 || ny_ >= self.ny as i64 {
                    continue;
                }
                let nb = ny_ as usize * self.nx + nx_ as usize;
                if closed[nb] {
                    continue;
                }
                let v = self.values[nb];
                if v >= 1.0 {
                    continue; // d(g, g') = ∞
                }
                let pn = self.center(nx_ as usize, ny_ as usize);
                let ng = g + pc.dist(pn) + delta * v;
                if ng < gcost[nb] {
                    gcost[nb] = ng;
                    came[nb] = cell;
                    heap.push(Item {
                        f: ng + pn.dist(goal_p),
                        g: ng,
                        cell: nb,
                    });
                }
            }
        }
        None
    }

    /// Turns a cell path into waypoints at the cell centres with orientation `theta`
    /// (𝒯^i = {(g₁.p, θ), …, (g*.p, θ)}), dropping the start cell and merging collinear runs
    /// (the geometry of the path is unchanged).
    pub fn waypoints(&self, path: &[(usize, usize)], theta: f64) -> Vec<Pose2> {
        let pts: Vec<Vec2> = path.iter().map(|c| self.center(c.0, c.1)).collect();
        let mut out: Vec<Pose2> = Vec::with_capacity(pts.len());
        for k in 1..pts.len() {
            if k + 1 < pts.len() {
                let (a, p, b) = (pts[k - 1], pts[k], pts[k + 1]);
                if (p - a).cross(b - p).abs() < 1e-12 && (p - a).dot(b - p) > 0.0 {
                    continue;
                }
            }
            out.push(Pose2::from_parts(pts[k], theta));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn open_grid(nx: usize, ny: usize) -> Grid {
        Grid {
            nx,
            ny,
            dx: 1.0,
            dy: 1.0,
            origin: Vec2::ZERO,
            values: vec![0.0; nx * ny],
        }
    }

    #[test]
    fn eq6_values() {
        assert_eq!(cell_value(0.5, 1.0, 2.0), 1.0);
        assert_eq!(cell_value(2.5, 1.0, 2.0), 0.0);
        assert!((cell_value(1.25, 1.0, 2.0) - 0.75).abs() < 1e-12);
    }

    #[test]
    fn straight_path_on_free_grid() {
        let g = open_grid(6, 3);
        let (path, cost) = g.soft_astar((0, 1), (5, 1)).unwrap();
        assert_eq!(path.len(), 6);
        assert!((cost - 5.0).abs() < 1e-12);
        let w = g.waypoints(&path, 0.3);
        assert_eq!(w.len(), 1, "collinear cells merge into one waypoint");
        assert!((w[0].x - 5.5).abs() < 1e-12 && (w[0].theta - 0.3).abs() < 1e-12);
    }

    #[test]
    fn wall_of_ones_is_impassable_and_soft_cells_are_avoided() {
        let mut g = open_grid(5, 5);
        for y in 0..5 {
            g.values[y * 5 + 2] = 1.0;
        }
        assert!(g.soft_astar((0, 2), (4, 2)).is_none());
        // open a hard gap at y = 0 and a soft (0.9) gap at y = 2: the path takes the soft gap
        // only if the detour is longer than the penalty Δ·0.9
        g.values[2] = 0.0;
        g.values[2 * 5 + 2] = 0.9;
        let (path, cost) = g.soft_astar((0, 2), (4, 2)).unwrap();
        assert!(path.contains(&(2, 2)), "{path:?}");
        assert!((cost - (4.0 + 0.9)).abs() < 1e-9);
        // with a costly soft cell the detour through the free gap wins
        g.values[2 * 5 + 2] = 0.999;
        g.values[5 + 2] = 0.0;
        let (path, _) = g.soft_astar((0, 2), (4, 2)).unwrap();
        assert!(path.contains(&(2, 1)), "{path:?}");
    }

    #[test]
    fn optimal_position_skips_blocked_cells_and_breaks_ties() {
        let mut g = open_grid(4, 1);
        g.values[0] = 1.0;
        // h is 0 everywhere: the tie goes to the freest cell, then nearest to the attractor
        g.values[1] = 0.5;
        let c = g
            .optimal_position(|_| 0.0, &[], |_| 0.0, Some(Vec2::new(0.0, 0.5)), None)
            .unwrap();
        assert_eq!(c, g.center(2, 0));
        // a strictly better h wins regardless of value
        let c = g
            .optimal_position(|p| (p.x - 1.5).abs(), &[], |_| 0.0, None, None)
            .unwrap();
        assert_eq!(c, g.center(1, 0));
        // an analytic optimum off the cell centres beats every centre
        let c = g
            .optimal_position(
                |p| (p.x - 2.2).abs(),
                &[Vec2::new(2.2, 0.5)],
                |_| 0.0,
                None,
                None,
            )
            .unwrap();
        assert_eq!(c, Vec2::new(2.2, 0.5));
        // unless it lies in a blocked cell
        let c = g
            .optimal_position(
                |p| (p.x - 0.2).abs(),
                &[Vec2::new(0.2, 0.5)],
                |_| 0.0,
                None,
                None,
            )
            .unwrap();
        assert_eq!(c, g.center(1, 0));
        // a restriction limits the cells searched
        let only_last = |p: Vec2| p.x > 3.0;
        let c = g
            .optimal_position(|p| (p.x - 1.5).abs(), &[], |_| 0.0, None, Some(&only_last))
            .unwrap();
        assert_eq!(c, g.center(3, 0));
    }
}
