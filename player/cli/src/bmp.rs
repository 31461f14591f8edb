//! BMP textures turned into PNG for the GLB and the renderer, which take
//! PNG (and, in the GLB, JPEG) only. Just what face models ship with:
//! uncompressed 24- and 32-bit BMPs (`BI_RGB`, or `BI_BITFIELDS` with the
//! standard BGRA masks), bottom-up or top-down, at most [`MAX_SIDE`] pixels a side.

use std::fmt;

/// Largest width or height accepted.
pub const MAX_SIDE: u32 = 16384;

/// Why a BMP could not be converted.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BmpError {
    /// Shorter than its headers or its pixel rows say.
    Truncated { needed: usize, have: usize },
    /// A header field this decoder does not handle (compression, depth, header size).
    Unsupported(String),
    /// A width or height of 0 or above [`MAX_SIDE`].
    BadSize { width: i64, height: i64 },
    /// The PNG encoder failed.
    Png(String),
}

impl fmt::Display for BmpError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BmpError::Truncated { needed, have } => write!(
                f,
                "truncated BMP: expected at least {needed} bytes, found {have}"
            ),
            BmpError::Unsupported(what) => write!(f, "unsupported BMP: {what}"),
            BmpError::BadSize { width, height } => write!(
                f,
                "BMP size {width} x {height}: expected 1..={MAX_SIDE} pixels a side"
            ),
            BmpError::Png(e) => write!(f, "PNG encoding failed: {e}"),
        }
    }
}

impl std::error::Error for BmpError {}

/// Whether `bytes` look like a BMP (the `BM` magic).
pub fn is_bmp(bytes: &[u8]) -> bool {
    bytes.starts_with(b"BM")
}

fn u16_at(b: &[u8], at: usize) -> Result<u16, BmpError> {
    b.get(at..at + 2)
        .map(|s| u16::from_le_bytes([s[0], s[1]]))
        .ok_or(BmpError::Truncated {
            needed: at + 2,
            have: b.len(),
        })
}

fn u32_at(b: &[u8], at: usize) -> Result<u32, BmpError> {
    b.get(at..at + 4)
        .map(|s| u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
        .ok_or(BmpError::Truncated {
            needed: at + 4,
            have: b.len(),
        })
}

/// Decodes an uncompressed 24/32-bit BMP into (width, height, RGBA rows top first).
pub fn decode(b: &[u8]) -> Result<(u32, u32, Vec<u8>), BmpError> {
    if !is_bmp(b) {
        return Err(BmpError::Unsupported("no BM signature".into()));
    }
    let offset = u32_at(b, 10)? as usize;
    let header = u32_at(b, 14)?;
    if header < 40 {
        return Err(BmpError::Unsupported(format!(
            "info header of {header} bytes (OS/2 BMPs are not read)"
        )));
    }
    let width = u32_at(b, 18)? as i32;
    let height = u32_at(b, 22)? as i32;
    let bits = u16_at(b, 28)?;
    let compression = u32_at(b, 30)?;
    if width <= 0 || height == 0 || width as u32 > MAX_SIDE || height.unsigned_abs() > MAX_SIDE {
        return Err(BmpError::BadSize {
            width: i64::from(width),
            height: i64::from(height),
        });
    }
    match (bits, compression) {
        (24, 0) | (32, 0) => {}
        (32, 3) => {
            let masks = (u32_at(b, 54)?, u32_at(b, 58)?, u32_at(b, 62)?);
            if masks != (0x00ff_0000, 0x0000_ff00, 0x0000_00ff) {
                return Err(BmpError::Unsupported(format!(
                    "32-bit bit fields {:08x} {:08x} {:08x} (only BGRA)",
                    masks.0, masks.1, masks.2
                )));
            }
        }
        _ => {
            return Err(BmpError::Unsupported(format!(
                "{bits} bits per pixel with compression {compression} (only uncompressed 24/32-bit)"
            )));
        }
    }
    let (w, h) = (width as usize, height.unsigned_abs() as usize);
    let bpp = usize::from(bits / 8);
    let stride = (w * bpp).div_ceil(4) * 4;
    let needed = offset.saturating_add(stride * h);
    if b.len() < needed {
        return Err(BmpError::Truncated {
            needed,
            have: b.len(),
        });
    }
    let mut rgba = Vec::with_capacity(w * h * 4);
    for y in 0..h {
        // Positive heights store the bottom row first.
        let row = if height > 0 { h - 1 - y } else { y };
        let start = offset + row * stride;
        for px in b[start..start + w * bpp].chunks_exact(bpp) {
            let alpha = if bpp == 4 && compression == 3 {
                px[3]
            } else {
                255
            };
            rgba.extend_from_slice(&[px[2], px[1], px[0], alpha]);
        }
    }
    Ok((w as u32, h as u32, rgba))
}

/// A BMP's pixels as PNG bytes.
pub fn to_png(b: &[u8]) -> Result<Vec<u8>, BmpError> {
    let (w, h, rgba) = decode(b)?;
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc
            .write_header()
            .map_err(|e| BmpError::Png(e.to_string()))?;
        writer
            .write_image_data(&rgba)
            .map_err(|e| BmpError::Png(e.to_string()))?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2 x 2 24-bit bottom-up BMP: rows padded to 8 bytes.
    fn bmp24() -> Vec<u8> {
        let mut b = Vec::new();
        b.extend_from_slice(b"BM");
        b.extend_from_slice(&(54u32 + 16).to_le_bytes());
        b.extend_from_slice(&[0; 4]);
        b.extend_from_slice(&54u32.to_le_bytes());
        b.extend_from_slice(&40u32.to_le_bytes());
        b.extend_from_slice(&2i32.to_le_bytes());
        b.extend_from_slice(&2i32.to_le_bytes());
        b.extend_from_slice(&1u16.to_le_bytes());
        b.extend_from_slice(&24u16.to_le_bytes());
        b.extend_from_slice(&[0; 24]);
        // Bottom row: blue, green; top row: red, white (BGR order).
        b.extend_from_slice(&[255, 0, 0, 0, 255, 0, 0, 0]);
        b.extend_from_slice(&[0, 0, 255, 255, 255, 255, 0, 0]);
        b
    }

    #[test]
    fn decodes_bottom_up_24_bit_rows_top_first() {
        let (w, h, px) = decode(&bmp24()).unwrap();
        assert_eq!((w, h), (2, 2));
        assert_eq!(
            px,
            [
                255, 0, 0, 255, 255, 255, 255, 255, // top: red, white
                0, 0, 255, 255, 0, 255, 0, 255, // bottom: blue, green
            ]
        );
        let png = to_png(&bmp24()).unwrap();
        assert!(png.starts_with(&[0x89, b'P', b'N', b'G']));
    }

    #[test]
    fn truncated_and_unsupported_are_errors() {
        let b = bmp24();
        for cut in 0..b.len() {
            assert!(decode(&b[..cut]).is_err(), "cut at {cut}");
        }
        let mut rle = bmp24();
        rle[30] = 1;
        assert!(matches!(decode(&rle), Err(BmpError::Unsupported(_))));
        let mut huge = bmp24();
        huge[18..22].copy_from_slice(&100_000i32.to_le_bytes());
        assert!(matches!(decode(&huge), Err(BmpError::BadSize { .. })));
    }
}
