//! The transform gizmo: three handles along the world axes (or the node's own, "local")
//! at the selected node's origin, drawn with egui's painter from the camera's
//! projection. A drag on one, as one undoable edit, moves the node along that axis by the
//! world distance the pointer covers along the handle's screen direction; or turns it
//! about the axis, a radian for each handle's length the pointer covers across the
//! handle, as a dial; or scales it by the distance along the handle over the handle's
//! length. Ctrl snaps each to its step ([`SNAP`]).

use eframe::egui;
use sdfmarch::glam::{Quat, Vec3};
use sdfmarch::scene::{Camera, Projection, Transform};

use super::app::Viewer;

/// A handle's length on the screen, in points.
pub const HANDLE: f32 = 80.0;
/// How near a handle the pointer must press to take it, in points.
const REACH: f32 = 8.0;
/// The steps that Ctrl snaps to: a move's in world units, a turn's in degrees, a
/// scale's factor.
pub const SNAP: f32 = 0.1;
pub const SNAP_DEGREES: f32 = 15.0;
pub const SNAP_SCALE: f32 = 0.1;

/// What a drag on a handle does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tool {
    Move,
    Rotate,
    Scale,
}

impl Tool {
    /// Every tool, its name and its key.
    pub const ALL: [(Tool, &'static str, egui::Key); 3] = [
        (Tool::Move, "Move", egui::Key::W),
        (Tool::Rotate, "Rotate", egui::Key::E),
        (Tool::Scale, "Scale", egui::Key::R),
    ];
}

/// The world axes and their colours.
const AXES: [(Vec3, egui::Color32); 3] = [
    (Vec3::X, egui::Color32::from_rgb(230, 70, 60)),
    (Vec3::Y, egui::Color32::from_rgb(90, 200, 80)),
    (Vec3::Z, egui::Color32::from_rgb(70, 120, 240)),
];

/// A drag under way on the handle of axis `axis` (0, 1 or 2), which began at `start` with
/// the node's transform `from` (in its parent's frame).
#[derive(Clone, Copy, Debug)]
pub struct Drag {
    pub axis: usize,
    pub start: egui::Pos2,
    pub from: Transform,
}

/// `p`'s depth along the view, and half the view's height at unit depth (perspective), or
/// at any depth with a depth of 1 (orthographic); `None` behind the eye.
fn depth_and_half(camera: &Camera, p: Vec3) -> Option<(f64, f64)> {
    let forward = camera.basis().forward;
    let (z, half) = match camera.projection {
        Projection::Perspective { fov_y_degrees } => {
            ((p - camera.eye).as_dvec3().dot(forward), ((fov_y_degrees as f64).to_radians() * 0.5).tan())
        }
        Projection::Orthographic { height } => (1.0, height as f64 * 0.5),
        _ => return None,
    };
    (z > 1e-9).then_some((z, half))
}

/// Where world point `p` falls in `rect`, the viewport, for `camera`; `None` behind the
/// eye.
pub fn project(camera: &Camera, rect: egui::Rect, p: Vec3) -> Option<egui::Pos2> {
    let (z, half) = depth_and_half(camera, p)?;
    let (b, v) = (camera.basis(), (p - camera.eye).as_dvec3());
    let aspect = (rect.width() / rect.height().max(1.0)) as f64;
    let (x, y) = (v.dot(b.right) / (z * half * aspect), v.dot(b.up) / (z * half));
    Some(rect.min + egui::vec2(((x + 1.0) * 0.5) as f32 * rect.width(), ((1.0 - y) * 0.5) as f32 * rect.height()))
}

/// The world length that spans one point of `rect` at `p`'s depth.
pub fn world_per_point(camera: &Camera, rect: egui::Rect, p: Vec3) -> Option<f32> {
    let (z, half) = depth_and_half(camera, p)?;
    Some((2.0 * z * half / rect.height().max(1.0) as f64) as f32)
}

/// The distance from `p` to the segment from `a` to `b`.
fn to_segment(p: egui::Pos2, a: egui::Pos2, b: egui::Pos2) -> f32 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_sq().max(1e-6)).clamp(0.0, 1.0);
    (a + ab * t - p).length()
}

impl Viewer {
    /// The selected node's origin in the world, and where its handles start and end on
    /// the screen (`rect`, the viewport), where it is selected and in front of the eye.
    pub fn handles(&self, rect: egui::Rect) -> Option<(Vec3, egui::Pos2, [egui::Pos2; 3])> {
        let path = self.selected.as_ref()?;
        let item = self.doc.get(path)?;
        let origin = (self.doc.parent_frame(path) * item.transform).translation;
        let camera = self.orbit.camera();
        let at = project(&camera, rect, origin)?;
        let length = HANDLE * world_per_point(&camera, rect, origin)?;
        let tips = self.axes()?.map(|axis| project(&camera, rect, origin + axis * length));
        Some((origin, at, [tips[0]?, tips[1]?, tips[2]?]))
    }

    /// The handles' directions in the world: the world axes, or the selected node's own
    /// where the gizmo is local.
    fn axes(&self) -> Option<[Vec3; 3]> {
        let path = self.selected.as_ref()?;
        let turn = match self.local_axes {
            true => (self.doc.parent_frame(path) * self.doc.get(path)?.transform).rotation.normalize(),
            false => Quat::IDENTITY,
        };
        Some(AXES.map(|(axis, _)| turn * axis))
    }

    /// The axis of the handle within reach of `pos`, the nearest where several are.
    pub fn handle_at(&self, rect: egui::Rect, pos: egui::Pos2) -> Option<usize> {
        let (_, at, tips) = self.handles(rect)?;
        (0..3)
            .map(|k| (k, to_segment(pos, at, tips[k])))
            .filter(|(_, d)| *d <= REACH)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(k, _)| k)
    }

    /// Takes the handle under `pos`, if any, for a drag.
    pub fn grab(&mut self, rect: egui::Rect, pos: egui::Pos2) -> bool {
        let Some(axis) = self.handle_at(rect, pos) else { return false };
        let Some(item) = self.selected.as_ref().and_then(|p| self.doc.get(p)) else { return false };
        self.dragging = Some(Drag { axis, start: pos, from: item.transform });
        true
    }

    /// Moves, turns or scales the node of the drag under way (by [`Viewer::tool`]) as the
    /// pointer at `pos` says, from where the drag began, snapped where `snap`.
    pub fn drag_to(&mut self, rect: egui::Rect, pos: egui::Pos2, snap: bool) {
        let (Some(drag), Some((_, at, tips)), Some(axes)) = (self.dragging, self.handles(rect), self.axes()) else {
            return;
        };
        let Some(path) = self.selected.clone() else { return };
        let (screen, d) = (tips[drag.axis] - at, pos - drag.start);
        // The drag along the handle and across it, in handle lengths.
        let along = d.dot(screen) / screen.length_sq().max(1e-6);
        let across = (screen.x * d.y - screen.y * d.x) / (screen.length() * HANDLE).max(1e-6);
        let step = |x: f32, unit: f32| if snap { (x / unit).round() * unit } else { x };
        let parent = self.doc.parent_frame(&path);
        let axis = axes[drag.axis];
        let mut to = drag.from;
        match self.tool {
            Tool::Move => {
                let origin = (parent * drag.from).translation;
                let Some(per_point) = world_per_point(&self.orbit.camera(), rect, origin) else { return };
                let world = step(along * HANDLE * per_point, SNAP);
                // The world axis in the node's parent's frame.
                to.translation += parent.rotation.inverse() * axis * (world / parent.scale);
            }
            Tool::Rotate => {
                let angle = step(across.to_degrees(), SNAP_DEGREES).to_radians();
                let (p, turn) = (parent.rotation.normalize(), Quat::from_axis_angle(axis, angle));
                to.rotation = (p.inverse() * turn * p * drag.from.rotation.normalize()).normalize();
            }
            Tool::Scale => to.scale = drag.from.scale * step(1.0 + along, SNAP_SCALE).max(SNAP_SCALE),
        }
        self.edit(|doc| {
            if let Some(item) = doc.get_mut(&path) {
                item.transform = to;
            }
        });
    }

    /// Draws the handles of the selection, the one dragged or under the pointer brighter.
    pub fn draw_handles(&self, painter: &egui::Painter, rect: egui::Rect, hover: Option<egui::Pos2>) {
        let Some((_, at, tips)) = self.handles(rect) else { return };
        let lit = self.dragging.map(|d| d.axis).or_else(|| hover.and_then(|p| self.handle_at(rect, p)));
        for (k, (_, color)) in AXES.iter().enumerate() {
            let (width, color) = if lit == Some(k) { (4.0, egui::Color32::WHITE) } else { (2.5, *color) };
            painter.line_segment([at, tips[k]], egui::Stroke::new(width, color));
            painter.circle_filled(tips[k], width + 2.0, color);
        }
    }
}
