//! PNG charts that render on a bare machine.
//!
//! All text is drawn with DejaVu Sans, embedded in the binary and registered
//! with plotters' `ab_glyph` backend, so no system font (nor fontconfig) is
//! needed. A PNG holds one or more charts stacked vertically; each chart has
//! its own axes, which are ranged automatically.
//!
//! Values are plotted as given: pass SI values and put the unit in the axis
//! label, e.g. `"Time (s)"`, `"Acceleration (m/s²)"`, `"PSD ((m/s²)²/Hz)"`.
//!
//! ```no_run
//! use railmon_sim::plot::{write_png, Chart};
//! use railmon_sim::signal::welch::welch_psd;
//! # let (t, acc): (Vec<f64>, Vec<f64>) = (vec![], vec![]);
//! let (f, psd) = welch_psd(&acc, 200.0, 1024);
//! let charts = [
//!     Chart::new("Carbody acceleration", "Time (s)", "Acceleration (m/s²)")
//!         .with_series("carbody", &t, &acc),
//!     Chart::new("Spectrum of carbody acceleration", "Frequency (Hz)", "PSD ((m/s²)²/Hz)")
//!         .with_series("carbody", &f, &psd)
//!         .log_y(),
//! ];
//! write_png("accel.png".as_ref(), &charts, 1200, 400)?;
//! # Ok::<(), railmon_sim::plot::PlotError>(())
//! ```

mod render;

pub use render::render_rgb;

use std::fmt;
use std::io;
use std::path::{Path, PathBuf};

use plotters::backend::{BitMapBackend, DrawingBackend};

/// The font family name the embedded font is registered under.
pub const FONT_FAMILY: &str = "railmon-dejavu-sans";

/// One line on a chart: `y` against `x`, in SI units.
///
/// A point is skipped, and the line broken there, when either coordinate is
/// NaN, infinite or larger in magnitude than 1e300, or (on a log axis) not
/// positive or more than 300 decades below the largest value. Points beyond the shorter of `x` and `y` are ignored. A point
/// with no neighbour on either side is drawn as a dot.
#[derive(Debug, Clone, Copy)]
pub struct Series<'a> {
    /// Legend text; shown when the chart has more than one series.
    pub label: &'a str,
    pub x: &'a [f64],
    pub y: &'a [f64],
}

/// One chart: axes, grid, optional title, one or more series.
#[derive(Debug, Clone)]
pub struct Chart<'a> {
    /// Drawn above the chart; empty for none.
    pub title: &'a str,
    /// Axis descriptions, with units: `"Time (s)"`.
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub series: Vec<Series<'a>>,
    /// Logarithmic axes (decades); non-positive values are skipped.
    pub log_x: bool,
    pub log_y: bool,
}

impl<'a> Chart<'a> {
    /// A chart with linear axes and no series yet.
    pub fn new(title: &'a str, x_label: &'a str, y_label: &'a str) -> Self {
        Self {
            title,
            x_label,
            y_label,
            series: Vec::new(),
            log_x: false,
            log_y: false,
        }
    }

    /// Adds a series.
    pub fn with_series(mut self, label: &'a str, x: &'a [f64], y: &'a [f64]) -> Self {
        self.series.push(Series { label, x, y });
        self
    }

    /// Makes the x axis logarithmic.
    pub fn log_x(mut self) -> Self {
        self.log_x = true;
        self
    }

    /// Makes the y axis logarithmic.
    pub fn log_y(mut self) -> Self {
        self.log_y = true;
        self
    }
}

/// Why a plot could not be made.
#[derive(Debug)]
pub enum PlotError {
    /// No chart was given.
    NoCharts,
    /// The image would be empty or unreasonably large.
    BadSize { width_px: u32, height_px: u64 },
    /// The embedded font could not be registered.
    Font,
    /// plotters failed while drawing or encoding.
    Draw(String),
    /// The PNG could not be written.
    Io { path: PathBuf, source: io::Error },
}

/// A plot that cannot be written is the user's to fix where its path is
/// (see [`output_error`](crate::io::output::output_error)).
impl From<PlotError> for crate::error::Failure {
    fn from(e: PlotError) -> Self {
        match e {
            PlotError::Io { path, source } => crate::io::output::output_error(&path, &source),
            other => crate::error::Failure::Other(other.to_string()),
        }
    }
}

impl fmt::Display for PlotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlotError::NoCharts => write!(f, "nothing to plot: no charts given"),
            PlotError::BadSize {
                width_px,
                height_px,
            } => write!(
                f,
                "bad image size {width_px}×{height_px} px: each side must be at least {} px and the image at most {} pixels",
                render::MIN_SIDE_PX,
                render::MAX_PIXELS
            ),
            PlotError::Font => write!(f, "the embedded plot font could not be loaded"),
            PlotError::Draw(reason) => write!(f, "drawing the plot failed: {reason}"),
            PlotError::Io { path, source } => {
                write!(f, "cannot write plot {}: {source}", path.display())
            }
        }
    }
}

impl std::error::Error for PlotError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            PlotError::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// Writes `charts`, stacked top to bottom, as one PNG of
/// `width_px` × (`height_per_chart_px` × number of charts) pixels.
///
/// The image is written to a temporary file in the same directory and renamed
/// over `path`, so a failure never leaves a half-written PNG behind.
pub fn write_png(
    path: &Path,
    charts: &[Chart],
    width_px: u32,
    height_per_chart_px: u32,
) -> Result<(), PlotError> {
    let rgb = render_rgb(charts, width_px, height_per_chart_px)?;
    let height_px = height_per_chart_px * charts.len() as u32; // checked by render_rgb

    let io_err = |source: io::Error| PlotError::Io {
        path: path.to_owned(),
        source,
    };
    // A device is no place for a plot (a rename would replace it).
    if crate::io::output::is_device(path) {
        return Err(io_err(io::ErrorKind::Unsupported.into()));
    }
    // The image encoder picks the format from the extension: keep ".png".
    let tmp = crate::io::output::temp_beside(path, ".png").map_err(io_err)?;
    let _registered = crate::io::output_set::staged(tmp.path()); // removed on Ctrl-C
    {
        let mut backend = BitMapBackend::new(tmp.path(), (width_px, height_px));
        backend
            .blit_bitmap((0, 0), (width_px, height_px), &rgb)
            .map_err(|e| PlotError::Draw(e.to_string()))?;
        backend
            .present()
            .map_err(|e| PlotError::Draw(format!("encoding {}: {e}", path.display())))?;
    }
    // tempfile creates files readable by the owner only; a plot is not secret.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(tmp.path(), std::fs::Permissions::from_mode(0o644))
            .map_err(io_err)?;
    }
    tmp.persist(path).map_err(|e| io_err(e.error))?;
    Ok(())
}
