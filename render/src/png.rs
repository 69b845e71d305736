//! PNG output: 8-bit sRGB by default, 16-bit as an option, through the `png` crate (the writer
//! behind the `png` feature; the sRGB encoding is always there). Linear values are brought into
//! [0, 1] by a [`Tone`] (hue-preserving highlight compression by default, or per-channel clipping)
//! and encoded with the sRGB transfer function (IEC 61966-2-1); the file carries an sRGB chunk
//! (perceptual intent), so viewers need not guess.

use super::Image;
#[cfg(feature = "png")]
use super::RenderError;
pub use super::colour::Tone;

/// Bits per channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BitDepth {
    /// 8 bits per channel (the default).
    #[default]
    Eight,
    /// 16 bits per channel.
    Sixteen,
}

fn encode(v: f64) -> f64 {
    let v = v.clamp(0.0, 1.0);
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// Encoded sRGB bytes of the image after `tone`, row by row (big-endian for 16 bits, as PNG stores
/// them).
pub fn srgb_bytes(img: &Image, depth: BitDepth, tone: Tone) -> Vec<u8> {
    let display = |c: &[f32; 3]| tone.apply(c.map(f64::from)).map(encode);
    match depth {
        BitDepth::Eight => img
            .pixels
            .iter()
            .flat_map(|c| display(c).map(|v| (v * 255.0).round() as u8))
            .collect(),
        BitDepth::Sixteen => img
            .pixels
            .iter()
            .flat_map(|c| display(c).map(|v| (v * 65535.0).round() as u16))
            .flat_map(u16::to_be_bytes)
            .collect(),
    }
}

/// Write the image as a PNG to `w`, its values brought into [0, 1] by `tone`.
#[cfg(feature = "png")]
pub fn write_png<W: std::io::Write>(
    img: &Image,
    depth: BitDepth,
    tone: Tone,
    w: W,
) -> Result<(), RenderError> {
    let mut enc = png::Encoder::new(w, img.width as u32, img.height as u32);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(match depth {
        BitDepth::Eight => png::BitDepth::Eight,
        BitDepth::Sixteen => png::BitDepth::Sixteen,
    });
    enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
    let mut writer = enc
        .write_header()
        .map_err(|e| RenderError(format!("writing the PNG: {e}")))?;
    writer
        .write_image_data(&srgb_bytes(img, depth, tone))
        .map_err(|e| RenderError(format!("writing the PNG: {e}")))?;
    writer
        .finish()
        .map_err(|e| RenderError(format!("writing the PNG: {e}")))
}
