//! Writing images: format from the file extension, atomically.
//!
//! The image is encoded into a temporary file beside the target and renamed
//! over it only once complete, so a failed or interrupted render never leaves
//! a truncated file and never clobbers an existing one.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// The image formats rtx writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputFormat {
    Png,
    Bmp,
}

#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("cannot write {}: unsupported extension {extension:?}; use .png or .bmp", path.display())]
    UnsupportedExtension { path: PathBuf, extension: String },
    #[error("cannot write {}: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },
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
            _ => Err(OutputError::UnsupportedExtension {
                path: path.to_path_buf(),
                extension,
            }),
        }
    }

    fn image_format(self) -> image::ImageFormat {
        match self {
            OutputFormat::Png => image::ImageFormat::Png,
            OutputFormat::Bmp => image::ImageFormat::Bmp,
        }
    }
}

/// Writes 8-bit sRGB pixels (`width * height * 3` bytes) to `path`.
pub fn write_image_atomically(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<(), OutputError> {
    let format = OutputFormat::from_path(path)?;
    let io_error = |source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    };
    let directory = match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let file_name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let temporary = directory.join(format!(".{file_name}.rtx-tmp-{}", std::process::id()));
    let result = (|| {
        let file = std::fs::File::create(&temporary).map_err(io_error)?;
        let mut writer = BufWriter::new(file);
        let image =
            image::RgbImage::from_raw(width, height, rgb.to_vec()).ok_or_else(|| OutputError::Encode {
                path: path.to_path_buf(),
                message: format!("{} bytes do not make a {width}x{height} RGB image", rgb.len()),
            })?;
        let mut encoded = std::io::Cursor::new(Vec::new());
        image
            .write_to(&mut encoded, format.image_format())
            .map_err(|error| OutputError::Encode {
                path: path.to_path_buf(),
                message: error.to_string(),
            })?;
        writer.write_all(encoded.get_ref()).map_err(io_error)?;
        let file = writer
            .into_inner()
            .map_err(|error| io_error(error.into_error()))?;
        file.sync_all().map_err(io_error)?;
        std::fs::rename(&temporary, path).map_err(io_error)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&temporary);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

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
