//! Reading rendered frames back for golden-free pixel tests: decode a PNG still to RGB and
//! find where a material's shades or a flat palette colour appear.
#![allow(dead_code)]

use kcac::render::palette::{self, Material};

pub struct Image {
    pub w: usize,
    pub h: usize,
    pub rgb: Vec<[u8; 3]>,
}

pub fn decode_png(bytes: &[u8]) -> Image {
    let mut dec = png::Decoder::new(bytes);
    dec.set_transformations(png::Transformations::EXPAND);
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    let (w, h) = (info.width as usize, info.height as usize);
    let rgb = buf[..w * h * 3]
        .chunks(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    Image { w, h, rgb }
}

/// An image from a frame's palette indices.
pub fn from_indices(w: usize, h: usize, pixels: &[u8]) -> Image {
    let p = palette::palette();
    Image {
        w,
        h,
        rgb: pixels.iter().map(|&i| p[i as usize]).collect(),
    }
}

impl Image {
    /// Pixels in columns `x0..x1` for which `keep` holds.
    pub fn find(&self, x0: usize, x1: usize, keep: impl Fn([u8; 3]) -> bool) -> Vec<(f64, f64)> {
        let mut out = Vec::new();
        for y in 0..self.h {
            for x in x0..x1 {
                if keep(self.rgb[y * self.w + x]) {
                    out.push((x as f64 + 0.5, y as f64 + 0.5));
                }
            }
        }
        out
    }

    /// Pixels of `material` (any of its shades) in columns `x0..x1`.
    pub fn material(&self, x0: usize, x1: usize, m: Material) -> Vec<(f64, f64)> {
        let p = palette::palette();
        let shades: std::collections::HashSet<[u8; 3]> = (0..palette::SHADES)
            .map(|l| p[m.index(l) as usize])
            .collect();
        assert!(shades
            .iter()
            .all(|c| palette::material_of_rgb(*c) == Some(m)));
        self.find(x0, x1, |c| shades.contains(&c))
    }

    /// Pixels of flat palette colour `index` in columns `x0..x1`.
    pub fn colour(&self, x0: usize, x1: usize, index: u8) -> Vec<(f64, f64)> {
        let want = palette::palette()[index as usize];
        self.find(x0, x1, |c| c == want)
    }
}

pub fn centroid(points: &[(f64, f64)]) -> (f64, f64) {
    assert!(!points.is_empty(), "no pixels");
    let n = points.len() as f64;
    (
        points.iter().map(|p| p.0).sum::<f64>() / n,
        points.iter().map(|p| p.1).sum::<f64>() / n,
    )
}

/// Bounding box (x0, y0, x1, y1) of points.
pub fn bbox(points: &[(f64, f64)]) -> (f64, f64, f64, f64) {
    assert!(!points.is_empty(), "no pixels");
    points.iter().fold(
        (
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ),
        |(a, b, c, d), p| (a.min(p.0), b.min(p.1), c.max(p.0), d.max(p.1)),
    )
}
