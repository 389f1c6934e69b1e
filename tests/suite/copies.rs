//! A repeat's copies share their cells (`docs/architecture.md`, Copies share their cells):
//! the object keeps the closed-form minimum over every copy at every point, a grid of any
//! size builds the same cells, and ten thousand copies cost about one copy a step, their
//! rays clipped to the copies.

use glam::{DVec3, Quat, Vec3};
use sdfmarch::compile::Tape;
use sdfmarch::cpu::{eval, eval_culled, v3};
use sdfmarch::scene::{Material, Modifier, Primitive, RenderSettings, Scene, Transform};

use crate::common::Rng;
use crate::common::agree::{near, tolerance};

/// A repeated child: a sphere, or a box of half extents `half` turned about y by an angle,
/// placed at `offset` in its copy. A turned box's distance does not grow with each
/// coordinate's distance from its centre alone, so the copy of the nearest centre is not
/// always the nearest copy: the candidates' other copies matter.
#[derive(Clone, Copy)]
enum Child {
    Sphere(f64),
    Box(DVec3, f32),
}

impl Child {
    /// The child's exact distance at `p`, in its copy's frame, less `offset`.
    fn distance(self, p: DVec3) -> f64 {
        match self {
            Child::Sphere(r) => p.length() - r as f32 as f64,
            Child::Box(b, turn) => {
                let p = Quat::from_rotation_y(turn).as_dquat().normalize().inverse() * p;
                let q = p.abs() - Grid::held(b);
                q.max(DVec3::ZERO).length() + q.max_element().min(0.0)
            }
        }
    }
}

/// A grid of `counts` copies of `child` at `offset`, `spacing` apart, or with `mirror` the
/// child's images in the planes of the mirrored axes instead, in a frame rotated by
/// `turn`, scaled by `scale` and moved to `at`; and the oracle of its field: the minimum
/// over every copy of the child's closed form, in world units.
pub(crate) struct Grid {
    child: Child,
    offset: DVec3,
    spacing: DVec3,
    counts: [u32; 3],
    turn: Quat,
    scale: f64,
    at: DVec3,
    mirror: Option<[bool; 3]>,
}

impl Grid {
    /// `counts` spheres of radius `r`, one apart, about the origin.
    fn spheres(r: f64, counts: [u32; 3]) -> Grid {
        let (offset, spacing, turn, scale, at) = (DVec3::ZERO, DVec3::ONE, Quat::IDENTITY, 1.0, DVec3::ZERO);
        Grid { child: Child::Sphere(r), offset, spacing, counts, turn, scale, at, mirror: None }
    }

    pub(crate) fn scene(&self) -> Scene {
        let mut s = Scene::new();
        let m = s.add_material(Material::new(Vec3::new(0.8, 0.5, 0.2))).unwrap();
        let shape = match self.child {
            Child::Sphere(r) => Primitive::Sphere { radius: r as f32 },
            Child::Box(b, _) => Primitive::Box { half_extents: b.as_vec3() },
        };
        let child = s.add_primitive(shape, m).unwrap();
        let turn = match self.child {
            Child::Box(_, turn) => Quat::from_rotation_y(turn),
            Child::Sphere(_) => Quat::IDENTITY,
        };
        let place = Transform { translation: self.offset.as_vec3(), rotation: turn, scale: 1.0 };
        s.set_transform(child, place).unwrap();
        let copies = match self.mirror {
            Some(axes) => Modifier::Mirror { axes },
            None => Modifier::Repeat { spacing: self.spacing.as_vec3(), counts: self.counts },
        };
        let grid = s.add_modifier(copies, child).unwrap();
        let frame = Transform { translation: self.at.as_vec3(), rotation: self.turn, scale: self.scale as f32 };
        s.set_transform(grid, frame).unwrap();
        s.add_root(grid).unwrap();
        s
    }

    /// `v` as the scene holds it, in `f32`.
    fn held(v: DVec3) -> DVec3 {
        v.as_vec3().as_dvec3()
    }

    /// The frame's rotation and scale as the scene holds them.
    fn similarity(&self) -> (glam::DQuat, f64) {
        (self.turn.as_dquat().normalize(), self.scale as f32 as f64)
    }

    /// The world point `p` in the grid's frame.
    fn frame(&self, p: DVec3) -> DVec3 {
        let (turn, scale) = self.similarity();
        turn.inverse() * (p - Grid::held(self.at)) / scale
    }

    /// The world point at `x` of the grid's frame.
    pub(crate) fn world(&self, x: DVec3) -> DVec3 {
        let (turn, scale) = self.similarity();
        turn * (x * scale) + Grid::held(self.at)
    }

    /// The copies' indices along axis `a`, centred on 0.
    fn copies(&self, a: usize) -> Vec<f64> {
        let n = self.counts[a];
        (0..n).map(|j| j as f64 - (n as f64 - 1.0) / 2.0).collect()
    }

    fn oracle(&self, p: DVec3) -> f64 {
        let x = self.frame(p);
        let mut best = f64::INFINITY;
        if let Some(axes) = self.mirror {
            // The image of the child by the sign pattern `s` is the child at `s x`.
            for mask in (0..8u32).filter(|m| (0..3).all(|a| axes[a] || m & (1 << a) == 0)) {
                let s = DVec3::from_array(std::array::from_fn(|a| if mask & (1 << a) != 0 { -1.0 } else { 1.0 }));
                best = best.min(self.child.distance(x * s - Grid::held(self.offset)));
            }
            return best * self.similarity().1;
        }
        for i in self.copies(0) {
            for j in self.copies(1) {
                for k in self.copies(2) {
                    let place = DVec3::new(i, j, k) * Grid::held(self.spacing) + Grid::held(self.offset);
                    best = best.min(self.child.distance(x - place));
                }
            }
        }
        best * self.similarity().1
    }

    /// Half the box about the frame's origin that holds every copy, grown by `more`.
    pub(crate) fn reach(&self, more: f64) -> DVec3 {
        let r = match self.child {
            Child::Sphere(r) => r,
            Child::Box(b, _) => b.length(),
        };
        let copies =
            |a: usize| if self.mirror.is_some() { 0.0 } else { (self.counts[a] as f64 - 1.0) / 2.0 * self.spacing[a] };
        DVec3::from_array(std::array::from_fn(|a| copies(a) + self.offset[a].abs() + r + more))
    }
}

/// The grids the tests below draw: a moved sphere on a rotated, scaled frame; a turned box
/// that reaches a cell past its own along x and z (its candidates' window of four) on
/// three layers; a grid of two copies along x, a class each, and nine along z; and a
/// turned box mirrored in x and z on a turned frame, crossing the plane of x.
pub(crate) fn grids() -> Vec<Grid> {
    vec![
        Grid {
            child: Child::Sphere(0.3),
            offset: DVec3::new(0.2, 0.0, 0.1),
            spacing: DVec3::ONE,
            counts: [40, 1, 31],
            turn: Quat::from_axis_angle(Vec3::new(1.0, 2.0, 0.5).normalize(), 0.7),
            scale: 1.7,
            at: DVec3::new(3.0, -1.0, 2.0),
            mirror: None,
        },
        Grid {
            child: Child::Box(DVec3::new(0.45, 0.2, 0.12), 0.6),
            offset: DVec3::new(0.3, 0.0, 0.0),
            spacing: DVec3::new(0.6, 1.0, 0.5),
            counts: [25, 3, 20],
            turn: Quat::from_rotation_y(0.4),
            scale: 1.0,
            at: DVec3::ZERO,
            mirror: None,
        },
        Grid {
            child: Child::Sphere(0.25),
            offset: DVec3::new(0.0, 0.1, 0.3),
            spacing: DVec3::new(1.0, 1.0, 0.8),
            counts: [2, 1, 9],
            turn: Quat::IDENTITY,
            scale: 1.0,
            at: DVec3::ZERO,
            mirror: None,
        },
        Grid {
            child: Child::Box(DVec3::new(0.45, 0.2, 0.12), 0.6),
            offset: DVec3::new(0.3, 0.1, 0.5),
            spacing: DVec3::ONE,
            counts: [1, 1, 1],
            turn: Quat::from_rotation_z(0.3),
            scale: 1.3,
            at: DVec3::new(-1.0, 0.5, 0.0),
            mirror: Some([true, false, true]),
        },
    ]
}

/// At 20 000 points through each grid and past its ends (and its edge copies, whose
/// candidates the grid clamps, in cells of their own), the tape's value is the oracle's
/// to `1e-9` of the scene's size in `f64` (the closed forms, differently summed), and
/// the culled evaluation, which runs the shared cells' codes, is the tape's to the cells'
/// margin (`tolerance`), and in `f32` within four units of `f32` more. Near the surface,
/// the shared cells run under a third of the object's code.
#[test]
fn shared_cells_keep_every_copys_value() {
    let mut rng = Rng::new(0x5eed);
    for (g, grid) in grids().iter().enumerate() {
        let tape = Tape::compile(&grid.scene()).unwrap();
        assert!(!tape.cells().is_empty(), "grid {g} has no cells");
        let (tol, size) = (tolerance(&tape), grid.at.length() + grid.reach(0.0).length() * grid.scale);
        let (mut s64, mut s32) = (Vec::new(), Vec::new());
        let (mut pruned, mut full) = (0u64, 0u64);
        for _ in 0..20_000 {
            let x = DVec3::new(rng.unit(), rng.unit(), rng.unit()) * 2.0 - 1.0;
            let p = grid.world(x * grid.reach(1.0));
            let q = v3(p.x, p.y, p.z);
            let (whole, oracle) = (eval::<f64, f64>(&tape, q, &mut s64), grid.oracle(p));
            assert!((whole - oracle).abs() <= 1e-9 * size, "grid {g} at {p}: {whole} against {oracle}");
            let (v, ran, _) = eval_culled::<f64, f64>(&tape, q, &mut s64, 0);
            assert!(near(v, whole, tol, false), "grid {g} at {p}: {v} against {whole}");
            let q32 = q.cast::<f32>();
            let (v32, whole32) =
                (eval_culled::<f32, f32>(&tape, q32, &mut s32, 0).0, eval::<f32, f32>(&tape, q32, &mut s32));
            assert!(near(v32, whole32, tol, true), "grid {g} at {p}: {v32} against {whole32} in f32");
            if v.abs() < 0.02 {
                (pruned, full) = (pruned + ran, full + tape.node_len() as u64);
            }
        }
        assert!(pruned * 3 < full, "grid {g}: {pruned} of {full} instructions near the surface");
    }
}

/// A grid's cells are its classes' (the interior, and the copies at either end, whose
/// candidates the grid clamps), built about one copy each: 8 x 8, 100 x 100 and 1000 x
/// 1000 copies of a sphere build the same number of cells and store the same code, and
/// far fewer cells than one tree over the grid would be given (its least budget, 32 768).
#[test]
fn a_grids_cells_do_not_grow_with_its_copies() {
    let cells = |n: u32| {
        let grid = Grid { counts: [n, 1, n], ..grids().remove(0) };
        let tape = Tape::compile(&grid.scene()).unwrap();
        (tape.cells().len(), tape.cell_code().len())
    };
    let few = cells(8);
    assert_eq!(cells(100), few);
    assert_eq!(cells(1000), few);
    assert!(few.0 > 0 && few.0 < 8192, "{few:?}");
}

/// A 100 x 100 grid of spheres of radius 0.3, one apart, seen from above at 256², depth
/// only, CPU `f32`, against the same spheres written as 10 000 roots (each its own
/// object, in its tiles' lists): the same hits, depths within the march's rounding, fewer
/// instructions a step than the roots' (which list several objects a tile), and within
/// 1.25 times their instructions a pixel.
#[test]
fn ten_thousand_copies_cost_about_one_copy_a_step() {
    let grid = Grid::spheres(0.3, [100, 1, 100]);
    let mut roots = Scene::new();
    let m = roots.add_material(Material::new(Vec3::new(0.8, 0.5, 0.2))).unwrap();
    for i in 0..100 {
        for k in 0..100 {
            let ball = roots.add_primitive(Primitive::Sphere { radius: 0.3 }, m).unwrap();
            let at = Vec3::new(i as f32 - 49.5, 0.0, k as f32 - 49.5);
            roots.set_transform(ball, Transform::from_translation(at)).unwrap();
            roots.add_root(ball).unwrap();
        }
    }
    let camera = sdfmarch::scene::Camera {
        eye: Vec3::new(0.3, 60.0, 40.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        projection: sdfmarch::scene::Projection::Orthographic { height: 100.0 },
    };
    let settings = RenderSettings { shading: false, ..crate::common::settings(256) };
    let render = |scene: &Scene| {
        let tape = Tape::compile(scene).unwrap();
        sdfmarch::cpu::render::<f32>(&tape, &camera, &Default::default(), &settings).unwrap()
    };
    let (copies, each) = (render(&grid.scene()), render(&roots));
    assert_eq!(copies.stats.hits, each.stats.hits);
    assert!(copies.stats.hits > 3000, "{}", copies.stats);
    for (a, b) in copies.depth.iter().zip(&each.depth) {
        assert!(a == b || (a - b).abs() <= 1e-3 * a.abs().max(1.0), "depth {a} against {b}");
    }
    // A ray steps to the box of every copy and through the copies' cells, clipped to the
    // own copy's sphere in each (`cpu::clip`), where without that it steps on the
    // field through the gaps; the roots start each ray on a sphere.
    let evals = |f: &sdfmarch::Frame| f.stats.node_evals_per_pixel.unwrap();
    let (steps, evals) = (copies.stats.steps_per_pixel / each.stats.steps_per_pixel, evals(&copies) / evals(&each));
    // 4.03 and 2.01 times without the clip, 1.67 and 1.13 with it; 1.25 is issue 34's
    // target.
    assert!(
        steps < 2.0 && evals < 1.25,
        "{steps} times the roots' steps, {evals} their evaluations: {} against {}",
        copies.stats,
        each.stats
    );
}

/// A 9 x 9 grid of spheres of radius 0.1, one apart, seen edge on from 10 away at a
/// field of view of 120 degrees, at 33² and an epsilon of 16: a pixel cone of 1.68,
/// over which the hit tolerance grows as fast as the ray goes.
pub(crate) fn wide_cone() -> (Scene, sdfmarch::scene::Camera, RenderSettings) {
    let grid = Grid::spheres(0.1, [9, 1, 9]);
    let camera = sdfmarch::scene::Camera::perspective_degrees(Vec3::new(0.0, 0.0, 10.0), Vec3::ZERO, 120.0);
    let settings = RenderSettings { epsilon: 16.0, shading: false, ..crate::common::settings(33) };
    (grid.scene(), camera, settings)
}

/// Where the pixel cone is 1 or more ([`wide_cone`]), the rays clipped to the copies hit
/// every pixel whose ray meets a copy (the closed form of a ray and a sphere), and every
/// pixel that they hit unclipped, from the eye (a box of the copies grown by such a
/// tolerance would be turned inside out, and missed 29 of the 553).
#[test]
fn a_wide_pixel_cone_hits_what_it_hits_unclipped() {
    use sdfmarch::scene::{Stage, Stages};
    let (scene, camera, settings) = wide_cone();
    let tape = Tape::compile(&scene).unwrap();
    let render = |s: &RenderSettings| sdfmarch::cpu::render::<f32>(&tape, &camera, &Default::default(), s).unwrap();
    // Without the beams, which would start the rays near the copies.
    let stages = Stages::ALL.without(Stage::Beams);
    let clipped = render(&RenderSettings { stages, ..settings });
    let unclipped = render(&RenderSettings { stages: stages.without(Stage::Clip), ..settings });
    let rays = camera.rays(33, 33);
    let mut met = 0;
    for (n, (a, b)) in clipped.depth.iter().zip(&unclipped.depth).enumerate() {
        assert_eq!(a.is_finite(), b.is_finite(), "pixel {n}: {a} clipped, {b} not");
        let (o, d) = rays.ray(n as u32 % 33, n as u32 / 33);
        let meets = (0..81).any(|c| {
            let w = o - DVec3::new((c % 9) as f64 - 4.0, 0.0, (c / 9) as f64 - 4.0);
            let b = w.dot(d);
            b < 0.0 && b * b - (w.length_squared() - 0.1 * 0.1) >= 0.0
        });
        met += usize::from(meets);
        assert!(!meets || a.is_finite(), "pixel {n} meets a copy, but misses");
    }
    assert!(met > 5 && unclipped.stats.hits > 500, "{met} rays meet a copy; {}", unclipped.stats);
}
