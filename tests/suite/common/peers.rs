//! The peers' scenes (`../shared/peers/scenes/make.py`, Fidget's benchmark scenes), built
//! in Rust for the tests and for `benches/regions.rs`, which includes this file.

use glam::Vec3;
use sdfmarch::scene::{Blend, Camera, Lighting, Material, Primitive, RenderSettings, Scene, SceneFile, Transform};

/// How the peers' scene d is written: the same spheres each way.
#[derive(Clone, Copy, Debug)]
pub enum Written {
    Roots,
    Tree,
    Chain,
}

/// Scene c as its chain and as a tree, and scene d each way: what the side-by-side runs.
pub const WRITTEN: [(&str, Written); 5] =
    [("c", Written::Chain), ("c", Written::Tree), ("d", Written::Roots), ("d", Written::Tree), ("d", Written::Chain)];

/// The peers' scenes (`../shared/peers/scenes/make.py`): `"c"`, 16 spheres of radius 0.3
/// in one left-folded quadratic smooth-union chain of k = 0.025, or `"d"`, 32 x 32 spheres
/// of radius 0.05, written `how`; both in the z = 0 plane over [-1, 1]^2.
pub fn peers(name: &str, how: Written) -> Scene {
    let (n, r) = if name == "c" { (4, 0.3) } else { (32, 0.05) };
    let lin = |i: usize| -1.0 + 2.0 * i as f32 / (n - 1) as f32;
    let mut s = Scene::new();
    let m = s.add_material(Material::new(Vec3::splat(0.5))).unwrap();
    let mut ids: Vec<_> = (0..n * n)
        .map(|i| {
            let id = s.add_primitive(Primitive::Sphere { radius: r }, m).unwrap();
            s.set_transform(id, Transform::from_translation(Vec3::new(lin(i % n), lin(i / n), 0.0))).unwrap();
            id
        })
        .collect();
    let blend = if name == "c" { Blend::smooth_union(0.025) } else { Blend::union() };
    match how {
        Written::Roots => {}
        Written::Chain => {
            let mut acc = ids[0];
            for &id in &ids[1..] {
                acc = s.add_blend(blend, acc, id).unwrap();
            }
            ids = vec![acc];
        }
        Written::Tree => {
            while ids.len() > 1 {
                ids = ids
                    .chunks(2)
                    .map(|c| if c.len() == 2 { s.add_blend(blend, c[0], c[1]).unwrap() } else { c[0] })
                    .collect();
            }
        }
    }
    for id in ids {
        s.add_root(id).unwrap();
    }
    s
}

/// The peers' view: orthographic, down -z over [-1.2, 1.2]^2, depth only.
pub fn peers_view(size: u32) -> (Camera, RenderSettings) {
    let camera = Camera::orthographic(Vec3::new(0.0, 0.0, 1.2), Vec3::ZERO, 2.4);
    let settings =
        RenderSettings { width: size, height: size, shading: false, max_distance: 2.4, ..Default::default() };
    (camera, settings)
}

/// The peers' scene `name` written `how`, in their view at `size`², as a scene file.
pub fn peers_file(name: &str, how: Written, size: u32) -> SceneFile {
    let (camera, settings) = peers_view(size);
    SceneFile { scene: peers(name, how), camera, lighting: Lighting::default(), settings }
}
