//! Where a rendered image came from, stored in the PNG files rtx writes.
//!
//! A failing snapshot should say whether the scene, the settings or the
//! renderer changed. Each PNG carries iTXt chunks with the rtx version, a
//! hash of the scene file's bytes, the seed, samples per pixel, resolution
//! and the command line; `rtx diff` prints both files' provenance when they
//! differ. (BMP has no place for text, so BMP output carries none.)

use std::fmt;

/// Text chunk keywords, in the order they are written.
const KEYS: [&str; 6] = [
    "rtx-version",
    "rtx-scene-hash",
    "rtx-seed",
    "rtx-spp",
    "rtx-resolution",
    "rtx-command",
];

/// The provenance of one render.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Provenance {
    pub version: String,
    /// FNV-1a 64-bit hash of the scene file's bytes, in hex.
    pub scene_hash: String,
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
            scene_hash: format!("{scene_hash:016x}"),
            seed: seed.to_string(),
            samples_per_pixel: samples_per_pixel.to_string(),
            resolution: format!("{width}x{height}"),
            command: command.to_string(),
        }
    }

    /// (keyword, value) pairs as stored in the PNG.
    pub fn entries(&self) -> [(&'static str, &str); 6] {
        [
            (KEYS[0], &self.version),
            (KEYS[1], &self.scene_hash),
            (KEYS[2], &self.seed),
            (KEYS[3], &self.samples_per_pixel),
            (KEYS[4], &self.resolution),
            (KEYS[5], &self.command),
        ]
    }

    /// Rebuilds provenance from PNG text chunks; `None` if there is none.
    pub fn from_entries<'a>(entries: impl IntoIterator<Item = (&'a str, String)>) -> Option<Self> {
        let mut provenance = Provenance::default();
        let mut found = false;
        for (key, value) in entries {
            let slot = match key {
                "rtx-version" => &mut provenance.version,
                "rtx-scene-hash" => &mut provenance.scene_hash,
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
            "rtx {}, scene hash {}, seed {}, {} spp, {}, command: {}",
            self.version, self.scene_hash, self.seed, self.samples_per_pixel, self.resolution, self.command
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
