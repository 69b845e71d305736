//! The renderer's files: 8- and 16-bit PNG decode to the same picture (16-bit finer), linear OpenEXR
//! reads back bit for bit with its sRGB chromaticities, and `glory render -o x.exr` writes one.

use glory_render::png::{BitDepth, write_png};
use glory_render::scene::SunSpectrum;
use glory_render::{Droplets, Image, render};

fn picture() -> Image {
    let w: Vec<f64> = (0..9).map(|k| 400.0 + 37.5 * k as f64).collect();
    let a: Vec<f64> = (0..=150).map(|k| 165.0 + 0.1 * k as f64).collect();
    let mut d = Droplets::constant(&w, &a, 1.0, 300.0, 0.85);
    // Rings that differ by wavelength, so the picture has colour and gradients.
    for (j, p) in d.p11.iter_mut().enumerate() {
        let (i, k) = (j / a.len(), j % a.len());
        let gamma = 180.0 - a[k];
        *p = 1.0 + 0.8 * (gamma * (2.0 + 0.2 * i as f64)).cos().powi(2) * (-gamma / 6.0).exp();
    }
    let mut s = glory_render::presets::fog();
    s.sun.spectrum = SunSpectrum::Flat;
    s.camera.fov_deg = 20.0;
    s.camera.width = 80;
    s.camera.height = 60;
    render(&s, &d, &|_| {}).unwrap()
}

fn decode(bytes: &[u8]) -> (png::BitDepth, Vec<f64>) {
    let dec = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let buf = &buf[..info.buffer_size()];
    assert_eq!((info.width, info.height), (80, 60));
    assert_eq!(info.color_type, png::ColorType::Rgb);
    let v = match info.bit_depth {
        png::BitDepth::Eight => buf.iter().map(|&b| b as f64 / 255.0).collect(),
        png::BitDepth::Sixteen => buf
            .chunks(2)
            .map(|c| u16::from_be_bytes([c[0], c[1]]) as f64 / 65535.0)
            .collect(),
        d => panic!("{d:?}"),
    };
    (info.bit_depth, v)
}

#[test]
fn sixteen_bit_png_is_the_eight_bit_picture_with_finer_steps() {
    let img = picture();
    let (mut a, mut b) = (Vec::new(), Vec::new());
    write_png(&img, BitDepth::Eight, Default::default(), &mut a).unwrap();
    write_png(&img, BitDepth::Sixteen, Default::default(), &mut b).unwrap();
    let (d8, v8) = decode(&a);
    let (d16, v16) = decode(&b);
    assert_eq!((d8, d16), (png::BitDepth::Eight, png::BitDepth::Sixteen));
    assert_eq!(v8.len(), v16.len());
    // Each 8-bit sample is the 16-bit one rounded to 1/255 (both round the same encoded value).
    let worst = v8
        .iter()
        .zip(&v16)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(worst <= 0.5 / 255.0 + 1.0 / 65535.0, "{worst}");
    // And the 16-bit file holds levels the 8-bit one cannot.
    let off_grid = v16
        .iter()
        .filter(|y| ((*y * 255.0) - (*y * 255.0).round()).abs() > 1e-3)
        .count();
    assert!(off_grid > v16.len() / 2, "{off_grid} of {}", v16.len());
    let mut levels8: Vec<u64> = v8.iter().map(|v| (v * 65535.0).round() as u64).collect();
    let mut levels16: Vec<u64> = v16.iter().map(|v| (v * 65535.0).round() as u64).collect();
    levels8.sort_unstable();
    levels8.dedup();
    levels16.sort_unstable();
    levels16.dedup();
    assert!(
        levels16.len() > 2 * levels8.len(),
        "{} vs {}",
        levels16.len(),
        levels8.len()
    );
}

fn read_exr(path: &std::path::Path) -> (Vec<[f32; 3]>, usize, usize, Option<[f32; 8]>) {
    let p = glory_render::exr::read_exr(path).unwrap();
    (p.pixels, p.width, p.height, p.chromaticities)
}

#[test]
fn linear_openexr_reads_back_exactly_with_srgb_chromaticities() {
    let img = picture();
    let bytes = glory_render::exr::exr_bytes(&img).unwrap();
    let dir = std::env::temp_dir().join(format!("glory-exr-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("x.exr");
    std::fs::write(&path, &bytes).unwrap();
    let (px, w, h, chroma) = read_exr(&path);
    assert_eq!((w, h), (img.width, img.height));
    assert_eq!(px, img.pixels, "the file's linear values are the image's");
    assert_eq!(
        chroma,
        Some([0.64, 0.33, 0.30, 0.60, 0.15, 0.06, 0.3127, 0.3290])
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The same image gives the same OpenEXR bytes every time: its blocks are compressed in
/// parallel, and are written in their own order, not the order they finish. 12 tiles.
#[test]
fn openexr_bytes_are_the_same_every_time() {
    let (width, height) = (256, 192);
    let pixels = (0..width * height)
        .map(|i| {
            let (x, y) = ((i % width) as f32, (i / width) as f32);
            [
                (x * 0.37).sin().abs() * 3.0,
                (y * 0.11).cos().abs(),
                x * y * 1e-4,
            ]
        })
        .collect();
    let img = Image {
        width,
        height,
        pixels,
        exposure_scale: 1.0,
    };
    let first = glory_render::exr::exr_bytes(&img).unwrap();
    for _ in 0..8 {
        assert!(
            glory_render::exr::exr_bytes(&img).unwrap() == first,
            "a second write gave other bytes"
        );
    }
}
