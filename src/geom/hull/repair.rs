//! `[hull.repair]` the paper's repairs A and B of a failed silhouette check (float kernel,
//! [`Repair::Paper`](super::Repair::Paper) only): the silhouette is split into closed cycles,
//! the paper's "clusters"; repair A keeps the largest, repair B turns each discarded one into a
//! hole to fill (E21).

use std::collections::{HashMap, HashSet};

use super::build::Builder;
use crate::geom::predicates::Kernel;

/// The silhouette edges split into simple cycles: `roots[e]` is the first edge of the cycle that
/// holds edge `e`, and `size[root]` that cycle's number of edges.
struct Clusters {
    roots: Vec<usize>,
    size: HashMap<usize, usize>,
    used: Vec<bool>,
}

impl<K: Kernel> Builder<'_, K> {
    /// `[hull.repair]` the paper's repairs A and B on a failed silhouette `horizon` of the
    /// faces marked `epoch` (listed in `visible`). Returns false when they do not apply (one
    /// cycle, an open chain, or a "hole" that is not enclosed); then `visible` is unchanged.
    pub(super) fn repair(&mut self, visible: &mut Vec<u32>, horizon: &[(u32, usize)], epoch: u32) -> bool {
        let ends: Vec<(u32, u32)> = horizon
            .iter()
            .map(|&(g, k)| {
                let fv = self.faces[g as usize].v;
                (fv[k], fv[(k + 1) % 3])
            })
            .collect();
        let Some(clusters) = split_cycles(&ends) else { return false };
        let (roots, size) = (clusters.roots, clusters.size);
        if size.len() < 2 {
            return false;
        }
        let keep = largest_cluster(&roots, &size);
        self.repairs.clusters_dropped += size.len() - 1;
        let Some(added) = self.hole_faces(horizon, &roots, keep, epoch) else { return false };
        self.repairs.holes_filled += size.len() - 1;
        self.repairs.hole_faces += added.len();
        for h in added {
            self.faces[h as usize].mark = epoch;
            visible.push(h);
        }
        true
    }

    /// `[hull.repair]` repair B (E21): each dropped cluster bounds a hole; the non-visible faces across its
    /// edges, and all non-visible faces reached from them without crossing the kept cluster,
    /// join the visible set. None when the flood reaches the far side of a kept edge (not a
    /// hole).
    fn hole_faces(&self, horizon: &[(u32, usize)], roots: &[usize], keep: usize, epoch: u32) -> Option<Vec<u32>> {
        let outer: Vec<u32> =
            horizon.iter().zip(roots).filter(|&(_, r)| *r == keep).map(|(&(g, k), _)| self.faces[g as usize].nb[k]).collect();
        let mut seen: HashSet<u32> = HashSet::new();
        let mut stack: Vec<u32> = Vec::new();
        let mut added: Vec<u32> = Vec::new();
        for (&(g, k), r) in horizon.iter().zip(roots) {
            if *r == keep {
                continue;
            }
            let h = self.faces[g as usize].nb[k];
            if seen.insert(h) {
                stack.push(h);
            }
        }
        while let Some(h) = stack.pop() {
            if outer.contains(&h) {
                return None;
            }
            added.push(h);
            for k in 0..3 {
                let n = self.faces[h as usize].nb[k];
                if self.faces[n as usize].mark != epoch && seen.insert(n) {
                    stack.push(n);
                }
            }
        }
        Some(added)
    }
}

/// `[hull.repair]` A: the cluster to keep, the one with the most edges, the first such in
/// silhouette order (`roots[e]` is edge e's cluster; `size` each cluster's edge count).
fn largest_cluster(roots: &[usize], size: &HashMap<usize, usize>) -> usize {
    let mut keep = roots[0];
    for &r in roots {
        if size[&r] > size[&keep] {
            keep = r;
        }
    }
    keep
}

/// Split the silhouette edges `ends` (`(from, to)` vertices) into closed cycles: from each
/// unused edge, walk edges from vertex to vertex (at a vertex with two leaving edges, the first
/// in silhouette order); whenever the walk comes back to a vertex already on its path, the
/// edges since then form a simple cycle and are split off. None when a walk ends open (an open
/// chain: not a boundary at all).
fn split_cycles(ends: &[(u32, u32)]) -> Option<Clusters> {
    let mut leaving: HashMap<u32, Vec<usize>> = HashMap::new();
    for (e, &(from, _)) in ends.iter().enumerate() {
        leaving.entry(from).or_default().push(e);
    }
    for l in leaving.values_mut() {
        l.reverse(); // pop() takes the first in silhouette order
    }
    let mut c = Clusters { roots: vec![usize::MAX; ends.len()], size: HashMap::new(), used: vec![false; ends.len()] };
    for e0 in 0..ends.len() {
        if !c.used[e0] {
            walk_cycles(e0, ends, &mut leaving, &mut c)?;
        }
    }
    Some(c)
}

/// One walk of [`split_cycles`] from edge `e0`, until it is back at its start with no edge
/// left to take there. None when it ends open.
fn walk_cycles(e0: usize, ends: &[(u32, u32)], leaving: &mut HashMap<u32, Vec<usize>>, c: &mut Clusters) -> Option<()> {
    let (start, _) = ends[e0];
    leaving.get_mut(&start).expect("listed").retain(|&x| x != e0);
    let mut path: Vec<usize> = Vec::new();
    let mut at: HashMap<u32, usize> = HashMap::from([(start, 0)]);
    let mut e = e0;
    loop {
        c.used[e] = true;
        path.push(e);
        let (_, w) = ends[e];
        if let Some(&i) = at.get(&w) {
            let cycle: Vec<usize> = path.drain(i..).collect();
            for &x in &cycle {
                at.remove(&ends[x].1);
                c.roots[x] = cycle[0];
            }
            c.size.insert(cycle[0], cycle.len());
            at.insert(w, path.len());
            // an empty path is back at the start (the cycle split off began at index 0, which
            // only the start has): the walk ends when no edge leaves it
            if path.is_empty() && leaving.get(&w).is_none_or(|l| l.is_empty()) {
                return Some(());
            }
        } else {
            at.insert(w, path.len());
        }
        // (an empty path is back at the start, which returned above if no edge leaves it)
        match leaving.get_mut(&w).and_then(|l| l.pop()) {
            Some(n) => e = n,
            None => return None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cycles as sorted lists of edge numbers, and their sizes by root.
    fn cycles(ends: &[(u32, u32)]) -> Option<Vec<Vec<usize>>> {
        let c = split_cycles(ends)?;
        let mut out: Vec<Vec<usize>> = Vec::new();
        for (&root, &n) in &c.size {
            let members: Vec<usize> = (0..ends.len()).filter(|&e| c.roots[e] == root).collect();
            assert_eq!(members.len(), n, "cluster {root}'s size");
            assert!(members.contains(&root), "a root is one of its cycle's edges");
            out.push(members);
        }
        assert!(c.roots.iter().all(|&r| r != usize::MAX), "every edge in a cycle");
        out.sort();
        Some(out)
    }

    /// `[hull.repair]` A keeps the cluster with the most edges, the first in silhouette order
    /// on ties: of two triangles the first listed, of a triangle and a square the square.
    #[test]
    fn repair_a_keeps_the_first_largest_cluster() {
        let size = HashMap::from([(0, 3), (3, 3), (6, 4)]);
        assert_eq!(largest_cluster(&[0, 0, 0, 3, 3, 3], &size), 0);
        assert_eq!(largest_cluster(&[3, 3, 3, 0, 0, 0], &size), 3);
        assert_eq!(largest_cluster(&[0, 0, 0, 6, 6, 6, 6], &size), 6);
    }

    /// `[hull.repair]` the paper's clusters: one cycle is one cluster; two disjoint triangles and
    /// a figure eight (two cycles through one vertex) are two, whichever edge the walk starts
    /// from; a cycle with a detour back through one of its vertices splits off the detour; an
    /// open chain, a cycle with a dangling edge, or a tail into a cycle, is no boundary (None).
    #[test]
    fn split_cycles_finds_the_papers_clusters() {
        assert_eq!(cycles(&[(0, 1), (1, 2), (2, 0)]), Some(vec![vec![0, 1, 2]]));
        assert_eq!(cycles(&[(0, 1), (3, 4), (1, 2), (4, 5), (2, 0), (5, 3)]), Some(vec![vec![0, 2, 4], vec![1, 3, 5]]));
        assert_eq!(cycles(&[(0, 1), (1, 2), (2, 0), (0, 3), (3, 4), (4, 0)]), Some(vec![vec![0, 1, 2], vec![3, 4, 5]]));
        assert_eq!(cycles(&[(0, 3), (3, 4), (4, 0), (0, 1), (1, 2), (2, 0)]), Some(vec![vec![0, 1, 2], vec![3, 4, 5]]));
        // 0 -> 1 -> 2 -> 1 -> 3 -> 0: the loop 1 -> 2 -> 1 comes off, 0 -> 1 -> 3 -> 0 stays
        assert_eq!(cycles(&[(0, 1), (1, 2), (2, 1), (1, 3), (3, 0)]), Some(vec![vec![0, 3, 4], vec![1, 2]]));
        assert_eq!(cycles(&[(0, 1), (1, 2)]), None);
        assert_eq!(cycles(&[(0, 1), (1, 2), (2, 0), (2, 5)]), None);
        // a tail into a cycle: the cycle 1 -> 2 -> 1 closes, the edge 0 -> 1 does not
        assert_eq!(cycles(&[(0, 1), (1, 2), (2, 1)]), None);
    }
}
