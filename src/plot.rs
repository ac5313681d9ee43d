//! The one error of the SVG charts: [`scanline::plot_svg`](crate::scanline::plot_svg),
//! [`normals_plot::profile_normals_svg`](crate::normals_plot::profile_normals_svg) and
//! [`accuracy::error_vs_time_svg`](crate::accuracy::error_vs_time_svg).

use plotters::drawing::DrawingAreaErrorKind;

/// An SVG chart could not be drawn: the error of `plotters`' SVG backend, shown as its own message. The charts
/// are drawn into a `String`, which does not fail, and with `plotters`' built-in font metrics, which do not
/// either, so this is the backend's error passed on rather than one a caller is expected to see.
#[derive(Debug, thiserror::Error)]
#[error(transparent)]
pub struct PlotError(#[from] pub DrawingAreaErrorKind<std::io::Error>);

#[cfg(test)]
mod tests {
    use super::*;

    /// The backend's error converts with `?` and keeps its message (no prefix, no source printed twice).
    #[test]
    fn plot_errors_show_the_backends_message() {
        fn draw() -> Result<(), PlotError> {
            Err(DrawingAreaErrorKind::SharingError)?
        }
        let e = draw().unwrap_err();
        assert!(matches!(e.0, DrawingAreaErrorKind::SharingError));
        assert_eq!(e.to_string(), "Multiple backend operation in progress");
        assert!(std::error::Error::source(&e).is_none());
    }
}
