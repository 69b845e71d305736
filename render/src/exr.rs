//! Linear OpenEXR output: the exposed, unclipped linear sRGB of the [`Image`] as 32-bit float R, G, B
//! channels, with the file's `chromaticities` attribute set to the sRGB primaries and the D65 white
//! (IEC 61966-2-1), so that software reading it knows what the numbers mean. [`read_exr`] reads
//! such a file back (the tests check that it round-trips exactly). No transfer function,
//! no clipping: values above 1 (the glory's centre, the sky near the sun) survive for grading.
//!
//! Written with the `exr` crate (pure Rust, no C library; see this crate's README.md), in its
//! default encoding (RLE, 64 × 64 tiles) but with the tiles in increasing order: the crate
//! compresses tiles in parallel, and with the order left `unspecified` it writes them as they
//! finish, so that the same image gave other bytes from one write to the next. Increasing order
//! makes the file a function of the image (OpenEXR's `lineOrder` attribute says which order).

use std::io::{Seek, Write};

use exr::meta::attribute::Chromaticities;
use exr::prelude::{Image as ExrImage, SpecificChannels, Vec2, WritableImage};

use super::{Image, RenderError};

/// The sRGB primaries and D65 white point (CIE 1931 xy).
pub fn srgb_chromaticities() -> Chromaticities {
    Chromaticities {
        red: Vec2(0.64, 0.33),
        green: Vec2(0.30, 0.60),
        blue: Vec2(0.15, 0.06),
        white: Vec2(0.3127, 0.3290),
    }
}

/// The `exr` crate's default encoding (RLE in 64 × 64 tiles) with the tiles written in increasing
/// order, whatever order their parallel compression finishes in: the same image, the same bytes.
pub fn repeatable_encoding() -> exr::image::Encoding {
    exr::image::Encoding {
        line_order: exr::meta::attribute::LineOrder::Increasing,
        ..exr::image::Encoding::FAST_LOSSLESS
    }
}

/// Write the image as a linear OpenEXR file (f32 RGB, lossless compression) to `w`.
pub fn write_exr<W: Write + Seek>(img: &Image, w: W) -> Result<(), RenderError> {
    let channels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
        let p = img.at(x, y);
        (p[0], p[1], p[2])
    });
    let mut image =
        ExrImage::from_encoded_channels((img.width, img.height), repeatable_encoding(), channels);
    image.attributes.chromaticities = Some(srgb_chromaticities());
    image
        .write()
        .to_buffered(w)
        .map_err(|e| RenderError(format!("writing the OpenEXR file: {e}")))
}

/// The image as OpenEXR bytes.
pub fn exr_bytes(img: &Image) -> Result<Vec<u8>, RenderError> {
    let mut out = std::io::Cursor::new(Vec::new());
    write_exr(img, &mut out)?;
    Ok(out.into_inner())
}

/// An OpenEXR file read back: linear RGB row-major from the top left, its size, and its
/// `chromaticities` attribute (red, green, blue, white as x, y pairs) when it has one.
#[derive(Debug, Clone, PartialEq)]
pub struct ExrPicture {
    pub pixels: Vec<[f32; 3]>,
    pub width: usize,
    pub height: usize,
    pub chromaticities: Option<[f32; 8]>,
}

/// Read the first RGB(A) layer of an OpenEXR file.
pub fn read_exr(path: &std::path::Path) -> Result<ExrPicture, RenderError> {
    use exr::prelude::{ReadChannels, ReadLayers, read};
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .rgba_channels(
            |res: Vec2<usize>, _| (vec![[0f32; 3]; res.width() * res.height()], res.width()),
            |(px, w): &mut (Vec<[f32; 3]>, usize),
             pos: Vec2<usize>,
             (r, g, b, _a): (f32, f32, f32, f32)| {
                px[pos.y() * *w + pos.x()] = [r, g, b]
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .map_err(|e| RenderError(format!("reading {}: {e}", path.display())))?;
    let size = image.layer_data.size;
    let chromaticities = image.attributes.chromaticities.map(|c| {
        [
            c.red.x(),
            c.red.y(),
            c.green.x(),
            c.green.y(),
            c.blue.x(),
            c.blue.y(),
            c.white.x(),
            c.white.y(),
        ]
    });
    Ok(ExrPicture {
        pixels: image.layer_data.channel_data.pixels.0,
        width: size.width(),
        height: size.height(),
        chromaticities,
    })
}
