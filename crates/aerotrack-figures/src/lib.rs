//! The SVG canvas every figure of the workspace is drawn on: [`svg`] hands a drawing
//! function a white plotters canvas of the figure's size and returns the SVG text, so the
//! crates that draw (`aerotrack-eval`'s protocol figures, `aerotrack-recognition`'s SRM
//! figures, `aerotrack-ppo`'s learning curve) share one way to render and keep only their
//! own error type and their own atomic write.
//!
//! It depends on no aerotrack crate: it is the one common home of crates that do not
//! depend on each other (recognition does not depend on eval).

use plotters::coord::Shift;
use plotters::prelude::{DrawingArea, IntoDrawingArea, SVGBackend, WHITE};

/// The drawing area of an SVG figure, in pixels from the top left.
pub type Canvas<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// What a drawing function returns: any plotters error (or a message) as a boxed error.
pub type DrawResult = Result<(), Box<dyn std::error::Error>>;

/// Draws with `draw` on a white canvas of `size` (width, height) pixels and returns the
/// SVG text.
///
/// # Errors
/// The message of the first error of the fill, of `draw` or of the final write into the
/// text.
pub fn svg(
    size: (u32, u32),
    draw: impl FnOnce(&Canvas<'_>) -> DrawResult,
) -> Result<String, String> {
    let mut svg = String::new();
    let drawn: DrawResult = (|| {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root)?;
        root.present()?;
        Ok(())
    })();
    drawn.map_err(|e| e.to_string())?;
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use plotters::prelude::*;

    #[test]
    fn a_figure_is_an_svg_of_its_size() {
        let text = svg((320, 200), |root| {
            root.draw(&Circle::new((10, 10), 3, BLACK.filled()))?;
            Ok(())
        })
        .unwrap();
        assert!(text.starts_with("<svg"), "{text}");
        assert!(
            text.contains("width=\"320\"") && text.contains("height=\"200\""),
            "{text}"
        );
        assert!(text.contains("<circle"), "{text}");
    }

    #[test]
    fn a_failing_drawing_gives_its_message() {
        let err = svg((10, 10), |_| Err("no data".into())).unwrap_err();
        assert_eq!(err, "no data");
    }
}
