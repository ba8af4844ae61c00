//! Text and the colour legend, with a small embedded 5×7 bitmap font.
//!
//! The font covers digits, Latin capitals (lower case is drawn in capitals), space and
//! `. , - + ( ) / : _ % = °`; anything else shows as `?`. Glyphs are scaled by whole pixels, so
//! text stays crisp and deterministic.

use image::{Rgba, RgbaImage};

use super::colormap::{ColorScale, VIRIDIS};

/// Glyph cell: 5 columns plus 1 spacing, 7 rows.
pub const GLYPH_ADVANCE: u32 = 6;
pub const GLYPH_HEIGHT: u32 = 7;

/// The font: each character's 7 rows, bit 4 the leftmost column (letters upper case).
#[rustfmt::skip]
const FONT: &[(char, [u8; 7])] = &[
    (' ', [0, 0, 0, 0, 0, 0, 0]),
    ('0', [0b01110, 0b10001, 0b10011, 0b10101, 0b11001, 0b10001, 0b01110]),
    ('1', [0b00100, 0b01100, 0b00100, 0b00100, 0b00100, 0b00100, 0b01110]),
    ('2', [0b01110, 0b10001, 0b00001, 0b00010, 0b00100, 0b01000, 0b11111]),
    ('3', [0b11111, 0b00010, 0b00100, 0b00010, 0b00001, 0b10001, 0b01110]),
    ('4', [0b00010, 0b00110, 0b01010, 0b10010, 0b11111, 0b00010, 0b00010]),
    ('5', [0b11111, 0b10000, 0b11110, 0b00001, 0b00001, 0b10001, 0b01110]),
    ('6', [0b00110, 0b01000, 0b10000, 0b11110, 0b10001, 0b10001, 0b01110]),
    ('7', [0b11111, 0b00001, 0b00010, 0b00100, 0b01000, 0b01000, 0b01000]),
    ('8', [0b01110, 0b10001, 0b10001, 0b01110, 0b10001, 0b10001, 0b01110]),
    ('9', [0b01110, 0b10001, 0b10001, 0b01111, 0b00001, 0b00010, 0b01100]),
    ('A', [0b01110, 0b10001, 0b10001, 0b11111, 0b10001, 0b10001, 0b10001]),
    ('B', [0b11110, 0b10001, 0b10001, 0b11110, 0b10001, 0b10001, 0b11110]),
    ('C', [0b01110, 0b10001, 0b10000, 0b10000, 0b10000, 0b10001, 0b01110]),
    ('D', [0b11100, 0b10010, 0b10001, 0b10001, 0b10001, 0b10010, 0b11100]),
    ('E', [0b11111, 0b10000, 0b10000, 0b11110, 0b10000, 0b10000, 0b11111]),
    ('F', [0b11111, 0b10000, 0b10000, 0b11110, 0b10000, 0b10000, 0b10000]),
    ('G', [0b01110, 0b10001, 0b10000, 0b10111, 0b10001, 0b10001, 0b01111]),
    ('H', [0b10001, 0b10001, 0b10001, 0b11111, 0b10001, 0b10001, 0b10001]),
    ('I', [0b01110, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0b01110]),
    ('J', [0b00111, 0b00010, 0b00010, 0b00010, 0b00010, 0b10010, 0b01100]),
    ('K', [0b10001, 0b10010, 0b10100, 0b11000, 0b10100, 0b10010, 0b10001]),
    ('L', [0b10000, 0b10000, 0b10000, 0b10000, 0b10000, 0b10000, 0b11111]),
    ('M', [0b10001, 0b11011, 0b10101, 0b10101, 0b10001, 0b10001, 0b10001]),
    ('N', [0b10001, 0b10001, 0b11001, 0b10101, 0b10011, 0b10001, 0b10001]),
    ('O', [0b01110, 0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b01110]),
    ('P', [0b11110, 0b10001, 0b10001, 0b11110, 0b10000, 0b10000, 0b10000]),
    ('Q', [0b01110, 0b10001, 0b10001, 0b10001, 0b10101, 0b10010, 0b01101]),
    ('R', [0b11110, 0b10001, 0b10001, 0b11110, 0b10100, 0b10010, 0b10001]),
    ('S', [0b01111, 0b10000, 0b10000, 0b01110, 0b00001, 0b00001, 0b11110]),
    ('T', [0b11111, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100]),
    ('U', [0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b01110]),
    ('V', [0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b01010, 0b00100]),
    ('W', [0b10001, 0b10001, 0b10001, 0b10101, 0b10101, 0b10101, 0b01010]),
    ('X', [0b10001, 0b10001, 0b01010, 0b00100, 0b01010, 0b10001, 0b10001]),
    ('Y', [0b10001, 0b10001, 0b10001, 0b01010, 0b00100, 0b00100, 0b00100]),
    ('Z', [0b11111, 0b00001, 0b00010, 0b00100, 0b01000, 0b10000, 0b11111]),
    ('.', [0, 0, 0, 0, 0, 0b01100, 0b01100]),
    (',', [0, 0, 0, 0, 0b01100, 0b00100, 0b01000]),
    ('-', [0, 0, 0, 0b11111, 0, 0, 0]),
    ('+', [0, 0b00100, 0b00100, 0b11111, 0b00100, 0b00100, 0]),
    ('(', [0b00010, 0b00100, 0b01000, 0b01000, 0b01000, 0b00100, 0b00010]),
    (')', [0b01000, 0b00100, 0b00010, 0b00010, 0b00010, 0b00100, 0b01000]),
    ('/', [0, 0b00001, 0b00010, 0b00100, 0b01000, 0b10000, 0]),
    (':', [0, 0b01100, 0b01100, 0, 0b01100, 0b01100, 0]),
    (';', [0, 0b01100, 0b01100, 0, 0b01100, 0b00100, 0b01000]),
    ('_', [0, 0, 0, 0, 0, 0, 0b11111]),
    ('%', [0b11000, 0b11001, 0b00010, 0b00100, 0b01000, 0b10011, 0b00011]),
    ('=', [0, 0, 0b11111, 0, 0b11111, 0, 0]),
    ('°', [0b01100, 0b10010, 0b10010, 0b01100, 0, 0, 0]),
];

/// The glyph of characters the font lacks: a question mark.
#[rustfmt::skip]
const MISSING: [u8; 7] = [0b01110, 0b10001, 0b00001, 0b00010, 0b00100, 0, 0b00100];

/// The 7 rows of a glyph, bit 4 the leftmost column.
pub fn glyph(c: char) -> [u8; 7] {
    let c = c.to_ascii_uppercase();
    FONT.iter()
        .find(|(k, _)| *k == c)
        .map_or(MISSING, |(_, rows)| *rows)
}

/// Width in pixels of `text` at integer `scale`.
pub fn text_width(text: &str, scale: u32) -> u32 {
    let n = text.chars().count() as u32;
    (n * GLYPH_ADVANCE).saturating_sub(1) * scale
}

/// Draws `text` with its top-left corner at (x, y), clipped to the image.
pub fn draw_text(img: &mut RgbaImage, x: i64, y: i64, text: &str, scale: u32, color: [u8; 3]) {
    let s = scale.max(1) as i64;
    for (k, c) in text.chars().enumerate() {
        let g = glyph(c);
        let gx = x + k as i64 * GLYPH_ADVANCE as i64 * s;
        for (row, bits) in g.iter().enumerate() {
            for col in 0..5 {
                if bits & (0b10000 >> col) != 0 {
                    fill_rect(img, gx + col * s, y + row as i64 * s, s, s, color);
                }
            }
        }
    }
}

/// Fills a rectangle, clipped to the image.
pub fn fill_rect(img: &mut RgbaImage, x: i64, y: i64, w: i64, h: i64, color: [u8; 3]) {
    let (iw, ih) = (img.width() as i64, img.height() as i64);
    for py in y.max(0)..(y + h).min(ih) {
        for px in x.max(0)..(x + w).min(iw) {
            img.put_pixel(
                px as u32,
                py as u32,
                Rgba([color[0], color[1], color[2], 255]),
            );
        }
    }
}

/// A value with three significant digits, without exponent for ordinary magnitudes.
pub fn format_value(v: f64) -> String {
    if !v.is_finite() {
        return "NAN".to_string();
    }
    if v == 0.0 {
        return "0".to_string();
    }
    let mag = v.abs().log10().floor() as i32;
    if !(-3..6).contains(&mag) {
        return format!("{v:.2e}").to_uppercase();
    }
    let decimals = (2 - mag).max(0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Layout of a legend: a vertical colour bar with max/min labels beside it and the quantity
/// name above it, inside the rectangle `[x, y, w, h]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Legend {
    pub rect: [i64; 4],
    /// The bar itself `[x, y, w, h]`.
    pub bar: [i64; 4],
}

/// The legend width needed for `name` and the labels of `scale` at text `scale_px`.
pub fn legend_width(name: &str, scale: &ColorScale, text_scale: u32) -> u32 {
    let label = text_width(&format_value(scale.max), text_scale)
        .max(text_width(&format_value(scale.min), text_scale));
    let bar = 4 * GLYPH_ADVANCE * text_scale;
    let pad = 3 * text_scale;
    (bar + pad + label).max(text_width(name, text_scale)) + 4 * pad
}

/// Draws the legend into `rect` (`[x, y, w, h]`), the bar filled from the colormap with its
/// top at `scale.max`.
pub fn draw_legend(
    img: &mut RgbaImage,
    rect: [i64; 4],
    name: &str,
    scale: &ColorScale,
    text_scale: u32,
    fg: [u8; 3],
) -> Legend {
    let s = text_scale.max(1) as i64;
    let [x, y, _, h] = rect;
    let pad = 3 * s;
    let line = (GLYPH_HEIGHT as i64 + 3) * s;
    let bar_w = 4 * GLYPH_ADVANCE as i64 * s;
    let bar_h = (h - 2 * line - 4 * pad).max(8);
    let bar_x = x + 2 * pad;
    let bar_y = y + line + 2 * pad + (h - 2 * line - 4 * pad - bar_h) / 2;
    draw_text(img, x + pad, y + pad, name, text_scale, fg);
    // Border, then the colours.
    fill_rect(img, bar_x - 1, bar_y - 1, bar_w + 2, bar_h + 2, fg);
    for row in 0..bar_h {
        let f = 1.0 - row as f64 / (bar_h - 1).max(1) as f64;
        let c = VIRIDIS[(f * 255.0).round().clamp(0.0, 255.0) as usize];
        fill_rect(img, bar_x, bar_y + row, bar_w, 1, c);
    }
    let lx = bar_x + bar_w + pad;
    draw_text(img, lx, bar_y, &format_value(scale.max), text_scale, fg);
    let low_y = bar_y + bar_h - GLYPH_HEIGHT as i64 * s;
    draw_text(img, lx, low_y, &format_value(scale.min), text_scale, fg);
    Legend {
        rect,
        bar: [bar_x, bar_y, bar_w, bar_h],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_font_has_one_glyph_per_character_within_five_columns() {
        let mut chars: Vec<char> = FONT.iter().map(|(c, _)| *c).collect();
        chars.sort_unstable();
        chars.dedup();
        assert_eq!(chars.len(), FONT.len());
        assert!(FONT.iter().all(|(_, rows)| rows.iter().all(|&r| r < 32)));
        assert_eq!(glyph('m'), glyph('M'));
        assert_ne!(glyph('M'), MISSING);
        assert_eq!(glyph('?'), MISSING);
        assert_eq!(glyph(' '), [0; 7]);
    }

    #[test]
    fn values_format_with_three_significant_digits() {
        assert_eq!(format_value(0.0), "0");
        assert_eq!(format_value(1.0), "1");
        assert_eq!(format_value(0.123456), "0.123");
        assert_eq!(format_value(-12.345), "-12.3");
        assert_eq!(format_value(254.9), "255");
        assert_eq!(format_value(1.5e-7), "1.50E-7");
        assert_eq!(format_value(f64::NAN), "NAN");
    }

    #[test]
    fn text_is_drawn_in_its_box_only() {
        let mut img = RgbaImage::from_pixel(100, 30, Rgba([255, 255, 255, 255]));
        draw_text(&mut img, 5, 5, "Ab1.", 2, [0, 0, 0]);
        let w = text_width("Ab1.", 2);
        let mut inside = 0;
        for (x, y, p) in img.enumerate_pixels() {
            let dark = p.0[0] == 0;
            let in_box = (5..5 + w).contains(&x) && (5..5 + 14).contains(&y);
            assert!(!dark || in_box, "ink outside the text box at {x},{y}");
            inside += dark as u32;
        }
        assert!(inside > 50);
        // Every glyph but space has ink; unknown characters fall back to '?'.
        for c in "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZ.,;-+()/:_%=°".chars() {
            assert!(glyph(c).iter().any(|&r| r != 0), "{c}");
        }
        assert_eq!(glyph('é'), glyph('?'));
        assert_ne!(glyph(';'), glyph('?'));
        assert_eq!(glyph('a'), glyph('A'));
    }
}
