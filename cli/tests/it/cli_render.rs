//! `glory render` as a user runs it: PNG and OpenEXR files of the asked size, and bad input refused
//! in one line with exit code 2.

use crate::glory;
#[test]
fn glory_render_writes_a_png_of_the_asked_size() {
    let dir = std::env::temp_dir().join(format!("glory-render-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("x.png");
    let o = glory(&[
        "render",
        "--preset",
        "fog",
        "--width",
        "64",
        "--height",
        "48",
        "--fov-deg",
        "10",
        "--wavelengths-nm",
        "400:700:7",
        "--tone",
        "clip",
        "--white",
        "d65",
        "--polariser-deg",
        "30",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let dec = png::Decoder::new(std::fs::File::open(&out).unwrap());
    let reader = dec.read_info().unwrap();
    let info = reader.info();
    assert_eq!((info.width, info.height), (64, 48));
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    assert_eq!(info.color_type, png::ColorType::Rgb);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn glory_render_refuses_bad_input_in_one_line_with_exit_code_2() {
    for args in [
        &["render", "--preset", "nope", "-o", "x.png"][..],
        &["render", "--width", "0", "-o", "x.png"],
        &["render", "--sun-elevation-deg", "-5", "-o", "x.png"],
        &["render", "--width", "ten", "-o", "x.png"],
        &["render", "--bits", "12", "-o", "x.png"],
        &["render", "--tone", "filmic", "-o", "x.png"],
        &["render", "--white", "d50", "-o", "x.png"],
        &["render", "--polariser-deg", "200", "-o", "x.png"],
        &[
            "render",
            "--server",
            "http://localhost:1",
            "--no-cache",
            "-o",
            "x.png",
        ],
        &["render", "--wavelengths-nm", "300:780:5", "-o", "x.png"],
        &[
            "render",
            "--distribution",
            "gamma:reff_um=-1,veff=0.1",
            "-o",
            "x.png",
        ],
    ] {
        let o = glory(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.starts_with("glory: "), "{err}");
        if let Some(flag) = args
            .iter()
            .find(|a| ["--tone", "--white", "--polariser-deg"].contains(a))
        {
            assert!(err.contains(flag), "{err}");
        }
        assert!(!std::path::Path::new("x.png").exists());
    }
}

#[test]
fn glory_render_writes_openexr_for_an_exr_name_or_format() {
    let dir = std::env::temp_dir().join(format!("glory-exr-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let base = [
        "render",
        "--width",
        "32",
        "--height",
        "24",
        "--fov-deg",
        "8",
        "--wavelengths-nm",
        "450:650:3",
        "--tolerance",
        "0.05",
    ];
    let by_name = dir.join("a.exr");
    let by_flag = dir.join("b.img");
    for (out, extra) in [(&by_name, &[][..]), (&by_flag, &["--format", "exr"][..])] {
        let o = crate::glory_command()
            .args(base)
            .args(extra)
            .arg("-o")
            .arg(out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let p = glory_render::exr::read_exr(out).unwrap();
        let (px, w, h) = (p.pixels, p.width, p.height);
        assert_eq!((w, h), (32, 24));
        assert!(
            px.iter()
                .all(|p| p.iter().all(|v| v.is_finite() && *v >= 0.0))
        );
    }
    let o = crate::glory_command()
        .args(base)
        .args(["--format", "tiff", "-o"])
        .arg(dir.join("c.tiff"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--format"));
    std::fs::remove_dir_all(&dir).unwrap();
}
