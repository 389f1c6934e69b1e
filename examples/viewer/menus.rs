//! The viewer's menu bar (File, Edit, View) and its keyboard shortcuts, with the sides
//! to look from and the view modes the menus offer.

use std::path::PathBuf;

use eframe::egui;

use super::app::{NO_DIALOG, SHIPPED, Viewer, shipped};
use super::colormap::Quantity;
use super::gizmo::Tool;
use super::orbit::{MAX_PITCH, Orbit};
use super::viewport::ViewMode;

impl Viewer {
    /// Keyboard shortcuts.
    pub(crate) fn shortcuts(&mut self, ctx: &egui::Context) {
        // Keys typed into a text or number field are the field's.
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let (redo, undo, frame_sel, frame_all, ortho, side) = ctx.input_mut(|i| {
            let (cmd, none) = (egui::Modifiers::COMMAND, egui::Modifiers::NONE);
            // Redo first: the plain shortcut also matches with Shift held.
            (
                i.consume_key(cmd | egui::Modifiers::SHIFT, egui::Key::Z) || i.consume_key(cmd, egui::Key::Y),
                i.consume_key(cmd, egui::Key::Z),
                i.consume_key(none, egui::Key::F),
                i.consume_key(none, egui::Key::Home),
                i.consume_key(none, egui::Key::Num5),
                SIDES.iter().find(|(_, key)| i.consume_key(none, *key)).map(|(side, _)| *side),
            )
        });
        let (tool, local, duplicate) = ctx.input_mut(|i| {
            let none = egui::Modifiers::NONE;
            let tool = Tool::ALL.iter().find(|(_, _, key)| i.consume_key(none, *key)).map(|(tool, _, _)| *tool);
            (tool, i.consume_key(none, egui::Key::L), i.consume_key(egui::Modifiers::SHIFT, egui::Key::D))
        });
        // Shift+H and Alt+H first: the plain key also matches with them held.
        let (others, show_all, hide, delete) = ctx.input_mut(|i| {
            let none = egui::Modifiers::NONE;
            (
                i.consume_key(egui::Modifiers::SHIFT, egui::Key::H),
                i.consume_key(egui::Modifiers::ALT, egui::Key::H),
                i.consume_key(none, egui::Key::H),
                i.consume_key(none, egui::Key::Delete) || i.consume_key(none, egui::Key::X),
            )
        });
        self.grid ^= ctx.input_mut(|i| i.consume_key(egui::Modifiers::NONE, egui::Key::G));
        if show_all {
            self.show_all();
        }
        if let Some(path) = self.selected.clone() {
            match (duplicate, others, hide, delete) {
                (true, ..) => self.duplicate(&path),
                (_, true, ..) => self.hide_others(&path),
                (_, _, true, _) => self.toggle_hidden(&path),
                (.., true) => self.delete(&path),
                _ => {}
            }
        }
        if let Some(tool) = tool {
            self.tool = tool;
        }
        self.local_axes ^= local;
        if ortho {
            self.orbit.orthographic ^= true;
            self.changed();
        }
        if let Some(side) = side {
            self.look_from(side);
        }
        if redo {
            self.redo();
        } else if undo {
            self.undo();
        }
        if frame_sel {
            self.frame_selected();
        }
        if frame_all {
            self.frame_all();
        }
    }

    pub(crate) fn menu(&mut self, ui: &mut egui::Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                if ui.button("New").clicked() {
                    ui.close();
                    self.new_document();
                }
                ui.horizontal(|ui| {
                    if ui.button("Open…").clicked() {
                        ui.close();
                        match self.dialog().pick_file() {
                            Some(path) => self.open(&path),
                            None => self.status = NO_DIALOG.into(),
                        }
                    }
                    if ui.button("Save as…").clicked() {
                        ui.close();
                        match self.dialog().save_file() {
                            Some(path) => self.save(&path),
                            None => self.status = NO_DIALOG.into(),
                        }
                    }
                });
                ui.horizontal(|ui| {
                    let label = ui.label("Path").id;
                    ui.text_edit_singleline(&mut self.path_field).labelled_by(label);
                });
                ui.horizontal(|ui| {
                    if ui.button("Open").clicked() {
                        let path = PathBuf::from(&self.path_field);
                        self.open(&path);
                    }
                    if ui.button("Save").clicked() {
                        let path = PathBuf::from(&self.path_field);
                        self.save(&path);
                    }
                });
                ui.menu_button("Shipped scenes", |ui| {
                    for name in SHIPPED {
                        if ui.button(*name).clicked() {
                            self.open(&shipped(name));
                        }
                    }
                });
                ui.menu_button("Recent", |ui| {
                    for path in self.recent.clone() {
                        if ui.button(path.display().to_string()).clicked() {
                            self.open(&path);
                        }
                    }
                });
                ui.separator();
                ui.horizontal(|ui| {
                    let label = ui.label("Screenshot").id;
                    ui.text_edit_singleline(&mut self.screenshot_field).labelled_by(label);
                    if ui.button("Save PNG").clicked() {
                        self.screenshot();
                    }
                });
            });
            ui.menu_button("Edit", |ui| {
                let (undo, redo) = (shortcut("Undo", "Ctrl+Z"), shortcut("Redo", "Ctrl+Shift+Z"));
                if ui.add_enabled(self.history.can_undo(), undo).clicked() {
                    self.undo();
                }
                if ui.add_enabled(self.history.can_redo(), redo).clicked() {
                    self.redo();
                }
                ui.separator();
                if let Some(path) = self.selected.clone() {
                    self.item_menu(ui, &path);
                } else {
                    ui.weak("Select a node to edit it");
                }
                if ui.add(shortcut("Show all", "Alt+H")).clicked() {
                    self.show_all();
                }
            });
            ui.menu_button("View", |ui| {
                for (mode, name) in MODES {
                    if ui.radio(self.mode == *mode, *name).clicked() {
                        self.set_mode(*mode);
                    }
                }
                if ui.checkbox(&mut self.tile_overlay, "Tile-list overlay").changed() {
                    self.changed();
                }
                let mut cpu = self.viewport.on_cpu_path();
                let hint = "Render with the CPU path (f32, every core) on a thread of its own, into the same \
                            textures: faster than a software adapter such as lavapipe";
                if ui.checkbox(&mut cpu, "Render on the CPU path").on_hover_text(hint).changed() {
                    self.set_cpu_path(cpu);
                }
                ui.separator();
                if ui.checkbox(&mut self.orbit.orthographic, "Orthographic (5)").changed() {
                    self.changed();
                }
                for (side, key) in SIDES {
                    if ui.add(shortcut(side.name(), key.name())).clicked() {
                        self.look_from(*side);
                    }
                }
                ui.separator();
                for (tool, name, key) in Tool::ALL {
                    let label = format!("{name} ({})", key.name());
                    if ui.radio(self.tool == tool, label).clicked() {
                        self.tool = tool;
                    }
                }
                ui.checkbox(&mut self.local_axes, "Local axes (L)");
                ui.checkbox(&mut self.grid, "Grid and axes (G)");
                ui.separator();
                if ui.add(shortcut("Frame all", "Home")).clicked() {
                    self.frame_all();
                }
                if ui.add(shortcut("Frame selected", "F")).clicked() {
                    self.frame_selected();
                }
                if ui.button("Reset camera").clicked() {
                    self.orbit =
                        Orbit { panel: self.orbit.panel, ..Orbit::of_file(&self.doc.camera, &self.doc.settings) };
                    self.changed();
                }
            });
            let name =
                self.file.as_ref().and_then(|p| p.file_name()).map_or("untitled".into(), |n| n.to_string_lossy());
            ui.label(format!("{name}{}", if self.unsaved() { " *" } else { "" }));
        });
    }
}

/// A button labelled `text`, with its keyboard shortcut shown beside it.
fn shortcut(text: &str, keys: &str) -> egui::Button<'static> {
    egui::Button::new(text.to_string()).shortcut_text(keys.to_string())
}

/// A side to look from, along an axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Side {
    /// From +z, looking towards -z.
    Front,
    /// From +x.
    Right,
    /// From above: as steep as the orbit goes, short of the pole where its basis turns
    /// over (88.8 degrees).
    Top,
}

impl Side {
    pub(crate) fn name(self) -> &'static str {
        match self {
            Side::Front => "Front",
            Side::Right => "Right",
            Side::Top => "Top",
        }
    }

    /// The orbit's yaw and pitch from this side.
    pub(crate) fn angles(self) -> (f32, f32) {
        match self {
            Side::Front => (0.0, 0.0),
            Side::Right => (std::f32::consts::FRAC_PI_2, 0.0),
            Side::Top => (0.0, MAX_PITCH),
        }
    }
}

/// The sides, and their keys (a numeric keypad's, as in Blender).
const SIDES: &[(Side, egui::Key)] =
    &[(Side::Front, egui::Key::Num1), (Side::Right, egui::Key::Num3), (Side::Top, egui::Key::Num7)];

/// The view modes, with their menu names.
const MODES: &[(ViewMode, &str)] = &[
    (ViewMode::Shaded, "Shaded"),
    (ViewMode::Mapped(Quantity::Normals), "Normals"),
    (ViewMode::Mapped(Quantity::Depth), "Depth"),
    (ViewMode::Mapped(Quantity::Materials), "Material id"),
    (ViewMode::Mapped(Quantity::Steps), "Steps heatmap"),
    (ViewMode::Mapped(Quantity::Evaluations), "Node evaluations heatmap"),
];
