//! Writing figures to files: format from the extension, atomic replace.

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use plotters::coord::Shift;
use plotters::prelude::{DrawingArea, DrawingBackend, IntoDrawingArea};
use plotters::style::colors::WHITE;

use crate::backend::{ActiveGuard, Kind, PngCanvas, SvgCanvas};
pub use crate::error::DrawError;
use crate::fonts::ensure_fonts;

/// Default figure size in pixels (PNG pixels; SVG user units).
pub const DEFAULT_SIZE: (u32, u32) = (1200, 800);

/// Errors from rendering or writing a figure.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The output path's extension is not `.png` or `.svg`.
    #[error("unsupported figure file extension in '{}': allowed extensions are .png and .svg", path.display())]
    BadExtension {
        /// The offending path.
        path: PathBuf,
    },
    /// The figure's data is inconsistent (for example a heat map whose value
    /// count is not rows × cols).
    #[error("invalid figure data for '{}': {message}", path.display())]
    InvalidData {
        /// The figure being written.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// plotters failed while drawing or encoding.
    #[error("drawing '{}' failed: {message}", path.display())]
    Draw {
        /// The figure being written.
        path: PathBuf,
        /// plotters' error, as text.
        message: String,
    },
    /// Creating, writing or renaming the file failed.
    #[error("I/O error writing '{}': {source}", path.display())]
    Io {
        /// The path involved.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
}

impl DrawError {
    fn with_path(self, path: &Path) -> PlotError {
        match self {
            DrawError::InvalidData(message) => PlotError::InvalidData { path: path.to_path_buf(), message },
            DrawError::Backend(message) => PlotError::Draw { path: path.to_path_buf(), message },
        }
    }
}

/// Output file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Raster PNG.
    Png,
    /// Vector SVG.
    Svg,
}

impl Format {
    /// Format from a path's extension (case-insensitive `png` / `svg`).
    pub fn from_path(path: &Path) -> Result<Format, PlotError> {
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("png") => Ok(Format::Png),
            Some("svg") => Ok(Format::Svg),
            _ => Err(PlotError::BadExtension { path: path.to_path_buf() }),
        }
    }

    fn extension(self) -> &'static str {
        match self {
            Format::Png => "png",
            Format::Svg => "svg",
        }
    }
}

/// Something that can be drawn onto a plotters drawing area and saved.
///
/// All figure types in this crate implement it; their inherent `save` and
/// `save_png_and_svg` methods call [`save`] and [`save_png_and_svg`].
pub trait Figure {
    /// Size in pixels used when saving.
    fn size(&self) -> (u32, u32);

    /// Draw the whole figure onto `area` (which is already filled white).
    /// Fonts are registered by the caller ([`save`] does it).
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), DrawError>;
}

static TMP_COUNTER: AtomicU64 = AtomicU64::new(0);

fn temp_path_for(path: &Path, format: Format) -> PathBuf {
    let n = TMP_COUNTER.fetch_add(1, Ordering::Relaxed);
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "figure".to_string());
    // Keep the real extension last: the PNG encoder picks the format from it.
    let tmp_name = format!(".{name}.{}-{n}.tmp.{}", std::process::id(), format.extension());
    path.with_file_name(tmp_name)
}

/// Render `figure` to `path`, PNG or SVG by the extension.
///
/// Parent directories are created. The figure is written to a temporary file
/// in the same directory and renamed over `path` when complete, so a reader
/// never sees a half-written figure. Returns `path` as a `PathBuf`.
pub fn save<F: Figure + ?Sized>(figure: &F, path: impl AsRef<Path>) -> Result<PathBuf, PlotError> {
    let path = path.as_ref();
    let format = Format::from_path(path)?;
    if path.file_name().is_none() {
        return Err(PlotError::BadExtension { path: path.to_path_buf() });
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        fs::create_dir_all(dir).map_err(|source| PlotError::Io { path: dir.to_path_buf(), source })?;
    }
    ensure_fonts();
    let tmp = temp_path_for(path, format);
    let result = write_tmp(figure, path, &tmp, format)
        .and_then(|()| fs::rename(&tmp, path).map_err(|source| PlotError::Io { path: path.to_path_buf(), source }));
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result.map(|()| path.to_path_buf())
}

fn write_tmp<F: Figure + ?Sized>(figure: &F, path: &Path, tmp: &Path, format: Format) -> Result<(), PlotError> {
    let size = figure.size();
    if size.0 < 50 || size.1 < 50 {
        return Err(PlotError::InvalidData {
            path: path.to_path_buf(),
            message: format!("figure size {}x{} is too small", size.0, size.1),
        });
    }
    match format {
        Format::Png => {
            let _active = ActiveGuard::new(Kind::Png);
            let root = PngCanvas::new(tmp, size).into_drawing_area();
            draw_root(figure, &root).map_err(|e| e.with_path(path))?;
            root.present().map_err(|e| DrawError::from(e).with_path(path))?;
        }
        Format::Svg => {
            let _active = ActiveGuard::new(Kind::Svg);
            let mut svg = String::new();
            {
                let root = SvgCanvas::new(&mut svg, size).into_drawing_area();
                draw_root(figure, &root).map_err(|e| e.with_path(path))?;
                root.present().map_err(|e| DrawError::from(e).with_path(path))?;
            }
            fs::write(tmp, &svg).map_err(|source| PlotError::Io { path: tmp.to_path_buf(), source })?;
        }
    }
    Ok(())
}

fn draw_root<F: Figure + ?Sized, DB: DrawingBackend>(
    figure: &F,
    root: &DrawingArea<DB, Shift>,
) -> Result<(), DrawError> {
    root.fill(&WHITE)?;
    figure.draw(root)
}

/// Write `base.png` and `base.svg`; returns the two paths, PNG first.
///
/// A `.png` or `.svg` extension on `base` is replaced; anything else is
/// kept as part of the name (`sigma_0.5` gives `sigma_0.5.png`).
pub fn save_png_and_svg<F: Figure + ?Sized>(figure: &F, base: impl AsRef<Path>) -> Result<[PathBuf; 2], PlotError> {
    let base = base.as_ref();
    let stem = if Format::from_path(base).is_ok() { base.with_extension("") } else { base.to_path_buf() };
    let with = |ext: &str| {
        let mut s = stem.clone().into_os_string();
        s.push(".");
        s.push(ext);
        PathBuf::from(s)
    };
    let png = save(figure, with("png"))?;
    let svg = save(figure, with("svg"))?;
    Ok([png, svg])
}

/// Implements inherent `save` / `save_png_and_svg` for a figure type so
/// callers need not import the [`Figure`] trait.
macro_rules! impl_save {
    ($ty:ty) => {
        impl $ty {
            /// Render to `path`; the format (PNG or SVG) follows the
            /// extension. Written atomically (temporary file + rename).
            pub fn save(&self, path: impl AsRef<std::path::Path>) -> Result<std::path::PathBuf, $crate::PlotError> {
                $crate::output::save(self, path)
            }

            /// Render to both `base.png` and `base.svg`; returns the paths.
            pub fn save_png_and_svg(
                &self,
                base: impl AsRef<std::path::Path>,
            ) -> Result<[std::path::PathBuf; 2], $crate::PlotError> {
                $crate::output::save_png_and_svg(self, base)
            }
        }
    };
}
pub(crate) use impl_save;
