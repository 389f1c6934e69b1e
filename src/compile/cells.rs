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
//! operand's whole subtree is left out. What is kept is a postorder subsequence of the
//! object's instructions, run by the same interpreter, and its value inside the cell is
//! the object's own: the left-out operand differs from the winner there by more than
//! [`margin`], so `f32` rounding cannot make it win.
//!
//! **Refinement.** Cells split coarse to fine, each child starting from its parent's
//! shortened tape, where [`pays_to_split`] says so, longest tape first, down to
//! [`CELL_DEPTH`] levels and within budgets that keep the compile time and the buffer
//! linear in the tape. Identical leaf tapes of an object are stored once.

use rustc_hash::FxHashMap;

use glam::DVec3;

use super::{Cell, Instr, Object, Tape};
use crate::field::{blend, primitive};
use crate::real::v3;
use crate::scene::{BlendOp, PrimitiveKind, SmoothKernel};

/// The deepest level of a cell tree: its smallest cells are `2^-CELL_DEPTH` of the cube's
/// side.
pub const CELL_DEPTH: u32 = 7;

/// A leaf whose code is at most this many instructions is evaluated exactly wherever a
/// primary ray steps in it, and its bound only lends the step its reach: the bound costs
/// an evaluation too, and is looser than the value.
pub const EXACT_LEAF_CODE: u32 = 3;

/// Objects of fewer primitives get no cells: a blend of two is as short as it gets.
const MIN_CELLED_PRIMITIVES: usize = 3;

/// Each cell is pruned for a cube this much larger than itself, relative to its side, so
/// that a point near a cell's face belongs to a cell whose tape is right for it, whichever
/// side `f32` rounding puts it.
const PAD: f64 = 1.0 / 16.0;

/// Away from the surface, a cell splits while its value at the centre is under this many
/// of its radii: where its bound, on which the march steps, is loose.
const FAR_SPLIT: f64 = 1.5;

/// A leaf keeps its pruned code only where that is at most this fraction of the
/// object's, near the surface...
const NEAR_CODE_SHARE: usize = 2;
/// ...and away from it; else it runs the object's own instructions.
const FAR_CODE_SHARE: usize = 4;

/// The budgets. Nodes of an object's tree (16 bytes each on the GPU): this many per
/// instruction of the object, at least [`MIN_BUDGET`], at most its share (by
/// instructions) of [`MAX_CELLS`] over the tape.
const BUDGET_PER_INSTR: usize = 1024;
const MIN_BUDGET: usize = 1 << 8;
const MAX_CELLS: usize = 1 << 19;
/// The leaves' stored code (16 bytes an instruction on the GPU): this many instructions
/// per instruction of the object, at most its share of [`MAX_CELL_CODE`].
const CODE_PER_INSTR: usize = 2048;
const MAX_CELL_CODE: usize = 1 << 20;
/// The instructions that pruning an object's cells may run, the compile time: this many
/// per instruction of the object, or its share of [`MAX_WORK`] up to [`MIN_WORK`] where
/// that is more.
const WORK_PER_INSTR: usize = 64;
const MAX_WORK: usize = 1 << 24;
const MIN_WORK: usize = 1 << 20;

/// What a blend keeps over a cell.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Keep {
    Both,
    A,
    B,
}

/// A node's value over a cell: at least `lo`, at most `hi`.
#[derive(Clone, Copy, Debug)]
struct Interval {
    lo: f64,
    hi: f64,
}

/// How far apart two operands' bounds must be before one is dropped: beyond the `f32`
/// rounding of a value near the object, whose scale is `|centre| + radius`.
fn margin(bounds_center: DVec3, radius: f64) -> f64 {
    1e-5 * (bounds_center.length() + radius)
}

/// What `op` keeps over a cell where its operands lie in `a` and `b`: for a smooth blend
/// of support `support`, one operand wins alone where they are farther apart than that.
fn keep(op: BlendOp, support: f64, a: Interval, b: Interval, m: f64) -> Keep {
    let gap = support + m;
    match op {
        BlendOp::Union | BlendOp::SmoothUnion if b.lo - a.hi > gap => Keep::A,
        BlendOp::Union | BlendOp::SmoothUnion if a.lo - b.hi > gap => Keep::B,
        BlendOp::Intersection | BlendOp::SmoothIntersection if a.lo - b.hi > gap => Keep::A,
        BlendOp::Intersection | BlendOp::SmoothIntersection if b.lo - a.hi > gap => Keep::B,
        // max(a, -b) is a where a + b stays positive; its other side, -b, is not an
        // operand of the tape.
        BlendOp::Subtraction | BlendOp::SmoothSubtraction if a.lo + b.lo > gap => Keep::A,
        _ => Keep::Both,
    }
}

/// The support of a blend's kernel in world units: 0 for a hard blend, infinite for the
/// exponential kernel, whose blend never equals the hard one.
fn support(op: BlendOp, kernel: SmoothKernel, k: f64) -> f64 {
    match (op.is_smooth(), kernel) {
        (false, _) => 0.0,
        (true, SmoothKernel::Quadratic) => 4.0 * k,
        (true, SmoothKernel::Cubic) => 6.0 * k,
        (true, SmoothKernel::Exponential) => f64::INFINITY,
    }
}

/// One cell's pruning: its shortened code, and the object's value and Lipschitz constant
/// at its centre, for the sphere of `radius` around it.
struct Pruned {
    code: Vec<u32>,
    value: f64,
    lip: f64,
    radius: f64,
}

/// Whether a cell gains from splitting: where the surface may pass through it (its bound
/// reaches 0), while it holds more than one primitive, since the march's last steps run
/// its code exactly and a smaller cell may hold one side of a seam alone; where it cannot,
/// while its code is longer than one primitive and its bound is loose ([`FAR_SPLIT`]),
/// since the march steps on that bound there.
fn pays_to_split(cell: &Pruned, primitives: usize) -> bool {
    let reach = cell.lip * cell.radius;
    if cell.value - reach <= 0.0 { primitives > 1 } else { primitives > 1 && cell.value < FAR_SPLIT * reach }
}

/// Scratch for one cell's pruning, and for a beam's evaluations.
#[derive(Default)]
pub(super) struct Scratch {
    /// Per position of the code: the node's value at the centre.
    value: Vec<f64>,
    /// Per position: whether the node's Lipschitz constant is 1 (else it is infinite).
    exact: Vec<bool>,
    /// Per position: where the node's subtree starts.
    start: Vec<u32>,
    keep: Vec<bool>,
    stack: Vec<usize>,
    /// The value stack of [`Tape::code_value`].
    values: Vec<f64>,
}

impl Tape {
    /// Evaluates `code` (indices into the instructions: a postorder program of one value,
    /// whose prunes are not taken) at `p` in `f64`: per position, the node's value into
    /// `s.value`, whether its Lipschitz constant is 1 into `s.exact`, and where its subtree
    /// starts into `s.start`. Compact, since a large object's code leaves the caches.
    /// Returns the program's value and the instructions run.
    pub(super) fn node_values(&self, code: impl IntoIterator<Item = u32>, p: DVec3, s: &mut Scratch) -> (f64, u64) {
        s.value.clear();
        s.exact.clear();
        s.start.clear();
        s.stack.clear();
        for ix in code {
            let pos = s.value.len();
            match self.instrs[ix as usize] {
                Instr::Primitive { kind, param, transform, .. } => {
                    let d = self.primitive_value(kind, param, transform, p);
                    s.value.push(d);
                    s.exact.push(kind.is_exact());
                    s.start.push(pos as u32);
                }
                Instr::Blend { op, kernel, param, swapped, .. } => {
                    let (top, second) = (s.stack.pop(), s.stack.pop());
                    #[expect(clippy::expect_used, reason = "the code is a balanced postorder program")]
                    let (top, second) = (top.expect("balanced code"), second.expect("balanced code"));
                    let (a, b) = if swapped { (top, second) } else { (second, top) };
                    let (d, _) = blend(op, kernel, self.params[param as usize], s.value[a], s.value[b]);
                    s.value.push(d);
                    s.exact.push(s.exact[a] && s.exact[b]);
                    s.start.push(s.start[second]);
                }
                Instr::Prune { .. } => continue,
            }
            s.stack.push(pos);
        }
        (s.value.last().copied().unwrap_or(f64::INFINITY), s.value.len() as u64)
    }

    /// The value of `code` at `p` in `f64`, as [`Tape::node_values`] computes it, with no
    /// record per node: what a beam's step needs. Returns it and the instructions run.
    pub(super) fn code_value(&self, code: impl IntoIterator<Item = u32>, p: DVec3, s: &mut Scratch) -> (f64, u64) {
        let stack = &mut s.values;
        stack.clear();
        let mut ran = 0;
        for ix in code {
            let d = match self.instrs[ix as usize] {
                Instr::Primitive { kind, param, transform, .. } => self.primitive_value(kind, param, transform, p),
                Instr::Blend { op, kernel, param, swapped, .. } => {
                    let (top, second) = (stack.pop(), stack.pop());
                    #[expect(clippy::expect_used, reason = "the code is a balanced postorder program")]
                    let (top, second) = (top.expect("balanced code"), second.expect("balanced code"));
                    let (a, b) = if swapped { (top, second) } else { (second, top) };
                    blend(op, kernel, self.params[param as usize], a, b).0
                }
                Instr::Prune { .. } => continue,
            };
            stack.push(d);
            ran += 1;
        }
        (stack.last().copied().unwrap_or(f64::INFINITY), ran)
    }

    /// The value at `p` of a primitive instruction's parts, in `f64`.
    fn primitive_value(&self, kind: PrimitiveKind, param: u32, transform: Option<u32>, p: DVec3) -> f64 {
        let q = &self.params[param as usize..];
        match transform {
            None => primitive(kind, v3(p.x, p.y, p.z), q),
            Some(t) => {
                let t = &self.transforms[t as usize];
                // The identity's product is `p` itself (for finite `p`), and the scale 1.
                if t.translation_only {
                    let l = p + t.offset;
                    return primitive(kind, v3(l.x, l.y, l.z), q);
                }
                let l = t.matrix * p + t.offset;
                primitive(kind, v3(l.x, l.y, l.z), q) * t.scale
            }
        }
    }

    /// The stored code of object `k`'s leaf cell that holds `p`, or `None` where `p` is
    /// evaluated by the object's own instructions: the object has no cells, `p` is outside
    /// their cube, or the leaf stores no code.
    pub(super) fn leaf_code(&self, k: usize, p: DVec3) -> Option<&[u32]> {
        let o = &self.objects[k];
        let mut node = o.cells?;
        let q = (p - o.bounds.center) / o.bounds.radius;
        if q.abs().max_element() > 1.0 {
            return None;
        }
        let cells = (1u32 << CELL_DEPTH) as f64;
        let at = q.to_array().map(|x| (((x + 1.0) * 0.5 * cells) as u32).min((1 << CELL_DEPTH) - 1));
        for level in 0..=CELL_DEPTH {
            match self.cells[node as usize] {
                Cell::Leaf { start, end, .. } => {
                    return (start < end).then(|| &self.cell_code[start as usize..end as usize]);
                }
                Cell::Split { first } => {
                    let bit = CELL_DEPTH - 1 - level;
                    node = first + (0..3).map(|a| ((at[a] >> bit) & 1) << a).sum::<u32>();
                }
            }
        }
        None
    }

    /// Prunes `code` (indices into the instructions: a postorder program of one value)
    /// for the sphere of `radius` around `center`.
    fn prune_code(&self, code: &[u32], center: DVec3, radius: f64, m: f64, s: &mut Scratch) -> Pruned {
        let n = code.len();
        self.node_values(code.iter().copied(), center, s);
        let interval = |pos: usize| {
            let (v, w) = (s.value[pos], if s.exact[pos] { radius } else { f64::INFINITY });
            Interval { lo: v - w, hi: v + w }
        };
        s.keep.clear();
        s.keep.resize(n, false);
        s.keep[n - 1] = true;
        for pos in (0..n).rev() {
            if !s.keep[pos] {
                continue;
            }
            let Instr::Blend { op, kernel, param, swapped, .. } = self.instrs[code[pos] as usize] else { continue };
            let second = pos - 1;
            let first = s.start[second] as usize - 1;
            let (a, b) = if swapped { (second, first) } else { (first, second) };
            let support = support(op, kernel, self.params[param as usize]);
            match keep(op, support, interval(a), interval(b), m) {
                Keep::Both => (s.keep[a], s.keep[b]) = (true, true),
                Keep::A => (s.keep[pos], s.keep[a]) = (false, true),
                Keep::B => (s.keep[pos], s.keep[b]) = (false, true),
            }
        }
        let (value, lip) = (s.value[n - 1], if s.exact[n - 1] { 1.0 } else { f64::INFINITY });
        let code = code.iter().zip(&s.keep).filter(|(_, k)| **k).map(|(c, _)| *c).collect();
        Pruned { code, value, lip, radius }
    }

    /// The cell tree of `object`, its nodes numbered from 0 and its leaves' code from 0,
    /// or `None` where it gets none.
    fn object_cells(&self, object: &Object, share: f64) -> Option<(Vec<Cell>, Vec<u32>)> {
        let b = &object.bounds;
        let code: Vec<u32> =
            (object.start..object.end).filter(|&i| !matches!(self.instrs[i as usize], Instr::Prune { .. })).collect();
        let primitives =
            |c: &[u32]| c.iter().filter(|&&i| matches!(self.instrs[i as usize], Instr::Primitive { .. })).count();
        if primitives(&code) < MIN_CELLED_PRIMITIVES || b.is_infinite() || b.is_empty() {
            return None;
        }
        let m = margin(b.center, b.radius);
        let len = code.len();
        let budget = MIN_BUDGET.max(BUDGET_PER_INSTR * len).min((MAX_CELLS as f64 * share) as usize);
        let mut work_left = (WORK_PER_INSTR * len).max(MIN_WORK.min((MAX_WORK as f64 * share) as usize));
        let mut code_left = (CODE_PER_INSTR * len).min((MAX_CELL_CODE as f64 * share) as usize);
        let mut cells = vec![Cell::Leaf { start: 0, end: 0, bound: f64::NEG_INFINITY }];
        let mut leaf_code: Vec<u32> = Vec::new();
        let mut leaves: FxHashMap<Vec<u32>, (u32, u32)> = FxHashMap::default();
        // This level's cells: node, centre, half side, and the code of their parent.
        let mut codes = vec![code];
        let mut level = vec![(0usize, b.center, b.radius, 0usize)];
        for depth in 0..=CELL_DEPTH {
            let pruned =
                par_map(&level, |s, &(_, c, h, k)| self.prune_code(&codes[k], c, h * (1.0 + PAD) * 3f64.sqrt(), m, s));
            // Which cells split, longest code first, within the budget.
            let mut candidates: Vec<usize> = (0..level.len())
                .filter(|&i| depth < CELL_DEPTH && pays_to_split(&pruned[i], primitives(&pruned[i].code)))
                .collect();
            candidates.sort_by_key(|&i| {
                let c = &pruned[i];
                std::cmp::Reverse((c.value <= c.lip * c.radius, c.code.len()))
            });
            let mut room = budget.saturating_sub(cells.len()) / 8;
            let mut split = vec![false; level.len()];
            for &i in &candidates {
                // Its children prune its code.
                let work = 8 * pruned[i].code.len();
                if room == 0 || work > work_left {
                    break;
                }
                (split[i], room, work_left) = (true, room - 1, work_left - work);
            }
            let mut next = Vec::new();
            for (i, (&(node, c, h, _), cell)) in level.iter().zip(pruned).enumerate() {
                if split[i] {
                    let first = cells.len();
                    cells[node] = Cell::Split { first: first as u32 };
                    cells.extend([cells[0]; 8]);
                    for k in 0..8 {
                        let sign = |bit: usize| if k & bit != 0 { 0.5 } else { -0.5 };
                        let child = c + DVec3::new(sign(1), sign(2), sign(4)) * h;
                        next.push((first + k, child, h * 0.5, codes.len()));
                    }
                    codes.push(cell.code);
                } else {
                    // A leaf stores its code where that is much shorter than the object's
                    // (away from the surface, where a primary ray steps on the bound and
                    // only shadows need the value, much shorter still), within the budget;
                    // else it runs the object's own instructions.
                    let far = cell.value - cell.lip * cell.radius > 0.0;
                    let share = if far { FAR_CODE_SHARE } else { NEAR_CODE_SHARE };
                    let stored = leaves.get(&cell.code).copied();
                    let (start, end) = match stored {
                        Some(range) => range,
                        None if share * cell.code.len() > len || cell.code.len() > code_left => (0, 0),
                        None => {
                            let start = leaf_code.len() as u32;
                            leaf_code.extend(&cell.code);
                            code_left -= cell.code.len();
                            let range = (start, leaf_code.len() as u32);
                            leaves.insert(cell.code, range);
                            range
                        }
                    };
                    // Lipschitz: the object is at least value - lip |p - c| everywhere.
                    let bound = if cell.lip == 1.0 { cell.value - m } else { f64::NEG_INFINITY };
                    cells[node] = Cell::Leaf { start, end, bound };
                }
            }
            if next.is_empty() {
                break;
            }
            level = next;
        }
        Some((cells, leaf_code))
    }

    /// Builds every object's cell tree (in parallel over objects with feature `cpu`).
    pub(crate) fn build_cells(&mut self) {
        // Every object's budget is its share of MAX_CELLS, by instructions.
        let total = self.len().max(1) as f64;
        let trees = par_map(&self.objects, |_, o| self.object_cells(o, (o.end - o.start) as f64 / total));
        for (object, tree) in self.objects.iter_mut().zip(trees) {
            let Some((cells, code)) = tree else { continue };
            let (node_base, code_base) = (self.cells.len() as u32, self.cell_code.len() as u32);
            object.cells = Some(node_base);
            self.cells.extend(cells.into_iter().map(|c| match c {
                Cell::Leaf { start, end, bound } => {
                    Cell::Leaf { start: start + code_base, end: end + code_base, bound }
                }
                Cell::Split { first } => Cell::Split { first: first + node_base },
            }));
            self.cell_code.extend(code);
        }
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
