//! Frames of palette indices to files: an animated GIF (the `gif` crate; every frame after
//! the first stores only the rectangle that changed, unchanged pixels in it transparent)
//! and PNG stills (the `png` crate, indexed colour). Same frames, same bytes.

use super::palette::{palette_bytes, TRANSPARENT};

/// One frame: `w × h` palette indices, row by row.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    pub w: usize,
    pub h: usize,
    pub pixels: Vec<u8>,
}

/// Why encoding failed (the encoders write into memory, so only on a bad frame size).
#[derive(Debug, thiserror::Error)]
#[error("encoding failed: {0}")]
pub struct EncodeError(pub String);

fn dim(v: usize) -> Result<u16, EncodeError> {
    u16::try_from(v)
        .ok()
        .filter(|&d| d > 0)
        .ok_or_else(|| EncodeError(format!("a frame side of {v} pixels (1 to 65535 allowed)")))
}

/// Builds an animated GIF in memory, one frame at a time.
pub struct GifWriter {
    encoder: gif::Encoder<Vec<u8>>,
    w: usize,
    h: usize,
    /// The last frame written in full (what the screen shows) and the one waiting for its
    /// delay to be known (a repeated frame only lengthens the pending one).
    shown: Option<Vec<u8>>,
    pending: Option<(Vec<u8>, u16)>,
}

impl GifWriter {
    pub fn new(w: usize, h: usize) -> Result<GifWriter, EncodeError> {
        let palette = palette_bytes();
        let mut encoder = gif::Encoder::new(Vec::new(), dim(w)?, dim(h)?, &palette)
            .map_err(|e| EncodeError(e.to_string()))?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .map_err(|e| EncodeError(e.to_string()))?;
        Ok(GifWriter {
            encoder,
            w,
            h,
            shown: None,
            pending: None,
        })
    }

    /// Add a frame shown for `delay_cs` hundredths of a second.
    pub fn push(&mut self, frame: &Frame, delay_cs: u16) -> Result<(), EncodeError> {
        if (frame.w, frame.h) != (self.w, self.h) || frame.pixels.len() != self.w * self.h {
            return Err(EncodeError(format!(
                "a {}×{} frame in a {}×{} animation",
                frame.w, frame.h, self.w, self.h
            )));
        }
        match &mut self.pending {
            Some((pixels, delay)) if *pixels == frame.pixels => {
                *delay = delay.saturating_add(delay_cs);
                return Ok(());
            }
            _ => {}
        }
        self.flush_pending()?;
        self.pending = Some((frame.pixels.clone(), delay_cs));
        Ok(())
    }

    fn flush_pending(&mut self) -> Result<(), EncodeError> {
        let Some((pixels, delay)) = self.pending.take() else {
            return Ok(());
        };
        let mut out = match &self.shown {
            None => gif::Frame {
                width: dim(self.w)?,
                height: dim(self.h)?,
                buffer: std::borrow::Cow::Borrowed(&pixels[..]),
                ..gif::Frame::default()
            },
            Some(prev) => delta(prev, &pixels, self.w, self.h)?,
        };
        out.delay = delay;
        out.dispose = gif::DisposalMethod::Keep;
        self.encoder
            .write_frame(&out)
            .map_err(|e| EncodeError(e.to_string()))?;
        drop(out);
        self.shown = Some(pixels);
        Ok(())
    }

    /// The finished file.
    pub fn finish(mut self) -> Result<Vec<u8>, EncodeError> {
        self.flush_pending()?;
        self.encoder
            .into_inner()
            .map_err(|e| EncodeError(e.to_string()))
    }
}

/// The rectangle of `next` that differs from `prev`, unchanged pixels in it transparent.
fn delta<'a>(prev: &[u8], next: &[u8], w: usize, h: usize) -> Result<gif::Frame<'a>, EncodeError> {
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
    for y in 0..h {
        let row = y * w..(y + 1) * w;
        let (a, b) = (&prev[row.clone()], &next[row]);
        if a == b {
            continue;
        }
        let first = a.iter().zip(b).position(|(p, q)| p != q).unwrap_or(0);
        let last = w
            - 1
            - a.iter()
                .rev()
                .zip(b.iter().rev())
                .position(|(p, q)| p != q)
                .unwrap_or(0);
        x0 = x0.min(first);
        x1 = x1.max(last + 1);
        y0 = y0.min(y);
        y1 = y + 1;
    }
    if x1 <= x0 {
        // Identical frames are merged before this; keep one pixel to carry the delay.
        (x0, y0, x1, y1) = (0, 0, 1, 1);
    }
    let mut buffer = Vec::with_capacity((x1 - x0) * (y1 - y0));
    for y in y0..y1 {
        for x in x0..x1 {
            let k = y * w + x;
            buffer.push(if prev[k] == next[k] {
                TRANSPARENT
            } else {
                next[k]
            });
        }
    }
    Ok(gif::Frame {
        left: x0 as u16,
        top: y0 as u16,
        width: dim(x1 - x0)?,
        height: dim(y1 - y0)?,
        buffer: std::borrow::Cow::Owned(buffer),
        transparent: Some(TRANSPARENT),
        ..gif::Frame::default()
    })
}

/// A PNG still of one frame (8-bit indexed colour).
pub fn png(frame: &Frame) -> Result<Vec<u8>, EncodeError> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, dim(frame.w)?.into(), dim(frame.h)?.into());
        enc.set_color(png::ColorType::Indexed);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_palette(palette_bytes());
        let mut writer = enc.write_header().map_err(|e| EncodeError(e.to_string()))?;
        writer
            .write_image_data(&frame.pixels)
            .map_err(|e| EncodeError(e.to_string()))?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(fill: u8, dot: Option<usize>) -> Frame {
        let mut pixels = vec![fill; 8 * 4];
        if let Some(k) = dot {
            pixels[k] = 9;
        }
        Frame { w: 8, h: 4, pixels }
    }

    #[test]
    fn gif_frames_decode_back_to_the_same_pixels() {
        let frames = [
            frame(3, None),
            frame(3, Some(13)),
            frame(3, Some(13)),
            frame(3, Some(30)),
        ];
        let mut g = GifWriter::new(8, 4).unwrap();
        for f in &frames {
            g.push(f, 5).unwrap();
        }
        let bytes = g.finish().unwrap();
        let mut options = gif::DecodeOptions::new();
        options.set_color_output(gif::ColorOutput::Indexed);
        let mut dec = options.read_info(&bytes[..]).unwrap();
        let mut screen = vec![0u8; 32];
        let mut got = Vec::new();
        while let Some(f) = dec.read_next_frame().unwrap() {
            for y in 0..f.height as usize {
                for x in 0..f.width as usize {
                    let v = f.buffer[y * f.width as usize + x];
                    if Some(v) != f.transparent {
                        screen[(f.top as usize + y) * 8 + f.left as usize + x] = v;
                    }
                }
            }
            got.push((screen.clone(), f.delay));
        }
        // The repeated frame is merged into its predecessor: three frames, 5 + 10 + 5 cs.
        assert_eq!(got.len(), 3);
        assert_eq!(got[0], (frames[0].pixels.clone(), 5));
        assert_eq!(got[1], (frames[1].pixels.clone(), 10));
        assert_eq!(got[2], (frames[3].pixels.clone(), 5));
    }

    #[test]
    fn png_round_trips_and_bad_sizes_are_errors() {
        let f = frame(7, Some(2));
        let bytes = png(&f).unwrap();
        let dec = png::Decoder::new(&bytes[..]);
        let mut reader = dec.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (8, 4));
        assert_eq!(&buf[..32], &f.pixels[..]);
        assert!(GifWriter::new(0, 4).is_err());
        let mut g = GifWriter::new(8, 4).unwrap();
        assert!(g
            .push(
                &Frame {
                    w: 4,
                    h: 8,
                    pixels: vec![0; 32]
                },
                1
            )
            .is_err());
    }
}
