//! The viewer's state and its panels: the menus, the scene outline, the inspector, the
//! quality controls and the statistics around the viewport.

use std::path::{Path as FilePath, PathBuf};

use eframe::{egui, egui_wgpu};
use sdfmarch::compile::{TILE_SIZE, Tape, TileLists};
use sdfmarch::gpu::{KernelKind, Renderer};
use sdfmarch::scene::{Blend, BlendOp, Material, Primitive, PrimitiveKind, RenderSettings, SceneFile, SmoothKernel};

use super::colormap::{Quantity, legend, material_legend, normal_legend, ramp};
use super::document::{Compiled, Document, History, Item, ItemKind, Path, Snapshot, euler_degrees, from_euler_degrees};
use super::orbit::{MAX_PITCH, Orbit};
use super::viewport::{ViewMode, Viewport, scaled};

/// The scenes that ship with the crate, by name.
pub const SHIPPED: &[&str] = &["showcase", "primitives", "spheres-1024"];

/// The shipped scene `name`'s path.
pub fn shipped(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/scenes").join(format!("{name}.json"))
}

/// Where Save writes a file opened from `path`: the file itself, or for a shipped scene
/// (the tests' input) a copy of that name in the working directory.
fn save_path(path: &FilePath) -> String {
    let shipped_dir = shipped("showcase");
    match (path.parent(), path.file_name()) {
        (Some(parent), Some(name)) if Some(parent) == shipped_dir.parent() => name.to_string_lossy().into_owned(),
        _ => path.display().to_string(),
    }
}

/// What the status bar says when the file dialog returns no file: cancelled, or no dialog
/// on this system (Linux needs the XDG desktop portal).
const NO_DIALOG: &str = "no file chosen (without a file dialog, the path field opens and saves by name)";

/// How long after the last input the view counts as still moving, in seconds.
const SETTLE: f64 = 0.25;
/// The most recent files kept.
const RECENT: usize = 8;

/// The whole viewer.
pub struct Viewer {
    pub doc: Document,
    /// The document as last saved or opened, for the unsaved-changes marker.
    saved: Document,
    pub compiled: Compiled,
    history: History,
    /// Whether the current pointer gesture has recorded its undo step.
    in_gesture: bool,
    pub selected: Option<Path>,
    /// What the last click in the viewport hit.
    pub picked: Option<String>,
    pub orbit: Orbit,
    pub renderer: Renderer,
    pub viewport: Viewport,
    pub mode: ViewMode,
    /// Where the viewport was last drawn, in points.
    pub viewport_rect: egui::Rect,
    /// Whether the tile-list overlay is drawn, and the lists of the last full-resolution
    /// frame's view.
    pub tile_overlay: bool,
    pub tiles: Option<TileLists>,
    /// The false-colour views' ends, per quantity.
    steps_max: f32,
    evals_max: f32,
    kernel: KernelKind,
    /// The scene file's path, and the path field's text.
    pub file: Option<PathBuf>,
    pub path_field: String,
    pub screenshot_field: String,
    recent: Vec<PathBuf>,
    /// The last error, shown until the next success.
    pub error: Option<String>,
    pub status: String,
    /// Whether the picture is out of date, and when the view last changed (egui's clock,
    /// in seconds; `now` is this frame's).
    dirty: bool,
    last_change: f64,
    now: f64,
    /// The floor of the current view, once counted ([`FLOOR_WIDTH`]).
    pub floor: Option<f64>,
}

/// The width in pixels of the CPU frame whose steps the floor is averaged over: it prunes
/// each object's whole code at every step, so it is counted when asked, on a small frame.
const FLOOR_WIDTH: u32 = 64;

impl Viewer {
    /// The viewer on egui's device (eframe's own, in the app), with the scene file at
    /// `path` or the showcase; a file that does not load, compile or upload is reported,
    /// and the showcase shown.
    pub fn new(state: &egui_wgpu::RenderState, path: Option<PathBuf>) -> Result<Viewer, String> {
        let requested = path.unwrap_or_else(|| shipped("showcase"));
        let mut renderer = Renderer::new(&state.device, &state.queue).map_err(|e| e.to_string())?;
        let mut start = |path: &FilePath| -> Result<(Document, Compiled), String> {
            let doc = Document::from_file(&SceneFile::load(path).map_err(|e| e.to_string())?)?;
            let compiled = doc.compile().map_err(|e| e.to_string())?;
            renderer.upload(&compiled.tape).map_err(|e| e.to_string())?;
            Ok((doc, compiled))
        };
        let (path, (doc, compiled), error) = match start(&requested) {
            Ok(started) => (requested, started, None),
            Err(e) => {
                let showcase = shipped("showcase");
                let started = start(&showcase)?;
                (showcase, started, Some(format!("{}: {e}", requested.display())))
            }
        };
        // A software adapter draws on the CPU path, which is faster on the same cores.
        let mut viewport = Viewport::new(state);
        viewport.set_cpu_path(renderer.is_software());
        Ok(Viewer {
            orbit: Orbit::from_camera(&doc.camera),
            saved: doc.clone(),
            doc,
            compiled,
            history: History::default(),
            in_gesture: false,
            selected: None,
            picked: None,
            renderer,
            viewport,
            mode: ViewMode::Shaded,
            viewport_rect: egui::Rect::NOTHING,
            tile_overlay: false,
            tiles: None,
            steps_max: 64.0,
            evals_max: 512.0,
            kernel: KernelKind::default(),
            path_field: save_path(&path),
            screenshot_field: "viewer.png".into(),
            recent: vec![path.clone()],
            file: Some(path),
            error,
            status: String::new(),
            dirty: true,
            floor: None,
            // The first frame renders at the budget's scale, then refines.
            last_change: 0.0,
            now: 0.0,
        })
    }

    /// Opens the scene file at `path`; a bad file leaves the current scene and says why.
    pub fn open(&mut self, path: &FilePath) {
        let loaded = SceneFile::load(path).map_err(|e| e.to_string()).and_then(|file| Document::from_file(&file));
        match loaded.and_then(|doc| self.upload(&doc).map(|c| (doc, c)).map_err(|e| e.to_string())) {
            Ok((doc, compiled)) => {
                self.orbit = Orbit::from_camera(&doc.camera);
                (self.saved, self.doc, self.compiled) = (doc.clone(), doc, compiled);
                self.history = History::default();
                self.selected = None;
                self.file = Some(path.to_path_buf());
                self.path_field = save_path(path);
                self.recent.retain(|p| p != path);
                self.recent.insert(0, path.to_path_buf());
                self.recent.truncate(RECENT);
                self.error = None;
                self.status = format!("opened {}", path.display());
                self.changed();
            }
            Err(e) => self.error = Some(format!("{}: {e}", path.display())),
        }
    }

    /// A new document of one unit sphere, with the current lighting and settings, framed;
    /// untitled until saved. Undo starts over.
    pub fn new_document(&mut self) {
        let item = Item::primitive("sphere".into(), PrimitiveKind::Sphere.example(), 0);
        let doc = Document {
            roots: vec![item],
            materials: vec![Material::new(sdfmarch::glam::Vec3::splat(0.7))],
            ..self.doc.clone()
        };
        match self.upload(&doc) {
            Ok(compiled) => {
                (self.saved, self.doc, self.compiled) = (doc.clone(), doc, compiled);
                self.history = History::default();
                (self.selected, self.file, self.error) = (None, None, None);
                self.status = "a new scene".into();
                self.frame_all();
            }
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    /// Saves the document to `path`.
    pub fn save(&mut self, path: &FilePath) {
        let doc = Document { camera: self.orbit.camera(), ..self.doc.clone() };
        match doc.to_file().and_then(|(file, _)| file.save(path)) {
            Ok(()) => {
                self.saved = self.doc.clone();
                self.file = Some(path.to_path_buf());
                self.status = format!("saved {}", path.display());
                self.error = None;
            }
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    /// The system's file dialog for scene files, in the current file's directory.
    fn dialog(&self) -> rfd::FileDialog {
        let dialog = rfd::FileDialog::new().add_filter("scene", &["json"]);
        match self.file.as_ref().and_then(|f| f.parent()) {
            Some(dir) => dialog.set_directory(dir),
            None => dialog,
        }
    }

    /// Whether the document differs from the file.
    pub fn unsaved(&self) -> bool {
        self.doc != self.saved
    }

    /// Compiles `doc` and uploads it.
    fn upload(&mut self, doc: &Document) -> sdfmarch::Result<Compiled> {
        let compiled = doc.compile()?;
        self.renderer.upload(&compiled.tape)?;
        Ok(compiled)
    }

    /// Applies `edit` to the document and shows it, and returns whether it took; an edit
    /// the scene rejects is undone and its error shown. One pointer gesture is one undo
    /// step. An edit of the settings alone leaves the tape as it is.
    pub fn edit(&mut self, edit: impl FnOnce(&mut Document)) -> bool {
        let mut doc = self.doc.clone();
        edit(&mut doc);
        if doc == self.doc {
            return false;
        }
        let geometry = doc.roots != self.doc.roots || doc.materials != self.doc.materials;
        if geometry {
            match self.upload(&doc) {
                Ok(compiled) => self.compiled = compiled,
                Err(e) => {
                    self.error = Some(e.to_string());
                    return false;
                }
            }
        }
        let before = std::mem::replace(&mut self.doc, doc);
        if !self.in_gesture {
            self.history.record(Snapshot { doc: before, selected: self.selected.clone() });
        }
        self.in_gesture = true;
        self.error = None;
        self.changed();
        true
    }

    /// Steps back one edit, to the document and selection before it.
    pub fn undo(&mut self) {
        self.step(true);
    }

    /// Steps forward one undone edit.
    pub fn redo(&mut self) {
        self.step(false);
    }

    /// Undoes (`back`) or redoes one edit; the history moves only once the document
    /// it returns to has compiled and uploaded.
    fn step(&mut self, back: bool) {
        let target = if back { self.history.peek_undo() } else { self.history.peek_redo() };
        let Some(target) = target.cloned() else { return };
        match self.upload(&target.doc) {
            Ok(compiled) => {
                let now = Snapshot {
                    doc: std::mem::replace(&mut self.doc, target.doc),
                    selected: std::mem::replace(&mut self.selected, target.selected),
                };
                if back {
                    self.history.undo(now);
                } else {
                    self.history.redo(now);
                }
                self.compiled = compiled;
                self.changed();
            }
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    /// Marks the picture out of date, the view as moving.
    fn changed(&mut self) {
        self.dirty = true;
        self.last_change = self.now;
        self.floor = None;
    }

    /// Counts the floor of the current view (`cpu::floor_per_step`) on a CPU frame
    /// [`FLOOR_WIDTH`] pixels wide, of the viewport's shape.
    pub fn count_floor(&mut self) {
        let [w, h] = self.viewport.size;
        let height = (FLOOR_WIDTH as f64 * h as f64 / w.max(1) as f64).round().max(1.0) as u32;
        let settings = RenderSettings { width: FLOOR_WIDTH, height, ..self.doc.settings };
        match sdfmarch::cpu::floor_per_step(&self.compiled.tape, &self.orbit.camera(), &self.doc.lighting, &settings) {
            Ok(floor) => self.floor = Some(floor),
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    /// Selects the primitive under `at`, in `[0, 1]` across the viewport of `full`
    /// pixels, by a CPU ray cast on the same tape.
    pub fn pick(&mut self, at: egui::Vec2, full: [u32; 2]) {
        if full.contains(&0) {
            return;
        }
        let camera = self.orbit.camera();
        let (i, j) = ((at.x * full[0] as f32) as u32, (at.y * full[1] as f32) as u32);
        let (origin, dir) = camera.ray(i.min(full[0] - 1), j.min(full[1] - 1), full[0], full[1]);
        let max = self.doc.settings.max_distance as f64;
        match sdfmarch::cpu::pick(&self.compiled.tape, origin, dir, max) {
            Some(hit) => {
                let path = self.compiled.paths[hit.node.index()].clone();
                let name = self.doc.get(&path).map_or_else(String::new, |item| item.name.clone());
                self.picked = Some(format!("{name} at depth {:.3}", hit.depth));
                self.selected = Some(path);
            }
            None => {
                self.picked = Some("nothing".into());
                self.selected = None;
            }
        }
    }

    fn frame_all(&mut self) {
        let bounds = finite_bounds(&self.compiled.tape);
        self.orbit.frame(&bounds, self.aspect());
        self.changed();
    }

    /// The viewport's width over its height, 1 before its first frame.
    fn aspect(&self) -> f32 {
        let [w, h] = self.viewport.size;
        if h > 0 { w as f32 / h as f32 } else { 1.0 }
    }

    /// Looks at the target from `side`, keeping the distance.
    pub fn look_from(&mut self, side: Side) {
        (self.orbit.yaw, self.orbit.pitch) = side.angles();
        self.changed();
    }

    fn frame_selected(&mut self) {
        let Some(path) = self.selected.clone() else { return };
        let Some(item) = self.doc.get(&path) else { return };
        let mut only = Document { roots: vec![item.clone()], ..self.doc.clone() };
        only.roots[0].transform = self.doc.parent_frame(&path) * item.transform;
        if let Ok(c) = only.compile() {
            self.orbit.frame(&finite_bounds(&c.tape), self.aspect());
            self.changed();
        }
    }

    fn screenshot(&mut self) {
        let path = PathBuf::from(&self.screenshot_field);
        match self
            .viewport
            .screenshot(self.mode)
            .and_then(|img| img.save(&path).map_err(|e| format!("{}: {e}", path.display())))
        {
            Ok(()) => {
                self.status =
                    format!("screenshot {} ({}x{})", path.display(), self.viewport.size[0], self.viewport.size[1])
            }
            Err(e) => self.error = Some(e),
        }
    }

    fn view_range(&self) -> (f32, f32) {
        match self.mode {
            ViewMode::Mapped(Quantity::Depth) => {
                let b = finite_bounds(&self.compiled.tape);
                let eye = self.orbit.camera().eye.as_dvec3();
                if b.is_infinite() || b.is_empty() {
                    (0.0, self.doc.settings.max_distance)
                } else {
                    let d = (eye - b.center).length();
                    ((d - b.radius).max(0.0) as f32, (d + b.radius) as f32)
                }
            }
            ViewMode::Mapped(Quantity::Steps) => (0.0, self.steps_max),
            ViewMode::Mapped(Quantity::Evaluations) => (0.0, self.evals_max),
            ViewMode::Mapped(Quantity::Normals | Quantity::Materials) | ViewMode::Shaded => (0.0, 1.0),
        }
    }

    /// Keyboard shortcuts.
    fn shortcuts(&mut self, ctx: &egui::Context) {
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

    fn menu(&mut self, ui: &mut egui::Ui) {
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
                if ui.add(shortcut("Frame all", "Home")).clicked() {
                    self.frame_all();
                }
                if ui.add(shortcut("Frame selected", "F")).clicked() {
                    self.frame_selected();
                }
                if ui.button("Reset camera").clicked() {
                    self.orbit = Orbit::from_camera(&self.doc.camera);
                    self.changed();
                }
            });
            let name =
                self.file.as_ref().and_then(|p| p.file_name()).map_or("untitled".into(), |n| n.to_string_lossy());
            ui.label(format!("{name}{}", if self.unsaved() { " *" } else { "" }));
        });
    }

    fn outline(&mut self, ui: &mut egui::Ui) {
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

    fn outline_item(&mut self, ui: &mut egui::Ui, path: Path) {
        let Some(item) = self.doc.get(&path) else { return };
        let (name, blend) = (item.name.clone(), matches!(item.kind, ItemKind::Blend { .. }));
        let selected = self.selected.as_ref() == Some(&path);
        let response = if blend {
            let id = ui.make_persistent_id(("outline", &path));
            let (_, header, _) = egui::collapsing_header::CollapsingState::load_with_default_open(ui.ctx(), id, true)
                .show_header(ui, |ui| ui.selectable_label(selected, &name))
                .body(|ui| {
                    for side in 0..2 {
                        let mut child = path.clone();
                        child.push(side);
                        self.outline_item(ui, child);
                    }
                });
            header.inner
        } else {
            ui.selectable_label(selected, &name)
        };
        if response.clicked() {
            self.selected = Some(path.clone());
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

    /// The structural edits of the item at `path`.
    fn item_menu(&mut self, ui: &mut egui::Ui, path: &[usize]) {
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
        if ui.button("Delete").clicked() {
            if self.edit(|doc| {
                doc.take(path);
            }) {
                self.selected = None;
            }
            ui.close();
        }
    }

    fn inspector(&mut self, ui: &mut egui::Ui) {
        ui.heading("Inspector");
        let Some(path) = self.selected.clone() else {
            ui.label("Select a node in the outline or click the picture.");
            return;
        };
        let Some(item) = self.doc.get(&path).cloned() else { return };
        let mut new = item.clone();
        ui.horizontal(|ui| {
            let label = ui.label("Name").id;
            ui.text_edit_singleline(&mut new.name).labelled_by(label);
        });
        egui::Grid::new("transform").num_columns(2).show(ui, |ui| {
            let label = ui.label("Translation").id;
            ui.horizontal(|ui| {
                for v in new.transform.translation.as_mut() {
                    ui.add(egui::DragValue::new(v).speed(0.01)).labelled_by(label);
                }
            });
            ui.end_row();
            let label = ui.label("Rotation (°)").id;
            let mut angles = euler_degrees(new.transform.rotation);
            let before = angles;
            ui.horizontal(|ui| {
                // Pitch spans a half turn, the others a whole one (`euler_degrees`).
                for (a, limit) in angles.iter_mut().zip([90.0, 180.0, 180.0]) {
                    ui.add(egui::DragValue::new(a).speed(0.5).range(-limit..=limit)).labelled_by(label);
                }
            });
            if angles != before {
                new.transform.rotation = from_euler_degrees(angles);
            }
            ui.end_row();
            let label = ui.label("Scale").id;
            ui.add(
                egui::DragValue::new(&mut new.transform.scale)
                    .speed(0.005)
                    .range(1e-6..=1e6)
                    .clamp_existing_to_range(false),
            )
            .labelled_by(label);
            ui.end_row();
        });
        ui.separator();
        match &mut new.kind {
            ItemKind::Primitive { shape, material } => {
                primitive_ui(ui, shape);
                ui.separator();
                material_ui(ui, material, self.doc.materials.len());
            }
            ItemKind::Blend { blend, .. } => blend_ui(ui, blend),
        }
        if new != item {
            self.edit(|doc| {
                if let Some(slot) = doc.get_mut(&path) {
                    *slot = new;
                }
            });
        }
        if let ItemKind::Primitive { material, .. } = item.kind {
            self.material_editor(ui, material);
        }
    }

    /// The selected primitive's material's own parameters (shared by its other users).
    fn material_editor(&mut self, ui: &mut egui::Ui, index: usize) {
        let Some(m) = self.doc.materials.get(index).copied() else { return };
        let mut new = m;
        egui::Grid::new("material").num_columns(2).show(ui, |ui| {
            let label = ui.label("Albedo").id;
            let mut rgb = new.albedo.to_array();
            // The picker's colour round trip is not exact: only an edit writes back.
            if ui.color_edit_button_rgb(&mut rgb).labelled_by(label).changed() {
                new.albedo = rgb.into();
            }
            ui.end_row();
            let label = ui.label("Roughness").id;
            ui.add(egui::Slider::new(&mut new.roughness, 0.0..=1.0)).labelled_by(label);
            ui.end_row();
            let label = ui.label("Metalness").id;
            ui.add(egui::Slider::new(&mut new.metalness, 0.0..=1.0)).labelled_by(label);
            ui.end_row();
        });
        if new != m {
            self.edit(|doc| doc.materials[index] = new);
        }
    }

    fn quality(&mut self, ui: &mut egui::Ui) {
        ui.heading("Quality");
        let defaults = RenderSettings::default();
        let mut s = self.doc.settings;
        egui::Grid::new("quality").num_columns(2).show(ui, |ui| {
            let label = ui.label("Max steps").id;
            ui.add(egui::DragValue::new(&mut s.max_steps).range(1..=RenderSettings::MAX_STEPS)).labelled_by(label);
            ui.end_row();
            let label = ui.label("Epsilon").id;
            ui.add(egui::DragValue::new(&mut s.epsilon).speed(0.01).range(1e-4..=10.0).clamp_existing_to_range(false))
                .labelled_by(label);
            ui.end_row();
            let label = ui.label("Omega").id;
            ui.add(egui::Slider::new(&mut s.omega, 1.0..=1.99).clamping(egui::SliderClamping::Edits))
                .labelled_by(label);
            ui.end_row();
            let label = ui.label("Shadow steps").id;
            ui.add(egui::DragValue::new(&mut s.shadow_steps).range(0..=RenderSettings::MAX_STEPS)).labelled_by(label);
            ui.end_row();
            ui.label("Culling");
            ui.checkbox(&mut s.cull, "culling and pruning");
            ui.end_row();
            ui.label("Refinement");
            ui.checkbox(&mut s.refine, "settle hits on the surface");
            ui.end_row();
        });
        ui.label(format!(
            "Recommended (the quality example's default): {} steps, epsilon {}, omega {}, culling and refinement on",
            defaults.max_steps, defaults.epsilon, defaults.omega
        ));
        if ui.button("Recommended").clicked() {
            s = RenderSettings { width: s.width, height: s.height, ..defaults };
        }
        if s != self.doc.settings {
            self.edit(|doc| doc.settings = s);
        }
        let mut kernel = self.kernel;
        egui::ComboBox::new("gpu-kernel", "Kernel").selected_text(kernel.name()).show_ui(ui, |ui| {
            for k in [KernelKind::Specialised, KernelKind::Generic, KernelKind::Generated] {
                ui.selectable_value(&mut kernel, k, k.name());
            }
        });
        if kernel != self.kernel {
            self.kernel = kernel;
            self.renderer.set_kernel(kernel);
            match self.renderer.upload(&self.compiled.tape) {
                Ok(()) => self.changed(),
                Err(e) => self.error = Some(e.to_string()),
            }
        }
        if let Some(tiles) = &self.tiles {
            ui.separator();
            let most = tiles.ranges.iter().map(|r| r[1]).max().unwrap_or(0);
            ui.label(format!(
                "Tile lists: {} tiles of {TILE_SIZE} px, {:.1} objects each",
                tiles.tiles(),
                tiles.objects_per_tile()
            ));
            legend(ui, 0.0, most.max(1) as f32, "objects");
        }
        if let ViewMode::Mapped(q) = self.mode {
            ui.separator();
            let (low, high) = self.view_range();
            match q {
                Quantity::Depth => legend(ui, low, high, "units"),
                Quantity::Steps => {
                    if ui
                        .add(egui::DragValue::new(&mut self.steps_max).range(1.0..=4096.0).prefix("scale to "))
                        .changed()
                    {
                        self.set_mode(self.mode);
                    }
                    legend(ui, low, high, "steps");
                }
                Quantity::Evaluations => {
                    if ui.add(egui::DragValue::new(&mut self.evals_max).range(1.0..=1e6).prefix("scale to ")).changed()
                    {
                        self.set_mode(self.mode);
                    }
                    legend(ui, low, high, "evals");
                }
                Quantity::Normals => normal_legend(ui),
                Quantity::Materials => {
                    let albedos: Vec<_> = self.doc.materials.iter().map(|m| m.albedo.to_array()).collect();
                    material_legend(ui, &albedos);
                }
            }
        }
    }

    fn stats(&mut self, ui: &mut egui::Ui) {
        ui.heading("Stats");
        let v = &self.viewport;
        let tape = &self.compiled.tape;
        let path = match v.on_cpu_path() {
            true => format!("the CPU path (the adapter: {})", self.renderer.adapter_name()),
            false => self.renderer.adapter_name().to_string(),
        };
        let mut rows =
            vec![("Renders on", path), ("Resolution", format!("{} x {} (scale {:.2})", v.size[0], v.size[1], v.scale))];
        if let Some(done) = v.progress() {
            rows.push(("Refining", format!("{:.0}%", done * 100.0)));
        }
        if let Some((ms, gpu)) = v.frame_ms {
            rows.push(if gpu { ("GPU", format!("{ms:.2} ms")) } else { ("Frame (wall)", format!("{ms:.1} ms")) });
        }
        rows.push(("Nodes / instructions", format!("{} / {}", self.compiled.paths.len(), tape.len())));
        rows.push(("Stack depth", tape.max_depth().to_string()));
        if let Some(c) = v.counters {
            rows.push(("Steps / px", format!("{:.2}", c.steps_per_pixel)));
            rows.push(("Evaluations / px", format!("{:.1}", c.evals_per_pixel)));
            rows.push(("Evaluations / step", format!("{:.1}", c.evals_per_pixel / c.steps_per_pixel.max(1e-9))));
            rows.push(("Hits", c.hits.to_string()));
        }
        if let Some(floor) = self.floor {
            rows.push(("Floor / step", format!("{floor:.2} primitives ({FLOOR_WIDTH} px wide)")));
        }
        rows.push(("Pipeline builds", self.renderer.pipeline_builds().to_string()));
        rows.push(("Last upload", format!("{} bytes", self.renderer.last_upload_bytes())));
        egui::Grid::new("stats").num_columns(2).show(ui, |ui| {
            for (k, v) in rows {
                ui.label(k);
                ui.label(v);
                ui.end_row();
            }
        });
        let hint = "The primitives that can change the field at a march step's point, averaged over a small CPU \
                    frame's steps: what a perfect pruning would evaluate";
        if self.floor.is_none() && ui.button("Count the floor").on_hover_text(hint).clicked() {
            self.count_floor();
        }
        if let Some(p) = &self.picked {
            ui.label(format!("Picked: {p}"));
        }
    }

    /// Shows `mode`, with its false colours' current ends: from the pictures drawn so far
    /// where they hold what it reads (the surface plane, which the CPU path always draws),
    /// else from a new render.
    pub fn set_mode(&mut self, mode: ViewMode) {
        self.mode = mode;
        let (lo, hi) = self.view_range();
        if !self.viewport.recolor((mode, lo, hi)) {
            self.changed();
        }
    }

    /// Renders on the CPU path or on the GPU's, from the next picture on.
    pub fn set_cpu_path(&mut self, on: bool) {
        self.viewport.set_cpu_path(on);
        self.changed();
    }

    fn viewport_ui(&mut self, ui: &mut egui::Ui) {
        if let Err(e) = self.viewport.poll() {
            self.error = Some(e.to_string());
        }
        let ppp = ui.pixels_per_point();
        let rect = ui.available_rect_before_wrap();
        self.viewport_rect = rect;
        let full = [(rect.width() * ppp).round().max(1.0) as u32, (rect.height() * ppp).round().max(1.0) as u32];
        let response = ui.allocate_rect(rect, egui::Sense::click_and_drag());
        let (scroll, zoom, shift) = ui.input(|i| (i.smooth_scroll_delta.y, i.zoom_delta(), i.modifiers.shift));
        if response.dragged() {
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
        // A moving view renders at the budget's scale; a still one refines, a band at a
        // time, the picture of the last change.
        let drawn = if moving && (self.dirty || size != self.viewport.size) {
            let tape = &self.compiled.tape;
            Some(self.viewport.render(&mut self.renderer, tape, full, scale, &camera, &lighting, &settings, view))
        } else if !moving && (self.dirty || !self.viewport.is_refined() || self.viewport.size != full) {
            if self.dirty {
                self.viewport.restart();
            }
            Some(self.viewport.refine(
                &mut self.renderer,
                &self.compiled.tape,
                full,
                &camera,
                &lighting,
                &settings,
                view,
            ))
        } else {
            None
        };
        if let Some(drawn) = drawn {
            self.dirty = false;
            if let Err(e) = drawn {
                self.error = Some(e.to_string());
            }
        }
        if self.viewport.busy() {
            // The CPU path's bands come in on its own thread.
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

impl eframe::App for Viewer {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.show(ui);
    }
}

impl Viewer {
    /// The whole window's contents.
    pub fn show(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        self.now = ctx.input(|i| i.time);
        if !ctx.input(|i| i.pointer.any_down()) {
            self.in_gesture = false;
        }
        self.shortcuts(&ctx);
        egui::Panel::top("menu").show(ui, |ui| self.menu(ui));
        egui::Panel::bottom("status").show(ui, |ui| match &self.error {
            Some(e) => ui.colored_label(egui::Color32::from_rgb(230, 80, 60), format!("error: {e}")),
            None => ui.label(&self.status),
        });
        egui::Panel::left("outline").resizable(true).default_size(220.0).show(ui, |ui| self.outline(ui));
        egui::Panel::right("inspector").resizable(true).default_size(300.0).show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| {
                self.inspector(ui);
                ui.separator();
                self.quality(ui);
                ui.separator();
                self.stats(ui);
            });
        });
        egui::CentralPanel::no_frame().show(ui, |ui| self.viewport_ui(ui));
    }
}

/// The view modes, with their menu names.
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
    fn name(self) -> &'static str {
        match self {
            Side::Front => "Front",
            Side::Right => "Right",
            Side::Top => "Top",
        }
    }

    /// The orbit's yaw and pitch from this side.
    fn angles(self) -> (f32, f32) {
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

const MODES: &[(ViewMode, &str)] = &[
    (ViewMode::Shaded, "Shaded"),
    (ViewMode::Mapped(Quantity::Normals), "Normals"),
    (ViewMode::Mapped(Quantity::Depth), "Depth"),
    (ViewMode::Mapped(Quantity::Materials), "Material id"),
    (ViewMode::Mapped(Quantity::Steps), "Steps heatmap"),
    (ViewMode::Mapped(Quantity::Evaluations), "Node evaluations heatmap"),
];

/// The bounds of the tape's bounded objects (a plane's are infinite).
fn finite_bounds(tape: &Tape) -> sdfmarch::scene::Bounds {
    tape.objects()
        .iter()
        .map(|o| o.bounds)
        .filter(|b| !b.is_infinite())
        .fold(sdfmarch::scene::Bounds::EMPTY, |acc, b| acc.union(&b))
}

/// Drag values for every parameter of `shape`, through its file form: a number, or three.
/// Changing the kind puts that kind's example in its place.
fn primitive_ui(ui: &mut egui::Ui, shape: &mut Primitive) {
    let mut kind = shape.kind();
    egui::ComboBox::from_label("Primitive").selected_text(kind.name()).show_ui(ui, |ui| {
        for &k in PrimitiveKind::ALL {
            ui.selectable_value(&mut kind, k, k.name());
        }
    });
    if kind != shape.kind() {
        *shape = kind.example();
        return;
    }
    let Ok(sdfmarch::serde_json::Value::Object(mut fields)) = sdfmarch::serde_json::to_value(*shape) else { return };
    egui::Grid::new("primitive").num_columns(2).show(ui, |ui| {
        for (name, value) in fields.iter_mut().filter(|(k, _)| k.as_str() != "type") {
            let label = ui.label(name.as_str()).id;
            let signed = matches!(name.as_str(), "offset" | "a" | "b" | "normal");
            let range = if signed { -1e4..=1e4 } else { 0.0..=1e4 };
            let drag = |ui: &mut egui::Ui, v: &mut sdfmarch::serde_json::Value| {
                let mut x = v.as_f64().unwrap_or(0.0) as f32;
                let widget =
                    egui::DragValue::new(&mut x).speed(0.005).range(range.clone()).clamp_existing_to_range(false);
                if ui.add(widget).labelled_by(label).changed() {
                    *v = x.into();
                }
            };
            ui.horizontal(|ui| match value {
                sdfmarch::serde_json::Value::Array(xs) => xs.iter_mut().for_each(|x| drag(ui, x)),
                v => drag(ui, v),
            });
            ui.end_row();
        }
    });
    if let Ok(edited) = sdfmarch::serde_json::from_value(sdfmarch::serde_json::Value::Object(fields)) {
        *shape = edited;
    }
}

/// The material a primitive uses, from the scene's table.
fn material_ui(ui: &mut egui::Ui, material: &mut usize, count: usize) {
    egui::ComboBox::from_label("Material").selected_text(format!("material {material}")).show_ui(ui, |ui| {
        for i in 0..count {
            ui.selectable_value(material, i, format!("material {i}"));
        }
    });
}

/// The blend's operation, kernel and thickness.
fn blend_ui(ui: &mut egui::Ui, blend: &mut Blend) {
    let mut op = blend.op;
    egui::ComboBox::from_label("Blend").selected_text(op.name()).show_ui(ui, |ui| {
        for &o in BlendOp::ALL {
            ui.selectable_value(&mut op, o, o.name());
        }
    });
    if op != blend.op {
        // A hard operation has no thickness or kernel; a smooth one needs a thickness.
        *blend = match op.is_smooth() {
            true if blend.op.is_smooth() => Blend { op, ..*blend },
            true => Blend::new(op, 0.1),
            false => Blend::new(op, 0.0),
        };
    }
    if blend.op.is_smooth() {
        egui::ComboBox::new("blend-kernel", "Kernel").selected_text(blend.kernel.name()).show_ui(ui, |ui| {
            for &k in SmoothKernel::ALL {
                ui.selectable_value(&mut blend.kernel, k, k.name());
            }
        });
        ui.add(egui::DragValue::new(&mut blend.k).speed(0.002).range(0.0..=10.0).prefix("k "));
    }
}
