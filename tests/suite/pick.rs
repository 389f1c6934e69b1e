//! `cpu::pick` against closed forms: the depth of a ray's first hit on spheres, and the
//! primitive whose surface it is, through transforms, a subtraction's carved face, modifiers
//! and the copies of a repeat.

use crate::common;

use common::Rng;
use glam::{DVec3, Vec3};
use sdfmarch::compile::Tape;
use sdfmarch::cpu::pick;
use sdfmarch::scene::{Blend, Material, Primitive, Scene, Transform};

/// The first hit of the unit ray `o + t d` on the sphere of `centre` and `radius`.
fn ray_sphere(o: DVec3, d: DVec3, centre: DVec3, radius: f64) -> Option<f64> {
    let oc = o - centre;
    let b = oc.dot(d);
    let closest = (oc - d * b).length_squared();
    (closest <= radius * radius).then(|| -b - (radius * radius - closest).sqrt()).filter(|t| *t >= 0.0)
}

#[test]
fn picks_the_nearest_of_scattered_spheres_at_its_closed_form_depth() {
    let mut rng = Rng::new(7);
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::ONE)).unwrap();
    let mut spheres = Vec::new();
    for _ in 0..12 {
        let (c, r) = (rng.dvec(4.0), rng.range(0.2, 0.8));
        let s = scene.add_primitive(Primitive::Sphere { radius: r as f32 }, m).unwrap();
        scene.set_transform(s, Transform::from_translation(c.as_vec3())).unwrap();
        scene.add_root(s).unwrap();
        spheres.push((s, c.as_vec3().as_dvec3(), r as f32 as f64));
    }
    let tape = Tape::compile(&scene).unwrap();
    let (mut hits, mut misses) = (0, 0);
    for _ in 0..400 {
        let o = DVec3::new(rng.range(-5.0, 5.0), rng.range(-5.0, 5.0), 12.0);
        let d = (DVec3::new(rng.range(-4.0, 4.0), rng.range(-4.0, 4.0), 0.0) - o).normalize();
        let expected = spheres
            .iter()
            .filter_map(|&(id, c, r)| ray_sphere(o, d, c, r).map(|t| (t, id)))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        match (pick(&tape, o, d, 100.0), expected) {
            (Some(hit), Some((t, id))) => {
                assert!((hit.depth - t).abs() < 1e-4 * (1.0 + t), "depth {} against {t}", hit.depth);
                assert_eq!(hit.node, id);
                assert!((hit.point - (o + d * hit.depth)).length() < 1e-9);
                hits += 1;
            }
            (None, None) => misses += 1,
            (got, want) => panic!("pick gave {got:?} where the closed form gives {want:?}"),
        }
    }
    assert!(hits > 50 && misses > 50, "{hits} hits and {misses} misses");
}

#[test]
fn a_carved_face_belongs_to_the_subtrahend() {
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::ONE)).unwrap();
    let n = scene.add_material(Material::new(Vec3::X)).unwrap();
    let block = scene.add_primitive(Primitive::Box { half_extents: Vec3::splat(1.0) }, m).unwrap();
    let hole = scene.add_primitive(Primitive::Sphere { radius: 0.5 }, n).unwrap();
    scene.set_transform(hole, Transform::from_translation(Vec3::new(0.0, 0.0, 1.0))).unwrap();
    let carved = scene.add_blend(Blend::subtraction(), block, hole).unwrap();
    scene.add_root(carved).unwrap();
    let tape = Tape::compile(&scene).unwrap();
    // Straight down the hole's axis: the bowl's bottom at z = 0.5; beside it, the face z = 1.
    let bowl = pick(&tape, DVec3::new(0.0, 0.0, 5.0), DVec3::NEG_Z, 100.0).unwrap();
    assert!((bowl.depth - 4.5).abs() < 1e-5 && bowl.node == hole, "{bowl:?}");
    let face = pick(&tape, DVec3::new(0.8, 0.0, 5.0), DVec3::NEG_Z, 100.0).unwrap();
    assert!((face.depth - 4.0).abs() < 1e-5 && face.node == block, "{face:?}");
    // The carved face shows the subtrahend's material, as the renderers shade it.
    assert_eq!((bowl.material, face.material), (n.index() as u32, m.index() as u32));
    // Starting past the scene, away from it: nothing.
    assert!(pick(&tape, DVec3::new(0.0, 0.0, 5.0), DVec3::Z, 100.0).is_none());
}

#[test]
fn follows_rotations_and_scales_and_stops_where_told() {
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::ONE)).unwrap();
    // A box 2 x 0.5 x 0.5, turned a quarter about z and doubled: 1 wide along x, 4 tall.
    let bar = scene.add_primitive(Primitive::Box { half_extents: Vec3::new(1.0, 0.25, 0.25) }, m).unwrap();
    let turn = Transform {
        translation: Vec3::new(3.0, 0.0, 0.0),
        rotation: glam::Quat::from_rotation_z(std::f32::consts::FRAC_PI_2),
        scale: 2.0,
    };
    scene.set_transform(bar, turn).unwrap();
    scene.add_root(bar).unwrap();
    let tape = Tape::compile(&scene).unwrap();
    // Along -z at (3, 1.9): inside the bar's 4-unit height; its front face is at z = 0.5.
    let hit = pick(&tape, DVec3::new(3.0, 1.9, 5.0), DVec3::new(0.0, 0.0, -2.0), 100.0).expect("the bar");
    assert!((hit.depth - 4.5).abs() < 1e-5 && hit.node == bar, "{hit:?}");
    // At (3, 2.1) the ray passes over its top; at (3.6, 0) beside it.
    assert!(pick(&tape, DVec3::new(3.0, 2.1, 5.0), DVec3::NEG_Z, 100.0).is_none());
    assert!(pick(&tape, DVec3::new(3.6, 0.0, 5.0), DVec3::NEG_Z, 100.0).is_none());
    // Short of the surface, or with no direction: nothing.
    assert!(pick(&tape, DVec3::new(3.0, 0.0, 5.0), DVec3::NEG_Z, 4.0).is_none());
    assert!(pick(&tape, DVec3::new(3.0, 0.0, 5.0), DVec3::ZERO, 100.0).is_none());
    // From inside the solid, the hit is where the ray starts.
    let inside = pick(&tape, DVec3::new(3.0, 0.0, 0.0), DVec3::NEG_Z, 100.0).expect("inside");
    assert_eq!(inside.depth, 0.0);
}

/// Through a modifier a hit lies off its child's own surface (0.5 out, for a sphere of
/// 0.2 rounded by 0.5): the pick names the child that shapes the surface there, not a
/// primitive whose own surface happens to lie nearer (a small sphere 0.45 from the hit,
/// which the ray passes by), at the closed-form depth of the rounded sphere, radius 0.7.
#[test]
fn a_modified_node_picks_as_its_child() {
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::ONE)).unwrap();
    let core = scene.add_primitive(Primitive::Sphere { radius: 0.2 }, m).unwrap();
    let rounded = scene.add_modifier(sdfmarch::scene::Modifier::Round { radius: 0.5 }, core).unwrap();
    let beside = scene.add_primitive(Primitive::Sphere { radius: 0.05 }, m).unwrap();
    scene.set_transform(beside, Transform::from_translation(Vec3::new(0.7, 0.3, 0.4))).unwrap();
    let both = scene.add_blend(Blend::union(), rounded, beside).unwrap();
    scene.add_root(both).unwrap();
    let tape = Tape::compile(&scene).unwrap();
    let hit = pick(&tape, DVec3::new(5.0, 0.0, 0.0), DVec3::NEG_X, 100.0).expect("the rounded sphere is ahead");
    assert!((hit.depth - 4.3).abs() < 1e-5, "{hit:?}");
    assert_eq!(hit.node, core, "{hit:?}");
}

/// A box of half extents (0.3, 1, 0.3) twisted by 2 radians a unit beside a sphere of
/// another material: a ray down onto its top, near the axis, meets the top face (turned,
/// but still holding the ray) at `y = 1`, and one along -x at `y = 0`, where the section is
/// not turned, meets the face at `x = 0.3`; both pick as the box, with its material.
#[test]
fn a_warped_node_picks_as_its_child() {
    let mut scene = Scene::new();
    let (m, n) =
        (scene.add_material(Material::new(Vec3::ONE)).unwrap(), scene.add_material(Material::new(Vec3::X)).unwrap());
    let column = scene.add_primitive(Primitive::Box { half_extents: Vec3::new(0.3, 1.0, 0.3) }, m).unwrap();
    let twisted = scene.add_modifier(sdfmarch::scene::Modifier::Twist { rate: 2.0 }, column).unwrap();
    let beside = scene.add_primitive(Primitive::Sphere { radius: 0.4 }, n).unwrap();
    scene.set_transform(beside, Transform::from_translation(Vec3::new(0.0, 0.0, 1.5))).unwrap();
    let both = scene.add_blend(Blend::union(), twisted, beside).unwrap();
    scene.add_root(both).unwrap();
    let tape = Tape::compile(&scene).unwrap();
    let top = pick(&tape, DVec3::new(0.1, 5.0, 0.05), DVec3::NEG_Y, 100.0).expect("the top face is below");
    assert!((top.depth - 4.0).abs() < 1e-5, "{top:?}");
    assert_eq!((top.node, top.material), (column, m.index() as u32), "{top:?}");
    let side = pick(&tape, DVec3::new(5.0, 0.0, 0.0), DVec3::NEG_X, 100.0).expect("the side is ahead");
    assert!((side.depth - 4.7).abs() < 1e-5, "{side:?}");
    assert_eq!((side.node, side.material), (column, m.index() as u32), "{side:?}");
}

/// A unit sphere's onion (a shell 0.1 to either side) cut open by a box above z = 0: a ray
/// down the axis meets the shell's inner face, 0.9 from the centre, which has the
/// sphere's material and picks as the sphere; one beside it, through the cut, meets the
/// cut face inside the shell, which has the box's, as a carved face does.
#[test]
fn an_onion_s_inner_face_has_its_child_s_material() {
    let mut scene = Scene::new();
    let (m, n) =
        (scene.add_material(Material::new(Vec3::ONE)).unwrap(), scene.add_material(Material::new(Vec3::X)).unwrap());
    let ball = scene.add_primitive(Primitive::Sphere { radius: 1.0 }, m).unwrap();
    let shell = scene.add_modifier(sdfmarch::scene::Modifier::Onion { thickness: 0.1 }, ball).unwrap();
    let cut = scene.add_primitive(Primitive::Box { half_extents: Vec3::splat(2.0) }, n).unwrap();
    scene.set_transform(cut, Transform::from_translation(Vec3::new(0.0, 0.0, 2.0))).unwrap();
    let open = scene.add_blend(Blend::subtraction(), shell, cut).unwrap();
    scene.add_root(open).unwrap();
    let tape = Tape::compile(&scene).unwrap();
    let inner = pick(&tape, DVec3::new(0.0, 0.0, 5.0), DVec3::NEG_Z, 100.0).expect("the inner face");
    assert!((inner.depth - 5.9).abs() < 1e-5, "{inner:?}");
    assert_eq!((inner.node, inner.material), (ball, m.index() as u32), "{inner:?}");
    let rim = pick(&tape, DVec3::new(0.95, 0.0, 5.0), DVec3::NEG_Z, 100.0).expect("the cut face");
    assert!((rim.depth - 5.0).abs() < 1e-5, "{rim:?}");
    assert_eq!(rim.material, n.index() as u32, "{rim:?}");
}

/// A 4 x 3 repeat of a sphere of radius 0.3, 1 apart, beside a box of another material:
/// a ray down onto each copy picks the sphere, with its material, at the closed-form
/// depth of that copy; one down between the copies meets the box below them, which picks
/// as the box.
#[test]
fn a_repeated_copy_picks_as_its_child() {
    let mut scene = Scene::new();
    let (m, n) =
        (scene.add_material(Material::new(Vec3::ONE)).unwrap(), scene.add_material(Material::new(Vec3::X)).unwrap());
    let ball = scene.add_primitive(Primitive::Sphere { radius: 0.3 }, m).unwrap();
    let spacing = Vec3::ONE;
    let grid = scene.add_modifier(sdfmarch::scene::Modifier::Repeat { spacing, counts: [4, 1, 3] }, ball).unwrap();
    let floor = scene.add_primitive(Primitive::Box { half_extents: Vec3::new(3.0, 0.1, 3.0) }, n).unwrap();
    scene.set_transform(floor, Transform::from_translation(Vec3::new(0.0, -1.0, 0.0))).unwrap();
    let both = scene.add_blend(Blend::union(), grid, floor).unwrap();
    scene.add_root(both).unwrap();
    let tape = Tape::compile(&scene).unwrap();
    for i in 0..4 {
        for k in 0..3 {
            let c = DVec3::new(i as f64 - 1.5, 0.0, k as f64 - 1.0);
            let o = c + DVec3::new(0.1, 5.0, -0.05);
            let hit = pick(&tape, o, DVec3::NEG_Y, 100.0).expect("a copy is below");
            let t = ray_sphere(o, DVec3::NEG_Y, c, 0.3).unwrap();
            assert!((hit.depth - t).abs() < 1e-5, "copy ({i}, {k}): {hit:?}, the sphere at {t}");
            assert_eq!((hit.node, hit.material), (ball, m.index() as u32), "copy ({i}, {k}): {hit:?}");
        }
    }
    let between = pick(&tape, DVec3::new(-1.0, 5.0, -0.5), DVec3::NEG_Y, 100.0).expect("the box is below");
    assert!((between.depth - 5.9).abs() < 1e-5, "{between:?}");
    assert_eq!((between.node, between.material), (floor, n.index() as u32), "{between:?}");
}
