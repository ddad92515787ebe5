//! The live preview page of `rtx watch --serve`: a small local web page
//! that shows the current image as it refines, the diagnostics of a broken
//! save, and the render's summary line.
//!
//! The page polls `/state` (JSON) a few times a second and reloads
//! `/image.png` when the state's version changes: polling needs no open
//! connection per viewer and survives the server restarting. Served by
//! `tiny_http` on a thread of its own; the renderer never waits for it
//! (the state is swapped under a mutex once per finished pass).

use std::net::SocketAddr;
use std::sync::{Arc, Mutex};

use serde::Serialize;

/// What the page shows.
#[derive(Clone, Debug, Default, Serialize)]
pub struct PreviewState {
    /// Bumped on every change, so the page knows when to reload.
    pub version: u64,
    /// `rendering`, `done` or `error`.
    pub status: String,
    /// Which pass the image is from, e.g. `1 spp preview` or `16 spp`.
    pub pass: String,
    /// The last finished pass's summary line (time, rays, noise).
    pub summary: String,
    /// Diagnostics of the last save, one per line (a broken save keeps the
    /// last good image).
    pub diagnostics: Vec<String>,
    /// The version of the image (`/image.png?v=...`).
    pub image_version: u64,
    #[serde(skip)]
    pub image_png: Vec<u8>,
}

/// The shared state, updated by the watch loop and read by the server.
pub type SharedState = Arc<Mutex<PreviewState>>;

/// Changes the shared state (and bumps its version).
pub fn update(state: &SharedState, change: impl FnOnce(&mut PreviewState)) {
    if let Ok(mut state) = state.lock() {
        change(&mut state);
        state.version += 1;
    }
}

/// Starts serving the page on `address` (a port of 0 picks a free one) and
/// returns the address bound.
pub fn serve(address: SocketAddr, state: SharedState) -> Result<SocketAddr, String> {
    let server = tiny_http::Server::http(address).map_err(|e| format!("cannot serve on {address}: {e}"))?;
    let bound = server
        .server_addr()
        .to_ip()
        .ok_or_else(|| format!("cannot serve on {address}: not an IP address"))?;
    std::thread::spawn(move || {
        for request in server.incoming_requests() {
            let path = request.url().split('?').next().unwrap_or("/").to_string();
            let (body, content_type, code) = match path.as_str() {
                "/" => (PAGE.as_bytes().to_vec(), "text/html; charset=utf-8", 200),
                "/state" => {
                    let json = state
                        .lock()
                        .ok()
                        .and_then(|s| serde_json::to_vec(&*s).ok())
                        .unwrap_or_default();
                    (json, "application/json", 200)
                }
                "/image.png" => {
                    let png = state.lock().map(|s| s.image_png.clone()).unwrap_or_default();
                    if png.is_empty() {
                        (b"no image yet".to_vec(), "text/plain", 404)
                    } else {
                        (png, "image/png", 200)
                    }
                }
                _ => (b"not found".to_vec(), "text/plain", 404),
            };
            let mut response = tiny_http::Response::from_data(body).with_status_code(code);
            for (name, value) in [("Content-Type", content_type), ("Cache-Control", "no-store")] {
                if let Ok(header) = tiny_http::Header::from_bytes(name, value) {
                    response = response.with_header(header);
                }
            }
            // A viewer that went away is not an error.
            let _ = request.respond(response);
        }
    });
    Ok(bound)
}

/// The page: an image, the summary line and the diagnostics.
const PAGE: &str = r#"<!doctype html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>rtx watch</title>
<style>
  body { font: 14px system-ui, sans-serif; margin: 16px; background: #1d1f21; color: #e0e0e0; }
  #status { font-weight: bold; }
  #status.error { color: #ff6b6b; }
  #status.done { color: #8fd18f; }
  #status.rendering { color: #f0c674; }
  img { display: block; margin: 12px 0; max-width: 100%; image-rendering: pixelated; border: 1px solid #444; }
  pre { background: #2b2d30; padding: 8px; white-space: pre-wrap; }
  #diagnostics { color: #ffb0b0; }
</style>
</head>
<body>
<div><span id="status">waiting</span> <span id="pass"></span></div>
<img id="image" alt="the current render" src="">
<pre id="summary"></pre>
<pre id="diagnostics" hidden></pre>
<script>
let shown = -1, imageShown = -1;
async function poll() {
  try {
    const state = await (await fetch('/state', { cache: 'no-store' })).json();
    if (state.version !== shown) {
      shown = state.version;
      const status = document.getElementById('status');
      status.textContent = state.status;
      status.className = state.status;
      document.getElementById('pass').textContent = state.pass;
      document.getElementById('summary').textContent = state.summary;
      const diagnostics = document.getElementById('diagnostics');
      diagnostics.textContent = state.diagnostics.join('\n');
      diagnostics.hidden = state.diagnostics.length === 0;
      if (state.image_version !== imageShown && state.image_version > 0) {
        imageShown = state.image_version;
        document.getElementById('image').src = '/image.png?v=' + state.image_version;
        document.getElementById('image').dataset.version = state.image_version;
      }
      document.body.dataset.version = state.version;
    }
  } catch (e) {
    document.getElementById('status').textContent = 'rtx watch is not running';
  }
  setTimeout(poll, 250);
}
poll();
</script>
</body>
</html>
"#;
