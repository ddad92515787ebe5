//! `rtx watch`: re-render whenever the scene file, or a texture or mesh it
//! uses, changes.
//!
//! **Why the loop looks like this.** Editors save in bursts (write, rename,
//! touch), so events are debounced: a change starts a quiet period, and
//! the scene is reloaded once nothing has changed for
//! [`WatchOptions::debounce`]. Folders, not files, are watched, because an
//! editor that saves by renaming a new file over the old one would end a
//! watch on the old file. A render runs on its own thread while the loop
//! keeps listening; a save during a render cancels it (the render checks a
//! flag once per row), so a stale image is never finished. Each save is
//! rendered progressively: a 1-spp preview first, then the scene's own
//! settings. A save that does not load keeps the last good image and
//! reports its diagnostics; the next good save recovers.

pub mod preview;

use std::collections::BTreeSet;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, mpsc};
use std::time::Duration;

use notify::Watcher as _;

use crate::film::Framebuffer;
use crate::output::OutputError;
use crate::provenance::Provenance;
use crate::render::{RenderError, RenderOptions, RenderStats, SamplingSettings, render_unless_cancelled};
use crate::scene::{Diagnostic, LoadedScene, SceneError, SceneOverrides, load_scene_file};

pub use preview::{PreviewState, SharedState};

/// What to watch and render.
#[derive(Clone, Debug)]
pub struct WatchOptions {
    pub scene: PathBuf,
    pub output: PathBuf,
    pub overrides: SceneOverrides,
    pub threads: Option<usize>,
    /// Serve the preview page here (loopback by default in the CLI).
    pub serve: Option<SocketAddr>,
    /// Quiet time after a change before reloading.
    pub debounce: Duration,
}

/// What the loop tells its caller, to print.
#[derive(Debug)]
pub enum WatchEvent<'a> {
    /// The preview page is served at this address.
    Serving(SocketAddr),
    /// A save loaded; its warnings.
    Loaded { warnings: &'a [Diagnostic] },
    /// A save did not load; the last good image stays.
    Invalid(&'a SceneError),
    /// A pass finished and was written.
    PassDone { pass: &'a str, stats: &'a RenderStats },
    /// A newer save made the render in progress stale.
    Cancelled,
    /// The image could not be written (the loop goes on).
    WriteFailed(&'a OutputError),
    /// The render failed (the loop goes on).
    RenderFailed(&'a RenderError),
}

/// Why watching cannot go on.
#[derive(Debug, thiserror::Error)]
pub enum WatchError {
    #[error("cannot watch {}: {message}", path.display())]
    Watch { path: PathBuf, message: String },
    #[error("{0}")]
    Serve(String),
}

enum Message {
    Changed(PathBuf),
    Rendered(Box<Result<Option<(Framebuffer, RenderStats)>, RenderError>>),
}

/// Watches and renders until the process is stopped (or watching fails).
pub fn watch(options: &WatchOptions, report: &mut dyn FnMut(WatchEvent)) -> Result<(), WatchError> {
    let scene = std::path::absolute(&options.scene).unwrap_or_else(|_| options.scene.clone());
    let state = SharedState::default();
    if let Some(address) = options.serve {
        let bound = preview::serve(address, state.clone()).map_err(WatchError::Serve)?;
        report(WatchEvent::Serving(bound));
    }
    let (sender, receiver) = mpsc::channel::<Message>();
    let change_sender = sender.clone();
    let mut watcher = notify::recommended_watcher(move |event: notify::Result<notify::Event>| {
        if let Ok(event) = event
            && !matches!(event.kind, notify::EventKind::Access(_))
        {
            for path in event.paths {
                let _ = change_sender.send(Message::Changed(path));
            }
        }
    })
    .map_err(|e| WatchError::Watch {
        path: scene.clone(),
        message: e.to_string(),
    })?;
    let mut watched_folders: BTreeSet<PathBuf> = BTreeSet::new();
    let mut interesting: BTreeSet<PathBuf> = BTreeSet::new();
    let mut watch_files = |files: &[PathBuf],
                           interesting: &mut BTreeSet<PathBuf>,
                           watcher: &mut notify::RecommendedWatcher|
     -> Result<(), WatchError> {
        for file in files {
            let file = std::path::absolute(file).unwrap_or_else(|_| file.clone());
            let folder = file
                .parent()
                .map_or_else(|| PathBuf::from("."), Path::to_path_buf);
            if watched_folders.insert(folder.clone()) {
                watcher
                    .watch(&folder, notify::RecursiveMode::NonRecursive)
                    .map_err(|e| WatchError::Watch {
                        path: folder.clone(),
                        message: e.to_string(),
                    })?;
            }
            interesting.insert(file);
        }
        Ok(())
    };
    watch_files(std::slice::from_ref(&scene), &mut interesting, &mut watcher)?;

    loop {
        let loaded = match load_scene_file(&options.scene, &options.overrides) {
            Ok(loaded) => loaded,
            Err(error) => {
                report(WatchEvent::Invalid(&error));
                let lines = diagnostic_lines(&error);
                preview::update(&state, |s| {
                    s.status = "error".to_string();
                    s.diagnostics = lines;
                });
                wait_for_change(&receiver, &interesting, options.debounce);
                continue;
            }
        };
        watch_files(&loaded.asset_files, &mut interesting, &mut watcher)?;
        report(WatchEvent::Loaded {
            warnings: &loaded.warnings,
        });
        let warnings: Vec<String> = loaded.warnings.iter().map(|d| d.to_string()).collect();
        let loaded = Arc::new(loaded);
        let passes = passes_of(&loaded);
        let mut stale = false;
        for (index, (label, settings)) in passes.iter().enumerate() {
            let pass = format!("pass {} of {}: {label}", index + 1, passes.len());
            preview::update(&state, |s| {
                s.status = "rendering".to_string();
                s.pass = pass.clone();
                s.diagnostics = warnings.clone();
            });
            let cancel = Arc::new(AtomicBool::new(false));
            let worker = {
                let (loaded, settings, cancel, sender) =
                    (loaded.clone(), settings.clone(), cancel.clone(), sender.clone());
                let render_options = RenderOptions {
                    threads: options.threads,
                    ..RenderOptions::default()
                };
                std::thread::spawn(move || {
                    let result =
                        render_unless_cancelled(&loaded.world, &settings, &render_options, &|| {}, &cancel);
                    let _ = sender.send(Message::Rendered(Box::new(result)));
                })
            };
            let result = loop {
                match receiver.recv() {
                    Ok(Message::Changed(path)) if interesting.contains(&path) => {
                        cancel.store(true, Ordering::Relaxed);
                        stale = true;
                    }
                    Ok(Message::Changed(_)) => {}
                    Ok(Message::Rendered(result)) => break *result,
                    // The watcher holds a sender, so this does not happen.
                    Err(_) => return Ok(()),
                }
            };
            let _ = worker.join();
            if stale {
                report(WatchEvent::Cancelled);
                break;
            }
            match result {
                Ok(Some((film, stats))) => {
                    let provenance =
                        Provenance::new(loaded.source_hash, settings).with_assets_hash(loaded.assets_hash);
                    if let Err(error) =
                        crate::output::write_film_atomically(&options.output, None, &film, Some(&provenance))
                    {
                        report(WatchEvent::WriteFailed(&error));
                    }
                    report(WatchEvent::PassDone {
                        pass: &pass,
                        stats: &stats,
                    });
                    let png = crate::output::png_bytes(&film).unwrap_or_default();
                    let last = index + 1 == passes.len();
                    preview::update(&state, |s| {
                        s.status = if last { "done" } else { "rendering" }.to_string();
                        s.summary = stats.to_string();
                        s.image_png = png;
                        s.image_version += 1;
                    });
                }
                Ok(None) => {}
                Err(error) => {
                    report(WatchEvent::RenderFailed(&error));
                    break;
                }
            }
        }
        if stale {
            // Let the burst of events of the save settle, then reload.
            drain_until_quiet(&receiver, options.debounce);
        } else {
            wait_for_change(&receiver, &interesting, options.debounce);
        }
    }
}

/// The passes of one save: a 1-spp preview when the scene asks for more,
/// then the scene's own settings.
fn passes_of(loaded: &LoadedScene) -> Vec<(String, crate::render::RenderSettings)> {
    let settings = &loaded.settings;
    let spp = settings.sampling.samples_per_pixel;
    let mut passes = Vec::new();
    if spp > 1 {
        let preview = settings.with_sampling(
            SamplingSettings {
                samples_per_pixel: 1,
                ..settings.sampling
            },
            0,
        );
        passes.push(("1 spp preview".to_string(), preview));
    }
    passes.push((format!("{spp} spp"), settings.clone()));
    passes
}

/// Blocks until a file of interest changes, then until the changes stop.
fn wait_for_change(receiver: &mpsc::Receiver<Message>, interesting: &BTreeSet<PathBuf>, debounce: Duration) {
    loop {
        match receiver.recv() {
            Ok(Message::Changed(path)) if interesting.contains(&path) => break,
            Ok(_) => {}
            Err(_) => return,
        }
    }
    drain_until_quiet(receiver, debounce);
}

/// Discards events until none has come for `debounce`.
fn drain_until_quiet(receiver: &mpsc::Receiver<Message>, debounce: Duration) {
    while receiver.recv_timeout(debounce).is_ok() {}
}

/// A load error's diagnostics, one line each, for the page.
fn diagnostic_lines(error: &SceneError) -> Vec<String> {
    match error {
        SceneError::Invalid { diagnostics } => crate::scene::diagnostics::sorted_by_position(diagnostics)
            .iter()
            .map(|d| d.to_string())
            .collect(),
        other => vec![other.to_string()],
    }
}
