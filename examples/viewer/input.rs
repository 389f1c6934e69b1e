//! The viewer's viewport: its input (orbit, pan, zoom, pick, the gizmo's drags), which
//! picture it draws and when, the selection's outline and gizmo, and the tile-list
//! overlay.

use eframe::egui;
use sdfmarch::compile::{TILE_SIZE, TileLists};

use super::app::{SETTLE, Viewer};
use super::colormap::ramp;
use super::viewport::scaled;

impl Viewer {
    pub(crate) fn viewport_ui(&mut self, ui: &mut egui::Ui) {
        if let Err(e) = self.viewport.poll(&mut self.renderer) {
            self.error = Some(e.to_string());
        }
        let ppp = ui.pixels_per_point();
        let rect = ui.available_rect_before_wrap();
        self.viewport_rect = rect;
        let full = [(rect.width() * ppp).round().max(1.0) as u32, (rect.height() * ppp).round().max(1.0) as u32];
        let response = ui.allocate_rect(rect, egui::Sense::click_and_drag());
        // The file's camera was framed for its image: the panel shows its whole width.
        let panel = rect.width() / rect.height().max(1.0);
        if (panel - self.orbit.panel).abs() > 1e-4 {
            self.orbit.panel = panel;
            self.changed();
        }
        let (scroll, zoom, shift, snap) =
            ui.input(|i| (i.smooth_scroll_delta.y, i.zoom_delta(), i.modifiers.shift, i.modifiers.command));
        // A drag that starts on a handle of the gizmo moves the selection; any other turns
        // or pans the view.
        if response.drag_started_by(egui::PointerButton::Primary)
            && let Some(origin) = ui.input(|i| i.pointer.press_origin())
        {
            self.grab(rect, origin);
        }
        if response.drag_stopped() {
            self.dragging = None;
        }
        if response.dragged() && self.dragging.is_some() {
            if let Some(pos) = response.interact_pointer_pos() {
                self.drag_to(rect, pos, snap);
            }
        } else if response.dragged() {
            let d = response.drag_delta();
            let pan = response.dragged_by(egui::PointerButton::Secondary)
                || response.dragged_by(egui::PointerButton::Middle)
                || shift;
            if pan {
                self.orbit.pan(d.x, d.y, rect.height());
            } else {
                self.orbit.rotate(d.x, d.y, rect.width());
            }
            self.changed();
        }
        if response.hovered() && (scroll != 0.0 || zoom != 1.0) {
            self.orbit.zoom(zoom * (scroll * 0.002).exp());
            self.changed();
        }
        if response.clicked()
            && let Some(pos) = response.interact_pointer_pos()
        {
            let at = (pos - rect.min) / rect.size();
            self.pick(at, full);
        }
        let moving = self.now - self.last_change < SETTLE;
        let scale = self.viewport.budget_scale(full);
        let size = scaled(full, scale);
        let camera = self.orbit.camera();
        let range = self.view_range();
        let (mode, lighting, settings) = (self.mode, self.doc.lighting.clone(), self.doc.settings);
        let view = (mode, range.0, range.1);
        // The GPU path draws once the view's pipeline, built ahead off this thread, is in;
        // where that build failed, the frame's own build says why.
        let ready = self.viewport.prepare(&mut self.renderer, &lighting, &settings, mode).unwrap_or_else(|e| {
            self.error = Some(e.to_string());
            true
        });
        let tiled = full.map(|n| n.div_ceil(TILE_SIZE));
        if self.dirty || self.tiles.as_ref().is_some_and(|t| [t.tiles_x, t.tiles_y] != tiled) {
            let lists = self.tile_overlay.then(|| {
                let (cone, flat) = camera.pixel_footprint(full[1]);
                let eps = settings.epsilon as f64;
                let tolerance = (cone * eps, flat * eps);
                TileLists::build(
                    &self.compiled.tape,
                    &camera,
                    full[0],
                    full[1],
                    tolerance,
                    settings.max_distance as f64,
                )
            });
            self.tiles = match lists.transpose() {
                Ok(lists) => lists,
                Err(e) => {
                    self.status = format!("no tile overlay: {e}");
                    None
                }
            };
        }
        // A moving view renders at the budget's scale (once no submission is in flight); a
        // still one refines, a band at a time, the picture of the last change.
        let drawn = if !ready {
            None
        } else if moving && (self.dirty || size != self.viewport.size) {
            let tape = &self.compiled.tape;
            Some(self.viewport.render(&mut self.renderer, tape, full, scale, &camera, &lighting, &settings, view))
        } else if !moving && (self.dirty || !self.viewport.is_refined() || self.viewport.size != full) {
            if self.dirty {
                self.viewport.restart();
            }
            let tape = &self.compiled.tape;
            Some(
                self.viewport
                    .refine(&mut self.renderer, tape, full, &camera, &lighting, &settings, view)
                    .map(|()| true),
            )
        } else {
            None
        };
        match drawn {
            Some(Ok(taken)) => self.dirty &= !taken,
            Some(Err(e)) => (self.dirty, self.error) = (false, Some(e.to_string())),
            None => {}
        }
        if self.viewport.busy() || !ready {
            // The CPU path's bands come in on its own thread, the GPU's submission on the
            // device's.
            ui.ctx().request_repaint_after_secs(0.01);
        } else if moving {
            ui.ctx().request_repaint_after_secs(SETTLE as f32);
        } else if !self.viewport.is_refined() && self.error.is_none() {
            ui.ctx().request_repaint();
        }
        let uv = egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0));
        if let Some(id) = self.viewport.texture(self.mode) {
            ui.painter().image(id, rect, uv, egui::Color32::WHITE);
        }
        // The refined rows so far, over the moving view's picture.
        if let Some((id, done)) = self.viewport.partial(self.mode) {
            let top = egui::Rect::from_min_size(rect.min, egui::vec2(rect.width(), rect.height() * done));
            let uv = egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, done));
            ui.painter().image(id, top, uv, egui::Color32::WHITE);
        }
        if let Some(id) = self.grid_overlay(ui.ctx()) {
            ui.painter().image(id, rect, uv, egui::Color32::WHITE);
        }
        if let Some(id) = self.selection_outline(ui.ctx()) {
            ui.painter().image(id, rect, uv, egui::Color32::WHITE);
        }
        if !ready && self.error.is_none() {
            let font = egui::FontId::proportional(15.0);
            let text = "building the GPU kernel for this view…";
            ui.painter().text(rect.center(), egui::Align2::CENTER_CENTER, text, font, egui::Color32::WHITE);
        }
        self.draw_handles(ui.painter(), rect, response.hover_pos());
        if let Some(tiles) = &self.tiles {
            draw_tiles(ui, &response, tiles, rect, full);
        }
    }
}

/// The tile-list overlay: each tile of `TILE_SIZE` pixels tinted by how many objects its
/// list holds, on the ramp from none to the most any tile lists (empty tiles are left
/// clear), and the hovered tile's count beside the pointer.
fn draw_tiles(ui: &egui::Ui, response: &egui::Response, tiles: &TileLists, rect: egui::Rect, full: [u32; 2]) {
    let most = tiles.ranges.iter().map(|r| r[1]).max().unwrap_or(0).max(1);
    let per_pixel = rect.size() / egui::vec2(full[0] as f32, full[1] as f32);
    let tile = |i: u32, j: u32| {
        let min = rect.min + egui::vec2(i as f32, j as f32) * TILE_SIZE as f32 * per_pixel;
        egui::Rect::from_min_size(min, TILE_SIZE as f32 * per_pixel).intersect(rect)
    };
    let painter = ui.painter_at(rect);
    let line = egui::Stroke::new(0.5, egui::Color32::from_white_alpha(40));
    for j in 0..tiles.tiles_y {
        for i in 0..tiles.tiles_x {
            let n = tiles.list(i * TILE_SIZE, j * TILE_SIZE).len() as u32;
            if n > 0 {
                painter.rect_filled(tile(i, j), 0.0, ramp(n as f32 / most as f32).gamma_multiply(0.45));
            }
            painter.rect_stroke(tile(i, j), 0.0, line, egui::StrokeKind::Inside);
        }
    }
    if let Some(pos) = response.hover_pos() {
        let at = (pos - rect.min) / per_pixel;
        let (x, y) = (at.x as u32, at.y as u32);
        if x < full[0] && y < full[1] {
            let (i, j) = (x / TILE_SIZE, y / TILE_SIZE);
            let text = format!("tile ({i}, {j}): {} objects", tiles.list(x, y).len());
            let font = egui::FontId::proportional(13.0);
            painter.text(pos + egui::vec2(14.0, 14.0), egui::Align2::LEFT_TOP, text, font, egui::Color32::WHITE);
        }
    }
}
