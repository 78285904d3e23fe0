//! Disjoint sets over `0..n` (union–find with path halving), the component machinery behind
//! [`crate::vertex_components`], non-manifold vertex detection and fan splitting.

/// Disjoint sets of the integers `0..n`. When two sets merge, the smaller root becomes the root
/// of both, so roots (and anything ordered by them) do not depend on the order of unions.
/// Crate-private: the repairs that need it (`manifold.rs`) live in this crate.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct UnionFind {
    parent: Vec<u32>,
}

impl UnionFind {
    /// `n` singleton sets.
    pub fn new(n: usize) -> Self {
        Self {
            parent: (0..n as u32).collect(),
        }
    }

    /// Makes this `n` singleton sets again, keeping the allocation.
    pub fn reset(&mut self, n: usize) {
        self.parent.clear();
        self.parent.extend(0..n as u32);
    }

    /// The root of `x`'s set (halving the path on the way).
    pub fn find(&mut self, mut x: u32) -> u32 {
        while self.parent[x as usize] != x {
            let grandparent = self.parent[self.parent[x as usize] as usize];
            self.parent[x as usize] = grandparent;
            x = grandparent;
        }
        x
    }

    /// Merges the sets of `a` and `b`; `true` when they were different.
    pub fn union(&mut self, a: u32, b: u32) -> bool {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra == rb {
            return false;
        }
        self.parent[ra.max(rb) as usize] = ra.min(rb);
        true
    }
}

#[cfg(test)]
mod tests {
    use super::UnionFind;

    #[test]
    fn the_smaller_root_wins_and_repeated_unions_report_false() {
        let mut sets = UnionFind::new(4);
        assert!(sets.union(3, 1));
        assert!(!sets.union(1, 3));
        assert_eq!(sets.find(3), 1);
        assert_eq!(sets.find(2), 2);
    }
}
