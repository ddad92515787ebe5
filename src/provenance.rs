//! Where a rendered image came from, stored in the PNG files rtx writes.
//!
//! A failing snapshot should say whether the scene, the settings or the
//! renderer changed, and a merge of farm tiles must refuse tiles that do
//! not belong together. Each PNG carries iTXt chunks with the rtx version
//! and build (git commit and/or a hash of the sources), a hash of the scene
//! file's bytes and one of every asset it used, a hash of the render
//! settings after every override, the seed, samples per pixel, the full
//! image's resolution, the region of it that the file holds, and, for a
//! farm tile, which tile of how many. `rtx diff` prints both files'
//! provenance when they differ. (BMP has no place for text, so BMP output
//! carries none.)
//!
//! **Only what decides the pixels.** The command line is not recorded: it
//! names the output path and the thread count, so two renders of the same
//! pixels would differ in bytes, and a merged image could never equal the
//! one-machine render byte for byte.

use std::fmt;

use crate::render::{PixelRect, RenderSettings};

/// Text chunk keywords, in the order they are written.
const KEYS: [&str; 10] = [
    "rtx-version",
    "rtx-build",
    "rtx-scene-hash",
    "rtx-assets-hash",
    "rtx-settings-hash",
    "rtx-seed",
    "rtx-spp",
    "rtx-resolution",
    "rtx-region",
    "rtx-tile",
];

/// This build of rtx: the git commit it was built from, and/or a hash of
/// its sources (see `build.rs`).
pub const BUILD_ID: &str = env!("RTX_BUILD_ID");

/// The provenance of one render.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Provenance {
    pub version: String,
    /// [`BUILD_ID`] of the renderer that wrote the image.
    pub build: String,
    /// FNV-1a 64-bit hash of the scene file's bytes, in hex.
    pub scene_hash: String,
    /// FNV-1a 64-bit hash of every asset (texture, mesh) the scene used.
    pub assets_hash: String,
    /// FNV-1a 64-bit hash of the render settings (camera, mode, sampling,
    /// depth, seed) after the command line's overrides.
    pub settings_hash: String,
    pub seed: String,
    pub samples_per_pixel: String,
    /// The full image's size, `WIDTHxHEIGHT`, also for a crop or tile.
    pub resolution: String,
    /// The pixels the file holds: `X,Y,WIDTH,HEIGHT` of the full image.
    pub region: String,
    /// `K/N` for tile K of a farm render of N tiles; empty otherwise.
    pub tile: String,
}

/// FNV-1a, 64-bit: a small, stable content hash (not cryptographic).
pub fn fnv1a_64(bytes: &[u8]) -> u64 {
    let mut hash = 0xcbf2_9ce4_8422_2325u64;
    for byte in bytes {
        hash ^= u64::from(*byte);
        hash = hash.wrapping_mul(0x0100_0000_01b3);
    }
    hash
}

/// The hash of the settings that decide a render's pixels. The thread
/// count (the `Multithread` flag) does not, so it is left out.
pub fn settings_hash(settings: &RenderSettings) -> u64 {
    let mut pixel_settings = settings.clone();
    pixel_settings.mode.multithread = false;
    fnv1a_64(format!("{pixel_settings:?}").as_bytes())
}

impl Provenance {
    /// The provenance of a full render of the scene whose file bytes hash
    /// to `scene_hash` ([`fnv1a_64`]) with `settings`.
    pub fn new(scene_hash: u64, settings: &RenderSettings) -> Self {
        let (width, height) = (settings.camera.width, settings.camera.height);
        Provenance {
            version: env!("CARGO_PKG_VERSION").to_string(),
            build: BUILD_ID.to_string(),
            scene_hash: format!("{scene_hash:016x}"),
            assets_hash: String::new(),
            settings_hash: format!("{:016x}", settings_hash(settings)),
            seed: settings.seed.to_string(),
            samples_per_pixel: settings.sampling.samples_per_pixel.to_string(),
            resolution: format!("{width}x{height}"),
            region: format!("0,0,{width},{height}"),
            tile: String::new(),
        }
    }

    /// The same provenance with the hash of the scene's assets.
    pub fn with_assets_hash(self, assets_hash: u64) -> Self {
        Provenance {
            assets_hash: format!("{assets_hash:016x}"),
            ..self
        }
    }

    /// The same provenance for a file that holds only `region`, as tile
    /// `index` of `count` when it is one.
    pub fn with_region(self, region: PixelRect, tile: Option<(u32, u32)>) -> Self {
        Provenance {
            region: format!("{},{},{},{}", region.x, region.y, region.width, region.height),
            tile: tile.map_or(String::new(), |(index, count)| format!("{index}/{count}")),
            ..self
        }
    }

    /// The region as a rectangle, if it parses.
    pub fn region_rect(&self) -> Option<PixelRect> {
        let parts: Vec<u32> = self
            .region
            .split(',')
            .map(|p| p.parse::<u32>())
            .collect::<Result<_, _>>()
            .ok()?;
        match parts.as_slice() {
            [x, y, width, height] => Some(PixelRect {
                x: *x,
                y: *y,
                width: *width,
                height: *height,
            }),
            _ => None,
        }
    }

    /// The full image's `(width, height)`, if it parses.
    pub fn resolution_size(&self) -> Option<(u32, u32)> {
        let (width, height) = self.resolution.split_once('x')?;
        Some((width.parse().ok()?, height.parse().ok()?))
    }

    /// `(index, count)` of a farm tile, if this is one.
    pub fn tile_index(&self) -> Option<(u32, u32)> {
        let (index, count) = self.tile.split_once('/')?;
        Some((index.parse().ok()?, count.parse().ok()?))
    }

    /// (keyword, value) pairs as stored in the PNG.
    pub fn entries(&self) -> [(&'static str, &str); 10] {
        [
            (KEYS[0], &self.version),
            (KEYS[1], &self.build),
            (KEYS[2], &self.scene_hash),
            (KEYS[3], &self.assets_hash),
            (KEYS[4], &self.settings_hash),
            (KEYS[5], &self.seed),
            (KEYS[6], &self.samples_per_pixel),
            (KEYS[7], &self.resolution),
            (KEYS[8], &self.region),
            (KEYS[9], &self.tile),
        ]
    }

    /// Rebuilds provenance from PNG text chunks; `None` if there is none.
    pub fn from_entries<'a>(entries: impl IntoIterator<Item = (&'a str, String)>) -> Option<Self> {
        let mut provenance = Provenance::default();
        let mut found = false;
        for (key, value) in entries {
            let slot = match key {
                "rtx-version" => &mut provenance.version,
                "rtx-build" => &mut provenance.build,
                "rtx-scene-hash" => &mut provenance.scene_hash,
                "rtx-assets-hash" => &mut provenance.assets_hash,
                "rtx-settings-hash" => &mut provenance.settings_hash,
                "rtx-seed" => &mut provenance.seed,
                "rtx-spp" => &mut provenance.samples_per_pixel,
                "rtx-resolution" => &mut provenance.resolution,
                "rtx-region" => &mut provenance.region,
                "rtx-tile" => &mut provenance.tile,
                _ => continue,
            };
            *slot = value;
            found = true;
        }
        found.then_some(provenance)
    }

    /// The fields that differ from `other`, by keyword.
    pub fn differences(&self, other: &Provenance) -> Vec<&'static str> {
        self.entries()
            .iter()
            .zip(other.entries().iter())
            .filter(|(a, b)| a.1 != b.1)
            .map(|(a, _)| a.0)
            .collect()
    }

    /// The fields that say which render this is (all but the region and
    /// tile) that differ from `other`: tiles of one render agree on all.
    pub fn render_differences(&self, other: &Provenance) -> Vec<&'static str> {
        self.differences(other)
            .into_iter()
            .filter(|key| !matches!(*key, "rtx-region" | "rtx-tile"))
            .collect()
    }
}

impl fmt::Display for Provenance {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "rtx {} ({}), scene hash {}, assets hash {}, settings hash {}, seed {}, {} spp, {}, region {}",
            self.version,
            self.build,
            self.scene_hash,
            if self.assets_hash.is_empty() {
                "none"
            } else {
                &self.assets_hash
            },
            self.settings_hash,
            self.seed,
            self.samples_per_pixel,
            self.resolution,
            self.region,
        )?;
        if !self.tile.is_empty() {
            write!(f, ", tile {}", self.tile)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv_matches_published_vectors() {
        assert_eq!(fnv1a_64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a_64(b"a"), 0xaf63_dc4c_8601_ec8c);
    }

    #[test]
    fn entries_round_trip_and_differences_are_named() {
        let settings =
            crate::scene::load_scene_text("(objects: [])", "a.ron", &crate::scene::SceneOverrides::default())
                .expect("valid")
                .settings;
        let a = Provenance::new(fnv1a_64(b"(objects: [])"), &settings);
        let back =
            Provenance::from_entries(a.entries().iter().map(|(k, v)| (*k, v.to_string()))).expect("some");
        assert_eq!(back, a);
        let mut more_samples = settings.clone();
        more_samples.sampling.samples_per_pixel = 16;
        let b = Provenance::new(fnv1a_64(b"(objects: [Sphere()])"), &more_samples);
        assert_eq!(
            a.differences(&b),
            vec!["rtx-scene-hash", "rtx-settings-hash", "rtx-spp"]
        );
        let tile = a.clone().with_region(
            PixelRect {
                x: 0,
                y: 8,
                width: 4,
                height: 2,
            },
            Some((3, 8)),
        );
        assert_eq!(tile.tile_index(), Some((3, 8)));
        assert!(tile.render_differences(&a).is_empty());
        assert_eq!(a.differences(&tile), vec!["rtx-region", "rtx-tile"]);
    }
}
