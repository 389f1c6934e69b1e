//! Building the cell trees (`compile::cells`): every object's, level by level, coarse to
//! fine, within the tape-wide budgets, splitting each cell while it gains and storing
//! each leaf's code (`docs/architecture.md`, Regions).

use rustc_hash::FxHashMap;

use glam::DVec3;

use super::cells::{CELL_DEPTH, Pruned, margin, par_map};
use super::folds::Fold;
use super::tolerance::Tolerance;
use super::{Cell, Tape};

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
/// The levels above this one split whatever their centre's floor, where their code is
/// longer than [`SMALL_CODE`]: a pruning at the centre of so large a cell says little of
/// its children's, and an object of a few primitives, all of which its centre needs,
/// would otherwise keep one cell.
const JUDGED_DEPTH: u32 = 3;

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
    /// The leaves' stored code (an instruction index each: 4 bytes, on the GPU too).
    pub code: usize,
    /// The instructions that pruning may run (about 30 ns each on one core here).
    pub work: usize,
}

/// At most this many cells a primitive of the celled objects, or [`MIN_CELLS`] where that
/// is more, within [`Budgets::cells`]...
const CELLS_PER_PRIMITIVE: usize = 512;
const MIN_CELLS: usize = 1 << 15;
/// ...and this much pruning work, or [`MIN_WORK`], within [`Budgets::work`]: a cell's
/// code, and so its pruning, shrinks as the cells do, but the levels that reach a
/// primitive's size grow with the primitives.
const WORK_PER_PRIMITIVE: usize = 1 << 13;
const MIN_WORK: usize = 1 << 25;

impl Budgets {
    /// What `Tape::compile` builds within: 32 MB of cells, 64 MB of code and about 15 s
    /// of one core's pruning (which a scene of some sixteen thousand primitives reaches:
    /// [`WORK_PER_PRIMITIVE`]).
    pub const DEFAULT: Budgets = Budgets { cells: 1 << 21, code: 1 << 24, work: 1 << 27 };
}

/// Whether a cell gains from splitting: above [`JUDGED_DEPTH`], while its code is longer
/// than [`SMALL_CODE`] (a few primitives' centre may need them all where its children
/// need few; a shorter code costs little as it is, and forcing its splits would spend the
/// cells of scenes of many small objects on their coarse levels); else, and below it,
/// while its code is longer than [`FLOOR_SLACK`] times
/// what a pruning for its centre alone keeps (where several primitives blend, every cell
/// keeps them, and a smaller cell comes no closer) and its children would gain
/// ([`FAR_FROM_FLOOR`], [`GAIN`], [`SMALL_CODE`]); in both, where the surface may pass
/// through it (its bound reaches 0), since the march's last steps run its code exactly,
/// and away from it while its bound is loose ([`FAR_SPLIT`]), since the march steps on
/// that bound there. `kept(r)` counts what a pruning of the cell's parent code for the
/// sphere of radius `r` about its centre keeps: the floor at 0, and at half the cell's
/// radius what its children would keep; each only where it decides, since each costs a
/// walk of that code.
fn pays_to_split(cell: &Pruned, depth: u32, mut kept: impl FnMut(f64) -> usize) -> bool {
    let reach = cell.lip * cell.radius;
    let len = cell.code.len();
    if len <= 1 || cell.value >= FAR_SPLIT * reach {
        return false;
    }
    if depth < JUDGED_DEPTH && len > SMALL_CODE {
        return true;
    }
    let floor = kept(0.0);
    len as f64 > FLOOR_SLACK * floor as f64
        && (len <= SMALL_CODE || len > FAR_FROM_FLOOR * floor || (kept(cell.radius * 0.5) as f64) < GAIN * len as f64)
}

impl Tape {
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
        let mut build = Build::new(budgets);
        let mut level = Vec::new();
        // The code that each cell of the level prunes, its parent's (an object's own code
        // for the roots), with where that is stored, once a child needed it.
        let mut parents: Vec<Parent> = Vec::new();
        // A fold's trees are its object's cells: an object without cells has no fold.
        let celled: Vec<Option<Vec<u32>>> = (0..self.objects.len()).map(|k| self.celled_code(k)).collect();
        let mut folds = Vec::new();
        for (o, code) in self.objects.iter_mut().zip(&celled) {
            o.fold = o.fold.filter(|_| code.is_some()).map(|f| {
                folds.push(std::mem::replace(&mut self.folds[f as usize], Fold::NONE));
                folds.len() as u32 - 1
            });
        }
        self.folds = folds;
        for (k, code) in celled.into_iter().enumerate() {
            let Some(code) = code else { continue };
            // An object's own cube, or its fold's trees' cubes in the modifier's frame.
            let root = |centre, half, tree| Pending { object: k, node: 0, centre, half, parent: 0, tree };
            let roots: Vec<Pending> = match self.objects[k].fold {
                Some(f) => {
                    let trees = self.folds[f as usize].trees.iter().enumerate();
                    trees.map(|(t, tree)| root(tree.centre, tree.half, Some((f as usize, t)))).collect()
                }
                None => vec![root(self.objects[k].bounds.center, self.objects[k].bounds.radius, None)],
            };
            for c in roots {
                let (node, tree) = (build.cells.len(), c.tree);
                level.push(Pending { node, parent: parents.len(), ..c });
                match tree {
                    Some((f, t)) => self.folds[f].trees[t].root = node as u32,
                    None => self.objects[k].cells = Some(node as u32),
                }
                build.cells.push(Cell::Leaf { start: 0, end: 0, bound: f64::NEG_INFINITY });
                // A root's parent code is its object's: a root runs that where it stores
                // none.
                parents.push(Parent { code: code.clone(), stored: Some((0, 0)), error: Tolerance::EXACT });
            }
        }
        // The cells follow the primitives: a cell tree's size grows with the surface, which
        // grows with them.
        let primitives: usize = parents.iter().map(|p| self.primitives(&p.code)).sum();
        let budgets = Budgets {
            cells: budgets.cells.min(MIN_CELLS.max(CELLS_PER_PRIMITIVE * primitives)),
            work: budgets.work.min(MIN_WORK.max(WORK_PER_PRIMITIVE * primitives)),
            ..budgets
        };
        build.work_left = budgets.work;
        let margins: Vec<f64> = self.objects.iter().map(|o| margin(o.bounds.center, o.bounds.radius)).collect();
        // The tolerance is the margin, the values' own `f32` rounding.
        let mut tolerances = vec![Tolerance::EXACT; self.objects.len()];
        for (c, p) in level.iter().zip(&parents) {
            tolerances[c.object] = Tolerance::new(margins[c.object], self.material_spread(&p.code));
        }
        let lens: Vec<usize> = self.objects.iter().map(|o| (o.end - o.start) as usize).collect();
        for depth in 0..=CELL_DEPTH {
            let pruned = par_map(&level, |s, c| {
                let (centre, scale) = self.cell_place(c);
                let radius = c.half * scale * (1.0 + PAD) * 3f64.sqrt();
                // What the cell's ancestors left of the tolerance.
                let (m, parent) = (margins[c.object], &parents[c.parent]);
                let (eps, last) = (tolerances[c.object].less(parent.error), depth == CELL_DEPTH);
                let mut cell = self.prune_code(&parent.code, centre, radius, m, eps, s);
                cell.split = !last
                    && pays_to_split(&cell, depth, |r| {
                        // The floor, for the centre alone, needs no margin.
                        self.count_kept(&parent.code, r, if r > 0.0 { m } else { 0.0 }, eps, s)
                    });
                cell
            });
            // Which cells split, near the surface and longest code first, within the budgets.
            let mut candidates: Vec<usize> = (0..level.len()).filter(|&i| pruned[i].split).collect();
            candidates.sort_by_key(|&i| {
                let c = &pruned[i];
                std::cmp::Reverse((c.value <= c.lip * c.radius, c.code.len()))
            });
            let mut split = vec![false; level.len()];
            // The room the next level's parents hold.
            for &i in &candidates {
                // Its children prune its code, and may run it.
                let len = pruned[i].code.len();
                let room = build.leaf_code.len() + len <= budgets.code;
                if build.cells.len() + 8 > budgets.cells || 8 * len > build.work_left || !room {
                    build.capped += 1;
                    continue;
                }
                split[i] = true;
                build.work_left -= 8 * len;
                build.cells.extend([Cell::Leaf { start: 0, end: 0, bound: f64::NEG_INFINITY }; 8]);
            }
            // The children are numbered in the order their parents come.
            let mut first = build.cells.len() - 8 * split.iter().filter(|s| **s).count();
            let (mut next, mut next_parents) = (Vec::new(), Vec::new());
            for (i, (c, mut cell)) in level.iter().zip(pruned).enumerate() {
                if split[i] {
                    build.cells[c.node] = Cell::Split { first: first as u32 };
                    for k in 0..8 {
                        let sign = |bit: usize| if k & bit != 0 { 0.5 } else { -0.5 };
                        let centre = c.centre + DVec3::new(sign(1), sign(2), sign(4)) * c.half;
                        let parent = next_parents.len();
                        let (object, half, tree) = (c.object, c.half * 0.5, c.tree);
                        next.push(Pending { object, node: first + k, centre, half, parent, tree });
                    }
                    let error = parents[c.parent].error.plus(cell.error);
                    next_parents.push(Parent { code: cell.code, stored: None, error });
                    first += 8;
                } else {
                    if let Some((f, t)) = c.tree {
                        // The leaf's bound stands at every copy of its class (`Fold::class_gap`).
                        let fold = &self.folds[f];
                        cell.value -=
                            2.0 * fold.class_gap(t, c.centre) * self.domains[fold.stage as usize].to_frame.scale;
                    }
                    build.leaf(c.node, cell, &mut parents[c.parent], lens[c.object], margins[c.object]);
                }
            }
            if next.is_empty() {
                break;
            }
            (level, parents) = (next, next_parents);
        }
        build.store_far();
        self.cells = build.cells;
        self.cell_code = build.leaf_code;
        build.capped
    }

    /// The world centre of cell `c` and the world length of its tree's unit: its own,
    /// or, in a fold's tree, the point of the copy that represents the tree's class and
    /// the modifier's scale.
    fn cell_place(&self, c: &Pending) -> (DVec3, f64) {
        match c.tree {
            None => (c.centre, 1.0),
            Some((f, t)) => {
                let fold = &self.folds[f];
                let to_frame = &self.domains[fold.stage as usize].to_frame;
                (fold.world_point(to_frame, t, c.centre), to_frame.scale)
            }
        }
    }

    /// Object `k`'s code without its prunes, where it gets cells: three primitives or
    /// more, and bounds that are neither infinite nor empty.
    fn celled_code(&self, k: usize) -> Option<Vec<u32>> {
        let (o, code) = (&self.objects[k], self.unpruned(k));
        let ok = self.primitives(&code) >= MIN_CELLED_PRIMITIVES && !o.bounds.is_infinite() && !o.bounds.is_empty();
        ok.then_some(code)
    }
}

/// A cell of the level being built.
struct Pending {
    object: usize,
    node: usize,
    /// Its centre and half side in its tree's space: the world's, or a fold's
    /// (`compile::folds`) for a fold's tree, given as `(fold, tree)`.
    centre: DVec3,
    half: f64,
    /// Its parent's code, an index into the level's parents.
    parent: usize,
    tree: Option<(usize, usize)>,
}

/// A split cell's code, which its children prune, where it is stored once a child runs
/// it, and how far it may lie from its object's value.
struct Parent {
    code: Vec<u32>,
    stored: Option<(u32, u32)>,
    error: Tolerance,
}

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
    /// shorter than the object's and there is room; else its `parent`'s code, stored once,
    /// where that is much shorter too and there is room; else the object's own
    /// instructions. A leaf that the room kept from its own code counts as capped. Away
    /// from the surface, the leaf is made by [`Build::store_far`].
    fn leaf(&mut self, node: usize, cell: Pruned, parent: &mut Parent, len: usize, m: f64) {
        // Lipschitz: the code the cell pruned is at least value - lip |p - c| everywhere;
        // the leaf's code lies within the leaf's error of it, and the object's own code
        // (which a leaf may fall back to) within the ancestors' error.
        let slack = m + cell.error.value + parent.error.value;
        let bound = if cell.lip == 1.0 { cell.value - slack } else { f64::NEG_INFINITY };
        if cell.value - cell.lip * cell.radius > 0.0 {
            // Away from the surface the march steps on the bound, and only shadows, normals
            // and materials run the code: such leaves store theirs last, shortest first.
            self.far.push((node, cell.code, bound, len));
            return;
        }
        let short = |code: &[u32]| NEAR_CODE_SHARE * code.len() <= len;
        let fits = |b: &Build, code: &[u32]| b.leaf_code.len() + code.len() <= b.code_room;
        let (start, end) = match self.stored.get(&cell.code).copied() {
            Some(range) => range,
            None if short(&cell.code) && fits(self, &cell.code) => self.store(cell.code),
            None => {
                self.capped += u64::from(short(&cell.code));
                match parent.stored {
                    Some(range) => range,
                    None => {
                        let fit = short(&parent.code) && fits(self, &parent.code);
                        let range = if fit { self.store(std::mem::take(&mut parent.code)) } else { (0, 0) };
                        parent.stored = Some(range);
                        range
                    }
                }
            }
        };
        self.cells[node] = Cell::Leaf { start, end, bound };
    }

    /// Stores the leaves away from the surface, shortest code first, where it is much
    /// shorter than their object's ([`FAR_CODE_SHARE`]) and there is room; the others run
    /// their object's own, and those that the room kept from theirs count as capped.
    fn store_far(&mut self) {
        let mut far = std::mem::take(&mut self.far);
        far.sort_by_key(|f| f.1.len());
        for (node, code, bound, len) in far {
            let short = FAR_CODE_SHARE * code.len() <= len;
            let fits = short && self.leaf_code.len() + code.len() <= self.code_room;
            let (start, end) = if fits || self.stored.contains_key(&code) { self.store(code) } else { (0, 0) };
            // One that the room kept from its code.
            self.capped += u64::from(start == end && short);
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

#[cfg(test)]
mod tests {
    use glam::{DVec3, Vec3};

    use super::Budgets;
    use crate::compile::Tape;
    use crate::compile::cells::margin;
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

    /// Cells built within cell, work and code budgets much smaller than the default ones
    /// are counted as capped and keep the object's value within the tolerance (the
    /// margin) at every point. Near the surface the default cells run under a tenth of the
    /// object's code; the tight cells and work stop a level or more above the cells of the
    /// spheres' spacing, where the walk's spheres start to drop out, and run more, but
    /// under three quarters; half the code costs the leaves away from the surface their
    /// codes, not the near ones.
    #[test]
    fn tight_budgets_are_counted_and_keep_the_values() {
        let tape = Tape::compile(&walk(150)).unwrap();
        let b = tape.bounds();
        let o = tape.objects[0].bounds;
        let tolerance = margin(o.center, o.radius);
        let near_cost = |tape: &Tape| {
            let (mut stack, mut ran, mut n) = (Vec::new(), 0, 0);
            // Points spread over the object's cube.
            let mut unit = crate::compile::unit_stream(0x9E37_79B9_7F4A_7C15);
            for _ in 0..20_000 {
                let p = b.center + DVec3::new(unit(), unit(), unit()) * b.radius;
                let q = v3(p.x, p.y, p.z);
                let (v, r, _) = eval_culled::<f64, f64>(tape, q, &mut stack, 0);
                let exact = eval::<f64, f64>(tape, q, &mut stack);
                assert!((v - exact).abs() <= tolerance, "at {p}: {v} against {exact}");
                if v.abs() < 0.02 {
                    (ran, n) = (ran + r, n + 1);
                }
            }
            ran as f64 / n as f64
        };
        // A quarter of the cells the default budgets build and a little work, each
        // within three quarters of the object's code; and half the code they store,
        // within 1.5 times their cost, since the leaves away from the surface, stored
        // last, give up their room first.
        let (free, unpruned) = (near_cost(&tape), tape.node_len() as f64);
        assert!(free * 10.0 < unpruned, "{free} instructions near the surface, of {unpruned}");
        let tight = [
            (Budgets { cells: tape.cells.len() / 4, ..Budgets::DEFAULT }, 0.75 * unpruned),
            (Budgets { work: 200_000, ..Budgets::DEFAULT }, 0.75 * unpruned),
            (Budgets { code: tape.cell_code.len() / 2, ..Budgets::DEFAULT }, 1.5 * free),
        ];
        for (budgets, most) in tight {
            let (tape, capped) = rebuilt(tape.clone(), budgets);
            assert!(capped > 0, "{budgets:?}: nothing capped");
            assert!(tape.cells.len() <= budgets.cells && tape.cell_code.len() <= budgets.code, "{budgets:?}");
            let cost = near_cost(&tape);
            assert!(cost < most, "{budgets:?}: {cost} instructions near the surface, of {unpruned}, {free} free");
        }
    }
}
