//! Finding a point's leaf cell: the one descent of a cell tree (an object's own, or a
//! fold's), and the leaf's code and lower bound at the point (`docs/architecture.md`,
//! Regions).

use glam::DVec3;

use super::cells::CELL_DEPTH;
use super::folds::FoldAt;
use super::{Cell, Tape};

/// A leaf found by [`Tape::leaf_of`]: its level, and its [`Cell::Leaf`]'s fields.
pub(crate) struct FoundLeaf {
    pub level: u32,
    pub start: u32,
    pub end: u32,
    pub bound: f64,
}

impl Tape {
    /// Object `k`'s leaf cell that holds `p`, where the object has cells and `p` is inside
    /// their cube: its stored code, if any, and its lower bound of the object's value at
    /// `p` (`Cell::Leaf::bound` less the distance from the cell's centre).
    /// In a fold's tree (`compile::folds`), the cube is the point's class's, about its
    /// own copy.
    pub(super) fn leaf_at(&self, k: usize, p: DVec3) -> Option<(Option<&[u32]>, f64)> {
        let o = &self.objects[k];
        if let Some(f) = o.fold {
            return match self.fold_at(&self.folds[f as usize], 1.0 / o.bounds.stretch, p.into()) {
                FoldAt::Outside(_) => None,
                at => self.fold_leaf(f, at),
            };
        }
        let q = (p - o.bounds.center) / o.bounds.radius;
        if q.abs().max_element() > 1.0 {
            return None;
        }
        self.cube_leaf(o.cells?, q, o.bounds.radius)
    }

    /// The leaf of fold `f`'s tree that holds the point that [`Tape::fold_at`] found `at`
    /// inside its class's cube, as [`Tape::leaf_at`] gives it; `None` outside them.
    fn fold_leaf(&self, f: u32, at: FoldAt<f64>) -> Option<(Option<&[u32]>, f64)> {
        let FoldAt::Cube { tree, u, .. } = at else { return None };
        let fold = &self.folds[f as usize];
        let t = &fold.trees[tree];
        let unit = t.half * self.domains[fold.stage as usize].to_frame.scale;
        self.cube_leaf(t.root, DVec3::from_array(u), unit)
    }

    /// The leaf of the tree rooted at `node` that holds `q`, a point of its cube in the
    /// cube's units (`-1..=1`), `unit` world long: its stored code, if any, and its
    /// bound at `q`.
    fn cube_leaf(&self, node: u32, q: DVec3, unit: f64) -> Option<(Option<&[u32]>, f64)> {
        let cells = (1u32 << CELL_DEPTH) as f64;
        let at = q.to_array().map(|x| (((x + 1.0) * 0.5 * cells) as u32).min((1 << CELL_DEPTH) - 1));
        let leaf = self.leaf_of(node, at)?;
        let code = (leaf.start < leaf.end).then(|| &self.cell_code[leaf.start as usize..leaf.end as usize]);
        let size = (1u32 << leaf.level) as f64;
        let centre = DVec3::from_array(at.map(|i| ((i >> (CELL_DEPTH - leaf.level)) as f64 + 0.5) / size * 2.0 - 1.0));
        Some((code, leaf.bound - (q - centre).length() * unit))
    }

    /// A lower bound of object `k`'s value at `p`, which has cells, from the leaf that
    /// holds the point of their cube nearest `p` (just inside it): that leaf's bound
    /// there less the distance to `p`, since the object's field is 1-Lipschitz. A fold's
    /// cubes hold every copy, and past them the box of the copies bounds the value.
    pub(super) fn bound_near(&self, k: usize, p: DVec3) -> f64 {
        let o = &self.objects[k];
        if let Some(f) = o.fold {
            return match self.fold_at(&self.folds[f as usize], 1.0 / o.bounds.stretch, p.into()) {
                FoldAt::Outside(bound) => bound,
                at => self.fold_leaf(f, at).map_or(f64::NEG_INFINITY, |(_, bound)| bound),
            };
        }
        let b = o.bounds;
        let inside = 1.0 - 1e-9;
        let q = b.center + ((p - b.center) / b.radius).clamp(DVec3::splat(-inside), DVec3::splat(inside)) * b.radius;
        self.leaf_at(k, q).map_or(f64::NEG_INFINITY, |(_, bound)| bound - (p - q).length())
    }

    /// The leaf of the cell tree rooted at `node` that holds the deepest-level cell `at`
    /// (its integer coordinates in the cube, `0..2^CELL_DEPTH` each): the one descent,
    /// which the compile's lookups and the CPU path's take, and whose twin is the loop of
    /// `object_code` in `shaders/objects.wgsl`. `None` only for a tree deeper than
    /// [`CELL_DEPTH`], which the compile never builds.
    pub(crate) fn leaf_of(&self, mut node: u32, at: [u32; 3]) -> Option<FoundLeaf> {
        for level in 0..=CELL_DEPTH {
            match self.cells[node as usize] {
                Cell::Leaf { start, end, bound } => return Some(FoundLeaf { level, start, end, bound }),
                Cell::Split { first } => {
                    let bit = CELL_DEPTH - 1 - level;
                    node = first + (0..3).map(|a| ((at[a] >> bit) & 1) << a).sum::<u32>();
                }
            }
        }
        None
    }
}
