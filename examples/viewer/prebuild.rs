//! The GPU path's pipelines, built ahead on threads of their own: for the targets of
//! every view (with the surface plane and without) as soon as the scene or the settings
//! need a kernel the renderer lacks, so that neither the first frame nor a switch to the
//! normal view waits seconds for one on the UI thread.

use std::sync::mpsc;

use sdfmarch::gpu::{BuiltPipeline, Renderer};
use sdfmarch::scene::{Lighting, RenderSettings};

/// The builds under way, by whether their targets have the surface plane.
#[derive(Default)]
pub struct Prebuilds {
    pending: Vec<(bool, mpsc::Receiver<sdfmarch::Result<BuiltPipeline>>)>,
}

impl Prebuilds {
    /// Hands the builds that have finished to `renderer`.
    pub fn land(&mut self, renderer: &mut Renderer) -> sdfmarch::Result<()> {
        let mut failed = None;
        self.pending.retain(|(_, done)| match done.try_recv() {
            Ok(built) => {
                match built {
                    Ok(built) => renderer.add_prepared(built),
                    Err(e) => failed = Some(e),
                }
                false
            }
            Err(mpsc::TryRecvError::Empty) => true,
            Err(mpsc::TryRecvError::Disconnected) => false,
        });
        failed.map_or(Ok(()), Err)
    }

    /// Starts the builds `renderer` lacks for `lighting` and `settings`, one per kind of
    /// targets at a time (a kind's next build starts once its last has landed): on
    /// threads of their own, or here where `inline`.
    pub fn start(
        &mut self,
        renderer: &mut Renderer,
        lighting: &Lighting,
        settings: &RenderSettings,
        inline: bool,
    ) -> sdfmarch::Result<()> {
        // The surface plane needs the shading.
        for surface in [false, true].into_iter().filter(|&s| !s || settings.shading) {
            if self.building(surface) {
                continue;
            }
            let Some(build) = renderer.prepare_off_thread(lighting, settings, surface)? else { continue };
            if inline {
                renderer.add_prepared(build.run()?);
                continue;
            }
            let (send, done) = mpsc::channel();
            std::thread::spawn(move || {
                // A viewer closed meanwhile no longer wants it.
                let _ = send.send(build.run());
            });
            self.pending.push((surface, done));
        }
        Ok(())
    }

    /// Whether a build for targets with the surface plane (or without) is under way.
    pub fn building(&self, surface: bool) -> bool {
        self.pending.iter().any(|(s, _)| *s == surface)
    }
}
