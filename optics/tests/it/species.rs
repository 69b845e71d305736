//! The species presets: the seed paper's Table 1 verbatim, names, profiles, distributions and
//! refractive indices against the cited literature values.

use glory_optics::OpticsError;
use glory_optics::species::{DefaultDistribution, RefractiveIndexModel, Species, VerticalProfile};

#[test]
fn table_1_radius_and_height_ranges() {
    // (species, r_min, r_max, H_max, H_min) from the seed paper's Table 1 (shared/PHYSICS.md §1).
    let table = [
        (Species::Dust, 0.05, 2.0, 5.0, 0.0),
        (Species::Smoke, 0.02, 1.8, 5.0, 0.0),
        (Species::BlackCarbon, 0.001, 0.5, 2.0, 0.0),
        (Species::Sulfate, 0.007, 0.7, 10.0, 0.0),
        (Species::SeaSalt, 1.0, 20.0, 2.0, 0.0),
        (Species::Fog, 0.1, 80.0, 0.8, 0.0),
        (Species::Cloud, 0.5, 100.0, 2.0, 1.0),
    ];
    assert_eq!(Species::all().len(), table.len());
    for ((s, r_min, r_max, h_max, h_min), listed) in table.into_iter().zip(Species::all()) {
        assert_eq!(s, listed, "Table 1 order");
        assert_eq!(s.radius_range_um(), (r_min, r_max), "{s}");
        assert_eq!(s.height_range_km(), (h_min, h_max), "{s}");
    }
}

#[test]
fn names_round_trip_and_aliases() {
    for s in Species::all() {
        assert_eq!(Species::from_name(s.name()).unwrap(), s);
        assert_eq!(s.name().parse::<Species>().unwrap(), s);
        // serde uses the same snake_case names.
        assert_eq!(
            serde_json::to_string(&s).unwrap(),
            format!("\"{}\"", s.name())
        );
    }
    let names: Vec<_> = Species::all().iter().map(|s| s.name()).collect();
    assert_eq!(
        names,
        [
            "dust",
            "smoke",
            "black_carbon",
            "sulfate",
            "sea_salt",
            "fog",
            "cloud"
        ]
    );
    assert_eq!(Species::from_name("soot").unwrap(), Species::BlackCarbon);
    assert_eq!(
        Species::from_name("Black Carbon").unwrap(),
        Species::BlackCarbon
    );
    assert_eq!(Species::from_name("sea-salt").unwrap(), Species::SeaSalt);
    assert!(matches!(
        Species::from_name("ash"),
        Err(OpticsError::UnknownName {
            kind: "species",
            ..
        })
    ));
}

#[test]
fn density_profile_inside_and_outside_the_layer() {
    // Dust: H0 = 2 km over 0–5 km.
    let d = Species::Dust;
    assert_eq!(d.density_profile(0.0).unwrap(), 1.0);
    assert!((d.density_profile(2.0).unwrap() - (-1.0f64).exp()).abs() < 1e-15);
    assert!((d.density_profile(5.0).unwrap() - (-2.5f64).exp()).abs() < 1e-15);
    assert_eq!(d.density_profile(5.0001).unwrap(), 0.0);
    assert_eq!(d.density_profile(-0.1).unwrap(), 0.0);
    // Cloud: uniform over 1–2 km, zero below and above.
    let c = Species::Cloud;
    assert_eq!(c.density_profile(0.5).unwrap(), 0.0);
    assert_eq!(c.density_profile(1.0).unwrap(), 1.0);
    assert_eq!(c.density_profile(1.7).unwrap(), 1.0);
    assert_eq!(c.density_profile(2.1).unwrap(), 0.0);
    assert!(matches!(
        c.density_profile(f64::NAN),
        Err(OpticsError::NonFinite { .. })
    ));
    // Every profile is in [0, 1] and finite everywhere.
    for s in Species::all() {
        for i in -10..=120 {
            let v = s.density_profile(i as f64 * 0.1).unwrap();
            assert!(
                (0.0..=1.0).contains(&v),
                "{s} at {} km: {v}",
                i as f64 * 0.1
            );
        }
    }
}

#[test]
fn scale_heights_follow_opac_types() {
    let expected = [
        (Species::Dust, Some(2.0)),
        (Species::Smoke, Some(8.0)),
        (Species::BlackCarbon, Some(8.0)),
        (Species::Sulfate, Some(8.0)),
        (Species::SeaSalt, Some(1.0)),
        (Species::Fog, None),
        (Species::Cloud, None),
    ];
    for (s, h0) in expected {
        match (s.preset().profile, h0) {
            (VerticalProfile::Exponential { scale_height_km }, Some(h)) => {
                assert_eq!(scale_height_km, h, "{s}")
            }
            (VerticalProfile::Uniform, None) => {}
            (p, _) => panic!("{s}: unexpected profile {p:?}"),
        }
    }
}

#[test]
fn default_distributions_sit_inside_the_radius_range() {
    for s in Species::all() {
        let (r_min, r_max) = s.radius_range_um();
        let r = match s.default_distribution() {
            DefaultDistribution::LogNormal { rg_um, sigma_g } => {
                assert!(sigma_g > 1.0);
                rg_um
            }
            DefaultDistribution::Gamma { reff_um, veff } => {
                assert!(veff > 0.0 && veff < 0.5);
                reff_um
            }
        };
        assert!((r_min..=r_max).contains(&r), "{s}: {r} µm");
    }
    // Droplets are gamma, aerosols log-normal; fog is narrower than cloud (glories).
    assert!(matches!(
        Species::Fog.default_distribution(),
        DefaultDistribution::Gamma {
            reff_um: 10.0,
            veff: 0.05
        }
    ));
    assert!(matches!(
        Species::Cloud.default_distribution(),
        DefaultDistribution::Gamma {
            reff_um: 10.0,
            veff: 0.1
        }
    ));
    assert!(matches!(
        Species::BlackCarbon.default_distribution(),
        DefaultDistribution::LogNormal {
            rg_um: 0.0118,
            sigma_g: 2.0
        }
    ));
}

#[test]
fn log_normal_effective_radius_and_variance() {
    // PHYSICS.md errata: r_eff = r_g exp(2.5 ln² σ_g), v_eff = exp(ln² σ_g) − 1.
    let d = DefaultDistribution::LogNormal {
        rg_um: 1.0,
        sigma_g: std::f64::consts::E.powf(0.5),
    };
    assert!((d.effective_radius_um() - (2.5f64 * 0.25).exp()).abs() < 1e-14);
    assert!((d.effective_variance() - (0.25f64.exp() - 1.0)).abs() < 1e-14);
    let g = DefaultDistribution::Gamma {
        reff_um: 7.0,
        veff: 0.02,
    };
    assert_eq!(
        (g.effective_radius_um(), g.effective_variance()),
        (7.0, 0.02)
    );
}

#[test]
fn refractive_indices_at_550_nm() {
    let expected = [
        (Species::Dust, 1.53, 5.5e-3),
        (Species::BlackCarbon, 1.95, 0.79),
        (Species::Sulfate, 1.43, 1e-8),
        (Species::SeaSalt, 1.50, 1e-8),
        (Species::Smoke, 1.53, 0.02),
    ];
    for (s, re, im) in expected {
        let m = s.refractive_index(550.0).unwrap();
        assert_eq!((m.re, m.im), (re, im), "{s}");
    }
    // Water droplets use the water model at 5 °C: n between the 0 °C (1.33568) and 25 °C values.
    for s in [Species::Fog, Species::Cloud] {
        assert!(s.is_water());
        assert_eq!(s.preset().index, RefractiveIndexModel::Water);
        let m = s.refractive_index(550.0).unwrap();
        assert!((1.3350..1.3357).contains(&m.re), "{s}: {}", m.re);
        assert!((m.im - 1.96e-9).abs() < 1e-15);
        let m0 = s.refractive_index_at(550.0, 0.0).unwrap();
        assert!((m0.re - 1.33568).abs() < 1e-5);
    }
    // κ ≥ 0 for every species and wavelength.
    for s in Species::all() {
        for nm in [380.0, 550.0, 780.0] {
            let m = s.refractive_index(nm).unwrap();
            assert!(m.im >= 0.0 && m.re > 1.0 && m.re.is_finite() && m.im.is_finite());
        }
    }
}

#[test]
fn refractive_index_domain() {
    assert!(matches!(
        Species::Dust.refractive_index(150.0),
        Err(OpticsError::OutOfRange {
            name: "wavelength_nm",
            ..
        })
    ));
    assert!(matches!(
        Species::Fog.refractive_index(1200.0),
        Err(OpticsError::OutOfRange { .. })
    ));
    assert!(matches!(
        Species::Fog.refractive_index_at(550.0, -20.0),
        Err(OpticsError::OutOfRange {
            name: "temperature_c",
            ..
        })
    ));
    assert!(Species::Sulfate.refractive_index(f64::NAN).is_err());
}

#[test]
fn every_preset_cites_sources() {
    for s in Species::all() {
        let p = s.preset();
        assert!(p.sources.len() > 40, "{s}");
        assert!(p.radius_min_um < p.radius_max_um && p.height_min_km < p.height_max_km);
    }
}
