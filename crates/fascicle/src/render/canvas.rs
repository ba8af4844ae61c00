//! The frame buffer: linear-in-storage sRGB colour and depth, split into row bands that
//! rasterise in parallel. Each band draws every primitive in the same order, so the picture is
//! the same for any number of threads.

/// Rows per band.
pub const BAND_ROWS: usize = 32;

/// Colour and depth of a whole picture.
#[derive(Debug, Clone)]
pub struct Canvas {
    pub width: usize,
    pub height: usize,
    /// sRGB colour in [0, 1], row-major.
    pub color: Vec<[f32; 3]>,
    /// Depth of the nearest opaque fragment (`f32::INFINITY` where none).
    pub depth: Vec<f32>,
}

/// A band of rows `[y0, y0 + rows)` of a canvas.
pub struct Band<'a> {
    pub y0: usize,
    pub width: usize,
    pub color: &'a mut [[f32; 3]],
    pub depth: &'a mut [f32],
}

impl Band<'_> {
    /// One past the last row.
    #[inline]
    pub fn y1(&self) -> usize {
        self.y0 + self.color.len() / self.width.max(1)
    }

    /// The pixel index of (x, y) inside the band.
    #[inline]
    pub fn at(&self, x: usize, y: usize) -> usize {
        (y - self.y0) * self.width + x
    }

    /// Columns `[x0, x1)` and rows `[y0, y1)` of the pixels whose centres may lie in the
    /// rectangle `[xmin, xmax] × [ymin, ymax]`, clipped to the band; `None` when empty.
    pub fn clip(&self, xmin: f64, ymin: f64, xmax: f64, ymax: f64) -> Option<[usize; 4]> {
        if !(xmin.is_finite() && ymin.is_finite() && xmax.is_finite() && ymax.is_finite()) {
            return None;
        }
        let x0 = (xmin - 0.5).ceil().max(0.0);
        let x1 = ((xmax - 0.5).floor() + 1.0).min(self.width as f64);
        let y0 = (ymin - 0.5).ceil().max(self.y0 as f64);
        let y1 = ((ymax - 0.5).floor() + 1.0).min(self.y1() as f64);
        (x1 > x0 && y1 > y0).then_some([x0 as usize, y0 as usize, x1 as usize, y1 as usize])
    }
}

impl Canvas {
    /// A canvas filled with `background`, no depth.
    pub fn new(width: usize, height: usize, background: [f32; 3]) -> Self {
        Canvas {
            width,
            height,
            color: vec![background; width * height],
            depth: vec![f32::INFINITY; width * height],
        }
    }

    /// Runs `draw` on every band, in parallel.
    pub fn for_each_band(&mut self, draw: impl Fn(&mut Band) + Sync) {
        use rayon::prelude::*;
        let w = self.width.max(1);
        self.color
            .par_chunks_mut(BAND_ROWS * w)
            .zip(self.depth.par_chunks_mut(BAND_ROWS * w))
            .enumerate()
            .for_each(|(i, (color, depth))| {
                let mut band = Band {
                    y0: i * BAND_ROWS,
                    width: w,
                    color,
                    depth,
                };
                draw(&mut band);
            });
    }

    /// The picture as 8-bit RGBA (opaque).
    pub fn to_rgba(&self) -> image::RgbaImage {
        let mut img = image::RgbaImage::new(self.width as u32, self.height as u32);
        for (px, c) in img.pixels_mut().zip(&self.color) {
            let q = c.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8);
            *px = image::Rgba([q[0], q[1], q[2], 255]);
        }
        img
    }
}
