//! Per-region pruning: each object of three primitives or more gets an octree of cells
//! over the cube around its bounding sphere, and each leaf cell the object's instructions
//! shortened to those that can change its value inside the cell, with a lower bound of
//! that value (`docs/architecture.md`, Regions).
//!
//! **Bounds.** Every node's field is Lipschitz: 1 for an exact primitive under the tape's
//! similarity transforms, and a blend's is the larger of its operands' (a min, a max and
//! the smooth kernels are all 1-Lipschitz in both operands jointly). One evaluation at a
//! cell's centre `c` then bounds each node over the cell's enclosing sphere of radius `r`:
//! `v(c) ± L r`. A bound primitive (the ellipsoid, the tri prism) has no such constant and
//! gets no bound, so nothing above it is pruned against it.
//!
//! **Pruning.** Walking the tape back from the object's root, a blend whose one operand
//! always wins over the cell (by more than a polynomial smooth kernel's support, where
//! the smooth blend is exactly the hard one) is replaced by that operand, and the other
//! operand's whole subtree is left out, as is a union's operand that lies beyond what
//! the unions above it let matter (the threshold of [`keep`]). What is kept is a
//! postorder subsequence of the object's instructions, run by the same interpreter, and
//! its value inside the cell is the object's own: the left-out operand differs from the winner there by more than
//! [`margin`], so `f32` rounding cannot make it win. The same walk within a tolerance
//! also leaves out far operands whose effect is under it (`compile::tolerance`): that is
//! what a leaf runs.
//!
//! **Refinement.** Cells split coarse to fine, each child starting from its parent's
//! shortened tape, down to [`CELL_DEPTH`] levels, within the tape's budgets:
//! `compile::cell_tree` builds the trees.

use glam::DVec3;

use super::tolerance::{Tolerance, choose};
use super::walk::{Interval, Keep, Scratch};
use super::{Instr, Tape};
use crate::scene::ValueForm;
use crate::scene::{BlendOp, ModifierKind, SmoothKernel};

/// The deepest level of a cell tree: its smallest cells are `2^-CELL_DEPTH` of the cube's
/// side.
pub const CELL_DEPTH: u32 = 10;

/// A leaf whose code is at most this many instructions is evaluated exactly wherever a
/// primary ray steps in it, and its bound only lends the step its reach: the bound costs
/// an evaluation too, and is looser than the value.
pub const EXACT_LEAF_CODE: u32 = 3;

/// How far apart two operands' bounds must be before one is dropped: beyond the `f32`
/// rounding of a value near the object, whose scale is `|centre| + radius`. It is also
/// the tolerance of a leaf's code (`compile::tolerance`).
pub(super) fn margin(bounds_center: DVec3, radius: f64) -> f64 {
    1e-5 * (bounds_center.length() + radius)
}

/// What `op` keeps over a cell where its operands lie in `a` and `b`, inside a tape where
/// its own value may change harmlessly wherever it lies above `ceil` (before and after):
/// what it keeps, and that threshold for each operand it keeps.
///
/// A smooth blend of support `s` is the hard one where its operands lie farther apart
/// than that. So a union's operand may be left out where it lies above the other by more
/// than `s`, or above `ceil` by more than `s`: where it then changes the blend, the other
/// lies above `ceil` too, within `h s` below it for some `h` in `(0, 1]`, and a
/// polynomial kernel lowers the blend under the lower operand by at most `dip h^2`, where
/// its dip (`k`) is under `s` (`4k` or `6k`); so the blend lies above `ceil` before and
/// after. The same argument gives each kept operand's own threshold, the lower of the two
/// bounds: where it changes only above that, the blend changes only above `ceil`. That
/// threshold is what lets a union leave out an operand that is far from the cell beside
/// a sibling far off in the tree, as a list of roots does (`docs/architecture.md`,
/// Regions). An intersection and the first operand of a subtraction lie below the blend,
/// so their threshold is the blend's; a subtraction's second may change wherever its
/// negation lies below the first by more than `s`. Each threshold grows by `m`, the
/// rounding margin, on the way down.
fn keep(op: BlendOp, s: f64, a: Interval, b: Interval, ceil: f64, m: f64) -> (Keep, f64, f64) {
    let gap = s + m;
    match op {
        BlendOp::Union | BlendOp::SmoothUnion => {
            let (ta, tb) = ((b.hi.min(ceil) + gap), (a.hi.min(ceil) + gap));
            if b.lo > tb {
                (Keep::A, ceil, ceil)
            } else if a.lo > ta {
                (Keep::B, ceil, ceil)
            } else {
                (Keep::Both, ta, tb)
            }
        }
        BlendOp::Intersection | BlendOp::SmoothIntersection if a.lo - b.hi > gap => (Keep::A, ceil, ceil),
        BlendOp::Intersection | BlendOp::SmoothIntersection if b.lo - a.hi > gap => (Keep::B, ceil, ceil),
        BlendOp::Intersection | BlendOp::SmoothIntersection => (Keep::Both, ceil + m, ceil + m),
        // max(a, -b) is a where a + b stays positive; its other side, -b, is not an
        // operand of the tape.
        BlendOp::Subtraction | BlendOp::SmoothSubtraction if a.lo + b.lo > gap => (Keep::A, ceil, ceil),
        BlendOp::Subtraction | BlendOp::SmoothSubtraction => (Keep::Both, ceil + m, gap - a.lo),
        BlendOp::Xor => (Keep::Both, f64::INFINITY, f64::INFINITY),
    }
}

/// The threshold of a modifier's child, in a tape where the modifier's own value may
/// change harmlessly wherever it lies above `ceil` ([`keep`]), for the modifier's
/// parameters `q` (a rounding's or an onion's world-space `c` first): where the child
/// lies above it, before and after a change, so does the modifier above `ceil`.
/// Rounding's `d - c` lies above `ceil` where `d` lies above `ceil + c`. The onion's
/// `|d| - c` lies above `ceil` where `|d|` lies above `ceil + c`, so where `d` does once
/// that is not negative, and everywhere where it is: the child may then change anywhere
/// (`-inf`). A displacement's bound lies above `ceil` where `d` lies above `L ceil + a`,
/// `L` its stretch and `a` its world amplitude (`q[2]` is `1 / L`, `q[3]` is `a`); a
/// twist's or a bend's threshold depends on the point's distance from its axis, and its
/// child has no Lipschitz bound to prune by (`Tape::steady`): `+inf`, no threshold. Each
/// grows by `m`, the rounding margin. A modifier that moves points alone changes no value
/// (and is no instruction).
pub(super) fn modifier_ceil(kind: ModifierKind, q: &[f64], ceil: f64, m: f64) -> f64 {
    let lifted = ceil + q[0] + m;
    match kind.value_form() {
        Some(ValueForm::Shell) if lifted < 0.0 => f64::NEG_INFINITY,
        Some(ValueForm::Shell | ValueForm::Offset) | None => lifted,
        Some(ValueForm::Warp) if kind == ModifierKind::Displace => ceil / q[2] + q[3] + m,
        Some(ValueForm::Warp) => f64::INFINITY,
    }
}

/// The support of a blend's kernel in world units: 0 for a hard blend, infinite for the
/// exponential kernel, whose blend never equals the hard one.
pub(super) fn support(op: BlendOp, kernel: SmoothKernel, k: f64) -> f64 {
    match (op.is_smooth(), kernel) {
        (false, _) => 0.0,
        (true, SmoothKernel::Quadratic) => 4.0 * k,
        (true, SmoothKernel::Cubic) => 6.0 * k,
        (true, SmoothKernel::Exponential) => f64::INFINITY,
    }
}

/// One cell's pruning: its shortened code, and the value and Lipschitz constant at its
/// centre of the code it pruned, for the sphere of `radius` around it.
pub(super) struct Pruned {
    /// What the cell runs as a leaf, and its children prune where it splits: within
    /// `error` of the code it pruned.
    pub code: Vec<u32>,
    pub error: Tolerance,
    pub value: f64,
    pub lip: f64,
    pub radius: f64,
    /// Whether the cell gains from splitting (`compile::cell_tree`).
    pub split: bool,
}

/// The share of the tolerance that a pruning tries again with, where the walk's proof
/// fails for the whole of it.
const RETRY_SHARE: f64 = 1.0 / 8.0;

impl Tape {
    /// The primitive instructions of object `k` that can change its value at `p`: those
    /// that its code, pruned for the point `p` alone with no margin, keeps. Each kept
    /// primitive's blends all keep both operands at `p`, where every blend is strictly
    /// increasing in each (a smooth one within its kernel's support); so removing a kept
    /// primitive changes the value, and removing any other does not. It prunes the whole
    /// object's code, not the leaf's: a leaf's may have left out operands that change the
    /// value within its tolerance.
    #[cfg(feature = "cpu")]
    pub(crate) fn active_primitives(&self, k: usize, p: DVec3) -> Vec<u32> {
        let code = self.unpruned(k);
        if code.is_empty() {
            return code;
        }
        let mut kept = self.prune_code(&code, p, 0.0, 0.0, Tolerance::EXACT, &mut Scratch::default()).code;
        kept.retain(|&i| matches!(self.instrs[i as usize], Instr::Primitive { .. }));
        kept
    }

    /// Prunes `code` (indices into the instructions: a postorder program of one value)
    /// for the sphere of `radius` around `center` (the point alone where `radius` is 0:
    /// its values are exact there, bound primitives' too), within the tolerance `eps`
    /// (exactly where it is 0). Leaves in `s` the node values, for [`Tape::count_kept`].
    pub(super) fn prune_code(
        &self,
        code: &[u32],
        center: DVec3,
        radius: f64,
        m: f64,
        eps: Tolerance,
        s: &mut Scratch,
    ) -> Pruned {
        let n = code.len();
        self.node_values(code, center, radius, m, s);
        // The code is its object's, or a pruning of it over a larger sphere, so its value
        // is the object's here: 1-Lipschitz where every kind in it is exact, though its
        // root may be a union of some of a modifier's candidates alone.
        let exact = s.slack[n - 1] == 0.0 || self.exact_kinds(code, 0..n);
        let (value, lip) = (s.value[n - 1], if exact { 1.0 } else { f64::INFINITY });
        let (code, error) = self.tolerant(code, radius, m, eps, s);
        Pruned { code, error, value, lip, radius, split: false }
    }

    /// The instructions of `code` that a tolerant pruning within `eps` for the sphere of
    /// `radius` keeps (the floor where `radius` is 0: about what a perfect pruning would
    /// run at the centre), from the values that [`Tape::node_values`] left in `s` for a
    /// sphere at least as large.
    pub(super) fn count_kept(&self, code: &[u32], radius: f64, m: f64, eps: Tolerance, s: &mut Scratch) -> usize {
        let _ = self.mark_kept(code, radius, m, eps, s);
        s.keep.iter().filter(|k| **k).count()
    }

    /// `code` pruned within `eps` for the sphere of `radius`, from the values that
    /// [`Tape::node_values`] left in `s`, and what it spent of `eps` (the value proven):
    /// where the tolerant walk's proof fails, within [`RETRY_SHARE`] of `eps`, and where
    /// that fails too, exactly.
    fn tolerant(&self, code: &[u32], radius: f64, m: f64, eps: Tolerance, s: &mut Scratch) -> (Vec<u32>, Tolerance) {
        let kept = |s: &Scratch| {
            let mut kept = Vec::with_capacity(s.keep.iter().filter(|k| **k).count());
            kept.extend(code.iter().zip(&s.keep).filter(|(_, k)| **k).map(|(c, _)| *c));
            kept
        };
        for eps in [eps, eps.times(RETRY_SHARE)] {
            if eps.value > 0.0 {
                let Some(weight) = self.mark_kept(code, radius, m, eps, s) else { return (kept(s), Tolerance::EXACT) };
                let value = self.tolerant_error(code, radius, s);
                if value <= eps.value {
                    return (kept(s), Tolerance { value, weight });
                }
            }
        }
        let _ = self.mark_kept(code, radius, m, Tolerance::EXACT, s);
        (kept(s), Tolerance::EXACT)
    }

    /// Marks in `s.keep` the positions of `code` that its pruning for the sphere of
    /// `radius` keeps, from the node values that [`Tape::node_values`] left in `s`: walking
    /// back from the root, each kept blend keeps what [`keep`] says of its operands, and
    /// where `eps` is not 0 and it keeps both, what the tolerant walk chooses within what
    /// is left of `eps` (`compile::tolerance`), leaving each blend's deviation in `s.dev`.
    /// Returns the share of the mix it spent, where that walk left any operand out.
    fn mark_kept(&self, code: &[u32], radius: f64, m: f64, eps: Tolerance, s: &mut Scratch) -> Option<f64> {
        let n = code.len();
        s.keep.clear();
        s.keep.resize(n, false);
        s.keep[n - 1] = true;
        s.gain.clear();
        s.gain.resize(n, 1.0);
        s.dev.clear();
        s.dev.resize(n, 0.0);
        s.ceil.clear();
        s.ceil.resize(n, f64::INFINITY);
        let (mut left, mut spent) = (eps, None);
        for pos in (0..n).rev() {
            if !s.keep[pos] {
                continue;
            }
            let (op, kernel, param, swapped) = match self.instrs[code[pos] as usize] {
                Instr::Blend { op, kernel, param, swapped, .. } => (op, kernel, param, swapped),
                // A modifier keeps its child, which changes the root as much as it does.
                Instr::Modifier { kind, param, .. } => {
                    let child = pos - 1;
                    s.keep[child] = true;
                    s.gain[child] = s.gain[pos];
                    s.ceil[child] = modifier_ceil(kind, &self.params[param as usize..], s.ceil[pos], m);
                    continue;
                }
                _ => continue,
            };
            let second = pos - 1;
            let first = s.start[second] as usize - 1;
            let (a, b) = if swapped { (second, first) } else { (first, second) };
            let k = self.params[param as usize];
            let (ia, ib, gain, ceil) = (s.interval(a, radius), s.interval(b, radius), s.gain[pos], s.ceil[pos]);
            let (what, ceils) = match keep(op, support(op, kernel, k), ia, ib, ceil, m) {
                // What the tolerant walk leaves out takes the blend's place and threshold.
                (Keep::Both, ca, cb) if eps.value > 0.0 => {
                    let c = choose(op, kernel, k, ia, ib, gain, &mut left);
                    s.dev[pos] = c.dev;
                    if c.keep != Keep::Both {
                        spent = Some(spent.unwrap_or(0.0) + c.share);
                    }
                    let ceils = if c.keep == Keep::Both { (ca, cb) } else { (ceil, ceil) };
                    ((c.keep, c.gains), ceils)
                }
                (other, ca, cb) => ((other, (gain, gain)), (ca, cb)),
            };
            let (what, gains) = what;
            (s.gain[a], s.gain[b]) = gains;
            (s.ceil[a], s.ceil[b]) = ceils;
            match what {
                Keep::Both => (s.keep[a], s.keep[b]) = (true, true),
                Keep::A => (s.keep[pos], s.keep[a]) = (false, true),
                Keep::B => (s.keep[pos], s.keep[b]) = (false, true),
            }
        }
        spent
    }

    /// Object `k`'s instructions less its prunes.
    pub(super) fn unpruned(&self, k: usize) -> Vec<u32> {
        let o = &self.objects[k];
        (o.start..o.end).filter(|&i| !matches!(self.instrs[i as usize], Instr::Prune { .. })).collect()
    }

    /// The primitive instructions of `code`.
    pub(super) fn primitives(&self, code: &[u32]) -> usize {
        code.iter().filter(|&&i| matches!(self.instrs[i as usize], Instr::Primitive { .. })).count()
    }
}

/// `f` over `items`, each call with scratch of its own thread: in parallel with rayon
/// under feature `cpu`, in order without it.
pub(super) fn par_map<T: Sync, U: Send>(items: &[T], f: impl Fn(&mut Scratch, &T) -> U + Sync + Send) -> Vec<U> {
    #[cfg(feature = "cpu")]
    {
        use rayon::prelude::*;
        items.par_iter().map_init(Scratch::default, |s, x| f(s, x)).collect()
    }
    #[cfg(not(feature = "cpu"))]
    {
        let mut s = Scratch::default();
        items.iter().map(|x| f(&mut s, x)).collect()
    }
}

#[cfg(test)]
mod tests {
    use glam::{DVec3, Vec3};

    use super::margin;
    use crate::compile::Tape;
    use crate::compile::tolerance::Tolerance;
    use crate::compile::walk::Scratch;
    use crate::scene::{Blend, Material, Modifier, Primitive, Scene, Transform};

    /// A scene of spheres of radius 0.05 at `centres`, of one material, and their nodes.
    fn spheres(centres: &[Vec3]) -> (Scene, Vec<crate::scene::NodeId>) {
        let mut s = Scene::new();
        let m = s.add_material(Material::new(Vec3::ONE)).unwrap();
        let ids = centres
            .iter()
            .map(|&at| {
                let id = s.add_primitive(Primitive::Sphere { radius: 0.05 }, m).unwrap();
                s.set_transform(id, Transform::from_translation(at)).unwrap();
                id
            })
            .collect();
        (s, ids)
    }

    /// Object 0's code of `tape`, of `len` instructions, pruned for the ball of `radius`
    /// about the origin: `(len, primitives)` of what it keeps, and its value equal to the
    /// whole code's at 2000 points of the ball.
    fn pruned_at_origin(tape: &Tape, len: usize, radius: f64, seed: u64) -> (usize, usize) {
        let code = tape.unpruned(0);
        assert_eq!(code.len(), len);
        let o = tape.objects[0].bounds;
        let (m, mut scratch) = (margin(o.center, o.radius), Scratch::default());
        let pruned = tape.prune_code(&code, DVec3::ZERO, radius, m, Tolerance::EXACT, &mut scratch).code;
        let mut unit = crate::compile::unit_stream(seed);
        for _ in 0..2000 {
            let p = DVec3::new(unit(), unit(), unit()).clamp_length_max(1.0) * radius;
            let (a, b) = (
                tape.code_value(pruned.iter().copied(), p, &mut scratch).0,
                tape.code_value(code.iter().copied(), p, &mut scratch).0,
            );
            assert_eq!(a, b, "at {p}: {pruned:?} of {code:?}");
        }
        (pruned.len(), tape.primitives(&pruned))
    }

    /// `smin(smin(x, y), r)` of spheres of radius 0.05, smooth unions of `k = 0.01`
    /// (support 0.04), over the ball of radius 0.1 about the origin, where `r`
    /// is 0 at the centre, `x` 0.15 and `y` 0.38. `y` lies within `x`'s support over the
    /// ball (0.38 - 0.1 is under 0.15 + 0.1 + 0.04), so a pruning that compares operands
    /// alone keeps it; but `smin(x, y)` only matters where it is under `r + 0.04`, at most
    /// 0.14, and there `y` lies beyond `x`'s support, so leaving `y` out changes nothing:
    /// the threshold from above leaves it out, and the pruned code's value is the whole
    /// code's at every point of the ball.
    #[test]
    fn a_union_leaves_out_an_operand_beyond_what_a_sibling_above_lets_matter() {
        let (mut s, ids) = spheres(&[Vec3::new(0.0, 0.2, 0.0), Vec3::new(0.0, -0.43, 0.0), Vec3::new(0.05, 0.0, 0.0)]);
        let xy = s.add_blend(Blend::smooth_union(0.01), ids[0], ids[1]).unwrap();
        let root = s.add_blend(Blend::smooth_union(0.01), xy, ids[2]).unwrap();
        s.add_root(root).unwrap();
        assert_eq!(pruned_at_origin(&Tape::compile(&s).unwrap(), 5, 0.1, 0x2545_F491_4F6C_DD1D), (3, 2));
    }

    /// `smin(round(min(x, y), 0.2), z)`, `k = 0.001` (support 0.004), over the ball of
    /// radius 0.05 about the origin, where `z` is 0 at the centre, `y` 0.15 and `x` 10:
    /// rounded by 0.2, `y` lies below `z` and wins, so the union under the rounding must
    /// keep it, though it lies above `z` by more than the ball's reach. The rounding lifts
    /// the threshold it passes down by its radius; the pruned code drops `x` alone and
    /// keeps the object's value at every point of the ball.
    #[test]
    fn a_modifier_lifts_the_threshold_it_passes_down() {
        let (mut s, ids) = spheres(&[Vec3::new(0.0, 10.05, 0.0), Vec3::new(0.0, -0.2, 0.0), Vec3::new(0.05, 0.0, 0.0)]);
        let xy = s.add_blend(Blend::union(), ids[0], ids[1]).unwrap();
        let rounded = s.add_modifier(Modifier::Round { radius: 0.2 }, xy).unwrap();
        // Smooth, so that the root stays one object (a hard union opens into two).
        let root = s.add_blend(Blend::smooth_union(0.001), rounded, ids[2]).unwrap();
        s.add_root(root).unwrap();
        assert_eq!(pruned_at_origin(&Tape::compile(&s).unwrap(), 6, 0.05, 0x9E37_79B9_7F4A_7C15), (4, 2));
    }

    /// A row of four spheres of radius 0.05, one apart, whose frame puts the origin a
    /// quarter of the spacing from the nearest place where the candidates change (a copy
    /// at -0.25, the next at 0.75): over the ball of radius 0.2 each candidate stands for
    /// one copy, so the pruning keeps the nearest alone; over the ball of 0.3, which
    /// reaches where the point's own copy changes, it keeps both candidates and their union.
    #[test]
    fn a_steady_repeat_keeps_the_nearest_copy() {
        let tape = row_at(0.25);
        assert_eq!(pruned_at_origin(&tape, 3, 0.2, 5), (1, 1));
        assert_eq!(pruned_at_origin(&tape, 3, 0.3, 6), (3, 2));
    }

    /// The same row moved so that a copy sits at the origin: over the ball of radius 0.2
    /// about it the point crosses that copy, so the other candidate stands for the copy
    /// on either side, 1 away; bounded by both (`Tape::copy_points`), it lies above the
    /// near copy over the whole ball, and the pruning keeps the near copy alone. Bounded by
    /// nothing, it would keep both.
    #[test]
    fn a_candidate_is_bounded_by_every_copy_it_may_stand_for() {
        assert_eq!(pruned_at_origin(&row_at(0.5), 3, 0.2, 7), (1, 1));
    }

    /// A row of four spheres of radius 0.05, one apart, its frame moved by `x` along x.
    fn row_at(x: f32) -> Tape {
        let (mut s, ids) = spheres(&[Vec3::ZERO]);
        let row = s.add_modifier(Modifier::Repeat { spacing: Vec3::ONE, counts: [4, 1, 1] }, ids[0]).unwrap();
        s.set_transform(row, Transform::from_translation(Vec3::new(x, 0.0, 0.0))).unwrap();
        s.add_root(row).unwrap();
        Tape::compile(&s).unwrap()
    }
}
