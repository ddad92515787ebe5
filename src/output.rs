//! Writing images: format from the file extension (or `--format`),
//! atomically.
//!
//! - `.png`: 8-bit sRGB, with provenance text chunks (the default);
//! - `--format png16`: 16-bit sRGB PNG, with provenance;
//! - `.bmp`: 8-bit sRGB, no provenance (BMP has no place for text);
//! - `.exr`: linear RGB, 32-bit float, unclamped: what compositors and a
//!   merge of tiles before tone mapping need.
//!
//! The image is encoded in memory, written to a temporary file beside the
//! target and renamed over it only once complete, so a failed or
//! interrupted render never leaves a truncated file and never clobbers an
//! existing one.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::provenance::Provenance;

/// The image formats rtx writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputFormat {
    Png,
    Png16,
    Bmp,
    Exr,
}

#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("cannot write {}: unsupported extension {extension:?}; use .png, .bmp or .exr", path.display())]
    UnsupportedExtension { path: PathBuf, extension: String },
    /// The cause is in the message only, so it is printed once.
    #[error("cannot write {}: {cause}", path.display())]
    Io { path: PathBuf, cause: std::io::Error },
    #[error("cannot encode {}: {message}", path.display())]
    Encode { path: PathBuf, message: String },
}

impl OutputFormat {
    /// The format named by `path`'s extension (case-insensitive).
    pub fn from_path(path: &Path) -> Result<OutputFormat, OutputError> {
        let extension = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        match extension.as_str() {
            "png" => Ok(OutputFormat::Png),
            "bmp" => Ok(OutputFormat::Bmp),
            "exr" => Ok(OutputFormat::Exr),
            _ => Err(OutputError::UnsupportedExtension {
                path: path.to_path_buf(),
                extension,
            }),
        }
    }
}

/// Writes a linear film to `path` in `format` (or the extension's), with
/// `provenance` where the format has room for it.
pub fn write_film_atomically(
    path: &Path,
    format: Option<OutputFormat>,
    film: &crate::film::Framebuffer,
    provenance: Option<&Provenance>,
) -> Result<(), OutputError> {
    let format = match format {
        Some(format) => format,
        None => OutputFormat::from_path(path)?,
    };
    let encode_error = |message: String| OutputError::Encode {
        path: path.to_path_buf(),
        message,
    };
    match format {
        OutputFormat::Png | OutputFormat::Bmp => write_encoded(
            path,
            format,
            film.width,
            film.height,
            &film.to_srgb8(),
            provenance,
        ),
        OutputFormat::Png16 => {
            let samples: Vec<u16> = film
                .pixels
                .iter()
                .flat_map(|c| [c.x, c.y, c.z])
                .map(crate::color::encode_srgb16)
                .collect();
            let big_endian: Vec<u8> = samples.iter().flat_map(|v| v.to_be_bytes()).collect();
            let bytes = encode_png(
                film.width,
                film.height,
                png::BitDepth::Sixteen,
                &big_endian,
                provenance,
            )
            .map_err(encode_error)?;
            write_bytes_atomically(path, &bytes)
        }
        OutputFormat::Exr => {
            // Native-endian f32 bytes, as the encoder takes them.
            let samples: Vec<u8> = film
                .pixels
                .iter()
                .flat_map(|c| [c.x, c.y, c.z])
                .flat_map(|v| (if v.is_finite() { v as f32 } else { 0.0 }).to_ne_bytes())
                .collect();
            let mut bytes = Vec::new();
            let encoder = image::codecs::openexr::OpenExrEncoder::new(std::io::Cursor::new(&mut bytes));
            image::ImageEncoder::write_image(
                encoder,
                &samples,
                film.width,
                film.height,
                image::ExtendedColorType::Rgb32F,
            )
            .map_err(|e| encode_error(e.to_string()))?;
            write_bytes_atomically(path, &bytes)
        }
    }
}

/// An 8-bit PNG of a film, in memory, without provenance: for the
/// `rtx watch` preview page.
pub fn png_bytes(film: &crate::film::Framebuffer) -> Result<Vec<u8>, String> {
    encode_png(
        film.width,
        film.height,
        png::BitDepth::Eight,
        &film.to_srgb8(),
        None,
    )
}

/// Writes RGB PNG samples as they are stored (8-bit, or 16-bit
/// big-endian) with `provenance`: for merged farm tiles, through the same
/// encoder as a render's PNG, so the same pixels give the same bytes.
pub fn write_png_samples_atomically(
    path: &Path,
    width: u32,
    height: u32,
    sixteen_bit: bool,
    samples: &[u8],
    provenance: Option<&Provenance>,
) -> Result<(), OutputError> {
    let depth = if sixteen_bit {
        png::BitDepth::Sixteen
    } else {
        png::BitDepth::Eight
    };
    let bytes =
        encode_png(width, height, depth, samples, provenance).map_err(|message| OutputError::Encode {
            path: path.to_path_buf(),
            message,
        })?;
    write_bytes_atomically(path, &bytes)
}

/// A PNG of RGB `data` (8-bit samples, or 16-bit big-endian ones) with
/// the provenance text chunks.
fn encode_png(
    width: u32,
    height: u32,
    depth: png::BitDepth,
    data: &[u8],
    provenance: Option<&Provenance>,
) -> Result<Vec<u8>, String> {
    let mut bytes = Vec::new();
    let mut encoder = png::Encoder::new(&mut bytes, width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(depth);
    encoder.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
    for (key, value) in provenance.map(Provenance::entries).into_iter().flatten() {
        encoder
            .add_itxt_chunk(key.to_string(), value.to_string())
            .map_err(|e| e.to_string())?;
    }
    let mut writer = encoder.write_header().map_err(|e| e.to_string())?;
    writer.write_image_data(data).map_err(|e| e.to_string())?;
    writer.finish().map_err(|e| e.to_string())?;
    Ok(bytes)
}

/// Writes 8-bit sRGB pixels (`width * height * 3` bytes) to `path`; a PNG
/// also gets the `provenance` text chunks.
pub fn write_image_atomically(
    path: &Path,
    width: u32,
    height: u32,
    rgb: &[u8],
    provenance: Option<&Provenance>,
) -> Result<(), OutputError> {
    let format = OutputFormat::from_path(path)?;
    write_encoded(path, format, width, height, rgb, provenance)
}

/// Writes the samples each pixel took as a grey image: black for the
/// fewest in the map, white for the most, log-scaled between (passes
/// double the count). Returns the fewest and the most.
pub fn write_samples_map_atomically(
    path: &Path,
    maps: &crate::render::PixelMaps,
) -> Result<(u32, u32), OutputError> {
    let fewest = maps.samples.iter().copied().min().unwrap_or(1).max(1);
    let most = maps.samples.iter().copied().max().unwrap_or(1).max(1);
    let range = (f64::from(most) / f64::from(fewest)).log2();
    let grey: Vec<u8> = maps
        .samples
        .iter()
        .map(|&n| {
            if range > 0.0 {
                let level = (f64::from(n.max(1)) / f64::from(fewest)).log2() / range;
                (level.clamp(0.0, 1.0) * 255.0).round() as u8
            } else {
                255
            }
        })
        .collect();
    write_grey_atomically(path, maps.width, maps.height, &grey)?;
    Ok((fewest, most))
}

/// Writes each pixel's estimated standard error as a grey image: linear in
/// the error, mid-grey at `scale`, white at twice `scale` or more.
pub fn write_noise_map_atomically(
    path: &Path,
    maps: &crate::render::PixelMaps,
    scale: f64,
) -> Result<(), OutputError> {
    let grey: Vec<u8> = maps
        .standard_error
        .iter()
        .map(|&error| {
            if scale > 0.0 {
                ((f64::from(error) / (2.0 * scale)).clamp(0.0, 1.0) * 255.0).round() as u8
            } else {
                0
            }
        })
        .collect();
    write_grey_atomically(path, maps.width, maps.height, &grey)
}

fn write_grey_atomically(path: &Path, width: u32, height: u32, grey: &[u8]) -> Result<(), OutputError> {
    let rgb: Vec<u8> = grey.iter().flat_map(|&g| [g, g, g]).collect();
    write_image_atomically(path, width, height, &rgb, None)
}

/// Encodes 8-bit sRGB pixels as `format` (PNG or BMP) and writes them.
fn write_encoded(
    path: &Path,
    format: OutputFormat,
    width: u32,
    height: u32,
    rgb: &[u8],
    provenance: Option<&Provenance>,
) -> Result<(), OutputError> {
    if rgb.len() != width as usize * height as usize * 3 {
        return Err(OutputError::Encode {
            path: path.to_path_buf(),
            message: format!("{} bytes do not make a {width}x{height} RGB image", rgb.len()),
        });
    }
    // Encode in memory first: the temporary file exists only while the
    // finished bytes are written, so an interrupted encode leaves nothing.
    let encoded = encode(format, width, height, rgb, provenance).map_err(|message| OutputError::Encode {
        path: path.to_path_buf(),
        message,
    })?;
    write_bytes_atomically(path, &encoded)
}

/// Writes finished file bytes through a temporary file and a rename.
fn write_bytes_atomically(path: &Path, encoded: &[u8]) -> Result<(), OutputError> {
    let io_error = |cause| OutputError::Io {
        path: path.to_path_buf(),
        cause,
    };
    let directory = match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let file_name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    remove_stale_temporaries(&directory, &file_name);
    // Unique per process and per write, so two threads writing the same
    // path never share a temporary file.
    static WRITES: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let write = WRITES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let temporary = directory.join(format!(
        ".{file_name}{TEMPORARY_MARK}{}-{write}",
        std::process::id()
    ));
    if let Ok(mut live) = LIVE_TEMPORARIES.lock() {
        live.push(temporary.clone());
    }
    let result = (|| {
        let file = std::fs::File::create(&temporary).map_err(io_error)?;
        let mut writer = BufWriter::new(file);
        writer.write_all(encoded).map_err(io_error)?;
        let file = writer
            .into_inner()
            .map_err(|error| io_error(error.into_error()))?;
        file.sync_all().map_err(io_error)?;
        std::fs::rename(&temporary, path).map_err(io_error)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&temporary);
    }
    if let Ok(mut live) = LIVE_TEMPORARIES.lock() {
        live.retain(|path| *path != temporary);
    }
    result
}

/// Temporary files being written now, for [`remove_live_temporaries`].
/// Touched twice per image written, never while rendering.
static LIVE_TEMPORARIES: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

/// Removes the temporary files of writes in progress: for a Ctrl-C or
/// SIGTERM handler, so an interrupted write leaves nothing behind (the old
/// output, if any, is untouched).
pub fn remove_live_temporaries() {
    if let Ok(live) = LIVE_TEMPORARIES.lock() {
        for path in live.iter() {
            let _ = std::fs::remove_file(path);
        }
    }
}

/// What marks rtx's temporary files: `.NAME.rtx-tmp-PID-N`.
const TEMPORARY_MARK: &str = ".rtx-tmp-";

/// Removes temporary files for `file_name` left by rtx processes that no
/// longer run (killed during a write). Where processes cannot be looked up
/// (no `/proc`), nothing is removed.
fn remove_stale_temporaries(directory: &Path, file_name: &str) {
    if !Path::new("/proc/self").exists() {
        return;
    }
    let prefix = format!(".{file_name}{TEMPORARY_MARK}");
    let Ok(entries) = std::fs::read_dir(directory) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some(rest) = name.strip_prefix(&prefix) else {
            continue;
        };
        let pid = rest.split('-').next().and_then(|p| p.parse::<u32>().ok());
        if let Some(pid) = pid
            && pid != std::process::id()
            && !Path::new(&format!("/proc/{pid}")).exists()
        {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

fn encode(
    format: OutputFormat,
    width: u32,
    height: u32,
    rgb: &[u8],
    provenance: Option<&Provenance>,
) -> Result<Vec<u8>, String> {
    let mut bytes = Vec::new();
    match format {
        OutputFormat::Png => {
            bytes = encode_png(width, height, png::BitDepth::Eight, rgb, provenance)?;
        }
        OutputFormat::Png16 | OutputFormat::Exr => {
            return Err("16-bit PNG and EXR are written from the linear film".to_string());
        }
        OutputFormat::Bmp => {
            let image = image::RgbImage::from_raw(width, height, rgb.to_vec())
                .ok_or_else(|| "pixel buffer does not match the size".to_string())?;
            image
                .write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Bmp)
                .map_err(|e| e.to_string())?;
        }
    }
    Ok(bytes)
}

/// The provenance stored in a PNG file's text chunks, if any.
pub fn read_provenance(bytes: &[u8]) -> Option<Provenance> {
    let reader = png::Decoder::new(std::io::Cursor::new(bytes)).read_info().ok()?;
    let info = reader.info();
    let entries: Vec<(String, String)> = info
        .utf8_text
        .iter()
        .filter_map(|chunk| chunk.get_text().ok().map(|text| (chunk.keyword.clone(), text)))
        .chain(
            info.uncompressed_latin1_text
                .iter()
                .map(|chunk| (chunk.keyword.clone(), chunk.text.clone())),
        )
        .collect();
    Provenance::from_entries(entries.iter().map(|(k, v)| (k.as_str(), v.clone())))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_carries_provenance_and_bmp_is_plain() {
        let dir = std::env::temp_dir().join(format!("rtx-output-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let provenance = Provenance {
            scene_hash: "0000000000000007".to_string(),
            seed: "3".to_string(),
            ..Provenance::default()
        };
        let rgb = [255, 0, 0, 0, 0, 255];
        let png = dir.join("a.png");
        write_image_atomically(&png, 2, 1, &rgb, Some(&provenance)).expect("png");
        let bytes = std::fs::read(&png).expect("read");
        assert_eq!(read_provenance(&bytes), Some(provenance.clone()));
        let decoded = image::load_from_memory(&bytes).expect("decodes").to_rgb8();
        assert_eq!(decoded.as_raw().as_slice(), &rgb);
        let bmp = dir.join("a.bmp");
        write_image_atomically(&bmp, 2, 1, &rgb, Some(&provenance)).expect("bmp");
        let decoded = image::open(&bmp).expect("decodes").to_rgb8();
        assert_eq!(decoded.as_raw().as_slice(), &rgb);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn format_follows_the_extension() {
        assert_eq!(
            OutputFormat::from_path(Path::new("a/b.PNG")).ok(),
            Some(OutputFormat::Png)
        );
        assert_eq!(
            OutputFormat::from_path(Path::new("b.bmp")).ok(),
            Some(OutputFormat::Bmp)
        );
        assert!(OutputFormat::from_path(Path::new("b.jpg")).is_err());
        assert!(OutputFormat::from_path(Path::new("noextension")).is_err());
    }
}
