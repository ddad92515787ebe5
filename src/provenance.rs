//! Where a rendered image came from, stored in the PNG files rtx writes.
//!
//! A failing snapshot should say whether the scene, the settings or the
//! renderer changed. Each PNG carries iTXt chunks with the rtx version and
//! build (git commit and/or a hash of the sources), a hash of the scene
//! file's bytes and one of every asset it used, the seed, samples per
//! pixel, resolution and the command line; `rtx diff` prints both files' provenance when they
//! differ. (BMP has no place for text, so BMP output carries none.)

use std::fmt;

/// Text chunk keywords, in the order they are written.
const KEYS: [&str; 8] = [
    "rtx-version",
    "rtx-build",
    "rtx-scene-hash",
    "rtx-assets-hash",
    "rtx-seed",
    "rtx-spp",
    "rtx-resolution",
    "rtx-command",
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
    pub seed: String,
    pub samples_per_pixel: String,
    pub resolution: String,
    pub command: String,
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

impl Provenance {
    /// `scene_hash` is [`fnv1a_64`] of the scene file's bytes.
    pub fn new(
        scene_hash: u64,
        seed: u64,
        samples_per_pixel: u32,
        width: u32,
        height: u32,
        command: &str,
    ) -> Self {
        Provenance {
            version: env!("CARGO_PKG_VERSION").to_string(),
            build: BUILD_ID.to_string(),
            scene_hash: format!("{scene_hash:016x}"),
            assets_hash: String::new(),
            seed: seed.to_string(),
            samples_per_pixel: samples_per_pixel.to_string(),
            resolution: format!("{width}x{height}"),
            command: command.to_string(),
        }
    }

    /// The same provenance with the hash of the scene's assets.
    pub fn with_assets_hash(self, assets_hash: u64) -> Self {
        Provenance {
            assets_hash: format!("{assets_hash:016x}"),
            ..self
        }
    }

    /// (keyword, value) pairs as stored in the PNG.
    pub fn entries(&self) -> [(&'static str, &str); 8] {
        [
            (KEYS[0], &self.version),
            (KEYS[1], &self.build),
            (KEYS[2], &self.scene_hash),
            (KEYS[3], &self.assets_hash),
            (KEYS[4], &self.seed),
            (KEYS[5], &self.samples_per_pixel),
            (KEYS[6], &self.resolution),
            (KEYS[7], &self.command),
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
                "rtx-seed" => &mut provenance.seed,
                "rtx-spp" => &mut provenance.samples_per_pixel,
                "rtx-resolution" => &mut provenance.resolution,
                "rtx-command" => &mut provenance.command,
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
}

impl fmt::Display for Provenance {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "rtx {} ({}), scene hash {}, assets hash {}, seed {}, {} spp, {}, command: {}",
            self.version,
            self.build,
            self.scene_hash,
            if self.assets_hash.is_empty() {
                "none"
            } else {
                &self.assets_hash
            },
            self.seed,
            self.samples_per_pixel,
            self.resolution,
            self.command
        )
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
        let a = Provenance::new(
            fnv1a_64(b"(objects: [])"),
            1,
            4,
            64,
            48,
            "rtx render a.ron -o a.png",
        );
        let back =
            Provenance::from_entries(a.entries().iter().map(|(k, v)| (*k, v.to_string()))).expect("some");
        assert_eq!(back, a);
        let b = Provenance::new(
            fnv1a_64(b"(objects: [Sphere()])"),
            1,
            16,
            64,
            48,
            "rtx render a.ron -o a.png",
        );
        assert_eq!(a.differences(&b), vec!["rtx-scene-hash", "rtx-spp"]);
    }
}
