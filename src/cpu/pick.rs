//! Picking: the first surface a ray meets, in `f64`, and the primitive that made it.

use glam::DVec3;

use super::eval::{eval, primitive_at, sample};
use super::pixel::active_instrs;
use crate::compile::{Instr, Tape};
use crate::real::{V3, v3};
use crate::scene::NodeId;

/// What a ray meets first ([`pick`]).
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct Pick {
    /// Distance along the unit ray to the surface.
    pub depth: f64,
    /// The surface point.
    pub point: DVec3,
    /// Of the primitive nodes that shape the field at the point, the one whose own
    /// distance there is smallest in magnitude: the one whose surface is there (under a
    /// modifier, whose modified surface), or nearest to it inside a smooth blend.
    pub node: NodeId,
    /// The dominant material at the point (an index into the scene's materials), as the
    /// renderers shade it.
    pub material: u32,
}

/// The most steps a pick takes.
const PICK_STEPS: u32 = 4096;

/// Sphere-traces the ray from `origin` along `direction` (any non-zero length) over the
/// tape, in `f64`, up to `max_distance`, and returns the first hit with the primitive
/// nearest to it: what an editor's click selects. A hit is where the distance falls below
/// `1e-6 (1 + t)`; an origin inside a solid is a hit at depth 0. `None` where the ray
/// leaves the scene, passes `max_distance` or runs out of steps first, and for a zero or
/// non-finite direction.
///
/// ```
/// use sdfmarch::compile::Tape;
/// use sdfmarch::cpu::pick;
/// use sdfmarch::glam::{DVec3, Vec3};
/// use sdfmarch::scene::{Blend, Material, Primitive, Scene, Transform};
///
/// # fn main() -> sdfmarch::Result<()> {
/// let mut scene = Scene::new();
/// let m = scene.add_material(Material::new(Vec3::ONE))?;
/// let ball = scene.add_primitive(Primitive::Sphere { radius: 1.0 }, m)?;
/// let block = scene.add_primitive(Primitive::Box { half_extents: Vec3::splat(0.5) }, m)?;
/// scene.set_transform(block, Transform::from_translation(Vec3::new(3.0, 0.0, 0.0)))?;
/// let both = scene.add_blend(Blend::union(), ball, block)?;
/// scene.add_root(both)?;
/// let tape = Tape::compile(&scene)?;
/// let hit = pick(&tape, DVec3::new(3.0, 0.0, 5.0), DVec3::NEG_Z, 100.0).expect("the box is ahead");
/// assert_eq!(hit.node, block);
/// assert!((hit.depth - 4.5).abs() < 1e-5);
/// assert!(pick(&tape, DVec3::new(1.5, 0.0, 5.0), DVec3::NEG_Z, 100.0).is_none());
/// # Ok(())
/// # }
/// ```
pub fn pick(tape: &Tape, origin: DVec3, direction: DVec3, max_distance: f64) -> Option<Pick> {
    let dir = direction.try_normalize()?;
    let p = |t: f64| {
        let x = origin + dir * t;
        v3(x.x, x.y, x.z)
    };
    // Start where the ray enters the scene's bounding sphere.
    let b = tape.bounds();
    let mut t = 0.0;
    if !b.is_infinite() {
        let oc = origin - b.center;
        let along = oc.dot(dir);
        let closest = (oc - dir * along).length_squared();
        if b.is_empty() || closest > b.radius * b.radius {
            return None;
        }
        t = (-along - (b.radius * b.radius - closest).sqrt()).max(0.0);
    }
    let mut stack = Vec::with_capacity(tape.max_depth() as usize);
    for _ in 0..PICK_STEPS {
        if t > max_distance {
            return None;
        }
        let d = eval::<f64, f64>(tape, p(t), &mut stack);
        if d.is_nan() {
            return None;
        }
        if d < 1e-6 * (1.0 + t) {
            let at = p(t);
            let node = nearest_primitive(tape, at)?;
            let point = DVec3::new(at.x, at.y, at.z);
            return Some(Pick { depth: t, point, node, material: sample::<f64>(tape, at).material });
        }
        t += d;
        // Past the bounding sphere, heading out: nothing further is in the scene.
        let from_centre = origin + dir * t - b.center;
        if !b.is_infinite() && from_centre.length() > b.radius && from_centre.dot(dir) > 0.0 {
            return None;
        }
    }
    None
}

/// Of the primitive instructions that can change the field at `p`
/// ([`active_primitives`](super::active_primitives)), the one whose own distance there is
/// smallest in magnitude: the primitive whose surface it is, or, under a modifier, whose
/// modified surface; of all of them where none can (a tie of equal values).
fn nearest_primitive(tape: &Tape, p: V3<f64>) -> Option<NodeId> {
    let active = active_instrs(tape, DVec3::new(p.x, p.y, p.z));
    let candidates: Vec<u32> = match active.is_empty() {
        true => (0..tape.instrs().len() as u32).collect(),
        false => active,
    };
    candidates
        .into_iter()
        .filter_map(|i| match tape.instrs()[i as usize] {
            Instr::Primitive { kind, param, transform, node, .. } => {
                Some((primitive_at(tape, kind, transform, &tape.params()[param as usize..], p).abs(), node))
            }
            _ => None,
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, node)| node)
}
