//! Assignment solvers: minimum-cost assignment (Hungarian algorithm) and bipartite matching.

/// Minimum-cost assignment of `n` rows to distinct columns of an `n × m` cost matrix
/// (`n ≤ m`), row-major. Returns the column assigned to each row.
///
/// O(n²·m) Hungarian algorithm with potentials (Kuhn–Munkres, shortest augmenting paths).
///
/// ```
/// use corral_core::assignment::min_cost_assignment;
/// let cost = [4.0, 1.0, 3.0, 2.0, 0.0, 5.0, 3.0, 2.0, 2.0];
/// let a = min_cost_assignment(&cost, 3, 3);
/// assert_eq!(a, vec![1, 0, 2]);
/// ```
pub fn min_cost_assignment(cost: &[f64], n: usize, m: usize) -> Vec<usize> {
    assert!(n <= m, "more rows than columns");
    assert_eq!(cost.len(), n * m);
    if n == 0 {
        return Vec::new();
    }
    const INF: f64 = f64::INFINITY;
    // 1-based arrays as in the classic formulation.
    let mut u = vec![0.0; n + 1];
    let mut v = vec![0.0; m + 1];
    let mut p = vec![0usize; m + 1]; // p[j] = row matched to column j
    let mut way = vec![0usize; m + 1];
    for i in 1..=n {
        p[0] = i;
        let mut j0 = 0usize;
        let mut minv = vec![INF; m + 1];
        let mut used = vec![false; m + 1];
        loop {
            used[j0] = true;
            let i0 = p[j0];
            let mut delta = INF;
            let mut j1 = 0usize;
            for j in 1..=m {
                if !used[j] {
                    let cur = cost[(i0 - 1) * m + (j - 1)] - u[i0] - v[j];
                    if cur < minv[j] {
                        minv[j] = cur;
                        way[j] = j0;
                    }
                    if minv[j] < delta {
                        delta = minv[j];
                        j1 = j;
                    }
                }
            }
            if j1 == 0 {
                // Only reachable with non-finite costs; fall back to the first free column.
                j1 = (1..=m).find(|&j| !used[j]).unwrap_or(1);
                delta = 0.0;
            }
            for j in 0..=m {
                if used[j] {
                    u[p[j]] += delta;
                    v[j] -= delta;
                } else {
                    minv[j] -= delta;
                }
            }
            j0 = j1;
            if p[j0] == 0 {
                break;
            }
        }
        loop {
            let j1 = way[j0];
            p[j0] = p[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }
    let mut ans = vec![0usize; n];
    for j in 1..=m {
        if p[j] != 0 {
            ans[p[j] - 1] = j - 1;
        }
    }
    ans
}

/// Whether every row can be matched to a distinct allowed column (Kuhn's augmenting paths).
/// `allowed[r * m + c]` says whether row `r` may take column `c`.
pub fn perfect_matching_exists(allowed: &[bool], n: usize, m: usize) -> bool {
    if n > m {
        return false;
    }
    let mut match_col: Vec<Option<usize>> = vec![None; m];
    fn try_row(
        r: usize,
        allowed: &[bool],
        m: usize,
        seen: &mut [bool],
        match_col: &mut [Option<usize>],
    ) -> bool {
        for c in 0..m {
            if allowed[r * m + c] && !seen[c] {
                seen[c] = true;
                if match_col[c].is_none_or(|r2| try_row(r2, allowed, m, seen, match_col)) {
                    match_col[c] = Some(r);
                    return true;
                }
            }
        }
        false
    }
    for r in 0..n {
        let mut seen = vec![false; m];
        if !try_row(r, allowed, m, &mut seen, &mut match_col) {
            return false;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn brute(cost: &[f64], n: usize) -> f64 {
        fn rec(k: usize, n: usize, used: &mut Vec<bool>, cost: &[f64], acc: f64, best: &mut f64) {
            if k == n {
                *best = best.min(acc);
                return;
            }
            for j in 0..n {
                if !used[j] {
                    used[j] = true;
                    rec(k + 1, n, used, cost, acc + cost[k * n + j], best);
                    used[j] = false;
                }
            }
        }
        let mut best = f64::INFINITY;
        rec(0, n, &mut vec![false; n], cost, 0.0, &mut best);
        best
    }

    #[test]
    fn hungarian_matches_brute_force() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for n in 1..=6 {
            for _ in 0..20 {
                let cost: Vec<f64> = (0..n * n).map(|_| rng.random::<f64>()).collect();
                let a = min_cost_assignment(&cost, n, n);
                let mut cols = a.clone();
                cols.sort();
                cols.dedup();
                assert_eq!(cols.len(), n, "not a permutation");
                let total: f64 = a.iter().enumerate().map(|(i, &j)| cost[i * n + j]).sum();
                assert!((total - brute(&cost, n)).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn rectangular_assignment_picks_cheapest_columns() {
        // 2 rows, 3 columns: row 0 best at col 2, row 1 best at col 0.
        let cost = [5.0, 4.0, 1.0, 1.0, 9.0, 2.0];
        assert_eq!(min_cost_assignment(&cost, 2, 3), vec![2, 0]);
    }

    #[test]
    fn matching_detects_conflict() {
        // Both rows may only take column 0.
        assert!(!perfect_matching_exists(&[true, false, true, false], 2, 2));
        assert!(perfect_matching_exists(&[true, true, true, false], 2, 2));
    }
}
