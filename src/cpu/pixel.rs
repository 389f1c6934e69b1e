//! One pixel of the reference tracer: its ray, clipped, marched and shaded; and the
//! per-frame state every pixel reads. `shaders/pixel.wgsl` is the WGSL twin.

use super::eval::eval;
use super::objects::{RayState, eval_reach, eval_staged};
use super::value::{Sample, StackValue};
use crate::Result;
use crate::compile::{Instr, Tape, TileLists};
use crate::march::{FrameSetup, Lattice};
use crate::real::{Real, V3, from_vec3, v3};
use crate::scene::{Lighting, NodeId, PixelRays, Stage, Stages};

/// One pixel's result.
#[derive(Clone, Copy, Debug)]
pub(super) struct Pixel<T> {
    /// Linear RGB, before the sRGB transfer.
    pub color: V3<T>,
    /// Distance along the unit ray to the surface; infinite on a miss.
    pub depth: T,
    /// Unit surface normal; zero on a miss.
    pub normal: V3<T>,
    /// Dominant material; `u32::MAX` on a miss.
    pub material: u32,
    /// Sphere-tracing steps taken by the primary ray.
    pub steps: u32,
    /// Tape instructions evaluated by the primary ray.
    pub node_evals: u64,
    /// The work after the hit: shadow-ray steps, and instructions for the normal, the
    /// material, the ambient occlusion and the shadows.
    pub shading: Work,
    /// Where the tracer counts it, the primitives that can change the field, summed over
    /// the primary ray's march steps ([`floor_per_step`](super::floor_per_step)).
    pub floor: u64,
}

/// Work counted apart from the primary ray's: sphere-tracing steps and tape instructions.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Work {
    pub steps: u32,
    pub evals: u64,
}

/// Everything per frame that the per-pixel code reads, in precision `T`.
pub(super) struct Tracer<'a, T> {
    /// The tape, rebased to the setup's origin.
    pub tape: &'a Tape,
    /// The frame's setup: the camera relative to that origin, the settings, the tolerance.
    pub setup: &'a FrameSetup,
    /// The lights, ambient and background.
    pub lighting: &'a Lighting,
    /// Per light, computed once per frame: unit direction, radiance, whether it casts shadows.
    pub lights: Vec<(V3<T>, V3<T>, bool)>,
    /// The farthest a ray travels.
    pub max_distance: T,
    /// The frame's widest hit tolerance, which the clips widen bounds by
    /// ([`FrameSetup::lattice`]); each ray marches on its own
    /// ([`FrameSetup::ray_lattice`]).
    pub lattice: Lattice<T>,
    /// The scene's bounding sphere; `None` when unbounded.
    pub bounds: Option<(V3<T>, T)>,
    /// The smallest normal tap (`march::TAP_FLOOR`).
    pub tap_floor: T,
    /// The culling stages that run ([`RenderSettings::culling`](crate::scene::RenderSettings::culling)).
    pub stages: Stages,
    /// With the tile lists among them, the objects each tile's primary rays can reach.
    pub tiles: Option<TileLists>,
    /// Instructions an unculled evaluation runs: the tape less its prunes.
    pub nodes: u64,
    /// The largest over-relaxation factor.
    pub omega: T,
    /// The primary rays, in f64.
    pub rays: PixelRays,
    /// Whether each march step counts the primitives that can change the field there
    /// ([`Pixel::floor`]).
    pub count_floor: bool,
}

impl<'a, T: Real> Tracer<'a, T> {
    /// The tracer of `tape`, rebased to `setup`'s origin.
    pub fn new(tape: &'a Tape, setup: &'a FrameSetup, lighting: &'a Lighting) -> Result<Self> {
        let b = tape.bounds;
        let s = &setup.settings;
        Ok(Tracer {
            tape,
            setup,
            lighting,
            lights: lighting
                .lights
                .iter()
                .map(|l| {
                    let d = l.unit_direction();
                    (v3(T::of(d.x), T::of(d.y), T::of(d.z)), from_vec3(l.color), l.shadows)
                })
                .collect(),
            max_distance: T::of(s.max_distance as f64),
            lattice: setup.lattice(),
            bounds: (!b.is_infinite())
                .then(|| (v3(T::of(b.center.x), T::of(b.center.y), T::of(b.center.z)), T::of(b.radius))),
            tap_floor: T::of(setup.tap_floor(tape)),
            stages: s.culling(),
            tiles: setup.tiles(tape)?,
            nodes: tape.node_len() as u64,
            omega: T::of(s.omega as f64),
            rays: setup.camera.rays(s.width, s.height),
            count_floor: false,
        })
    }

    /// The scene's value at `p`, culled or not, and the instructions that took. `hint`
    /// is the object that won the last evaluation along this ray. With culling, an
    /// object's bounds or its cell's bound above `floor` stand for its value
    /// ([`eval_staged`]): the value is exact wherever it is at most `floor`.
    pub fn value<V: StackValue<T>>(&self, p: V3<T>, floor: T, stack: &mut Vec<V>, hint: &mut usize) -> (V, u64) {
        if self.stages.any() {
            let (v, evals, winner) = eval_staged(self.tape, p, stack, *hint, self.stages, floor);
            *hint = winner;
            (v, evals)
        } else {
            (eval(self.tape, p, stack), self.nodes)
        }
    }

    /// A primary ray's distance and the reach of its step: over its tile's `list` when
    /// there is one (`hint` is then a position in the list), and there a lower bound of it
    /// where that is above `floor` ([`eval_reach`]); else [`Self::value`], which is its
    /// own reach.
    pub fn primary(
        &self,
        p: V3<T>,
        ray: &mut RayState<'a, T>,
        stack: &mut Vec<T>,
        hint: &mut usize,
        list: Option<&[u32]>,
        floor: T,
    ) -> (T, u64, T) {
        let Some(list) = list else {
            let (d, evals) = self.value(p, T::INFINITY, stack, hint);
            return (d, evals, d);
        };
        let (v, evals, winner, reach) = eval_reach(self.tape, list, p, ray, stack, *hint, floor, self.stages);
        *hint = winner;
        (v, evals, reach)
    }

    /// How many primitives can change the scene's field at `p` ([`active_primitives`]).
    pub fn floor_at(&self, p: V3<T>) -> u64 {
        active_instrs(self.tape, glam::DVec3::new(p.x.f64(), p.y.f64(), p.z.f64())).len() as u64
    }

    /// The scene's distance at `p`, exact wherever it is at most `floor` and a lower bound
    /// of it elsewhere ([`Self::value`]), its instructions counted in `work`.
    pub fn dist(&self, p: V3<T>, floor: T, stack: &mut Vec<T>, hint: &mut usize, work: &mut Work) -> T {
        let (d, evals) = self.value(p, floor, stack, hint);
        work.evals += evals;
        d
    }

    /// Pixel `(i, j)`, counted from the top left.
    pub fn pixel(&self, i: u32, j: u32, stack: &mut Vec<T>, samples: &mut Vec<Sample<T>>) -> Pixel<T> {
        let s = &self.setup.settings;
        let (o64, d64) = self.rays.ray(i, j);
        let o = v3(T::of(o64.x), T::of(o64.y), T::of(o64.z));
        let dir = v3(T::of(d64.x), T::of(d64.y), T::of(d64.z));
        let mut out = Pixel {
            color: from_vec3(self.lighting.background),
            depth: T::INFINITY,
            normal: V3::splat(T::ZERO),
            material: u32::MAX,
            steps: 0,
            node_evals: 0,
            shading: Work::default(),
            floor: 0,
        };
        let list = self.tiles.as_ref().map(|t| t.list(i, j));
        // A tile that lists no object misses.
        if list.is_some_and(|l| l.is_empty()) {
            return out;
        }
        let span = match list {
            Some(list) if self.stages.has(Stage::Clip) => self.clip_listed(o, dir, list),
            _ => self.clip(o, dir),
        };
        let Some((t0, t1)) = span else { return out };
        // With the tile lists, the ray runs over its block's span only.
        let (t0, t1) = match &self.tiles {
            Some(t) => {
                let [start, end] = t.spans.span(i, j);
                (t0.max(T::of(start as f64)), t1.min(T::of(end as f64)))
            }
            None => (t0, t1),
        };
        if t0 > t1 {
            return out;
        }
        let mut hint = 0;
        let lattice = self.setup.ray_lattice(d64);
        let hit = self.march(o, dir, t0, t1, &lattice, list, stack, &mut hint, &mut out);
        // From here on every object counts: normals, materials and shadows leave the tile.
        if let Some(list) = list {
            hint = list[hint] as usize;
        }
        let Some(t) = hit else { return out };
        out.depth = t;
        if !s.shading {
            return out;
        }
        let p = o + dir * t;
        let tol = lattice.tolerance(t);
        let h = tol.max(T::of(1e-6) * p.length()).max(self.tap_floor);
        // The gradient is taken a tap's length back along the ray: a refined hit lies on
        // the surface, where the taps of a zero-thickness shape (a disc) would straddle it.
        let work = &mut out.shading;
        let n = self.normal(p - dir * h, h, stack, &mut hint, work);
        let n = if n.dot(n) > T::ZERO { n } else { -dir };
        let (sample, evals) = self.value(p, T::INFINITY, samples, &mut hint);
        work.evals += evals;
        out.color = self.shade(p, n, dir, &sample, h, stack, &mut hint, work);
        out.normal = n;
        out.material = sample.material;
        out
    }
}

/// The primitive instructions that can change the field of `tape` at `p`: those of the
/// object nearest there that can change its value ([`Tape::active_primitives`]).
pub(super) fn active_instrs(tape: &Tape, p: glam::DVec3) -> Vec<u32> {
    if tape.objects.is_empty() {
        return Vec::new();
    }
    let (_, _, k) = eval_staged::<f64, f64>(tape, v3(p.x, p.y, p.z), &mut Vec::new(), 0, Stages::ALL, f64::INFINITY);
    tape.active_primitives(k, p)
}

/// The primitives that can change the scene's field at `p`: those whose removal from the
/// scene would change its value there. They are the primitives of the object nearest to
/// `p` (ties aside) that lie within their blends' reach of the value: one where hard
/// unions meet, two or more where smooth blends do. How many there are at a march's steps
/// is what a perfect pruning would evaluate ([`floor_per_step`](super::floor_per_step)).
///
/// ```
/// use sdfmarch::compile::Tape;
/// use sdfmarch::glam::{DVec3, Vec3};
/// use sdfmarch::scene::{Blend, Material, Primitive, Scene, Transform};
///
/// # fn main() -> sdfmarch::Result<()> {
/// let mut scene = Scene::new();
/// let m = scene.add_material(Material::new(Vec3::ONE))?;
/// let a = scene.add_primitive(Primitive::Sphere { radius: 0.5 }, m)?;
/// let b = scene.add_primitive(Primitive::Sphere { radius: 0.5 }, m)?;
/// scene.set_transform(b, Transform::from_translation(Vec3::X))?;
/// let both = scene.add_blend(Blend::smooth_union(0.05), a, b)?;
/// scene.add_root(both)?;
/// let tape = Tape::compile(&scene)?;
/// // Where the spheres meet, both shape the surface; beside one, that one alone.
/// assert_eq!(sdfmarch::cpu::active_primitives(&tape, DVec3::new(0.5, 0.5, 0.0)), [a, b]);
/// assert_eq!(sdfmarch::cpu::active_primitives(&tape, DVec3::new(-0.6, 0.0, 0.0)), [a]);
/// # Ok(())
/// # }
/// ```
pub fn active_primitives(tape: &Tape, p: glam::DVec3) -> Vec<NodeId> {
    let mut nodes: Vec<NodeId> = active_instrs(tape, p)
        .into_iter()
        .filter_map(|i| match tape.instrs[i as usize] {
            Instr::Primitive { node, .. } => Some(node),
            _ => None,
        })
        .collect();
    nodes.sort_by_key(|n| n.index());
    nodes
}
