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

use super::{Cell, Instr, Tape};
use crate::field::{blend, primitive};
use crate::real::v3;
use crate::scene::{BlendOp, PrimitiveKind, SmoothKernel};

/// The deepest level of a cell tree: its smallest cells are `2^-CELL_DEPTH` of the cube's
/// side.
pub const CELL_DEPTH: u32 = 10;

/// A cell splits while its code is longer than this many times its floor, what a pruning
/// for its centre alone keeps (at least one primitive, so a code of one never splits)...
const FLOOR_SLACK: f64 = 1.5;
/// ...and while it is longer than this many times its floor, or a pruning for half its
/// radius keeps under [`GAIN`] of its code, or it is at most [`SMALL_CODE`] long: while its
/// children would gain (a cell of a few primitives gains two evaluations a step from each
/// one its children leave out).
const FAR_FROM_FLOOR: usize = 4;
const GAIN: f64 = 0.8;
const SMALL_CODE: usize = 7;
/// The levels above this one always gain: a pruning at the centre of so large a cell says
/// little of its children's.
const JUDGED_DEPTH: u32 = 3;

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

/// A leaf keeps its pruned code only where that is at most this fraction of the object's,
/// near the surface...
const NEAR_CODE_SHARE: usize = 2;
/// ...and away from it, where only settling a contact, shadows and normals run it; else
/// it runs the object's own instructions.
const FAR_CODE_SHARE: usize = 4;

/// The budgets over a whole tape's cells, which keep its compile time and buffer bounded
/// whatever the scene.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Budgets {
    /// Cells (16 bytes each on the GPU).
    pub cells: usize,
    /// The leaves' stored code (16 bytes an instruction on the GPU).
    pub code: usize,
    /// The instructions that pruning may run (about 30 ns each on one core here).
    pub work: usize,
}

/// At most this many cells a primitive of the celled objects, or [`MIN_CELLS`] where that
/// is more, within [`Budgets::cells`].
const CELLS_PER_PRIMITIVE: usize = 512;
const MIN_CELLS: usize = 1 << 15;

impl Budgets {
    /// What `Tape::compile` builds within: 32 MB of cells, 64 MB of code and about 4 s of
    /// one core's pruning.
    pub const DEFAULT: Budgets = Budgets { cells: 1 << 21, code: 1 << 22, work: 1 << 25 };
}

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
    /// The instructions that a pruning for the centre alone keeps: what a perfect
    /// pruning would run there.
    floor: usize,
    /// The instructions that a pruning for the sphere of half the radius about the centre
    /// keeps: about what the cell's children would.
    half: usize,
}

/// Whether a cell gains from splitting: while its code is longer than [`FLOOR_SLACK`]
/// times what a pruning for its centre alone keeps (where several primitives blend, every
/// cell keeps them, and a smaller cell comes no closer) and its children would gain
/// ([`FAR_FROM_FLOOR`], [`GAIN`], [`SMALL_CODE`], [`JUDGED_DEPTH`]); where the surface may pass through it (its bound
/// reaches 0), since the march's last steps run its code exactly; away from it, while its
/// bound is loose ([`FAR_SPLIT`]), since the march steps on that bound there.
fn pays_to_split(cell: &Pruned, depth: u32) -> bool {
    let reach = cell.lip * cell.radius;
    let len = cell.code.len();
    let long = len as f64 > FLOOR_SLACK * cell.floor as f64;
    let gains = depth < JUDGED_DEPTH
        || len <= SMALL_CODE
        || len > FAR_FROM_FLOOR * cell.floor
        || (cell.half as f64) < GAIN * len as f64;
    long && gains && cell.value < FAR_SPLIT * reach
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

    /// Object `k`'s leaf cell that holds `p`, where the object has cells and `p` is inside
    /// their cube: its stored code, if any, and its lower bound of the object's value at
    /// `p` (`Cell::Leaf::bound` less the distance from the cell's centre).
    pub(super) fn leaf_at(&self, k: usize, p: DVec3) -> Option<(Option<&[u32]>, f64)> {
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
                Cell::Leaf { start, end, bound } => {
                    let code = (start < end).then(|| &self.cell_code[start as usize..end as usize]);
                    let size = (1u32 << level) as f64;
                    let centre =
                        DVec3::from_array(at.map(|i| ((i >> (CELL_DEPTH - level)) as f64 + 0.5) / size * 2.0 - 1.0));
                    return Some((code, bound - (q - centre).length() * o.bounds.radius));
                }
                Cell::Split { first } => {
                    let bit = CELL_DEPTH - 1 - level;
                    node = first + (0..3).map(|a| ((at[a] >> bit) & 1) << a).sum::<u32>();
                }
            }
        }
        None
    }

    /// The primitive instructions of object `k` that can change its value at `p`: those
    /// that its code, pruned for the point `p` alone with no margin, keeps. Each kept
    /// primitive's blends all keep both operands at `p`, where every blend is strictly
    /// increasing in each (a smooth one within its kernel's support); so removing a kept
    /// primitive changes the value, and removing any other does not.
    #[cfg(feature = "cpu")]
    pub(crate) fn active_primitives(&self, k: usize, p: DVec3) -> Vec<u32> {
        let leaf = self.leaf_at(k, p).and_then(|(code, _)| code);
        let code = leaf.map_or_else(|| self.unpruned(k), <[u32]>::to_vec);
        if code.is_empty() {
            return code;
        }
        let mut kept = self.prune_code(&code, p, 0.0, 0.0, false, &mut Scratch::default()).code;
        kept.retain(|&i| matches!(self.instrs[i as usize], Instr::Primitive { .. }));
        kept
    }

    /// Prunes `code` (indices into the instructions: a postorder program of one value)
    /// for the sphere of `radius` around `center` (the point alone where `radius` is 0:
    /// its values are exact there, bound primitives' too). With `floor`, also counts the
    /// instructions that a pruning for the centre alone keeps.
    fn prune_code(&self, code: &[u32], center: DVec3, radius: f64, m: f64, floor: bool, s: &mut Scratch) -> Pruned {
        let n = code.len();
        self.node_values(code.iter().copied(), center, s);
        let kept = |radius: f64, m: f64, s: &mut Scratch| {
            self.mark_kept(code, radius, m, s);
            s.keep.iter().filter(|k| **k).count()
        };
        let (floor, half) = match floor {
            true => (kept(0.0, 0.0, s), kept(radius * 0.5, m, s)),
            false => (0, 0),
        };
        self.mark_kept(code, radius, m, s);
        let (value, lip) = (s.value[n - 1], if s.exact[n - 1] { 1.0 } else { f64::INFINITY });
        let code = code.iter().zip(&s.keep).filter(|(_, k)| **k).map(|(c, _)| *c).collect();
        Pruned { code, value, lip, radius, floor, half }
    }

    /// Marks in `s.keep` the positions of `code` that its pruning for the sphere of
    /// `radius` keeps, from the node values that [`Tape::node_values`] left in `s`: walking
    /// back from the root, each kept blend keeps what [`keep`] says of its operands.
    fn mark_kept(&self, code: &[u32], radius: f64, m: f64, s: &mut Scratch) {
        let n = code.len();
        let (value, exact) = (&s.value, &s.exact);
        let interval = |pos: usize| {
            let w = if radius == 0.0 || exact[pos] { radius } else { f64::INFINITY };
            Interval { lo: value[pos] - w, hi: value[pos] + w }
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
    }

    /// Builds every celled object's tree (`compile::cells`, Refinement), all objects' level
    /// by level, coarse to fine, so that the tape-wide budgets go to the coarse levels of
    /// every object before the fine levels of any: each level's cells are pruned in
    /// parallel, then the ones that [`pays_to_split`] split, near the surface first and
    /// longest code first, while the budgets last. Returns the splits the budgets refused.
    ///
    /// A split cell below the roots reserves room for its own code in the leaves' store:
    /// each of its children stores its code where there is room, and else runs its
    /// parent's, stored once. So no leaf ever falls back to its whole object's code.
    pub(crate) fn build_cells(&mut self, budgets: Budgets) -> u64 {
        // The cells follow the primitives: a cell tree's size grows with the surface, which
        // grows with them.
        let primitives: usize =
            (0..self.objects.len()).filter_map(|k| self.celled_code(k)).map(|c| self.primitives(&c)).sum();
        let budgets = Budgets { cells: budgets.cells.min(MIN_CELLS.max(CELLS_PER_PRIMITIVE * primitives)), ..budgets };
        let mut build = Build::new(budgets);
        let mut level = Vec::new();
        // The code that each cell of the level prunes, its parent's (an object's own code
        // for the roots), with where that is stored, once a child needed it.
        let mut parents: Vec<Parent> = Vec::new();
        for k in 0..self.objects.len() {
            if let Some(code) = self.celled_code(k) {
                let b = self.objects[k].bounds;
                let node = build.cells.len();
                level.push(Pending { object: k, node, centre: b.center, half: b.radius, parent: parents.len() });
                self.objects[k].cells = Some(node as u32);
                build.cells.push(Cell::Leaf { start: 0, end: 0, bound: f64::NEG_INFINITY });
                // A root's parent code is its object's: a root runs that where it stores
                // none.
                parents.push((code, Some((0, 0))));
            }
        }
        let margins: Vec<f64> = self.objects.iter().map(|o| margin(o.bounds.center, o.bounds.radius)).collect();
        let lens: Vec<usize> = self.objects.iter().map(|o| (o.end - o.start) as usize).collect();
        // The room held for this level's parents' codes.
        let mut held: usize = 0;
        for depth in 0..=CELL_DEPTH {
            let pruned = par_map(&level, |s, c| {
                let radius = c.half * (1.0 + PAD) * 3f64.sqrt();
                self.prune_code(&parents[c.parent].0, c.centre, radius, margins[c.object], true, s)
            });
            // Which cells split, near the surface and longest code first, within the budgets.
            let mut candidates: Vec<usize> =
                (0..level.len()).filter(|&i| depth < CELL_DEPTH && pays_to_split(&pruned[i], depth)).collect();
            candidates.sort_by_key(|&i| {
                let c = &pruned[i];
                std::cmp::Reverse((c.value <= c.lip * c.radius, c.code.len()))
            });
            let mut split = vec![false; level.len()];
            // The room the next level's parents hold.
            let mut holds = 0;
            for &i in &candidates {
                // Its children prune its code, and may run it.
                let len = pruned[i].code.len();
                let room = build.leaf_code.len() + held + holds + len <= budgets.code;
                if build.cells.len() + 8 > budgets.cells || 8 * len > build.work_left || !room {
                    build.capped += 1;
                    continue;
                }
                split[i] = true;
                build.work_left -= 8 * len;
                holds += len;
                build.cells.extend([Cell::Leaf { start: 0, end: 0, bound: f64::NEG_INFINITY }; 8]);
            }
            // The children are numbered in the order their parents come.
            let mut first = build.cells.len() - 8 * split.iter().filter(|s| **s).count();
            let (mut next, mut next_parents) = (Vec::new(), Vec::new());
            for (i, (c, cell)) in level.iter().zip(pruned).enumerate() {
                if split[i] {
                    build.cells[c.node] = Cell::Split { first: first as u32 };
                    for k in 0..8 {
                        let sign = |bit: usize| if k & bit != 0 { 0.5 } else { -0.5 };
                        let centre = c.centre + DVec3::new(sign(1), sign(2), sign(4)) * c.half;
                        let parent = next_parents.len();
                        next.push(Pending { object: c.object, node: first + k, centre, half: c.half * 0.5, parent });
                    }
                    next_parents.push((cell.code, None));
                    first += 8;
                } else {
                    build.leaf(c.node, cell, &mut parents[c.parent], &mut held, lens[c.object], margins[c.object]);
                }
            }
            if next.is_empty() {
                break;
            }
            (level, parents, held) = (next, next_parents, holds);
        }
        build.store_far();
        self.cells = build.cells;
        self.cell_code = build.leaf_code;
        build.capped
    }

    /// Object `k`'s code without its prunes, where it gets cells: three primitives or
    /// more, and bounds that are neither infinite nor empty.
    fn celled_code(&self, k: usize) -> Option<Vec<u32>> {
        let (o, code) = (&self.objects[k], self.unpruned(k));
        let ok = self.primitives(&code) >= MIN_CELLED_PRIMITIVES && !o.bounds.is_infinite() && !o.bounds.is_empty();
        ok.then_some(code)
    }

    /// Object `k`'s instructions less its prunes.
    fn unpruned(&self, k: usize) -> Vec<u32> {
        let o = &self.objects[k];
        (o.start..o.end).filter(|&i| !matches!(self.instrs[i as usize], Instr::Prune { .. })).collect()
    }

    /// The primitive instructions of `code`.
    fn primitives(&self, code: &[u32]) -> usize {
        code.iter().filter(|&&i| matches!(self.instrs[i as usize], Instr::Primitive { .. })).count()
    }
}

/// A cell of the level being built.
struct Pending {
    object: usize,
    node: usize,
    centre: DVec3,
    half: f64,
    /// Its parent's code, an index into the level's parents.
    parent: usize,
}

/// A split cell's code, which its children prune, and where it is stored once a child
/// runs it.
type Parent = (Vec<u32>, Option<(u32, u32)>);

/// The cell trees being built, and what is left of the budgets.
struct Build {
    cells: Vec<Cell>,
    leaf_code: Vec<u32>,
    /// Identical codes are stored once.
    stored: FxHashMap<Vec<u32>, (u32, u32)>,
    /// The leaves away from the surface, stored last: node, code, bound and the object's
    /// length.
    far: Vec<(usize, Vec<u32>, f64, usize)>,
    work_left: usize,
    /// The most instructions the store may hold.
    code_room: usize,
    capped: u64,
}

impl Build {
    /// Nothing built yet, within `budgets`.
    fn new(budgets: Budgets) -> Self {
        Build {
            cells: Vec::new(),
            leaf_code: Vec::new(),
            stored: FxHashMap::default(),
            far: Vec::new(),
            work_left: budgets.work,
            code_room: budgets.code,
            capped: 0,
        }
    }

    /// Makes node `node` the leaf of `cell`, of an object of `len` instructions and
    /// pruning margin `m`. Near the surface, it runs its own code where that is much
    /// shorter than the object's and there is room beside what the `held` parents hold;
    /// else its `parent`'s code, stored once from its parent's room, where that is much
    /// shorter too; else the object's own instructions. Away from it, the leaf is made by
    /// [`Build::store_far`].
    fn leaf(&mut self, node: usize, cell: Pruned, parent: &mut Parent, held: &mut usize, len: usize, m: f64) {
        // Lipschitz: the object is at least value - lip |p - c| everywhere.
        let bound = if cell.lip == 1.0 { cell.value - m } else { f64::NEG_INFINITY };
        if cell.value - cell.lip * cell.radius > 0.0 {
            // Away from the surface the march steps on the bound, and only shadows, normals
            // and materials run the code: such leaves store theirs last, shortest first.
            self.far.push((node, cell.code, bound, len));
            return;
        }
        let short = |code: &[u32]| NEAR_CODE_SHARE * code.len() <= len;
        let (start, end) = match self.stored.get(&cell.code).copied() {
            Some(range) => range,
            None if short(&cell.code) && self.leaf_code.len() + *held + cell.code.len() <= self.code_room => {
                self.store(cell.code)
            }
            None => match parent.1 {
                Some(range) => range,
                None => {
                    // The parent's room becomes its stored code.
                    *held -= parent.0.len();
                    let range = if short(&parent.0) { self.store(std::mem::take(&mut parent.0)) } else { (0, 0) };
                    parent.1 = Some(range);
                    range
                }
            },
        };
        self.cells[node] = Cell::Leaf { start, end, bound };
    }

    /// Stores the leaves away from the surface, shortest code first, where it is much
    /// shorter than their object's ([`FAR_CODE_SHARE`]) and there is room; the others run
    /// their object's own.
    fn store_far(&mut self) {
        let mut far = std::mem::take(&mut self.far);
        far.sort_by_key(|f| f.1.len());
        for (node, code, bound, len) in far {
            let fits = FAR_CODE_SHARE * code.len() <= len && self.leaf_code.len() + code.len() <= self.code_room;
            let (start, end) = if fits || self.stored.contains_key(&code) { self.store(code) } else { (0, 0) };
            self.cells[node] = Cell::Leaf { start, end, bound };
        }
    }

    /// Stores `code` in the leaves' store, or finds it there; its range.
    fn store(&mut self, code: Vec<u32>) -> (u32, u32) {
        if let Some(&range) = self.stored.get(&code) {
            return range;
        }
        let start = self.leaf_code.len() as u32;
        self.leaf_code.extend(&code);
        let range = (start, self.leaf_code.len() as u32);
        self.stored.insert(code, range);
        range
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

    use super::Budgets;
    use crate::compile::Tape;
    use crate::cpu::{eval, eval_culled, v3};
    use crate::scene::{Blend, Material, Primitive, Scene, Transform};

    /// A random walk of `n` overlapping spheres of radius 0.05, in one chain of smooth
    /// unions whose blends reach 0.04.
    fn walk(n: usize) -> Scene {
        let mut s = Scene::new();
        let m = s.add_material(Material::new(Vec3::ONE)).unwrap();
        let (mut at, mut chain) = (Vec3::ZERO, None);
        for i in 0..n {
            let turn = (i as f32 * 0.7).sin() * 1.3;
            at += Vec3::new(turn.cos(), (i as f32 * 0.3).sin(), turn.sin()).normalize() * 0.065;
            let id = s.add_primitive(Primitive::Sphere { radius: 0.05 }, m).unwrap();
            s.set_transform(id, Transform::from_translation(at)).unwrap();
            chain = Some(chain.map_or(id, |c| s.add_blend(Blend::smooth_union(0.01), c, id).unwrap()));
        }
        s.add_root(chain.unwrap()).unwrap();
        s
    }

    /// `tape`'s cells built anew within `budgets`, and the splits they refused.
    fn rebuilt(mut tape: Tape, budgets: Budgets) -> (Tape, u64) {
        tape.cells.clear();
        tape.cell_code.clear();
        tape.objects.iter_mut().for_each(|o| o.cells = None);
        let capped = tape.build_cells(budgets);
        (tape, capped)
    }

    /// Cells built within cell and work budgets much smaller than the default ones are
    /// counted as capped, keep the object's value at every point, and cost at most twice
    /// what the default budgets do near the surface.
    #[test]
    fn tight_budgets_are_counted_and_keep_the_values() {
        let tape = Tape::compile(&walk(150)).unwrap();
        let b = tape.bounds();
        // A quarter of the cells the default budgets build, and a little work. (A code
        // budget under what the default ones store coarsens the cells much more: the
        // parents' held room refuses splits from the second level on.)
        let tight = [
            Budgets { cells: tape.cells.len() / 4, ..Budgets::DEFAULT },
            Budgets { work: 200_000, ..Budgets::DEFAULT },
        ];
        let near_cost = |tape: &Tape| {
            let (mut stack, mut ran, mut n) = (Vec::new(), 0, 0);
            // xorshift64: points spread over the object's cube.
            let mut state = 0x9E37_79B9_7F4A_7C15u64;
            let mut unit = || {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
            };
            for _ in 0..20_000 {
                let p = b.center + DVec3::new(unit(), unit(), unit()) * b.radius;
                let q = v3(p.x, p.y, p.z);
                let (v, r, _) = eval_culled::<f64, f64>(tape, q, &mut stack, 0);
                assert_eq!(v, eval::<f64, f64>(tape, q, &mut stack), "at {p}");
                if v.abs() < 0.02 {
                    (ran, n) = (ran + r, n + 1);
                }
            }
            ran as f64 / n as f64
        };
        let free = near_cost(&tape);
        for budgets in tight {
            let (tape, capped) = rebuilt(tape.clone(), budgets);
            assert!(capped > 0, "{budgets:?}: nothing capped");
            assert!(tape.cells.len() <= budgets.cells && tape.cell_code.len() <= budgets.code, "{budgets:?}");
            let cost = near_cost(&tape);
            assert!(
                cost < 2.0 * free.max(10.0),
                "{budgets:?}: {cost} instructions near the surface, {free} by default, {} unpruned",
                tape.node_len()
            );
        }
    }
}
