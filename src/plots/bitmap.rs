//! The PNG and GIF backend: plotters' bitmap backend, with its one-pixel
//! horizontal and vertical lines always drawn from the smaller coordinate.
//!
//! plotters-bitmap 0.3.7 draws a 1-px horizontal line as the pixel
//! rectangle `[from.x, to.x + 1)`; drawn right to left that rectangle
//! misses both end pixels, so a path made of short segments going left (a
//! survey's westward legs) came out dotted in every PNG while the SVG was
//! solid. Ordering the end points before the bitmap backend sees them
//! fixes every figure at once; everything else is passed through.

use plotters::backend::BitMapBackend;
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind,
};

/// [`BitMapBackend`] with horizontal and vertical 1-px lines ordered.
pub struct Bitmap<'a>(pub BitMapBackend<'a>);

/// `(from, to)` ordered so that a horizontal line runs left to right and
/// a vertical one top to bottom (other lines unchanged: the rasterizer
/// orders them itself).
fn ordered(from: BackendCoord, to: BackendCoord) -> (BackendCoord, BackendCoord) {
    let horizontal_back = from.1 == to.1 && from.0 > to.0;
    let vertical_back = from.0 == to.0 && from.1 > to.1;
    if horizontal_back || vertical_back {
        (to, from)
    } else {
        (from, to)
    }
}

type Error<'a> = DrawingErrorKind<<BitMapBackend<'a> as DrawingBackend>::ErrorType>;

impl<'a> DrawingBackend for Bitmap<'a> {
    type ErrorType = <BitMapBackend<'a> as DrawingBackend>::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.0.get_size()
    }

    fn ensure_prepared(&mut self) -> Result<(), Error<'a>> {
        self.0.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), Error<'a>> {
        self.0.present()
    }

    fn draw_pixel(&mut self, point: BackendCoord, color: BackendColor) -> Result<(), Error<'a>> {
        self.0.draw_pixel(point, color)
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), Error<'a>> {
        let (from, to) = ordered(from, to);
        self.0.draw_line(from, to, style)
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), Error<'a>> {
        self.0.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), Error<'a>> {
        self.0.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), Error<'a>> {
        self.0.fill_polygon(vert, style)
    }

    fn draw_text<T: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &T,
        pos: BackendCoord,
    ) -> Result<(), Error<'a>> {
        self.0.draw_text(text, style, pos)
    }

    fn estimate_text_size<T: BackendTextStyle>(
        &self,
        text: &str,
        style: &T,
    ) -> Result<(u32, u32), Error<'a>> {
        self.0.estimate_text_size(text, style)
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), Error<'a>> {
        self.0.blit_bitmap(pos, size, src)
    }
}

#[cfg(test)]
mod tests {
    use super::Bitmap;
    use plotters::prelude::*;

    /// The pixels of a row drawn as ten 3-px segments going left, with and
    /// without the wrapper: every pixel with it, gaps without.
    #[test]
    fn a_path_drawn_right_to_left_is_solid() {
        let draw = |wrapped: bool| {
            let mut buf = vec![255u8; 40 * 3 * 3];
            {
                let bitmap = BitMapBackend::with_buffer(&mut buf, (40, 3));
                let path: Vec<(i32, i32)> = (0..=10).map(|k| (35 - 3 * k, 1)).collect();
                if wrapped {
                    let root = Bitmap(bitmap).into_drawing_area();
                    root.draw(&PathElement::new(path, BLACK.stroke_width(1)))
                        .unwrap();
                    root.present().unwrap();
                } else {
                    let root = bitmap.into_drawing_area();
                    root.draw(&PathElement::new(path, BLACK.stroke_width(1)))
                        .unwrap();
                    root.present().unwrap();
                }
            }
            (5..=35).filter(|x| buf[(40 + x) * 3] == 0).count()
        };
        assert_eq!(draw(true), 31, "every pixel from x = 5 to 35");
        assert!(draw(false) < 31, "the bitmap backend alone leaves gaps");
    }
}
