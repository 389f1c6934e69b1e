//! Evaluating a code in `f64` for the compile: every node's value at a cell's centre,
//! for its pruning (`compile::cells`), walking down by the instructions' bounding
//! spheres where that spares work, and a code's value alone, for the beams.

use glam::DVec3;

use super::cells::{modifier_ceil, support};
use super::walk::{Scratch, Task};
use super::{Instr, MIN_PRUNED_LEN, Tape};
use crate::field::{blend, modifier, primitive};
use crate::real::v3;
use crate::scene::{BlendOp, PrimitiveKind, ValueForm};

/// Codes and subtrees of fewer instructions are evaluated whole, in postorder, by
/// [`Tape::node_values`]: what walking down them could leave out costs about what the
/// walk does.
const BOUNDED_CODE: usize = 64;

impl Tape {
    /// Evaluates `code` (indices into the instructions: a postorder program of one value,
    /// whose prunes are not taken) at `c` in `f64`, for the pruning of the sphere of
    /// `radius` about it with margin `m`: per position, the node's value into `s.value`,
    /// how far past the radius it may lie from that value into `s.slack`, and where its subtree starts
    /// into `s.start`.
    ///
    /// A code of [`BOUNDED_CODE`] instructions or more is walked down from its root, and
    /// what [`Tape::mark_kept`] would leave out is left out from the instructions'
    /// bounding spheres alone, unevaluated: each union's nearer operand (by its sphere)
    /// goes first, and each operand gets the threshold that [`keep`] gives it, with
    /// `+inf` for a sibling not yet evaluated (a higher threshold is still one). A
    /// second operand whose sphere's bound over the cell lies beyond its threshold (a
    /// union's), or beyond what its blend keeps (a subtraction's), is not evaluated: its
    /// value is `+inf`, so that the blend is its other operand and the walk leaves it out.
    /// Each such step keeps the root's value over the cell, as [`keep`] shows, so the
    /// values are those of a program whose root is `code`'s there, and its pruning is one
    /// of `code`'s. The positions inside what is left out keep `+inf`. So a cell of a
    /// tree whose subtrees lie apart costs what it keeps, not its parent's whole code.
    pub(super) fn node_values(&self, code: &[u32], c: DVec3, radius: f64, m: f64, s: &mut Scratch) {
        let n = code.len();
        s.value.clear();
        s.value.resize(n, f64::INFINITY);
        s.slack.clear();
        s.slack.resize(n, 0.0);
        s.start.clear();
        s.start.reserve(n);
        for (pos, &ix) in code.iter().enumerate() {
            // A blend's subtree starts where its first operand's does, which ends just
            // before its second operand's subtree.
            let start = match self.instrs[ix as usize] {
                Instr::Blend { .. } => s.start[s.start[pos - 1] as usize - 1],
                Instr::Modifier { .. } => s.start[pos - 1],
                _ => pos as u32,
            };
            s.start.push(start);
        }
        if n < BOUNDED_CODE {
            return self.run_subtree(code, 0..n, c, radius, s);
        }
        let bounds = &self.instr_bounds;
        // A node's lower bound over the sphere of `radius`, from its own sphere, where its
        // subtree is large enough for the bound to spare work.
        let below = |s: &Scratch, pos: usize| {
            let large = pos + 1 - s.start[pos] as usize >= MIN_PRUNED_LEN;
            if large { bounds[code[pos] as usize].grown(radius).lower_bound(c) } else { f64::NEG_INFINITY }
        };
        let lo = |s: &Scratch, pos: usize| s.value[pos] - (radius + s.slack[pos]);
        let hi = |s: &Scratch, pos: usize| s.value[pos] + (radius + s.slack[pos]);
        s.tasks.clear();
        s.tasks.push(Task::Visit { pos: n - 1, ceil: f64::INFINITY });
        while let Some(task) = s.tasks.pop() {
            let (pos, ceil) = match task {
                Task::Visit { pos, ceil } => (pos, ceil),
                Task::Second { first, second, below, gap, ceil, subtracted } => {
                    // What `keep` gives the second operand, and whether it leaves it out.
                    let ceil = if subtracted { gap - lo(s, first) } else { hi(s, first).min(ceil) + gap };
                    if below <= ceil {
                        s.tasks.push(Task::Visit { pos: second, ceil });
                    }
                    continue;
                }
                Task::Join { pos, a, b } => {
                    let Instr::Blend { op, kernel, param, closes_copies, .. } = self.instrs[code[pos] as usize] else {
                        continue;
                    };
                    s.value[pos] = blend(op, kernel, self.params[param as usize], s.value[a], s.value[b]).0;
                    s.slack[pos] = self.blend_slack(code, s, pos, (a, b), closes_copies);
                    continue;
                }
                Task::Modify { pos } => {
                    self.run_subtree(code, pos..pos + 1, c, radius, s);
                    continue;
                }
            };
            let start = s.start[pos] as usize;
            let blend = match self.instrs[code[pos] as usize] {
                Instr::Blend { op, kernel, param, swapped, .. } if pos - start >= BOUNDED_CODE => {
                    (op, kernel, param, swapped)
                }
                // The child may change wherever the modifier's threshold lets it.
                Instr::Modifier { kind, param, .. } if pos - start >= BOUNDED_CODE => {
                    s.tasks.push(Task::Modify { pos });
                    let ceil = modifier_ceil(kind, &self.params[param as usize..], ceil, m);
                    s.tasks.push(Task::Visit { pos: pos - 1, ceil });
                    continue;
                }
                _ => {
                    self.run_subtree(code, start..pos + 1, c, radius, s);
                    continue;
                }
            };
            let (op, kernel, param, swapped) = blend;
            let (second, first) = (pos - 1, s.start[pos - 1] as usize - 1);
            let (a, b) = if swapped { (second, first) } else { (first, second) };
            let gap = support(op, kernel, self.params[param as usize]) + m;
            s.tasks.push(Task::Join { pos, a, b });
            match op {
                BlendOp::Union | BlendOp::SmoothUnion => {
                    let (ba, bb) = (below(s, a), below(s, b));
                    let (near, far, below) = if bb < ba { (b, a, ba) } else { (a, b, bb) };
                    s.tasks.push(Task::Second { first: near, second: far, below, gap, ceil, subtracted: false });
                    s.tasks.push(Task::Visit { pos: near, ceil: ceil + gap });
                }
                BlendOp::Subtraction | BlendOp::SmoothSubtraction => {
                    let below = below(s, b);
                    s.tasks.push(Task::Second { first: a, second: b, below, gap, ceil, subtracted: true });
                    s.tasks.push(Task::Visit { pos: a, ceil: ceil + m });
                }
                BlendOp::Intersection | BlendOp::SmoothIntersection | BlendOp::Xor => {
                    let ceil = if op == BlendOp::Xor { f64::INFINITY } else { ceil + m };
                    s.tasks.push(Task::Visit { pos: b, ceil });
                    s.tasks.push(Task::Visit { pos: a, ceil });
                }
            }
        }
    }

    /// Evaluates positions `run` of `code` at `c`, a whole subtree in postorder, into
    /// `s.value` and `s.slack` for the sphere of `radius` about `c` ([`Tape::node_values`],
    /// whose `s.start` it reads).
    fn run_subtree(&self, code: &[u32], run: std::ops::Range<usize>, c: DVec3, radius: f64, s: &mut Scratch) {
        for pos in run {
            match self.instrs[code[pos] as usize] {
                Instr::Primitive { kind, param, transform, .. } => {
                    let value = self.primitive_value(kind, param, transform, c);
                    s.value[pos] = value;
                    s.slack[pos] = match self.copy_points(transform, c, radius).filter(|_| kind.is_exact()) {
                        None => f64::INFINITY,
                        Some(points) if points.len() == 1 => 0.0,
                        // Each copy's value is 1-Lipschitz: the primitive lies within their
                        // spread of its own.
                        Some(points) => points
                            .iter()
                            .map(|&at| (self.local_value(kind, param, transform, at) - value).abs())
                            .fold(0.0, f64::max),
                    };
                }
                Instr::Blend { op, kernel, param, swapped, closes_copies, .. } => {
                    let (second, first) = (pos - 1, s.start[pos - 1] as usize - 1);
                    let (a, b) = if swapped { (second, first) } else { (first, second) };
                    s.value[pos] = blend(op, kernel, self.params[param as usize], s.value[a], s.value[b]).0;
                    s.slack[pos] = self.blend_slack(code, s, pos, (a, b), closes_copies);
                }
                Instr::Modifier { kind, param, transform, .. } => {
                    let at = || self.frame_point(transform, v3(c.x, c.y, c.z));
                    s.value[pos] = modifier(kind, s.value[pos - 1], &self.params[param as usize..], at);
                    s.slack[pos] = match kind.value_form() {
                        // A warp's bound is 1-Lipschitz over a child of exact primitives,
                        // where the modifiers above it keep it one copy's.
                        Some(ValueForm::Warp) => {
                            let exact = self.exact_kinds(code, s.start[pos] as usize..pos);
                            if exact && self.steady(transform, c, radius) { 0.0 } else { f64::INFINITY }
                        }
                        // A rounding's or an onion's value moves by at most its child's.
                        _ => s.slack[pos - 1],
                    };
                }
                Instr::Prune { .. } => {}
            }
        }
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
                Instr::Modifier { kind, param, transform, .. } => {
                    #[expect(clippy::expect_used, reason = "the code is a balanced postorder program")]
                    let d = stack.pop().expect("balanced code");
                    modifier(kind, d, &self.params[param as usize..], || self.frame_point(transform, v3(p.x, p.y, p.z)))
                }
                Instr::Prune { .. } => continue,
            };
            stack.push(d);
            ran += 1;
        }
        (stack.last().copied().unwrap_or(f64::INFINITY), ran)
    }

    /// Whether every primitive at positions `run` of `code` is of an exact kind, and no
    /// warp lies among them: the minimum over a modifier's copies is then 1-Lipschitz, as
    /// its child is, and so is a warp's bound over it (a warp's own value is a bound, not
    /// a distance, and a copy that the candidates leave out may lie below it).
    pub(super) fn exact_kinds(&self, code: &[u32], run: std::ops::Range<usize>) -> bool {
        code[run].iter().all(|&i| match self.instrs[i as usize] {
            Instr::Primitive { kind, .. } => kind.is_exact(),
            Instr::Modifier { kind, .. } => !kind.is_warp(),
            _ => true,
        })
    }

    /// The slack of the blend at `pos` of `code` over operands `a` and `b`: a blend is
    /// 1-Lipschitz in its operands together, so it moves by at most the larger of theirs;
    /// the union that closes a modifier's copies is the minimum over every copy, 1-Lipschitz
    /// again where the primitives below it are exact.
    fn blend_slack(&self, code: &[u32], s: &Scratch, pos: usize, (a, b): (usize, usize), closes_copies: bool) -> f64 {
        if closes_copies && self.exact_kinds(code, s.start[pos] as usize..pos) {
            return 0.0;
        }
        s.slack[a].max(s.slack[b])
    }

    /// The value of a primitive instruction's parts at `p`, a point in the frame after its
    /// chain of steps (`Tape::copy_points`), in `f64`.
    fn local_value(&self, kind: PrimitiveKind, param: u32, transform: Option<u32>, p: crate::real::V3<f64>) -> f64 {
        let q = &self.params[param as usize..];
        match transform {
            None => primitive(kind, p, q),
            Some(t) => primitive(kind, self.transforms[t as usize].apply(p), q) * self.transforms[t as usize].scale,
        }
    }

    /// The value at `p` of a primitive instruction's parts, in `f64`.
    fn primitive_value(&self, kind: PrimitiveKind, param: u32, transform: Option<u32>, p: DVec3) -> f64 {
        let p = v3(p.x, p.y, p.z);
        let domain = transform.and_then(|t| self.transforms[t as usize].domain);
        self.local_value(kind, param, transform, domain.map_or(p, |d| self.unfold(d, p)))
    }
}

#[cfg(test)]
mod tests {
    use glam::{DVec3, Vec3};

    use crate::compile::Tape;
    use crate::compile::cells::margin;
    use crate::compile::tolerance::Tolerance;
    use crate::compile::walk::Scratch;
    use crate::scene::{Blend, Bounds, Material, NodeId, Primitive, Scene, Transform};

    /// A balanced tree of smooth unions over `nodes`.
    fn balanced(s: &mut Scene, nodes: &[NodeId], blend: Blend) -> NodeId {
        match nodes {
            [one] => *one,
            _ => {
                let (a, b) = nodes.split_at(nodes.len() / 2);
                let (a, b) = (balanced(s, a, blend), balanced(s, b, blend));
                s.add_blend(blend, a, b).unwrap()
            }
        }
    }

    /// Eight clusters of sixteen overlapping spheres each, clusters 0.7 apart on a line
    /// (within the blend's reach of their neighbours),
    /// in one balanced smooth tree (255 instructions), pruned for 1000 cells of random
    /// centres over the clusters' line and radii from 0.02 to 1: walking down with the
    /// instructions' bounding spheres keeps exactly the code that evaluating everything
    /// keeps, and evaluates under half of it over the small cells (radius under 0.2)
    /// within 0.14 of a cluster's centre, which need that cluster, its neighbours' near
    /// spheres and the paths to them.
    #[test]
    fn walking_down_by_the_bounds_keeps_what_evaluating_everything_keeps() {
        let mut s = Scene::new();
        let m = s.add_material(Material::new(Vec3::ONE)).unwrap();
        let mut unit = crate::compile::unit_stream(0x6A09_E667_F3BC_C908);
        let mut spheres = Vec::new();
        for c in 0..8 {
            for _ in 0..16 {
                let at =
                    Vec3::new(c as f32 * 0.7, 0.0, 0.0) + Vec3::new(unit() as f32, unit() as f32, unit() as f32) * 0.2;
                let id = s.add_primitive(Primitive::Sphere { radius: 0.1 }, m).unwrap();
                s.set_transform(id, Transform::from_translation(at)).unwrap();
                spheres.push(id);
            }
        }
        let root = balanced(&mut s, &spheres, Blend::smooth_union(0.02));
        s.add_root(root).unwrap();
        let tape = Tape::compile(&s).unwrap();
        let mut blind = tape.clone();
        blind.instr_bounds.iter_mut().for_each(|b| *b = Bounds::UNBOUNDED);
        let code = tape.unpruned(0);
        assert_eq!(code.len(), 255);
        let o = tape.objects[0].bounds;
        let (m, mut scratch) = (margin(o.center, o.radius), Scratch::default());
        let (mut ran, mut small) = (0, 0);
        for _ in 0..1000 {
            let centre = DVec3::new(2.45 + 3.0 * unit(), 0.3 * unit(), 0.3 * unit());
            let radius = 0.02 + 0.49 * (unit() + 1.0);
            let cell = tape.prune_code(&code, centre, radius, m, Tolerance::EXACT, &mut scratch);
            let evaluated = scratch.value.iter().filter(|v| v.is_finite()).count();
            let all = blind.prune_code(&code, centre, radius, m, Tolerance::EXACT, &mut scratch);
            assert_eq!(cell.code, all.code, "the cell of radius {radius} about {centre}");
            assert_eq!(cell.value, all.value, "the cell of radius {radius} about {centre}");
            let in_cluster = (((centre.x + 0.35) / 0.7).fract() - 0.5).abs() < 0.2;
            if radius < 0.2 && in_cluster {
                (ran, small) = (ran + evaluated, small + 1);
            }
        }
        assert!(small > 20, "only {small} small cells in clusters");
        assert!(2 * ran < small * code.len(), "{ran} instructions evaluated over {small} cells of {} each", code.len());
    }
}
