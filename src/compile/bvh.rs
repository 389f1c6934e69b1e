//! The objects' bounding spheres in a binary hierarchy, for the evaluations that visit
//! every object (normals, materials, shadows): nearest subtree first, and a subtree whose
//! sphere is no nearer than the minimum so far skipped whole (`docs/architecture.md`,
//! Objects).

use glam::DVec3;

use super::Tape;
use crate::scene::Bounds;

/// A node's objects at most: a leaf of this many is cheaper to scan than to split.
const LEAF_OBJECTS: usize = 4;

/// Up to this many objects, an evaluation over all of them tests each one's bounds in
/// turn, on the CPU and in the kernel alike: the hierarchy does not pay.
const LINEAR_OBJECTS: usize = 64;

/// The deepest a hierarchy gets: its median splits halve the objects at each level, and
/// a tape holds at most [`Tape::MAX_INSTRUCTIONS`] (2^22) objects. A walk's stack needs
/// one entry per level and one more.
pub(crate) const MAX_BVH_DEPTH: usize = 24;

/// A node of the hierarchy: a sphere around its objects' spheres, and either its
/// children or its objects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct BvhNode {
    /// Contains every sphere below it, with the largest stretch among them.
    pub bounds: Bounds,
    /// Its children, at `first` and `first + 1` in [`Bvh::nodes`], where it is split;
    /// else its objects, [`Bvh::order`]`[first..first + count]`.
    pub first: u32,
    /// The objects of a leaf; 0 where the node is split.
    pub count: u32,
}

/// The hierarchy over a tape's bounded objects, and the objects it leaves out.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Bvh {
    /// The nodes, the root first; empty where no object is bounded.
    pub nodes: Vec<BvhNode>,
    /// Object indices, each leaf's a range.
    pub order: Vec<u32>,
    /// The unbounded objects (a plane), which every evaluation visits, ascending.
    pub unbounded: Vec<u32>,
}

impl Bvh {
    /// The hierarchy over the objects of `tape`, split at the median of their centres
    /// along the longest side of the box around them.
    pub(super) fn build(tape: &Tape) -> Bvh {
        let objects = &tape.objects;
        let (mut order, unbounded): (Vec<u32>, Vec<u32>) =
            (0..objects.len() as u32).partition(|&i| !objects[i as usize].bounds.is_infinite());
        let mut bvh = Bvh { nodes: Vec::new(), order: Vec::new(), unbounded };
        if !order.is_empty() {
            let centre = |i: u32| objects[i as usize].bounds.center;
            bvh.nodes.push(BvhNode { bounds: Bounds::EMPTY, first: 0, count: 0 });
            let mut todo = vec![(0usize, 0usize, order.len())];
            while let Some((node, start, end)) = todo.pop() {
                let items = &mut order[start..end];
                let union = items.iter().fold(Bounds::EMPTY, |b, &i| b.union(&objects[i as usize].bounds));
                // Grown past the union's rounding, so that a node's lower bound is never
                // above one of its objects'.
                let bounds = union.grown(1e-12 * (union.center.length() + union.radius));
                if items.len() <= LEAF_OBJECTS {
                    bvh.nodes[node] = BvhNode { bounds, first: start as u32, count: items.len() as u32 };
                    continue;
                }
                let (lo, hi) = items.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), &i| {
                    (lo.min(centre(i)), hi.max(centre(i)))
                });
                let axis = (hi - lo).max_position();
                let mid = items.len() / 2;
                items.select_nth_unstable_by(mid, |&a, &b| centre(a)[axis].total_cmp(&centre(b)[axis]));
                let first = bvh.nodes.len();
                bvh.nodes.extend([BvhNode { bounds: Bounds::EMPTY, first: 0, count: 0 }; 2]);
                bvh.nodes[node] = BvhNode { bounds, first: first as u32, count: 0 };
                todo.extend([(first, start, start + mid), (first + 1, start + mid, end)]);
            }
        }
        bvh.order = order;
        bvh
    }

    /// Whether evaluations over all of the tape's `objects` walk the hierarchy.
    pub fn used(&self, objects: usize) -> bool {
        objects > LINEAR_OBJECTS && !self.nodes.is_empty()
    }

    /// The hierarchy in coordinates relative to `origin` ([`Tape::rebased`]).
    pub(super) fn rebased(&mut self, origin: DVec3) {
        for n in &mut self.nodes {
            n.bounds.center -= origin;
        }
    }
}

#[cfg(test)]
mod tests {
    use glam::{DVec3, Vec3};

    use super::{Bvh, LEAF_OBJECTS};
    use crate::compile::Tape;
    use crate::scene::{Material, Primitive, Scene, Transform};

    /// 300 spheres of random sizes scattered in a box, and a plane.
    fn scattered() -> Tape {
        let mut s = Scene::new();
        let m = s.add_material(Material::new(Vec3::ONE)).unwrap();
        let plane = s.add_primitive(Primitive::Plane { normal: Vec3::Y, offset: 2.0 }, m).unwrap();
        s.add_root(plane).unwrap();
        let mut x = 0.5f32;
        let mut next = || {
            x = (x * 3.7 + 0.31).fract();
            x
        };
        for _ in 0..300 {
            let id = s.add_primitive(Primitive::Sphere { radius: 0.05 + 0.2 * next() }, m).unwrap();
            let at = Vec3::new(next() * 9.0, next() * 3.0, next() * 5.0);
            s.set_transform(id, Transform::from_translation(at)).unwrap();
            s.add_root(id).unwrap();
        }
        Tape::compile(&s).unwrap()
    }

    /// The objects under node `k`, and the deepest level below it.
    fn below(bvh: &Bvh, k: usize) -> (Vec<u32>, usize) {
        let n = &bvh.nodes[k];
        if n.count > 0 {
            return (bvh.order[n.first as usize..(n.first + n.count) as usize].to_vec(), 1);
        }
        let (mut a, da) = below(bvh, n.first as usize);
        let (b, db) = below(bvh, n.first as usize + 1);
        a.extend(b);
        (a, 1 + da.max(db))
    }

    #[test]
    fn every_bounded_object_sits_in_one_leaf_inside_each_sphere_above_it() {
        let tape = scattered();
        let bvh = &tape.bvh;
        assert_eq!(bvh.unbounded, vec![0], "the plane is the one unbounded object");
        let (mut all, depth) = below(bvh, 0);
        all.sort_unstable();
        assert_eq!(all, (1..tape.objects.len() as u32).collect::<Vec<_>>());
        // Median splits: a balanced tree.
        assert!(depth <= 1 + (300f64 / LEAF_OBJECTS as f64).log2().ceil() as usize + 1, "depth {depth}");
        for (k, node) in bvh.nodes.iter().enumerate() {
            assert!(node.count as usize <= LEAF_OBJECTS);
            for i in below(bvh, k).0 {
                let o = tape.objects[i as usize].bounds;
                let gap = (o.center - node.bounds.center).length() + o.radius - node.bounds.radius;
                assert!(gap < 0.0, "node {k} leaves out object {i} by {gap}");
                assert!(node.bounds.stretch >= o.stretch);
            }
        }
    }

    #[test]
    fn a_rebased_hierarchy_moves_with_its_objects() {
        let tape = scattered();
        let origin = DVec3::new(3e4, -2e4, 1e4);
        let moved = tape.rebased(origin);
        for (a, b) in tape.bvh.nodes.iter().zip(&moved.bvh.nodes) {
            assert_eq!(b.bounds.center, a.bounds.center - origin);
            assert_eq!((b.bounds.radius, b.first, b.count), (a.bounds.radius, a.first, a.count));
        }
    }
}
