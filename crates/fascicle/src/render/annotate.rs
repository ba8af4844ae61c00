//! What a picture says beside the muscle: the legend (a colour bar, or the categories of a
//! categorical colouring), the key of the attachments and failed lines under it, the scale
//! bar and the caption.

use image::RgbaImage;

use super::colormap::ColorScale;
use super::layout::{line_height, nice_length, Layout};
use super::text::{self, draw_text, fill_rect, GLYPH_HEIGHT};

/// A named colour swatch of a legend or key.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    pub name: String,
    pub color: [f32; 3],
}

impl Entry {
    pub fn new(name: impl Into<String>, color: [f32; 3]) -> Self {
        Entry {
            name: name.into(),
            color,
        }
    }
}

/// How the lines' colours are explained.
#[derive(Debug, Clone, PartialEq)]
pub enum Colours {
    /// A colour bar over the value range.
    Bar(ColorScale),
    /// One swatch per category.
    Categories(Vec<Entry>),
}

/// The legend column: the quantity's name, its colours, and the key under them.
#[derive(Debug, Clone, PartialEq)]
pub struct Legend {
    pub name: String,
    pub colours: Colours,
    /// Attachment regions and the failed lines' mark.
    pub key: Vec<Entry>,
}

/// The width of a column of swatches with these names.
fn swatches_width(entries: &[Entry], s: u32) -> u32 {
    entries
        .iter()
        .map(|e| (3 + GLYPH_HEIGHT + 3 + 3) * s + text::text_width(&e.name, s))
        .max()
        .unwrap_or(0)
}

impl Legend {
    /// The colour scale of the lines' values (a unit one for categorical colours, which have
    /// none).
    pub fn scale(&self) -> ColorScale {
        match &self.colours {
            Colours::Bar(scale) => *scale,
            Colours::Categories(_) => ColorScale::new(0.0, 1.0),
        }
    }

    /// The column's width at `s` pixels per font pixel.
    pub fn width(&self, s: u32) -> u32 {
        let colours = match &self.colours {
            Colours::Bar(scale) => text::legend_width(&self.name, scale, s),
            Colours::Categories(entries) => {
                swatches_width(entries, s).max(text::text_width(&self.name, s) + 3 * s) + 3 * s
            }
        };
        colours.max(swatches_width(&self.key, s) + 3 * s)
    }

    /// Draws the legend into `layout.legend` and the key under it.
    pub fn draw(&self, img: &mut RgbaImage, layout: &Layout, fg: [u8; 3]) {
        let s = layout.text_scale.max(1);
        let [x, y, w, h] = layout.legend;
        let bottom = match &self.colours {
            Colours::Bar(scale) => {
                text::draw_legend(img, [x, y, w, h], &self.name, scale, s, fg);
                y + h
            }
            Colours::Categories(entries) => {
                let si = s as i64;
                draw_text(img, x + 3 * si, y + 3 * si, &self.name, s, fg);
                let top = y + 3 * si + line_height(s) as i64 + 2 * si;
                draw_swatches(img, x, top, entries, s, fg)
            }
        };
        draw_swatches(img, x, bottom + 2 * s as i64, &self.key, s, fg);
    }
}

/// Draws one swatch and name per row from `(x, y)`; returns the y below the last row.
fn draw_swatches(
    img: &mut RgbaImage,
    x: i64,
    y: i64,
    entries: &[Entry],
    s: u32,
    fg: [u8; 3],
) -> i64 {
    let si = s as i64;
    let side = GLYPH_HEIGHT as i64 * si;
    let mut row = y;
    for e in entries {
        let rgb = e.color.map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8);
        fill_rect(img, x + 3 * si, row, side, side, rgb);
        draw_text(img, x + 3 * si + side + 3 * si, row, &e.name, s, fg);
        row += line_height(s) as i64;
    }
    row
}

/// The scale bar: a bar of a round length (1, 2 or 5 times a power of ten, about a fifth of
/// the first panel's height) with its length in mm, at the left of the footer. Returns the
/// length drawn (`None` when there is no room or no scene).
pub fn draw_scale_bar(
    img: &mut RgbaImage,
    layout: &Layout,
    panel_height: f64,
    fg: [u8; 3],
) -> Option<f64> {
    let camera = layout.panels.first()?;
    let s = layout.text_scale.max(1) as i64;
    let length = nice_length(0.2 * panel_height / camera.scale)?;
    let px = (length * camera.scale).round() as i64;
    let [x0, y0, _, h] = layout.footer;
    if h <= 0 || px < 2 {
        return None;
    }
    let (x, y) = (x0 + 3 * s, y0 + s);
    let glyph = GLYPH_HEIGHT as i64 * s;
    // The bar at mid-height of the text, with end ticks as tall as the text.
    fill_rect(img, x, y + glyph / 2 - s / 2, px, s.max(1), fg);
    fill_rect(img, x, y, s.max(1), glyph, fg);
    fill_rect(img, x + px - s.max(1), y, s.max(1), glyph, fg);
    let label = format!("{} MM", text::format_value(length));
    draw_text(img, x + px + 3 * s, y, &label, layout.text_scale, fg);
    Some(length)
}

/// Draws the caption's lines under the scale bar.
pub fn draw_caption(img: &mut RgbaImage, layout: &Layout, lines: &[String], fg: [u8; 3]) {
    let s = layout.text_scale.max(1);
    let [x0, y0, _, _] = layout.footer;
    let step = line_height(s) as i64;
    for (k, line) in lines.iter().enumerate() {
        let y = y0 + s as i64 + step * (k as i64 + 1);
        draw_text(img, x0 + 3 * s as i64, y, line, s, fg);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_legend_is_as_wide_as_its_longest_name() {
        let short = Legend {
            name: "HEAD".into(),
            colours: Colours::Categories(vec![Entry::new("A", [1.0, 0.0, 0.0])]),
            key: vec![],
        };
        let long = Legend {
            key: vec![Entry::new("NOT REACHED THE INSERTION", [1.0, 0.0, 0.0])],
            ..short.clone()
        };
        assert!(long.width(2) > short.width(2));
        assert!(long.width(2) >= text::text_width("NOT REACHED THE INSERTION", 2));
    }
}
