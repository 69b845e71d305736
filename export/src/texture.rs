//! Textures for real-time engines: the phase function integrated to linear sRGB per angle.
//!
//! For a sun spectrum S(λ) and a white W(λ), texel `RGB(θ)` is the linear sRGB of the spectrum
//! `S(λ) P11(λ, θ)` relative to the white: CIE 1931 2° XYZ relative to W (Y_W = 1), Bradford from W
//! to D65, IEC 61966-2-1 (optics' `SrgbPipeline`, the reference renderer's chain). With W = S (the
//! default) an isotropic scatterer (P11 = 1) gives RGB = (1, 1, 1): the texel is the phase function
//! in the table's 4π normalisation, coloured; an engine divides by 4π for per-steradian values.
//!
//! The angles are resampled onto a uniform grid (what a GPU's linear filtering assumes) by the ln P11
//! interpolant of [`crate::resample`]; the texture is 16-bit float RGB OpenEXR, one row per table
//! (the slice or the whole sphere, whatever the table covers), with the angle range and, for an
//! atlas, each row's r_eff in the file's attributes (`glory_angle_first_deg`, `glory_angle_last_deg`,
//! `glory_reff_um`).

use glory_format::Table;
use glory_optics::colour::SrgbPipeline;
use glory_optics::solar::SolarSpectrum;

use crate::{ExportError, p11_rows, resample};

/// The most texels per row.
pub const MAX_WIDTH: usize = 16384;

/// What [`rows`] computes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    pub sun: SolarSpectrum,
    /// The white the colours are relative to (`None`: the sun itself).
    pub white: Option<SolarSpectrum>,
    /// Uniform angles: first, last (degrees) and count; `None`: the table's range at its finest step.
    pub angles: Option<(f64, f64, usize)>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            sun: SolarSpectrum::AstmG173Etr,
            white: None,
            angles: None,
        }
    }
}

/// A texture: `height` rows of `width` linear-sRGB texels.
#[derive(Debug, Clone, PartialEq)]
pub struct Texture {
    pub width: usize,
    pub height: usize,
    /// Row-major, `[row][angle]`.
    pub rgb: Vec<[f32; 3]>,
    pub angles_deg: Vec<f64>,
    /// Per row.
    pub reff_um: Vec<f64>,
    pub table_ids: Vec<String>,
}

/// The uniform angle grid for `t` under `o`.
fn angle_grid(t: &Table, o: &Options) -> Result<Vec<f64>, ExportError> {
    let a = &t.angles_deg;
    let (first, last, count) = match o.angles {
        Some(g) => g,
        None => {
            let step = a
                .windows(2)
                .map(|w| w[1] - w[0])
                .fold(f64::INFINITY, f64::min);
            let span = a[a.len() - 1] - a[0];
            let n = ((span / step).round() as usize + 1).clamp(2, MAX_WIDTH);
            (a[0], a[a.len() - 1], n)
        }
    };
    if !(2..=MAX_WIDTH).contains(&count)
        || first.partial_cmp(&last) != Some(std::cmp::Ordering::Less)
    {
        return Err(ExportError(format!(
            "texture angles: {first}:{last}:{count} must be increasing with 2 to {MAX_WIDTH} texels"
        )));
    }
    if first < a[0] - 1e-9 || last > a[a.len() - 1] + 1e-9 {
        return Err(ExportError(format!(
            "texture angles {first}° to {last}° reach outside the table's {}° to {}°",
            a[0],
            a[a.len() - 1]
        )));
    }
    Ok((0..count)
        .map(|k| first + (last - first) * k as f64 / (count - 1) as f64)
        .collect())
}

/// Linear sRGB per angle of one table.
fn row(t: &Table, o: &Options, angles: &[f64]) -> Result<Vec<[f32; 3]>, ExportError> {
    let w = &t.wavelengths_nm;
    let sun = o.sun.sample(w)?;
    let white = match o.white {
        Some(s) => s.sample(w)?,
        None => sun.clone(),
    };
    let pipe = SrgbPipeline::new(w, &white).map_err(|e| {
        ExportError(format!(
            "colour needs a table over visible wavelengths (360–830 nm, at least 2): {e}"
        ))
    })?;
    let rows = p11_rows(t)?;
    let resampled: Vec<Vec<f64>> = rows
        .iter()
        .map(|r| resample(&t.angles_deg, r, angles))
        .collect::<Result<_, _>>()?;
    let mut spectrum = vec![0.0; w.len()];
    let mut out = Vec::with_capacity(angles.len());
    for j in 0..angles.len() {
        for ((s, e), r) in spectrum.iter_mut().zip(&sun).zip(&resampled) {
            *s = e * r[j];
        }
        let c = pipe.linear_srgb(&spectrum)?;
        out.push([c.r as f32, c.g as f32, c.b as f32]);
    }
    Ok(out)
}

/// One row: the table's phase function in colour.
pub fn texture(t: &Table, o: &Options) -> Result<Texture, ExportError> {
    atlas(&[t], o)
}

/// One row per table, ordered by r_eff (a family over r_eff makes the atlas an engine indexes by
/// droplet size); every table must cover the angles.
pub fn atlas(tables: &[&Table], o: &Options) -> Result<Texture, ExportError> {
    let Some(first) = tables.first() else {
        return Err(ExportError("no table to export".into()));
    };
    let mut tables = tables.to_vec();
    tables.sort_by(|a, b| a.moments.reff_um.total_cmp(&b.moments.reff_um));
    let angles = angle_grid(first, o)?;
    let mut rgb = Vec::with_capacity(angles.len() * tables.len());
    for t in &tables {
        angle_grid(
            t,
            &Options {
                angles: Some((angles[0], angles[angles.len() - 1], angles.len())),
                ..*o
            },
        )?;
        rgb.extend(row(t, o, &angles)?);
    }
    Ok(Texture {
        width: angles.len(),
        height: tables.len(),
        rgb,
        angles_deg: angles,
        reff_um: tables.iter().map(|t| t.moments.reff_um).collect(),
        table_ids: tables.iter().map(|t| t.id.as_str().to_string()).collect(),
    })
}

/// The texture as 16-bit-float RGB OpenEXR bytes (sRGB primaries, D65 white in `chromaticities`).
pub fn to_exr(tex: &Texture) -> Result<Vec<u8>, ExportError> {
    use exr::meta::attribute::{AttributeValue, Chromaticities, Text};
    use exr::prelude::{Image, SpecificChannels, Vec2, WritableImage, f16};
    if tex
        .rgb
        .iter()
        .flatten()
        .any(|v| !v.is_finite() || v.abs() > 65504.0)
    {
        return Err(ExportError(
            "a texel is beyond 16-bit float range (65504); choose angles away from the forward peak"
                .into(),
        ));
    }
    let channels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
        let p = tex.rgb[y * tex.width + x];
        (
            f16::from_f32(p[0]),
            f16::from_f32(p[1]),
            f16::from_f32(p[2]),
        )
    });
    // Tiles in increasing order (not as their parallel compression finishes): the same texture,
    // the same bytes.
    let encoding = exr::image::Encoding {
        line_order: exr::meta::attribute::LineOrder::Increasing,
        ..exr::image::Encoding::FAST_LOSSLESS
    };
    let mut image = Image::from_encoded_channels((tex.width, tex.height), encoding, channels);
    image.attributes.chromaticities = Some(Chromaticities {
        red: Vec2(0.64, 0.33),
        green: Vec2(0.30, 0.60),
        blue: Vec2(0.15, 0.06),
        white: Vec2(0.3127, 0.3290),
    });
    let mut put = |k: &str, v: String| {
        image
            .attributes
            .other
            .insert(Text::from(k), AttributeValue::Text(Text::from(v.as_str())));
    };
    put("glory_angle_first_deg", format!("{}", tex.angles_deg[0]));
    put(
        "glory_angle_last_deg",
        format!("{}", tex.angles_deg[tex.angles_deg.len() - 1]),
    );
    put(
        "glory_reff_um",
        tex.reff_um
            .iter()
            .map(|r| format!("{r}"))
            .collect::<Vec<_>>()
            .join(" "),
    );
    put("glory_table_ids", tex.table_ids.join(" "));
    let mut out = std::io::Cursor::new(Vec::new());
    image
        .write()
        .to_buffered(&mut out)
        .map_err(|e| ExportError(format!("writing the OpenEXR file: {e}")))?;
    let mut bytes = out.into_inner();
    sort_header_attributes(&mut bytes)?;
    Ok(bytes)
}

/// Puts the attributes of a single-part OpenEXR file's header in name order, in place.
///
/// The exr crate writes the attributes it does not know (`glory_*` here) from a hash map, in an
/// order that changes with every map's random seed, so the same texture gave other bytes from one
/// write to the next. The OpenEXR file layout (openexr.com, "OpenEXR File Layout": magic number,
/// version field, then attributes as `name\0 type\0 size:i32 value` up to an empty name) gives the
/// order no meaning, and the OpenEXR library itself writes them sorted by name (its header is a
/// `std::map`). Reordering within the header keeps its length, so the offset table after it,
/// which holds absolute file positions, stays right.
fn sort_header_attributes(bytes: &mut [u8]) -> Result<(), ExportError> {
    let bad = |why: &str| {
        ExportError(format!(
            "the OpenEXR header written is not as expected: {why}"
        ))
    };
    if bytes.len() < 8 || bytes[..4] != [0x76, 0x2f, 0x31, 0x01] {
        return Err(bad("no magic number"));
    }
    // Version field bit 12: a multi-part file, whose headers follow one another.
    if bytes[5] & 0x10 != 0 {
        return Err(bad("a multi-part file"));
    }
    let c_string = |at: usize| -> Result<usize, ExportError> {
        bytes[at..]
            .iter()
            .position(|&b| b == 0)
            .map(|n| at + n)
            .ok_or_else(|| bad("an unterminated name"))
    };
    let mut attrs: Vec<(usize, usize, usize)> = Vec::new(); // (start, name end, end)
    let mut at = 8;
    loop {
        let name_end = c_string(at)?;
        if name_end == at {
            break;
        }
        let type_end = c_string(name_end + 1)?;
        let size_at = type_end + 1;
        let size = bytes
            .get(size_at..size_at + 4)
            .map(|s| i32::from_le_bytes([s[0], s[1], s[2], s[3]]))
            .ok_or_else(|| bad("a truncated attribute"))?;
        let end = usize::try_from(size)
            .ok()
            .and_then(|n| (size_at + 4).checked_add(n))
            .filter(|&e| e <= bytes.len())
            .ok_or_else(|| bad("an attribute longer than the file"))?;
        attrs.push((at, name_end, end));
        at = end;
    }
    let header = 8..at;
    let mut sorted = attrs.clone();
    sorted.sort_by(|a, b| bytes[a.0..a.1].cmp(&bytes[b.0..b.1]));
    let reordered: Vec<u8> = sorted
        .iter()
        .flat_map(|&(s, _, e)| bytes[s..e].iter().copied())
        .collect();
    bytes[header].copy_from_slice(&reordered);
    Ok(())
}
