//! A 1024 × 768 picture of the `fog` preset from a prebuilt table (the table is computed once,
//! outside the timing): the whole `render` (disk blur, spectra, multiple scattering, pixels,
//! exposure), the same with the older two-stream fill (the peer: what the adding–doubling costs),
//! the pixels alone from a prepared scene, and the multiple-scattering solve alone.

use criterion::{Criterion, criterion_group, criterion_main};
use glory_render::{self as render, Droplets, PreparedScene, presets};
use glory_request::{StrOr, TableSpec};

fn bench(c: &mut Criterion) {
    let mut scene = presets::fog();
    scene.camera.width = 1024;
    scene.camera.height = 768;
    let spec = TableSpec {
        distribution: StrOr::Str("gamma:reff_um=10,veff=0.01".into()),
        wavelengths_nm: StrOr::Str("380:780:41".into()),
        angles_deg: StrOr::Value(glory_render::picture::angles_for(&scene)),
        index: StrOr::Str("water".into()),
        temperature_c: None,
        medium_index: None,
        tolerance: Some(1e-2),
        precision: None,
    };
    let p = glory_request::prepare(&spec).unwrap();
    let d = Droplets::from_table(&glory_request::build(&p, &|_| {}).unwrap()).unwrap();
    let mut g = c.benchmark_group("render");
    g.sample_size(20);
    g.bench_function("fog_1024x768_from_table", |b| {
        b.iter(|| render::render(&scene, &d, &|_| {}).unwrap())
    });
    let mut two_stream = scene.clone();
    two_stream.multiple_scattering = glory_render::scene::MultipleScattering::TwoStream;
    g.bench_function("fog_1024x768_two_stream_fill", |b| {
        b.iter(|| render::render(&two_stream, &d, &|_| {}).unwrap())
    });
    g.bench_function("multiple_scattering_41_wavelengths", |b| {
        b.iter(|| glory_render::light::Light::new(&scene, &d).unwrap())
    });
    let prepared = PreparedScene::new(&scene, &d).unwrap();
    g.bench_function("fog_1024x768_pixels_only", |b| {
        b.iter(|| render::render_prepared(&scene, &prepared, &|_| {}))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
