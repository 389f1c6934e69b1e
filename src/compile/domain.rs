//! The modifiers that move points (mirror, repeat, polar repeat, elongation, twist, bend): for each copy of its
//! child that the march must evaluate, one step of the way from the world to the frame of
//! each primitive below it (`docs/architecture.md`, Domain modifiers).
//!
//! A repeat's field is the minimum over its copies. A point's own copy is the one whose
//! child's centre is nearest. Along an axis where the child reaches `m` cells past its
//! centre's (`m = 0` where it fits its cell), a copy `j` cells from the point's own, on
//! the far side of the point by more than `m`, or on the near side by more than `m + 1`,
//! is never nearer than the copy one cell closer:
//! each point of it is farther from the point, component by component, than the same
//! point of that copy. So the candidates `-m..=m + 1` towards the point's side hold the
//! nearest copy, and the tape evaluates each once, joined by hard unions; the cells
//! leave out the candidates that cannot be nearest there. A polar repeat's copies are
//! alike, in angle, where the child does not wrap around the axis (distances grow with
//! the angle between two points up to half a turn). A mirror's copies are its images,
//! each evaluated.

use std::f64::consts::TAU;

use arrayvec::ArrayVec;
use glam::DVec3;

use super::similarity::Similarity;
use super::{Instr, InverseTransform, Tape};
use crate::Result;
pub(crate) use crate::field::DomainOp;
use crate::field::{repeat_axis, unfold};
use crate::real::{Real, V3, v3};
use crate::scene::{Bounds, Modifier, ModifierKind, NodeId};

/// The most candidate copies one modifier evaluates at a point; a repeat whose child
/// reaches farther past its cell than that allows is refused.
pub const MAX_CANDIDATES: usize = 64;

/// The frame a node is emitted in: a similarity from the space of the modifiers that
/// move points above it (the world's where there are none), after their chain of steps.
#[derive(Clone, Copy)]
pub(super) struct Frame {
    pub sim: Similarity,
    pub chain: Option<Chain>,
}

/// The steps of the modifiers that move points above a node, stored in
/// [`Tape::domains`] from `first`.
#[derive(Clone, Copy)]
pub(super) struct Chain {
    pub first: u32,
    len: u32,
    /// The product of the steps' scales: world distance over distance in the space after
    /// the last step.
    scale: f64,
    /// The world bounds of the outermost modifier, which hold every node below it.
    pub bounds: Bounds,
}

impl Frame {
    pub(super) const WORLD: Frame = Frame { sim: Similarity::IDENTITY, chain: None };

    /// The frame of a node of transform `t` below this one.
    pub(super) fn then_node(&self, id: NodeId, t: &crate::scene::Transform) -> Result<Frame> {
        Ok(Frame { sim: self.sim.then_node(id, t)?, chain: self.chain })
    }

    /// Bounds in this frame, in the world: placed by the similarity, or the outermost
    /// modifier's under a chain.
    pub(super) fn place(&self, b: &Bounds) -> Bounds {
        match self.chain {
            Some(c) if !b.is_empty() => c.bounds,
            _ => self.sim.place(b),
        }
    }

    /// World distance over distance in this frame.
    pub(super) fn scale(&self) -> f64 {
        self.sim.scale * self.chain.map_or(1.0, |c| c.scale)
    }
}

/// One step of a point's way to a primitive's frame: into the modifier's frame, then
/// moved by the op.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct DomainStage {
    /// From the frame before (the world's, or the previous modifier's after its move) to
    /// the modifier's; its scale is the modifier's relative to that frame.
    pub to_frame: InverseTransform,
    pub op: DomainOp,
    /// Offset into [`Tape::params`] of the op's parameters (`field::unfold` reads them).
    pub param: u32,
    /// Whether it is the chain's last step.
    pub last: bool,
}

/// The op that a modifier of kind `kind` moves points by, where it moves them.
pub(crate) fn op_of(kind: ModifierKind) -> Option<DomainOp> {
    match kind {
        ModifierKind::Round | ModifierKind::Onion | ModifierKind::Displace => None,
        ModifierKind::Twist | ModifierKind::Bend => Some(DomainOp::Turn),
        ModifierKind::Mirror => Some(DomainOp::Reflect),
        ModifierKind::Repeat => Some(DomainOp::Repeat),
        ModifierKind::Polar => Some(DomainOp::Polar),
        ModifierKind::Elongate => Some(DomainOp::Elongate),
    }
}

/// The candidate copies of `modifier` over a child within `child` (in the modifier's
/// frame), each its op's parameters; or why there would be too many, with the field.
pub(super) fn candidates(modifier: &Modifier, child: Bounds) -> Result<Vec<Vec<f64>>, (&'static str, String)> {
    let unbounded = child.is_infinite();
    match *modifier {
        Modifier::Round { .. } | Modifier::Onion { .. } | Modifier::Displace { .. } => Ok(Vec::new()),
        // One copy, turned: a twist about y by its rate times y, a bend about z by its rate
        // times x.
        Modifier::Twist { rate } => Ok(vec![vec![rate as f64, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0]]),
        Modifier::Bend { rate } => Ok(vec![vec![rate as f64, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0]]),
        Modifier::Mirror { axes } => Ok((0..8u32)
            .filter(|mask| (0..3).all(|a| axes[a] || mask & (1 << a) == 0))
            .map(|mask| {
                let sign = |a: u32| if mask & (1 << a) != 0 { -1.0 } else { 1.0 };
                let mirrored = |a: usize| f64::from(u8::from(axes[a]));
                vec![sign(0), sign(1), sign(2), 0.0, mirrored(0), mirrored(1), mirrored(2), 0.0]
            })
            .collect()),
        Modifier::Repeat { spacing, counts } => {
            let spacing = spacing.as_dvec3().to_array();
            let mut per_axis: Vec<Vec<f64>> = Vec::with_capacity(3);
            let mut reach = [0.0; 3];
            // A child without bounds is told apart about its cell's centre.
            let centre = if unbounded { [0.0; 3] } else { child.center.to_array() };
            for a in 0..3 {
                if counts[a] == 1 {
                    per_axis.push(vec![0.0]);
                    continue;
                }
                if counts[a] == 0 && unbounded {
                    let why = "repeats a child without bounds without end: every copy could be nearest at a point";
                    return Err(("counts", why.to_string()));
                }
                // Past `counts - 1` cells the window holds every copy (some twice), as it
                // must for a child without bounds; without end, there is no such count.
                let all = if counts[a] == 0 { f64::INFINITY } else { counts[a] as f64 - 1.0 };
                // Copies are told apart about the child's centre, which it reaches past by
                // its radius.
                let m = if unbounded { all } else { cells_past(child.radius, spacing[a]).min(all) };
                reach[a] = m;
                per_axis.push((-(m as i64)..=m as i64 + 1).map(|d| d as f64).collect());
            }
            let total: usize = per_axis.iter().map(Vec::len).product();
            if total > MAX_CANDIDATES {
                let why = if unbounded { "repeats a child without bounds" } else { "is below the child's size" };
                return Err((
                    "spacing",
                    format!("{why}: {total} copies could be nearest at a point, above the {MAX_CANDIDATES} evaluated"),
                ));
            }
            let step = |a: usize| if counts[a] == 1 { 1.0 } else { spacing[a] };
            // Half the count less one, or -1 for copies without end (`field::unfold`).
            let half = |a: usize| if counts[a] == 0 { -1.0 } else { (counts[a] as f64 - 1.0) / 2.0 };
            let mut out = Vec::with_capacity(total);
            for &dz in &per_axis[2] {
                for &dy in &per_axis[1] {
                    for &dx in &per_axis[0] {
                        out.push(vec![
                            step(0),
                            step(1),
                            step(2),
                            0.0,
                            half(0),
                            half(1),
                            half(2),
                            0.0,
                            dx,
                            dy,
                            dz,
                            0.0,
                            reach[0],
                            reach[1],
                            reach[2],
                            0.0,
                            centre[0],
                            centre[1],
                            centre[2],
                            0.0,
                        ]);
                    }
                }
            }
            Ok(out)
        }
        Modifier::Polar { count } => {
            let sector = TAU / count as f64;
            let axis_distance = child.center.x.hypot(child.center.z);
            // How many sectors past its own the child reaches, where it does not wrap
            // round the axis.
            let m = (!unbounded && child.radius < axis_distance).then(|| {
                let angle = child.center.z.atan2(child.center.x).abs() + (child.radius / axis_distance).asin();
                cells_past(angle, sector) as i64
            });
            let deltas: Vec<f64> = match m {
                Some(m) if 2 * m + 2 < count as i64 => (-m..=m + 1).map(|d| d as f64).collect(),
                _ => (0..count).map(f64::from).collect(),
            };
            if deltas.len() > MAX_CANDIDATES {
                return Err((
                    "count",
                    format!(
                        "makes {} copies that could each be nearest at a point (the child wraps round the axis), above the {MAX_CANDIDATES} evaluated",
                        deltas.len()
                    ),
                ));
            }
            Ok(deltas.into_iter().map(|d| vec![count as f64, sector, d, 0.0]).collect())
        }
        // One copy, stretched.
        Modifier::Elongate { extent } => {
            let e = extent.as_dvec3();
            Ok(vec![vec![-e.x, -e.y, -e.z, 0.0, e.x, e.y, e.z, 0.0]])
        }
    }
}

/// The points of [`Tape::copy_points`].
pub(super) type CopyPoints = ArrayVec<V3<f64>, MAX_COPY_POINTS>;

/// The most copies [`Tape::copy_points`] lists for a candidate over a sphere, and the
/// most pieces of the sphere's span it takes along one axis of a repeat: past them the
/// sphere is large beside the spacing, and a bound over every copy would be loose.
const MAX_COPY_POINTS: usize = 8;
const MAX_PIECES: usize = 4;

/// Along axis `a` of a repeat step of parameters `q` (`field::unfold`), the coordinates
/// at `x` in the frames of the copies that the candidate stands for over `x - r..=x + r`,
/// `x`'s own first: one for each piece between the places where the candidate changes
/// (multiples of half the spacing, within the grid), or `None` past [`MAX_PIECES`].
fn repeat_copies(x: f64, r: f64, a: usize, q: &[f64]) -> Option<ArrayVec<f64, MAX_PIECES>> {
    let (spacing, given) = (q[a], q[4 + a]);
    let endless = given < 0.0;
    let (half, last) = if endless { (0.0, f64::INFINITY) } else { (given, 2.0 * given) };
    // The candidate's coordinate at `x` where it stands for the copy that it does at `v`.
    let copy = |v: f64| x - (v - repeat_axis(v, [q[a], q[4 + a], q[8 + a], q[12 + a], q[16 + a]]));
    let mut out = ArrayVec::new();
    out.push(copy(x));
    if last == 0.0 {
        return Some(out);
    }
    let u = (x - q[16 + a]) / spacing + half;
    let w = r / spacing + rounding_slack(if endless { u.abs() } else { u.abs() + last });
    // The changes inside the span, in half spacings, within the grid.
    let first = (2.0 * (u - w)).ceil().max(if endless { f64::NEG_INFINITY } else { 0.0 });
    let end = (2.0 * (u + w)).floor().min(2.0 * last);
    if end - first + 2.0 > MAX_PIECES as f64 {
        return None;
    }
    let mut edges: ArrayVec<f64, { MAX_PIECES + 1 }> = ArrayVec::new();
    edges.push(u - w);
    edges.extend((first as i64..=end as i64).map(|k| k as f64 / 2.0).filter(|&e| e > u - w && e < u + w));
    edges.push(u + w);
    for pair in edges.windows(2) {
        let at = copy((0.5 * (pair[0] + pair[1]) - half) * spacing + q[16 + a]);
        // Copies lie a spacing apart; the same copy by another way rounds alike.
        if out.iter().all(|&o| (o - at).abs() > 0.25 * spacing) {
            out.try_push(at).ok()?;
        }
    }
    Some(out)
}

/// How many cells past its own a child reaching `extent` from the centre of its cell
/// reaches, where the cells are `spacing` wide.
pub(super) fn cells_past(extent: f64, spacing: f64) -> f64 {
    (extent / spacing - 0.5).max(0.0).ceil()
}

/// How far `f32` rounding may move a number of size `size`, with room to spare: a
/// candidate chosen in `f32` near where the candidates change may be the neighbour of
/// the one chosen in `f64`.
fn rounding_slack(size: f64) -> f64 {
    1e-5 * (size + 1.0)
}

impl Tape {
    /// The frames of a modifier's candidate copies, each a chain of steps one longer than
    /// `world`'s, with its op `op` and its parameters from `copies`: appends the chains
    /// and the parameters to the tape. `world` is the modifier's own frame and `bounds`
    /// its world bounds.
    pub(super) fn copy_frames(
        &mut self,
        op: DomainOp,
        copies: Vec<Vec<f64>>,
        world: Frame,
        bounds: Bounds,
    ) -> Vec<Frame> {
        let outer = world.chain.map_or(0..0, |c| c.first as usize..(c.first + c.len) as usize);
        let mut frames = Vec::with_capacity(copies.len());
        for params in copies {
            let param = self.params.len() as u32;
            self.params.extend(params);
            let first = self.domains.len() as u32;
            self.domains.extend_from_within(outer.clone());
            if let Some(last) = self.domains.last_mut().filter(|_| !outer.is_empty()) {
                last.last = false;
            }
            self.domains.push(DomainStage { to_frame: world.sim.inverse(), op, param, last: true });
            let chain = Chain {
                first,
                len: outer.len() as u32 + 1,
                scale: world.scale(),
                bounds: world.chain.map_or(bounds, |c| c.bounds),
            };
            frames.push(Frame { sim: Similarity::IDENTITY, chain: Some(chain) });
        }
        frames
    }

    /// Whether every candidate along the chain of a primitive of `transform` stands for
    /// one copy over the whole sphere of `radius` about `c` ([`Tape::copy_points`]): its
    /// value there is then a fixed copy's, as exact as the primitive.
    pub(super) fn steady(&self, transform: Option<u32>, c: DVec3, radius: f64) -> bool {
        self.copy_points(transform, c, radius).is_some_and(|points| points.len() == 1)
    }

    /// The points, in the frame after the chain of steps of a primitive of `transform`,
    /// of every copy that its candidates may stand for over the sphere of `radius` about
    /// `c`, each taken at `c` itself: `c`'s own first. `None` where they are too many
    /// ([`MAX_COPY_POINTS`]) or a step cannot say.
    ///
    /// A repeat's candidate changes where the point's own copy does (half way between
    /// copies) and where the point crosses its copy (which changes the side it lies on),
    /// both at multiples of half the spacing within the grid: between two of them the
    /// candidate stands for one copy, so the pieces of the sphere's span along each axis
    /// give its copies there. A polar repeat's change likewise in angle, and near the axis:
    /// it says only where it does not change. A mirror's image is numbered from the point's
    /// own side, so it is the child at a 1-Lipschitz map of the point (its coordinates'
    /// sizes, signed), as is an elongation's one copy: each is one point. A twist's or a
    /// bend's one copy never changes either, but its turn stretches space, so the
    /// primitive's value is not 1-Lipschitz in the world's point: it cannot say, and the
    /// warp's own bound can (`compile::values`). Each fixed copy's value is 1-Lipschitz,
    /// so the primitive lies within the values at these points, widened by the radius,
    /// over the whole sphere.
    pub(super) fn copy_points(&self, transform: Option<u32>, c: DVec3, radius: f64) -> Option<CopyPoints> {
        let at = v3(c.x, c.y, c.z);
        let mut points: ArrayVec<(V3<f64>, f64), MAX_COPY_POINTS> = ArrayVec::new();
        points.push((at, radius));
        let Some(first) = transform.and_then(|t| self.transforms[t as usize].domain) else {
            return Some(points.into_iter().map(|(p, _)| p).collect());
        };
        for stage in &self.domains[first as usize..] {
            let q = &self.params[stage.param as usize..];
            let mut next = ArrayVec::new();
            for (p, r) in points {
                let p = stage.to_frame.apply(p);
                // The sphere in the modifier's frame, grown by the rounding of its place.
                let r = r / stage.to_frame.scale + rounding_slack(p.length());
                match stage.op {
                    DomainOp::Reflect | DomainOp::Elongate => next.try_push((unfold(stage.op, p, q), r)).ok()?,
                    DomainOp::Turn => return None,
                    DomainOp::Repeat => {
                        let (xs, ys, zs) =
                            (repeat_copies(p.x, r, 0, q)?, repeat_copies(p.y, r, 1, q)?, repeat_copies(p.z, r, 2, q)?);
                        for &z in &zs {
                            for &y in &ys {
                                for &x in &xs {
                                    next.try_push((v3(x, y, z), r)).ok()?;
                                }
                            }
                        }
                    }
                    DomainOp::Polar => {
                        let axis = p.x.hypot(p.z);
                        let u = p.z.atan2(p.x) / q[1];
                        let change = (2.0 * u).round() / 2.0;
                        if axis <= r || (u - change).abs() <= (r / axis).asin() / q[1] + rounding_slack(q[0]) {
                            return None;
                        }
                        next.try_push((unfold(stage.op, p, q), r)).ok()?;
                    }
                }
            }
            points = next;
            if stage.last {
                break;
            }
        }
        Some(points.into_iter().map(|(p, _)| p).collect())
    }

    /// The turns of the kernel's loops that running the instructions `range` takes at
    /// most: one an instruction, and one a step of each primitive's or warp's chain of steps, which
    /// `unfold_chain` (`shaders/domains.wgsl`) walks in a loop of its own. llvmpipe counts
    /// both against its loop limit (`gpu::llvmpipe`).
    pub(crate) fn loop_turns(&self, range: std::ops::Range<u32>) -> u64 {
        let chain = |t: u32| {
            let first = self.transforms[t as usize].domain?;
            Some(self.domains[first as usize..].iter().position(|s| s.last).map_or(0, |i| i + 1) as u64)
        };
        self.instrs[range.start as usize..range.end as usize]
            .iter()
            .map(|i| match *i {
                Instr::Primitive { transform: Some(t), .. } | Instr::Modifier { transform: Some(t), .. } => {
                    1 + chain(t).unwrap_or(0)
                }
                _ => 1,
            })
            .sum()
    }

    /// The world point `p` in the frame of `transform` (after its chain of steps, where it
    /// has one), and that frame's world scale: the world's own for `None`.
    #[inline(always)]
    pub(crate) fn frame_point<T: Real>(&self, transform: Option<u32>, p: V3<T>) -> (V3<T>, T) {
        match transform {
            None => (p, T::ONE),
            Some(t) => {
                let t = &self.transforms[t as usize];
                let p = t.domain.map_or(p, |d| self.unfold(d, p));
                (t.apply(p), T::of(t.scale))
            }
        }
    }

    /// The world point `p` moved along the chain of domain stages from `first`.
    #[inline(always)]
    pub(crate) fn unfold<T: Real>(&self, first: u32, mut p: V3<T>) -> V3<T> {
        for stage in &self.domains[first as usize..] {
            p = unfold(stage.op, stage.to_frame.apply(p), &self.params[stage.param as usize..]);
            if stage.last {
                break;
            }
        }
        p
    }
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use crate::compile::Tape;
    use crate::scene::{Material, Modifier, Primitive, Scene};

    /// A sphere mirrored in x and z is four primitives of one step each and three unions:
    /// 11 turns; a sphere repeated twice along x (it fits its cell: two candidates) and
    /// that mirrored in x is four primitives of two steps, the repeat's union in each of
    /// the mirror's two copies and the mirror's: 15.
    #[test]
    fn each_step_of_a_chain_is_a_turn_of_the_kernel_s_loops() {
        let turns = |nest: &dyn Fn(&mut Scene, crate::scene::NodeId) -> crate::scene::NodeId| {
            let mut s = Scene::new();
            let m = s.add_material(Material::new(Vec3::ONE)).unwrap();
            let ball = s.add_primitive(Primitive::Sphere { radius: 0.2 }, m).unwrap();
            let top = nest(&mut s, ball);
            s.add_root(top).unwrap();
            let tape = Tape::compile(&s).unwrap();
            (tape.len(), tape.loop_turns(0..tape.len() as u32))
        };
        let mirrored = |s: &mut Scene, c| s.add_modifier(Modifier::Mirror { axes: [true, false, true] }, c).unwrap();
        assert_eq!(turns(&mirrored), (7, 11));
        let nested = |s: &mut Scene, c| {
            let row = s.add_modifier(Modifier::Repeat { spacing: Vec3::ONE, counts: [2, 1, 1] }, c).unwrap();
            s.add_modifier(Modifier::Mirror { axes: [true, false, false] }, row).unwrap()
        };
        assert_eq!(turns(&nested), (7, 15));
    }
}
