//! The compiler's modifiers: one that changes its child's value is an instruction after
//! the child's; one that moves points emits its child once per candidate copy
//! (`compile::domain`), joined by hard unions; a twist or a bend does both, its one copy
//! turned.

use super::{Emitter, Frame, Item, Work};
use crate::compile::Instr;
use crate::compile::domain::{DomainOp, candidates, op_of};
use crate::compile::folds::Fold;
use crate::scene::{BlendOp, Bounds, MAX_STRETCH, Modifier, NodeId, warp_bounds};
use crate::{Result, SceneError};

impl Emitter<'_> {
    /// Pushes the work of modifier node `id` in the frame `world` (its own), within world
    /// `bounds`: its child, then itself, with its parameters (a rounding's or an onion's in
    /// world units, a warp's in its frame, with the frame's transform and its bounds there);
    /// a twist's or a bend's child in a chain of steps one longer, turned; or, for one that
    /// moves points alone, its copies ([`Emitter::visit_copies`]).
    pub(super) fn visit_modifier(
        &mut self,
        id: NodeId,
        modifier: Modifier,
        child: NodeId,
        world: Frame,
        bounds: Bounds,
        work: &mut Vec<Work>,
    ) -> Result<()> {
        let kind = modifier.kind();
        if !kind.is_instruction() {
            return self.visit_copies(id, &modifier, child, world, bounds, work);
        }
        let reach = modifier.reach() as f64 * world.scale();
        if reach > crate::scene::MAX_K as f64 {
            let field = match modifier {
                Modifier::Onion { .. } => "thickness",
                Modifier::Displace { .. } => "amplitude",
                _ => "radius",
            };
            let reason = format!(
                "is {reach:e} in world units under its ancestors' scales, above the {:e} that the f32 kernels allow",
                crate::scene::MAX_K
            );
            return Err(SceneError::InvalidNode { node: id, field: field.into(), reason }.into());
        }
        self.tape.features.modifiers.insert(kind);
        let param = self.tape.params.len() as u32;
        let b = warp_bounds(&modifier, self.node_bounds[child.index()]);
        let (c, r) = (b.center, b.radius);
        let stretch = match modifier {
            Modifier::Twist { rate } | Modifier::Bend { rate } => Some(("rate", 1.0 + rate.abs() as f64 * r)),
            Modifier::Displace { amplitude, frequency } => {
                Some(("frequency", 1.0 + amplitude as f64 * frequency as f64))
            }
            _ => None,
        };
        // A turn of a child without bounds stretches space without bound, unless it turns
        // not at all (`1 + 0 * inf` is NaN, which passes).
        if let Some((field, stretch)) = stretch.filter(|s| s.1 > MAX_STRETCH) {
            let reason = match stretch.is_finite() {
                true => format!(
                    "stretches its child's field by up to {stretch:.1} over its bounds, above the {MAX_STRETCH} within which a pixel's cone finds its surface"
                ),
                false => "stretches its child's field without bound: its child has no bounds".to_string(),
            };
            return Err(SceneError::InvalidNode { node: id, field: field.into(), reason }.into());
        }
        let (q, transform) = match modifier {
            Modifier::Twist { rate } | Modifier::Bend { rate } => {
                ([rate.abs() as f64, 0.0, 0.0, 0.0, c.x, c.y, c.z, r], self.frame_transform(&world))
            }
            Modifier::Displace { amplitude, frequency } => {
                let (a, f) = (amplitude as f64, frequency as f64);
                ([a, f, 1.0 / (1.0 + a * f), reach, c.x, c.y, c.z, r], self.frame_transform(&world))
            }
            _ => ([reach, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], None),
        };
        let words = if kind.is_warp() { 8 } else { 4 };
        self.tape.params.extend(&q[..words]);
        self.pending += 1;
        work.push(Work::Modify(Instr::Modifier { kind, param, transform, node: id }, bounds));
        let frame = match op_of(kind) {
            Some(op) => {
                let copies = candidates(&modifier, self.node_bounds[child.index()])
                    .map_err(|(field, reason)| SceneError::InvalidNode { node: id, field: field.into(), reason })?;
                self.tape.copy_frames(op, copies, world, bounds)[0]
            }
            None => world,
        };
        work.push(Work::Visit(Item::Node(child), frame, None));
        Ok(())
    }

    /// Pushes the work of modifier node `id`, which moves points, in the frame `world`
    /// (its own), within world `bounds`: its child once for each candidate copy
    /// (`compile::domain`), each in a chain of steps one longer, joined by hard unions.
    fn visit_copies(
        &mut self,
        id: NodeId,
        modifier: &Modifier,
        child: NodeId,
        world: Frame,
        bounds: Bounds,
        work: &mut Vec<Work>,
    ) -> Result<()> {
        let copies = candidates(modifier, self.node_bounds[child.index()])
            .map_err(|(field, reason)| SceneError::InvalidNode { node: id, field: field.into(), reason })?;
        let kind = modifier.kind();
        // One copy (a polar repeat of one, a repeat of one along each axis) is the child,
        // but an elongation's moves the point.
        let Some(op) = op_of(kind).filter(|&op| copies.len() > 1 || op == DomainOp::Elongate) else {
            work.push(Work::Visit(Item::Node(child), world, None));
            return Ok(());
        };
        self.tape.features.modifiers.insert(kind);
        let frames = self.tape.copy_frames(op, copies, world, bounds);
        // An object's top repeat or mirror shares its cells between its copies.
        if let (Some(j), None, Some(chain)) = (self.top, world.chain, frames[0].chain) {
            if let Some(fold) = Fold::of(modifier, self.node_bounds[child.index()], chain.first) {
                self.tape.objects[j].fold = Some(self.tape.folds.len() as u32);
                self.tape.folds.push(fold);
            }
        }
        let k = self.tape.params.len() as u32;
        self.tape.params.extend([0.0; 4]);
        let union = |closes_copies| Instr::Blend {
            op: BlendOp::Union,
            kernel: Default::default(),
            param: k,
            swapped: false,
            closes_copies,
            node: Some(id),
        };
        self.tape.features.blends.insert(BlendOp::Union);
        for (i, &frame) in frames.iter().enumerate().skip(1).rev() {
            self.pending += 1;
            work.push(Work::Emit(union(i == frames.len() - 1 && world.chain.is_none()), bounds, false));
            work.push(Work::Visit(Item::Node(child), frame, None));
        }
        work.push(Work::Visit(Item::Node(child), frames[0], None));
        Ok(())
    }
}
