//! The viewer's outline: the tree of blends and modifiers, its drag and drop, the palette
//! that adds primitives, and each item's menu of structural edits.

use eframe::egui;
use sdfmarch::scene::{Blend, BlendOp, ModifierKind, PrimitiveKind};

use super::app::Viewer;
use super::document::{Document, Item, Path};

impl Viewer {
    pub(crate) fn outline(&mut self, ui: &mut egui::Ui) {
        ui.heading("Scene");
        ui.horizontal(|ui| {
            ui.menu_button("+ Add", |ui| {
                for &kind in PrimitiveKind::ALL {
                    if ui.button(kind.name()).clicked() {
                        self.add_root(kind);
                        ui.close();
                    }
                }
            });
            ui.label(format!("{} roots", self.doc.roots.len()));
        });
        egui::ScrollArea::vertical().show(ui, |ui| {
            for i in 0..self.doc.roots.len() {
                self.outline_item(ui, vec![i]);
            }
        });
    }

    pub(crate) fn outline_item(&mut self, ui: &mut egui::Ui, path: Path) {
        let Some(item) = self.doc.get(&path) else { return };
        let children = item.children();
        // A hidden item, or one under a hidden blend, is named dimmed and in italics.
        let name = match self.doc.is_shown(&path) {
            true => egui::RichText::new(&item.name),
            false => egui::RichText::new(&item.name).weak().italics(),
        };
        let selected = self.selected.as_ref() == Some(&path);
        let response = if children > 0 {
            let id = ui.make_persistent_id(("outline", &path));
            let (_, header, _) = egui::collapsing_header::CollapsingState::load_with_default_open(ui.ctx(), id, true)
                .show_header(ui, |ui| ui.selectable_label(selected, name.clone()))
                .body(|ui| {
                    for side in 0..children {
                        let mut child = path.clone();
                        child.push(side);
                        self.outline_item(ui, child);
                    }
                });
            header.inner
        } else {
            ui.selectable_label(selected, name)
        };
        if response.clicked() {
            self.select(Some(path.clone()));
        }
        // Drag a node onto another to move it into a union with it.
        let response = response.interact(egui::Sense::drag());
        response.dnd_set_drag_payload(path.clone());
        if response.dnd_hover_payload::<Path>().is_some_and(|from| !path.starts_with(&from)) {
            let stroke = ui.visuals().selection.stroke;
            ui.painter().rect_stroke(response.rect, 2.0, stroke, egui::StrokeKind::Inside);
        }
        if let Some(from) = response.dnd_release_payload::<Path>() {
            let mut new = None;
            if self.edit(|doc| new = doc.move_onto(&from, &path, Blend::union())) {
                self.selected = new.map(|at| [at, vec![1]].concat());
            }
        }
        response.context_menu(|ui| self.item_menu(ui, &path));
    }

    /// Adds a primitive of `kind` as a root of its own, at the origin with its example
    /// parameters, and selects it.
    pub fn add_root(&mut self, kind: PrimitiveKind) {
        let item = Item::primitive(self.doc.new_name(kind.name()), kind.example(), 0);
        if self.edit(|doc| doc.roots.push(item)) {
            self.selected = Some(vec![self.doc.roots.len() - 1]);
        }
    }

    /// Blends the item at `path` by `op` with a new primitive of `kind` (its example),
    /// and selects the blend.
    pub fn blend_with(&mut self, path: &[usize], op: BlendOp, kind: PrimitiveKind) {
        let other = Item::primitive(self.doc.new_name(kind.name()), kind.example(), 0);
        let blend = Blend::new(op, if op.is_smooth() { 0.1 } else { 0.0 });
        if self.edit(|doc| {
            doc.wrap(path, blend, other);
        }) {
            self.selected = Some(path.to_vec());
        }
    }

    /// Puts a modifier of `kind`, sized to the item (`Document::modify_sized`), over the
    /// item at `path`, and selects it.
    pub fn modify_with(&mut self, path: &[usize], kind: ModifierKind) {
        if self.edit(|doc| {
            doc.modify_sized(path, kind);
        }) {
            self.selected = Some(path.to_vec());
        }
    }

    /// The structural edits of the item at `path`.
    pub(crate) fn item_menu(&mut self, ui: &mut egui::Ui, path: &[usize]) {
        ui.menu_button("Blend with a new", |ui| {
            for &op in BlendOp::ALL {
                ui.menu_button(op.name(), |ui| {
                    for &kind in PrimitiveKind::ALL {
                        if ui.button(kind.name()).clicked() {
                            self.blend_with(path, op, kind);
                            ui.close();
                        }
                    }
                });
            }
        });
        ui.menu_button("Modify with", |ui| {
            for &kind in ModifierKind::ALL {
                if ui.button(kind.name()).clicked() {
                    self.modify_with(path, kind);
                    ui.close();
                }
            }
        });
        if path.len() > 1 && ui.button("Make root").clicked() {
            let mut new = None;
            if self.edit(|doc| new = doc.make_root(path)) {
                self.selected = new;
            }
            ui.close();
        }
        if path.len() == 1 && self.doc.roots.len() > 1 {
            let names: Vec<String> = self.doc.roots.iter().map(|r| r.name.clone()).collect();
            let mut chosen = None;
            ui.menu_button("Union into root", |ui| {
                for (onto, name) in names.iter().enumerate() {
                    if onto != path[0] && ui.button(name).clicked() {
                        chosen = Some(onto);
                        ui.close();
                    }
                }
            });
            if let Some(onto) = chosen {
                let mut new = None;
                if self.edit(|doc| new = doc.combine_roots(path[0], onto, Blend::union())) {
                    self.selected = new;
                }
            }
        }
        if ui.add(egui::Button::new("Duplicate").shortcut_text("Shift+D")).clicked() {
            self.duplicate(path);
            ui.close();
        }
        let hidden = self.doc.get(path).is_some_and(|item| item.hidden);
        if ui.add(egui::Button::new(if hidden { "Show" } else { "Hide" }).shortcut_text("H")).clicked() {
            self.toggle_hidden(path);
            ui.close();
        }
        if ui.add(egui::Button::new("Hide others").shortcut_text("Shift+H")).clicked() {
            self.hide_others(path);
            ui.close();
        }
        if ui.add(egui::Button::new("Delete").shortcut_text("Del")).clicked() {
            self.delete(path);
            ui.close();
        }
    }

    /// Removes the item at `path`, its subtree with it; a blend that loses an operand
    /// becomes the other (`Document::take`).
    pub fn delete(&mut self, path: &[usize]) {
        if self.edit(|doc| {
            doc.take(path);
        }) {
            self.selected = None;
        }
    }

    /// Hides the item at `path`, or shows it if hidden: an edit, which undo steps back.
    /// Hiding what would leave nothing to draw is refused, and says so.
    pub fn toggle_hidden(&mut self, path: &[usize]) {
        let mut doc = self.doc.clone();
        let Some(item) = doc.get_mut(path) else { return };
        item.hidden ^= true;
        if !doc.draws_anything() {
            self.error = Some("hiding it would leave nothing to draw (Alt+H shows all)".into());
            return;
        }
        self.edit(|d| *d = doc);
    }

    /// Hides every item but the one at `path` (solo).
    pub fn hide_others(&mut self, path: &[usize]) {
        self.edit(|doc| doc.hide_others(path));
    }

    /// Shows every hidden item.
    pub fn show_all(&mut self) {
        self.edit(Document::show_all);
    }

    /// Copies the item at `path`, its subtree and all, as a new root where it stands in
    /// the world, and selects the copy, for the gizmo to move.
    pub fn duplicate(&mut self, path: &[usize]) {
        let Some(item) = self.doc.get(path) else { return };
        let mut copy = item.clone();
        copy.transform = self.doc.parent_frame(path) * item.transform;
        copy.name = self.doc.new_name(&format!("{} copy", item.name.split(" #").next().unwrap_or("node")));
        if self.edit(|doc| doc.roots.push(copy)) {
            self.selected = Some(vec![self.doc.roots.len() - 1]);
        }
    }
}
