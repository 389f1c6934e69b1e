//! Hide, hide others (solo), show all and delete: what is hidden leaves the picture and
//! picking, the file keeps it, and a blend with one operand hidden is the other in place.

use super::*;

/// The refined picture's depth at the pixel under `at`, a point of the viewport in
/// points, with that pixel's ray.
fn depth_at(h: &Harness<'_, Viewer>, at: egui::Pos2) -> (f32, glam::DVec3, glam::DVec3) {
    let v = h.state();
    let rect = v.viewport_rect;
    let [w, hgt] = v.viewport.size;
    let uv = (at - rect.min) / rect.size();
    let (i, j) = ((uv.x * w as f32) as u32, (uv.y * hgt as f32) as u32);
    let (origin, dir) = v.orbit.camera().ray(i, j, w, hgt);
    (v.viewport.depth().expect("a refined picture")[(j * w + i) as usize], origin, dir.normalize())
}

/// The unit sphere at `x` is drawn where its centre projects: the pixel's depth is where
/// its ray meets the sphere in closed form, to a pixel's footprint at that depth (about
/// 5.1 / height units, which bounds the march's hit tolerance).
fn assert_drawn(h: &Harness<'_, Viewer>, x: f32) {
    let (depth, origin, dir) = depth_at(h, sphere_centre(h.state().viewport_rect, x));
    let to_centre = glam::DVec3::new(x as f64, 0.0, 0.0) - origin;
    let along = to_centre.dot(dir);
    let front = along - (1.0 - (to_centre.length_squared() - along * along)).sqrt();
    assert!((depth as f64 - front).abs() < 0.01, "the sphere at x = {x}: depth {depth}, not {front}");
}

fn assert_hidden(h: &Harness<'_, Viewer>, x: f32) {
    let (depth, ..) = depth_at(h, sphere_centre(h.state().viewport_rect, x));
    assert!(depth.is_infinite(), "the sphere at x = {x} is hidden, yet drawn at depth {depth}");
}

/// H hides the selection: it leaves the picture and a click there picks nothing, while
/// the file would still hold it (no unsaved change). Shift+H shows one node alone, H
/// refuses to hide the last shown one, Alt+H shows all, and undo steps back each.
#[test]
fn hidden_nodes_leave_the_picture_and_picking_and_solo_shows_one_alone() {
    let Some(mut h) = viewer(two_spheres()) else { return };
    assert_drawn(&h, -1.5);
    assert_drawn(&h, 1.5);
    h.state_mut().select(Some(vec![1]));
    h.key_press(egui::Key::H);
    h.run();
    assert!(h.state().doc.roots[1].hidden && !h.state().unsaved(), "hidden, which the file does not hold");
    assert_eq!(h.state().compiled.tape.objects().len(), 1, "the tape holds the shown sphere alone");
    assert_drawn(&h, -1.5);
    assert_hidden(&h, 1.5);
    let rect = h.state().viewport_rect;
    click(&h, sphere_centre(rect, 1.5));
    h.run();
    assert_eq!(h.state().selected, None, "a hidden node is not picked");
    // Solo the hidden one: it shows, and the other hides.
    h.state_mut().select(Some(vec![1]));
    h.key_press_modifiers(egui::Modifiers::SHIFT, egui::Key::H);
    h.run();
    assert_hidden(&h, -1.5);
    assert_drawn(&h, 1.5);
    h.key_press(egui::Key::H);
    h.run();
    let v = h.state();
    assert!(!v.doc.roots[1].hidden && v.error.as_deref().is_some_and(|e| e.contains("nothing to draw")));
    h.key_press_modifiers(egui::Modifiers::ALT, egui::Key::H);
    h.run();
    assert!(h.state().doc.roots.iter().all(|r| !r.hidden), "Alt+H shows all");
    assert_drawn(&h, -1.5);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run();
    assert!(h.state().doc.roots[0].hidden && !h.state().doc.roots[1].hidden, "undo returns to the solo");
    assert_hidden(&h, -1.5);
}

/// Delete removes the selection; the blend it sat in becomes the other operand.
#[test]
fn delete_removes_the_selection() {
    let Some(mut h) = viewer(two_spheres()) else { return };
    h.state_mut().select(Some(vec![0]));
    h.key_press(egui::Key::Delete);
    h.run();
    assert_eq!((h.state().doc.roots.len(), h.state().selected.clone()), (1, None));
    assert_hidden(&h, -1.5);
    assert_drawn(&h, 1.5);
}

/// A blend with one operand hidden is the other, in the blend's frame, through nested
/// blends: the compiled field is the one shown sphere's closed form where the composed
/// transforms put it, its node picks as its own path, and the file still holds all five.
#[test]
fn a_blend_with_an_operand_hidden_is_the_other_operand_in_place() {
    let sphere = |radius, at: Vec3, hidden| Item {
        transform: Transform::from_translation(at),
        hidden,
        ..Item::primitive(format!("sphere {radius}"), Primitive::Sphere { radius }, 0)
    };
    let blend = |a, b, transform| Item {
        name: "union".into(),
        transform,
        kind: ItemKind::Blend { blend: Blend::union(), a: Box::new(a), b: Box::new(b) },
        hidden: false,
    };
    // Inner blend: turned a quarter about z and moved 1 along x; outer: raised 2.
    let turn = Transform {
        rotation: glam::Quat::from_rotation_z(std::f32::consts::FRAC_PI_2),
        ..Transform::from_translation(Vec3::X)
    };
    let inner = blend(sphere(0.5, Vec3::X, false), sphere(0.7, Vec3::ZERO, true), turn);
    let outer = blend(inner, sphere(0.9, Vec3::ZERO, true), Transform::from_translation(Vec3::Y * 2.0));
    let file = SceneFile::load(two_spheres()).expect("the scene");
    let doc = document::Document { roots: vec![outer], ..document::Document::from_file(&file).expect("the document") };
    let compiled = doc.compile().expect("compiles");
    // (1, 0, 0) turned a quarter is (0, 1, 0); moved by (1, 0, 0) and raised by 2: (1, 3, 0).
    let centre = glam::DVec3::new(1.0, 3.0, 0.0);
    for p in [centre, centre + glam::DVec3::new(0.0, 2.0, 0.0), glam::DVec3::new(-1.0, 0.5, 2.0)] {
        let d: f64 = sdfmarch::cpu::distance(&compiled.tape, p);
        let exact = (p - centre).length() - 0.5;
        assert!((d - exact).abs() < 1e-6, "at {p}: {d}, not {exact}");
    }
    assert_eq!(compiled.paths, vec![vec![0, 0, 0]], "the one node is the shown sphere's");
    assert_eq!(doc.to_file().expect("the file").0.scene.nodes().len(), 5, "the file holds every item");
}
