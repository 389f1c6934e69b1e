//! The move gizmo: its handles where the camera's projection puts the selection, taken
//! by a press near one, and drags that move the selection along its axis by the world
//! distance the pointer covers, snapped with Ctrl, one undo step each.

use super::*;

/// Presses the primary button at `from`, moves it by `by` in six steps and releases it,
/// with `modifiers` held throughout.
fn drag(h: &mut Harness<'_, Viewer>, from: egui::Pos2, by: egui::Vec2, modifiers: egui::Modifiers) {
    let button =
        |pos, pressed| egui::Event::PointerButton { pos, button: egui::PointerButton::Primary, pressed, modifiers };
    h.event(egui::Event::ModifiersChanged(modifiers));
    h.event(egui::Event::PointerMoved(from));
    h.run();
    h.event(button(from, true));
    h.run();
    for k in 1..=6 {
        h.event(egui::Event::PointerMoved(from + by * (k as f32 / 6.0)));
        h.run();
    }
    h.event(button(from + by, false));
    h.event(egui::Event::ModifiersChanged(egui::Modifiers::NONE));
    h.run();
}

/// With the right sphere of two selected (at x = 1.5, eight units in front of a 40°
/// pinhole, widened to the panel: `tests/viewer/pictures.rs`), its handles start where the projection puts its centre, and the x and y
/// handles run `HANDLE` points right and up from there, at that depth; a press near one
/// takes it and nowhere else does. A drag of the x handle 50 points to the right moves
/// the sphere 50 points' worth of world along x (`2 * 8 * tan(fov / 2) / height` a point); one
/// of the y handle 33 points up with Ctrl held moves it that far along y in steps of
/// `SNAP`; each is one undo step.
#[test]
fn the_gizmo_moves_the_selection_along_the_axis_dragged() {
    let Some(mut h) = viewer(two_spheres()) else { return };
    h.state_mut().select(Some(vec![1]));
    h.run();
    let rect = h.state().viewport_rect;
    let (w, ht) = (rect.width(), rect.height());
    // The 40° pinhole framed for the file's image, widened to show its width in a
    // narrower panel.
    let image = RenderSettings::default();
    let half = 20f32.to_radians().tan() * (image.width as f32 / image.height as f32 / (w / ht)).max(1.0);
    let at = rect.min + egui::vec2((0.5 + 1.5 / (8.0 * half * w / ht) * 0.5) * w, 0.5 * ht);
    let (_, shown, tips) = h.state().handles(rect).expect("the selection's handles");
    assert!((shown - at).length() < 0.01, "{shown:?} against {at:?}");
    assert!((tips[0] - (at + egui::vec2(gizmo::HANDLE, 0.0))).length() < 0.01, "x: {:?}", tips[0]);
    assert!((tips[1] - (at - egui::vec2(0.0, gizmo::HANDLE))).length() < 0.01, "y: {:?}", tips[1]);
    let v = h.state();
    let near = [(egui::vec2(60.0, 3.0), Some(0)), (egui::vec2(3.0, -60.0), Some(1)), (egui::vec2(40.0, 40.0), None)];
    for (offset, axis) in near {
        assert_eq!(v.handle_at(rect, at + offset), axis, "at {offset:?} from the centre");
    }
    let per_point = 2.0 * 8.0 * half / ht;
    let translation = |h: &Harness<'_, Viewer>| h.state().doc.roots[1].transform.translation;
    drag(&mut h, at + egui::vec2(60.0, 0.0), egui::vec2(50.0, 0.0), egui::Modifiers::NONE);
    let moved = translation(&h);
    assert!((moved.x - (1.5 + 50.0 * per_point)).abs() < 1e-4 && moved.y == 0.0 && moved.z == 0.0, "{moved}");
    let at = at + egui::vec2(50.0, 0.0);
    drag(&mut h, at + egui::vec2(0.0, -60.0), egui::vec2(0.0, -33.0), egui::Modifiers::COMMAND);
    let snapped = (33.0 * per_point / gizmo::SNAP).round() * gizmo::SNAP;
    assert!((translation(&h).y - snapped).abs() < 1e-5, "{} against {snapped}", translation(&h));
    h.state_mut().undo();
    assert_eq!(translation(&h), moved, "one undo step for the y drag");
    h.state_mut().undo();
    assert_eq!(translation(&h), Vec3::new(1.5, 0.0, 0.0), "one for the x drag");
}

/// E makes a drag on a handle a turn about its axis, as a dial: a radian for each
/// handle's length the pointer covers across the handle (a drag of 40 points to the right
/// of the upward y handle, 80 points long, turns half a radian about +y), in 15° steps
/// with Ctrl held. L puts the handles on the node's own axes: turned a quarter turn about
/// z, its x handle runs up the screen. R makes a drag a scale, by the distance along the
/// handle over its length (40 points along the x handle: 1.5 times).
#[test]
fn the_gizmo_turns_and_scales_on_world_or_local_axes() {
    let Some(mut h) = viewer(two_spheres()) else { return };
    h.state_mut().select(Some(vec![1]));
    h.run();
    let rect = h.state().viewport_rect;
    let (_, at, _) = h.state().handles(rect).expect("the selection's handles");
    let transform = |h: &Harness<'_, Viewer>| h.state().doc.roots[1].transform;
    h.key_press(egui::Key::E);
    h.run();
    assert_eq!(h.state().tool, gizmo::Tool::Rotate);
    drag(&mut h, at + egui::vec2(0.0, -60.0), egui::vec2(40.0, 0.0), egui::Modifiers::NONE);
    let turned = transform(&h).rotation;
    assert!(turned.angle_between(glam::Quat::from_rotation_y(0.5)) < 1e-4, "{turned}");
    h.state_mut().undo();
    drag(&mut h, at + egui::vec2(0.0, -60.0), egui::vec2(40.0, 0.0), egui::Modifiers::COMMAND);
    let snapped = transform(&h).rotation;
    assert!(snapped.angle_between(glam::Quat::from_rotation_y(30f32.to_radians())) < 1e-4, "{snapped}");
    h.state_mut().undo();
    let quarter = glam::Quat::from_rotation_z(std::f32::consts::FRAC_PI_2);
    h.state_mut().edit(|doc| doc.roots[1].transform.rotation = quarter);
    h.key_press(egui::Key::L);
    h.run();
    let (_, at, tips) = h.state().handles(rect).expect("the local handles");
    assert!((tips[0] - (at - egui::vec2(0.0, gizmo::HANDLE))).length() < 0.01, "the local x handle: {:?}", tips[0]);
    h.key_press(egui::Key::L);
    h.key_press(egui::Key::R);
    h.run();
    assert!(!h.state().local_axes && h.state().tool == gizmo::Tool::Scale);
    drag(&mut h, at + egui::vec2(60.0, 0.0), egui::vec2(40.0, 0.0), egui::Modifiers::NONE);
    assert!((transform(&h).scale - 1.5).abs() < 1e-5, "{}", transform(&h).scale);
}
