//! Conformance: every tracer (the CPU reference in f32 and in f64, and the GPU kernel of
//! each kind) against analytic ray-sphere, ray-box and ray-plane intersections on small
//! images, with every pixel's ray built here from the conventions of
//! `docs/architecture.md` ("Conventions"), independently of `Camera::ray`. `conformance!` runs
//! each case on each tracer, as a test of its own.
//!
//! Tolerances. A ray stops at the first step where the distance is below
//! `tol(t) = epsilon * footprint(t)`: `footprint(t) = 2 tan(fov_y / 2) / H * cos^2(a) * t`
//! for a perspective camera, `a` the ray's angle to the view's axis, and `view_height / H`
//! for an orthographic one (`common::rays`). Every shape here is exact
//! and convex, so sphere tracing never passes the surface, and at a point `delta` before a
//! hit whose incidence cosine is `c` the distance is at least `delta * c` (a plane or face:
//! exactly; a sphere: `sqrt(r^2 + 2 delta r c + delta^2) >= r + delta c`). So
//! `0 <= t* - t < tol(t*) / c`, which each hit pixel is checked against; `epsilon` is chosen
//! so that this is below `1e-4 t*` at every pixel, which is checked too. With the pixel cone
//! of these tiny images (about 0.03 rad) that needs `epsilon` near 1e-4 rather than 0.01:
//! at 0.01 the tolerance alone would be 3e-4 t. `max_steps` (2048) is eight times the
//! most any pixel here takes (246, a grazing ray on the plane), and small enough that
//! llvmpipe runs the plain interpreter.
//!
//! Each test also checks its own preconditions: no missing ray passes within `tol` of a
//! surface (it would rightly count as a hit), and no hitting ray passes within `tol` of
//! another shape before its hit (it would rightly stop there).
//!
//! Precision. The f64 tracer is held to those bounds with the slack of the f32 its frame
//! stores depth in (1e-7 t*), and of the f32 camera every path's rays start from (its
//! eye and target about the frame's origin, and its basis from their difference):
//! `eps32 (|o| + t*) / cos`. The f32 tracers compute each distance to within a few ulps
//! of the coordinates, `eps32 (|o| + t*)`, which moves the point where the march stops by
//! that over the incidence cosine: their depths get a slack of `4 eps32 (|o| + t*) / cos`
//! on either side (measured on the CPU: at most 0.75 eps32 (|o| + t*) beyond the surface
//! and 0.28 over the bound short of it). Their normals get `eps32 (|o| + t*) / h` more,
//! the rounding of a tap over the tap spacing `h` (measured: at most 0.1 of it). The GPU
//! returns its normals and material ids from the surface plane, and is checked alike.

use crate::common;

use common::gpu::{gpu_frame, shared};
use common::rays::Rays;
use common::shapes::Shape;
use glam::{DVec3, Quat, Vec3};
use sdfmarch::Frame;
use sdfmarch::compile::Tape;
use sdfmarch::cpu::render;
use sdfmarch::gpu::{KernelKey, KernelKind};
use sdfmarch::scene::{
    Camera, Lighting, Material, MaterialId, Modifier, NodeId, Primitive, Projection, RenderSettings, Scene, Transform,
};

/// A tracer under test.
#[derive(Clone, Copy, Debug)]
enum Tracer {
    Cpu32,
    Cpu64,
    Gpu(KernelKind),
}

impl Tracer {
    /// The frame of `tape`, or `None` where the GPU is missing (and the test skips).
    fn render(self, tape: &Tape, camera: &Camera, settings: &RenderSettings) -> Option<Frame> {
        let lighting = Lighting::default();
        Some(match self {
            Tracer::Cpu32 => render::<f32>(tape, camera, &lighting, settings).unwrap(),
            Tracer::Cpu64 => render::<f64>(tape, camera, &lighting, settings).unwrap(),
            Tracer::Gpu(kind) => {
                let mut r = shared()?;
                r.set_kernel(kind);
                let frame = gpu_frame(&mut r, tape, camera, &lighting, settings);
                // A tape with cells gets the specialised kernel where a generated one is
                // asked for (`KernelKey::for_tape`).
                let generated = KernelKey::for_tape(tape, kind, 1).unwrap().is_generated();
                let expected = if kind == KernelKind::Generated && !generated { KernelKind::Specialised } else { kind };
                assert_eq!(frame.stats.kernel.as_deref(), Some(expected.name()));
                frame
            }
        })
    }

    /// The slack of this tracer's depths at a hit `t_star` along a ray from `o` at
    /// incidence cosine `cos`, and of its normals there with taps `h` apart (see the
    /// module documentation).
    fn slack(self, o: DVec3, t_star: f64, cos: f64, h: f64) -> (f64, f64) {
        let storage = 1e-7 * t_star;
        let coordinates = f32::EPSILON as f64 * (o.length() + t_star);
        match self {
            // The camera is f32 on every path: its eye and target, re-expressed about the
            // frame's origin (`Camera::relative_to`), and their difference, which gives the
            // view's basis, are rounded to it, which moves a ray by about one unit in the
            // last place of the coordinates.
            Tracer::Cpu64 => (storage + coordinates / cos, 0.0),
            _ => (storage + 4.0 * coordinates / cos, coordinates / h),
        }
    }
}

/// Runs each case, a function of a [`Tracer`], as one test per tracer, in a module named
/// after the case.
macro_rules! conformance {
    ($($case:ident),+ $(,)?) => {$(
        mod $case {
            use super::{KernelKind, Tracer};

            #[test]
            fn cpu_f32() {
                super::$case(Tracer::Cpu32);
            }

            #[test]
            fn cpu_f64() {
                super::$case(Tracer::Cpu64);
            }

            #[test]
            fn gpu_specialised() {
                super::$case(Tracer::Gpu(KernelKind::Specialised));
            }

            #[test]
            fn gpu_generic() {
                super::$case(Tracer::Gpu(KernelKind::Generic));
            }

            #[test]
            fn gpu_generated() {
                super::$case(Tracer::Gpu(KernelKind::Generated));
            }
        }
    )+};
}

conformance!(
    perspective_spheres,
    perspective_box,
    perspective_plane,
    orthographic_spheres,
    orthographic_box,
    orthographic_plane,
    perspective_box_unrefined,
    orthographic_spheres_unrefined,
    settled_at_the_defaults,
    perspective_modifiers,
    orthographic_modifiers,
    perspective_copies,
    orthographic_copies,
    perspective_elongated,
    orthographic_elongated,
    perspective_clipped_copies,
    orthographic_clipped_copies,
);

/// A scene built twice: in the crate, and as analytic shapes with their material ids.
struct Case {
    scene: Scene,
    shapes: Vec<(Shape, MaterialId)>,
}

impl Case {
    fn new() -> Self {
        let mut scene = Scene::new();
        // Material 0 is unused, so that a wrong id of 0 cannot pass.
        scene.add_material(Material::new(Vec3::splat(0.5))).unwrap();
        Case { scene, shapes: Vec::new() }
    }

    fn add(&mut self, shape: Primitive, t: Transform, analytic: Shape) {
        let m = self.scene.add_material(Material::new(Vec3::new(0.2, 0.6, 0.9))).unwrap();
        let id = self.scene.add_primitive(shape, m).unwrap();
        self.scene.set_transform(id, t).unwrap();
        self.scene.add_root(id).unwrap();
        self.shapes.push((analytic, m));
    }

    fn sphere(&mut self, c: Vec3, r: f32) {
        let analytic = Shape::Sphere { c: c.as_dvec3(), r: r as f64 };
        self.add(Primitive::Sphere { radius: r }, Transform::from_translation(c), analytic);
    }

    fn boxed(&mut self, c: Vec3, q: Quat, h: Vec3) {
        let t = Transform { translation: c, rotation: q, scale: 1.0 };
        let analytic = Shape::Box { c: c.as_dvec3(), q: t.drotation(), h: h.as_dvec3() };
        self.add(Primitive::Box { half_extents: h }, t, analytic);
    }

    /// A root of node `id`, whose material is `m` and whose analytic shape is `analytic`.
    fn add_root(&mut self, id: NodeId, analytic: Shape, m: MaterialId) {
        self.add_copies(id, vec![analytic], m);
    }

    /// A root of node `id`, whose material is `m` and whose analytic shape is the union of
    /// `copies`.
    fn add_copies(&mut self, id: NodeId, copies: Vec<Shape>, m: MaterialId) {
        self.scene.add_root(id).unwrap();
        self.shapes.extend(copies.into_iter().map(|s| (s, m)));
    }

    fn plane(&mut self, n: Vec3, offset: f32) {
        let analytic = Shape::Plane { n: n.as_dvec3().normalize(), offset: offset as f64 };
        self.add(Primitive::Plane { normal: n, offset }, Transform::IDENTITY, analytic);
    }
}

/// Renders `case` with `tracer` and checks every pixel against the analytic shapes. With
/// `refine` off, the bounds are the same (these shapes are exact, so a contact is never
/// past the surface either, and lies short of it by less than `tol / cos`), and against the refined frame it hits the same pixels in no more
/// steps, fewer where refining moved a depth; returns whether it moved one (`None` where
/// the GPU is missing).
#[allow(clippy::too_many_arguments)]
fn check(
    tracer: Tracer,
    case: &Case,
    camera: Camera,
    w: u32,
    h: u32,
    epsilon: f32,
    max_distance: f32,
    refine: bool,
) -> Option<bool> {
    let settings = RenderSettings {
        width: w,
        height: h,
        max_steps: 2048,
        epsilon,
        max_distance,
        shadow_steps: 0,
        refine,
        ..RenderSettings::default()
    };
    let tape = Tape::compile(&case.scene).unwrap();
    let frame = tracer.render(&tape, &camera, &settings)?;
    let mut moved = false;
    if !refine {
        let refined = tracer.render(&tape, &camera, &RenderSettings { refine: true, ..settings })?;
        let hit = |f: &Frame| f.depth.iter().map(|d| d.is_finite()).collect::<Vec<_>>();
        assert_eq!(hit(&frame), hit(&refined), "refinement changed which pixels hit");
        let steps = |f: &Frame| f.counts.iter().map(|c| c[0] as u64).sum::<u64>();
        let (unrefined, refined_steps) = (steps(&frame), steps(&refined));
        moved = frame.depth != refined.depth;
        // A refinement may end where it began, having spent steps.
        assert!(
            unrefined <= refined_steps && (!moved || unrefined < refined_steps),
            "{unrefined} steps unrefined, {refined_steps} refined"
        );
    }
    let rays = Rays::new(&camera, w, h);
    let (eps, max_d) = (epsilon as f64, max_distance as f64);
    let floor = sdfmarch::march::TAP_FLOOR * tape.length_scale(max_distance);
    let flat_floor = rays.flat_floor(tape.bounds(), max_d);
    let mut hits = 0;
    for j in 0..h {
        for i in 0..w {
            let px = (j * w + i) as usize;
            let (o, d) = rays.ray(i, j);
            let tol = |t: f64| rays.tol(eps, t, d).max(flat_floor);
            // The nearest analytic hit within max_distance.
            let nearest = case
                .shapes
                .iter()
                .enumerate()
                .filter_map(|(k, (s, _))| s.hit(o, d).map(|(t, n)| (t, n, k)))
                .filter(|&(t, _, _)| t <= max_d)
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let depth = frame.depth[px] as f64;
            let Some((t_star, n_star, k)) = nearest else {
                // Precondition: the ray clears every surface by more than the tolerance.
                for (s, _) in &case.shapes {
                    let clear = s.min_clearance(o, d, max_d, &tol);
                    assert!(
                        clear > 0.0,
                        "pixel ({i}, {j}) grazes {s:?} within the tolerance ({clear}); pick another view"
                    );
                }
                assert_eq!(depth, f64::INFINITY, "pixel ({i}, {j}) should miss");
                if let (Some(normals), Some(materials)) = (&frame.normals, &frame.material_ids) {
                    assert_eq!(normals[px], [0.0; 3], "pixel ({i}, {j}): miss normal");
                    assert_eq!(materials[px], u32::MAX, "pixel ({i}, {j}): miss material");
                }
                continue;
            };
            hits += 1;
            // Preconditions: no other shape comes within tolerance before the hit, the hit is
            // not within tolerance of max_distance, and the bound below is under 1e-4 t*.
            for (m, (s, _)) in case.shapes.iter().enumerate() {
                if m != k {
                    let clear = s.min_clearance(o, d, t_star, &tol);
                    assert!(clear > 0.0, "pixel ({i}, {j}) grazes {s:?} before its hit ({clear}); pick another view");
                }
            }
            let cos = -n_star.dot(d);
            let bound = tol(t_star) / cos;
            assert!(bound <= 1e-4 * t_star, "pixel ({i}, {j}): incidence cosine {cos} too grazing for epsilon {eps}");
            assert!(t_star + bound < max_d, "pixel ({i}, {j}): hit at {t_star} too close to max_distance");

            // Depth: never beyond the surface, and short of it by less than tol / cos, to
            // the tracer's slack. The normal taps are a step `h` (the hit tolerance, at
            // least 1e-6 |p| and `TAP_FLOOR` of the scene's length scale) apart.
            let p = o + d * depth;
            let step = tol(depth).max(1e-6 * p.length()).max(floor);
            let (slack, normal_slack) = tracer.slack(o, t_star, cos, step);
            assert!(depth.is_finite(), "pixel ({i}, {j}) should hit {:?} at {t_star}", case.shapes[k].0);
            assert!(depth <= t_star + slack, "pixel ({i}, {j}): depth {depth} beyond the surface at {t_star}");
            assert!(
                t_star - depth <= bound + slack,
                "pixel ({i}, {j}): depth {depth}, surface at {t_star}, bound {bound}"
            );
            assert!((depth - t_star).abs() <= 1e-4 * t_star, "pixel ({i}, {j}): depth {depth} vs {t_star}");
            let (Some(normals), Some(materials)) = (&frame.normals, &frame.material_ids) else { continue };

            // Normal: the analytic gradient at the returned point. The four tetrahedral taps'
            // second-order error does not cancel, and is at most about 2.6 h |Hessian| per
            // unit gradient, the Hessian being zero on planes and box faces and 1 / r on a
            // sphere, a capsule and a rounded box's edges. On top: f32 storage, and the f32 depth's offset along the ray (under
            // 1e-6 over radii of at least 0.5).
            let n = normals[px];
            let n = DVec3::new(n[0] as f64, n[1] as f64, n[2] as f64);
            let curvature = match case.shapes[k].0 {
                Shape::Sphere { r, .. } | Shape::RoundedBox { r, .. } | Shape::Capsule { r, .. } => 1.0 / r,
                _ => 0.0,
            };
            let expected = case.shapes[k].0.gradient(p);
            let n_tol = 2e-6 + 6.0 * step * curvature + normal_slack;
            assert!((n - expected).length() <= n_tol, "pixel ({i}, {j}): normal {n} vs {expected} (allowed {n_tol})");
            // And the normal at the exact hit point: the returned point is t* - depth before
            // it, and outside a sphere of radius r the normal turns by at most 1/r per unit
            // moved (faces and planes: not at all).
            let hit_tol = n_tol + (t_star - depth).abs() * curvature;
            assert!(
                (n - n_star).length() <= hit_tol,
                "pixel ({i}, {j}): normal {n} vs hit normal {n_star} (allowed {hit_tol})"
            );

            assert_eq!(materials[px], case.shapes[k].1.index() as u32, "pixel ({i}, {j}): material");
        }
    }
    assert_eq!(frame.stats.hits, hits as u64);
    assert!(hits > 0 && hits < (w * h) as usize, "the view must show both hits and misses ({hits})");
    Some(moved)
}

fn camera(eye: Vec3, target: Vec3, up: Vec3, projection: Projection) -> Camera {
    Camera { eye, target, up, projection }
}

/// The two spheres' view: a tilted up vector, off the spheres' centre.
fn tilted(projection: Projection) -> Camera {
    camera(Vec3::new(0.5, 1.0, 5.0), Vec3::new(0.3, 0.1, 0.0), Vec3::new(0.2, 1.0, 0.1), projection)
}

/// The box's view, from above one corner, at the origin.
fn corner(projection: Projection) -> Camera {
    camera(Vec3::new(2.5, 2.0, 4.0), Vec3::ZERO, Vec3::Y, projection)
}

fn two_spheres() -> Case {
    let mut case = Case::new();
    case.sphere(Vec3::new(0.0, 0.0, 0.0), 1.0);
    case.sphere(Vec3::new(1.4, 0.7, -0.9), 0.5);
    case
}

fn rotated_box() -> Case {
    let mut case = Case::new();
    let q = Quat::from_axis_angle(Vec3::new(1.0, 2.0, 0.5).normalize(), 0.7);
    case.boxed(Vec3::new(0.2, -0.1, 0.0), q, Vec3::new(0.8, 0.5, 0.6));
    case.sphere(Vec3::new(-1.3, 0.6, 0.4), 0.5);
    case
}

/// The modifiers' view, from above and to the right, clear of grazing rays.
fn modifiers_view(projection: Projection) -> Camera {
    camera(Vec3::new(1.5, 2.5, 4.0), Vec3::new(-0.4, 0.1, 0.0), Vec3::Y, projection)
}

/// The modifiers, each under a transform of its own: a box rounded by `r` in a frame
/// turned, moved and scaled by 1.5 (a box of `1.5 h` rounded by `1.5 r` in the world),
/// and a sphere's onion of an onion, whose outer surface, `R + t1 + t2` from the centre,
/// is the first a ray from outside meets.
fn modified() -> Case {
    let mut case = Case::new();
    let m = case.scene.add_material(Material::new(Vec3::new(0.9, 0.4, 0.1))).unwrap();
    let (h, r, s) = (Vec3::new(0.5, 0.3, 0.4), 0.15, 1.5);
    let q = Quat::from_axis_angle(Vec3::new(0.3, 1.0, -0.4).normalize(), 0.6);
    let c = Vec3::new(0.3, -0.2, 0.1);
    let block = case.scene.add_primitive(Primitive::Box { half_extents: h }, m).unwrap();
    let rounded = case.scene.add_modifier(Modifier::Round { radius: r }, block).unwrap();
    case.scene.set_transform(rounded, Transform { translation: c, rotation: q, scale: s }).unwrap();
    let (dq, s) = (Transform { translation: c, rotation: q, scale: s }.drotation(), s as f64);
    case.add_root(rounded, Shape::RoundedBox { c: c.as_dvec3(), q: dq, h: h.as_dvec3() * s, r: r as f64 * s }, m);
    let m = case.scene.add_material(Material::new(Vec3::new(0.1, 0.8, 0.3))).unwrap();
    let (radius, t1, t2) = (0.35, 0.1, 0.05);
    let ball = case.scene.add_primitive(Primitive::Sphere { radius }, m).unwrap();
    let inner = case.scene.add_modifier(Modifier::Onion { thickness: t1 }, ball).unwrap();
    let outer = case.scene.add_modifier(Modifier::Onion { thickness: t2 }, inner).unwrap();
    let at = Vec3::new(-1.3, 0.6, 0.4);
    case.scene.set_transform(inner, Transform::from_translation(at)).unwrap();
    case.add_root(outer, Shape::Sphere { c: at.as_dvec3(), r: (radius + t1 + t2) as f64 }, m);
    case
}

/// The copies' view, from above and in front, clear of grazing rays.
fn copies_view(projection: Projection) -> Camera {
    camera(Vec3::new(0.8, 3.0, 4.5), Vec3::new(0.0, -0.1, 0.0), Vec3::Y, projection)
}

/// The modifiers that move points, each copy an analytic shape: a repeat, 3 by 2 copies
/// 0.9 apart, of a turned box placed across its cell's edge (so that the copy beside a
/// point's own can be nearest), under a turned frame; a mirror in x and z of a sphere, in
/// a frame moved and scaled by 0.8; and a polar repeat of five spheres, the first on x,
/// the others turned from x towards z.
fn copies() -> Case {
    let mut case = Case::new();
    let m = case.scene.add_material(Material::new(Vec3::new(0.9, 0.4, 0.1))).unwrap();
    let (h, spacing) = (Vec3::new(0.2, 0.25, 0.15), Vec3::new(0.9, 1.0, 0.9));
    let turn = Quat::from_rotation_y(0.4);
    let at = Vec3::new(0.35, 0.0, 0.1);
    let block = case.scene.add_primitive(Primitive::Box { half_extents: h }, m).unwrap();
    case.scene.set_transform(block, Transform { translation: at, rotation: turn, scale: 1.0 }).unwrap();
    let grid = case.scene.add_modifier(Modifier::Repeat { spacing, counts: [3, 1, 2] }, block).unwrap();
    let (frame_turn, frame_at) = (Quat::from_rotation_y(-0.3), Vec3::new(0.2, -0.6, -0.4));
    case.scene.set_transform(grid, Transform { translation: frame_at, rotation: frame_turn, scale: 1.0 }).unwrap();
    let boxes = (0..3)
        .flat_map(|i| (0..2).map(move |k| Vec3::new(i as f32 - 1.0, 0.0, k as f32 - 0.5) * spacing))
        .map(|cell| Shape::Box {
            c: (frame_at + frame_turn * (cell + at)).as_dvec3(),
            q: (frame_turn * turn).as_dquat(),
            h: h.as_dvec3(),
        })
        .collect();
    case.add_copies(grid, boxes, m);
    let m = case.scene.add_material(Material::new(Vec3::new(0.1, 0.8, 0.3))).unwrap();
    let ball = case.scene.add_primitive(Primitive::Sphere { radius: 0.25 }, m).unwrap();
    let c = Vec3::new(0.45, 0.3, 0.35);
    case.scene.set_transform(ball, Transform::from_translation(c)).unwrap();
    let mirrored = case.scene.add_modifier(Modifier::Mirror { axes: [true, false, true] }, ball).unwrap();
    let (place, scale) = (Vec3::new(-1.5, 0.6, 0.3), 0.8);
    case.scene.set_transform(mirrored, Transform { translation: place, rotation: Quat::IDENTITY, scale }).unwrap();
    let balls = [(1.0, 1.0), (-1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)].map(|(x, z)| Shape::Sphere {
        c: (place + c * Vec3::new(x, 1.0, z) * scale).as_dvec3(),
        r: 0.25 * scale as f64,
    });
    case.add_copies(mirrored, balls.to_vec(), m);
    let m = case.scene.add_material(Material::new(Vec3::new(0.2, 0.3, 0.9))).unwrap();
    let ball = case.scene.add_primitive(Primitive::Sphere { radius: 0.18 }, m).unwrap();
    case.scene.set_transform(ball, Transform::from_translation(Vec3::new(0.55, 0.0, 0.0))).unwrap();
    let ring = case.scene.add_modifier(Modifier::Polar { count: 5 }, ball).unwrap();
    let centre = Vec3::new(1.6, 0.7, 0.6);
    case.scene.set_transform(ring, Transform::from_translation(centre)).unwrap();
    let ring_balls = (0..5)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 5.0;
            Shape::Sphere { c: centre.as_dvec3() + DVec3::new(a.cos(), 0.0, a.sin()) * 0.55, r: 0.18 }
        })
        .collect();
    case.add_copies(ring, ring_balls, m);
    case
}

/// A repeat whose rays are clipped to its copies (`cpu::clip`): 6 by 6 copies, 0.5 apart,
/// of a sphere of radius 0.12, each sphere analytic.
fn clipped_copies() -> Case {
    let mut case = Case::new();
    let m = case.scene.add_material(Material::new(Vec3::new(0.7, 0.7, 0.2))).unwrap();
    let ball = case.scene.add_primitive(Primitive::Sphere { radius: 0.12 }, m).unwrap();
    let spacing = Vec3::new(0.5, 1.0, 0.5);
    let grid = case.scene.add_modifier(Modifier::Repeat { spacing, counts: [6, 1, 6] }, ball).unwrap();
    let balls = (0..36)
        .map(|c| {
            let cell = Vec3::new((c % 6) as f32 - 2.5, 0.0, (c / 6) as f32 - 2.5) * spacing;
            Shape::Sphere { c: cell.as_dvec3(), r: 0.12 }
        })
        .collect();
    case.add_copies(grid, balls, m);
    case
}

/// The clipped copies seen low, so that the rays between the front copies cross several
/// copies' cells before they meet one (a clip that let them on past their own cell's
/// face, or three times as far as it, drew holes on every path).
fn clipped_view(projection: Projection) -> Camera {
    camera(Vec3::new(0.7, 0.9, 4.0), Vec3::new(0.0, -0.1, 0.0), Vec3::Y, projection)
}

/// Perspective, the clipped copies: analytic hits of every copy.
fn perspective_clipped_copies(tracer: Tracer) {
    let cam = clipped_view(Projection::Perspective { fov_y_degrees: 40.0 });
    check(tracer, &clipped_copies(), cam, 48, 40, 1e-4, 100.0, true);
}

/// Orthographic, the same copies.
fn orthographic_clipped_copies(tracer: Tracer) {
    let cam = clipped_view(Projection::Orthographic { height: 2.4 });
    check(tracer, &clipped_copies(), cam, 48, 40, 1e-5, 100.0, true);
}

/// The elongations, each an analytic shape: a sphere of radius 0.35 elongated by 0.6
/// along its frame's x (a capsule 1.2 long), the frame turned about z and moved; and a
/// box of half extents (0.2, 0.3, 0.2) elongated by (0.3, 0, 0.2) (the box of those half
/// extents more), its frame turned about y.
fn elongated() -> Case {
    let mut case = Case::new();
    let m = case.scene.add_material(Material::new(Vec3::new(0.9, 0.4, 0.1))).unwrap();
    let ball = case.scene.add_primitive(Primitive::Sphere { radius: 0.35 }, m).unwrap();
    let capsule = case.scene.add_modifier(Modifier::Elongate { extent: Vec3::new(0.6, 0.0, 0.0) }, ball).unwrap();
    let (turn, at) = (Quat::from_rotation_z(0.5), Vec3::new(-0.5, 0.4, 0.2));
    case.scene.set_transform(capsule, Transform { translation: at, rotation: turn, scale: 1.0 }).unwrap();
    let u = (turn * Vec3::X).as_dvec3();
    case.add_copies(capsule, vec![Shape::Capsule { a: at.as_dvec3() - u * 0.6, u, len: 1.2, r: 0.35 }], m);
    let m = case.scene.add_material(Material::new(Vec3::new(0.2, 0.3, 0.9))).unwrap();
    let (h, extent) = (Vec3::new(0.2, 0.3, 0.2), Vec3::new(0.3, 0.0, 0.2));
    let block = case.scene.add_primitive(Primitive::Box { half_extents: h }, m).unwrap();
    let long = case.scene.add_modifier(Modifier::Elongate { extent }, block).unwrap();
    let (turn, at) = (Quat::from_rotation_y(0.4), Vec3::new(0.9, -0.6, -0.8));
    case.scene.set_transform(long, Transform { translation: at, rotation: turn, scale: 1.0 }).unwrap();
    let grown = Shape::Box { c: at.as_dvec3(), q: turn.as_dquat(), h: (h + extent).as_dvec3() };
    case.add_copies(long, vec![grown], m);
    case
}

fn plane_and_sphere() -> Case {
    let mut case = Case::new();
    case.plane(Vec3::new(0.0, 1.0, 0.1), 1.0);
    case.sphere(Vec3::new(0.3, 0.0, 0.0), 0.75);
    case
}

/// Perspective, two spheres (non-square image, tilted up vector): analytic ray-sphere hits.
fn perspective_spheres(tracer: Tracer) {
    let cam = tilted(Projection::Perspective { fov_y_degrees: 45.0 });
    check(tracer, &two_spheres(), cam, 48, 32, 1e-4, 100.0, true);
}

/// Perspective, a rotated box and a sphere: analytic slab and ray-sphere hits.
fn perspective_box(tracer: Tracer) {
    let cam = corner(Projection::Perspective { fov_y_degrees: 40.0 });
    check(tracer, &rotated_box(), cam, 40, 40, 1e-4, 100.0, true);
}

/// Perspective, a plane (unbounded scene, clipped at max_distance) and a sphere: analytic ray-plane and ray-sphere hits.
fn perspective_plane(tracer: Tracer) {
    let cam = camera(
        Vec3::new(0.0, 1.5, 5.0),
        Vec3::new(0.0, -0.5, 0.0),
        Vec3::Y,
        Projection::Perspective { fov_y_degrees: 60.0 },
    );
    check(tracer, &plane_and_sphere(), cam, 32, 32, 1e-4, 40.0, true);
}

/// Orthographic, two spheres: analytic hits of parallel rays from the view plane.
fn orthographic_spheres(tracer: Tracer) {
    let cam = tilted(Projection::Orthographic { height: 3.5 });
    check(tracer, &two_spheres(), cam, 48, 32, 1e-5, 100.0, true);
}

/// Orthographic, a rotated box and a sphere: analytic slab and ray-sphere hits.
fn orthographic_box(tracer: Tracer) {
    let cam = corner(Projection::Orthographic { height: 3.0 });
    check(tracer, &rotated_box(), cam, 40, 40, 1e-5, 100.0, true);
}

/// Orthographic, a plane and a sphere, looking slightly down: the upper rows reach the plane beyond max_distance and miss.
fn orthographic_plane(tracer: Tracer) {
    let cam =
        camera(Vec3::new(0.0, 1.5, 5.0), Vec3::new(0.0, 1.3, 0.0), Vec3::Y, Projection::Orthographic { height: 4.0 });
    check(tracer, &plane_and_sphere(), cam, 32, 32, 1e-5, 20.0, true);
}

/// Perspective, a rounded box and a sphere's onion of an onion: analytic hits of the box's
/// parts (three grown boxes and twelve edge capsules) and of the onion's outer sphere.
fn perspective_modifiers(tracer: Tracer) {
    let cam = modifiers_view(Projection::Perspective { fov_y_degrees: 45.0 });
    check(tracer, &modified(), cam, 40, 40, 1e-4, 100.0, true);
}

/// Orthographic, the same modifiers.
fn orthographic_modifiers(tracer: Tracer) {
    let cam = modifiers_view(Projection::Orthographic { height: 3.5 });
    check(tracer, &modified(), cam, 40, 40, 1e-5, 100.0, true);
}

/// Perspective, a repeat, a mirror and a polar repeat: analytic hits of every copy.
fn perspective_copies(tracer: Tracer) {
    let cam = copies_view(Projection::Perspective { fov_y_degrees: 50.0 });
    check(tracer, &copies(), cam, 48, 40, 1e-4, 100.0, true);
}

/// Orthographic, the same copies.
fn orthographic_copies(tracer: Tracer) {
    let cam = copies_view(Projection::Orthographic { height: 3.2 });
    check(tracer, &copies(), cam, 48, 40, 1e-5, 100.0, true);
}

/// Perspective, a capsule and a box made by elongation: analytic hits of each.
fn perspective_elongated(tracer: Tracer) {
    let cam = corner(Projection::Perspective { fov_y_degrees: 45.0 });
    check(tracer, &elongated(), cam, 48, 40, 1e-4, 100.0, true);
}

/// Orthographic, the same elongations.
fn orthographic_elongated(tracer: Tracer) {
    let cam = corner(Projection::Orthographic { height: 3.2 });
    check(tracer, &elongated(), cam, 48, 40, 1e-5, 100.0, true);
}

/// `perspective_box` with each hit's contact as its depth (`RenderSettings::refine` off).
fn perspective_box_unrefined(tracer: Tracer) {
    let cam = corner(Projection::Perspective { fov_y_degrees: 40.0 });
    // At this tolerance refining moves depths; at `orthographic_spheres`' it need not.
    let moved = check(tracer, &rotated_box(), cam, 40, 40, 1e-4, 100.0, false);
    assert!(moved.is_none_or(|m| m), "refining moved no depth");
}

/// `orthographic_spheres` with each hit's contact as its depth.
fn orthographic_spheres_unrefined(tracer: Tracer) {
    let cam = tilted(Projection::Orthographic { height: 3.5 });
    check(tracer, &two_spheres(), cam, 48, 32, 1e-5, 100.0, false);
}

/// At the default settings (epsilon 0.125, the default step budget), the refinement
/// settles the hits on their surfaces, as `RenderSettings::refine` says: within
/// `1e-6 t* / cos` of it, to the tracer's slack, on each pixel whose ray crosses a surface
/// clear of other surfaces and silhouettes (twice the tolerance, as above). A ray that
/// crosses at grazing incidence may not settle in `REFINE_STEPS` evaluations and keeps its
/// contact, within `tol(t*) / cos` short; those are counted, and held to incidence
/// cosines under 0.3 and to 2% of the hits (measured, on every path alike: 13 of 893 on
/// the two spheres, 1 of 1039 on the box, 2 of 4082 on the plane and sphere). Two
/// spheres, a rotated box, and a plane under a sphere, at 64x64.
fn settled_at_the_defaults(tracer: Tracer) {
    let views = [
        (two_spheres(), tilted(Projection::Perspective { fov_y_degrees: 45.0 })),
        (rotated_box(), corner(Projection::Perspective { fov_y_degrees: 40.0 })),
        (
            plane_and_sphere(),
            camera(
                Vec3::new(0.0, 1.5, 5.0),
                Vec3::new(0.0, -0.5, 0.0),
                Vec3::Y,
                Projection::Perspective { fov_y_degrees: 50.0 },
            ),
        ),
    ];
    let settings = RenderSettings { width: 64, height: 64, shadow_steps: 0, ..RenderSettings::default() };
    let (eps, max_d) = (settings.epsilon as f64, settings.max_distance as f64);
    for (case, camera) in views {
        let tape = Tape::compile(&case.scene).unwrap();
        let Some(frame) = tracer.render(&tape, &camera, &settings) else { return };
        let rays = Rays::new(&camera, 64, 64);
        let (mut settled, mut unsettled) = (0, 0);
        for j in 0..64 {
            for i in 0..64 {
                let (o, d) = rays.ray(i, j);
                let ambiguous = |t: f64| 2.0 * rays.tol(eps, t, d);
                let nearest = case
                    .shapes
                    .iter()
                    .enumerate()
                    .filter_map(|(k, (s, _))| s.hit(o, d).map(|(t, n)| (t, n, k)))
                    .min_by(|a, b| a.0.total_cmp(&b.0));
                let Some((t_star, n, k)) = nearest else { continue };
                let clear = case
                    .shapes
                    .iter()
                    .enumerate()
                    .all(|(m, (s, _))| m == k || s.min_clearance(o, d, t_star, &ambiguous) > 0.0);
                if !clear || t_star + ambiguous(t_star) >= max_d {
                    continue;
                }
                let cos = -n.dot(d);
                let depth = frame.depth[(j * 64 + i) as usize] as f64;
                let (slack, _) = tracer.slack(o, t_star, cos, 1.0);
                let what = format!("pixel ({i}, {j}): depth {depth}, the surface at {t_star}, incidence cosine {cos}");
                assert!(depth <= t_star + slack, "{what}: beyond the surface");
                if t_star - depth <= 1e-6 * t_star / cos + slack {
                    settled += 1;
                } else {
                    assert!(t_star - depth <= rays.tol(eps, t_star, d) / cos + slack, "{what}: short of its contact");
                    assert!(cos < 0.3, "{what}: unsettled");
                    unsettled += 1;
                }
            }
        }
        assert!(settled >= 500 && unsettled * 50 <= settled, "{settled} hits settled, {unsettled} not");
    }
}
