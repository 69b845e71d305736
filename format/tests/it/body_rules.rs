//! SPEC.md §6.3: the body's MessagePack schema. Required fields, closed maps inside `key`, open
//! ones elsewhere, numbers as integers or floats, duplicate keys, and the class of each failure.

use glory_format::{DistributionSpec, LogNormalMode, MixtureComponent, Precision, Table};

use crate::common::{
    Msg, Variant, assert_glory_classifies, body, edited, sample, variant, with_msg,
};

const TOP: [&str; 19] = [
    "format",
    "key",
    "id",
    "precision",
    "n_wavelengths",
    "n_angles",
    "wavelengths_nm",
    "angles_deg",
    "cext_um2",
    "csca_um2",
    "cabs_um2",
    "ssa",
    "g",
    "cback_um2_sr",
    "p11",
    "dolp",
    "moments",
    "tolerance",
    "error_estimate",
];
const MOMENTS: [&str; 5] = [
    "mean_radius_um",
    "reff_um",
    "veff",
    "mean_area_um2",
    "volume_um3",
];
const KEY: [&str; 8] = [
    "distribution",
    "wavelengths_nm",
    "index",
    "medium_index",
    "angles_deg",
    "tolerance",
    "precision",
    "engine_version",
];

/// A table whose key has a mixture with a log-normal mode inside.
pub fn mixture_table(p: Precision) -> Table {
    let (mut t, _) = sample(p);
    t.key.distribution = DistributionSpec::Mixture {
        components: vec![
            MixtureComponent {
                weight: 3.0,
                distribution: DistributionSpec::LogNormal {
                    modes: vec![LogNormalMode {
                        weight: 1.0,
                        rg_um: 8.0,
                        sigma_g: 1.3,
                    }],
                    rmin_um: 0.1,
                    rmax_um: 50.0,
                },
            },
            MixtureComponent {
                weight: 1.0,
                distribution: DistributionSpec::Mono { r_um: 12.5 },
            },
        ],
    };
    t.id = t.key.id();
    t
}

/// `levels` nested arrays around nil.
fn nested(levels: usize) -> Msg {
    (0..levels).fold(Msg::Nil, |m, _| Msg::Arr(vec![m]))
}

pub fn variants() -> Vec<Variant> {
    let (_, b) = sample(Precision::F64);
    let mixture = edited(&mixture_table(Precision::F64), |_| {});
    let mut v = Vec::new();
    let mut add = |name: &str, file: &[u8], class: &'static str, edit: &dyn Fn(&mut Msg)| {
        let mut m = body(file);
        edit(&mut m);
        v.push(variant(name, with_msg(file, &m), class));
    };
    let future = || Msg::str("future");

    // Every field is required, except moments.water_mass_g.
    for f in TOP {
        add(&format!("no {f}"), &b, "Msgpack", &|m| m.remove(f));
    }
    for f in MOMENTS {
        add(&format!("no moments.{f}"), &b, "Msgpack", &|m| {
            m.at("moments").remove(f)
        });
    }
    add("no moments.water_mass_g", &b, "ok", &|m| {
        m.at("moments").remove("water_mass_g")
    });
    add("moments.water_mass_g nil", &b, "Msgpack", &|m| {
        *m.path(&["moments", "water_mass_g"]) = Msg::Nil
    });
    for f in KEY {
        add(&format!("no key.{f}"), &b, "Msgpack", &|m| {
            m.at("key").remove(f)
        });
    }
    add("no distribution.veff", &b, "Msgpack", &|m| {
        m.path(&["key", "distribution"]).remove("veff")
    });
    add("no distribution.kind", &b, "Msgpack", &|m| {
        m.path(&["key", "distribution"]).remove("kind")
    });
    add("no index.kind", &b, "Msgpack", &|m| {
        m.path(&["key", "index"]).remove("kind")
    });

    // Unknown fields: skipped in the body and in moments, refused anywhere in the key.
    add("unknown body field", &b, "ok", &|m| {
        m.push(future(), Msg::Bool(true))
    });
    add("unknown moments field", &b, "ok", &|m| {
        m.at("moments").push(future(), Msg::F64(1.0))
    });
    add("unknown key field", &b, "Msgpack", &|m| {
        m.at("key").push(future(), Msg::F64(1.0))
    });
    add("key.schema", &b, "Msgpack", &|m| {
        m.at("key")
            .push(Msg::str("schema"), Msg::str("glory-key/1"))
    });
    add("unknown distribution field", &b, "Msgpack", &|m| {
        m.path(&["key", "distribution"])
            .push(future(), Msg::F64(1.0))
    });
    add("a field of another kind", &b, "Msgpack", &|m| {
        m.path(&["key", "distribution"])
            .push(Msg::str("r_um"), Msg::F64(1.0))
    });
    add("unknown index field", &b, "Msgpack", &|m| {
        m.path(&["key", "index"]).push(future(), Msg::Nil)
    });
    add("unknown distribution kind", &b, "Msgpack", &|m| {
        *m.path(&["key", "distribution", "kind"]) = Msg::str("weibull")
    });
    add("unknown component field", &mixture, "Msgpack", &|m| {
        m.path(&["key", "distribution", "components"])
            .first()
            .push(future(), Msg::Nil)
    });
    add("unknown mode field", &mixture, "Msgpack", &|m| {
        // The first component is the log-normal one.
        let c = m.path(&["key", "distribution", "components"]).first();
        c.path(&["distribution", "modes"])
            .first()
            .push(future(), Msg::Nil)
    });
    add("the mixture as it is", &mixture, "ok", &|_| {});

    // Duplicate keys are refused wherever they are.
    add("tolerance twice", &b, "Msgpack", &|m| {
        m.push(Msg::str("tolerance"), Msg::F64(1e-6))
    });
    add("unknown field twice", &b, "Msgpack", &|m| {
        m.push(future(), Msg::Nil);
        m.push(future(), Msg::Nil);
    });
    add("key.medium_index twice", &b, "Msgpack", &|m| {
        m.at("key").push(Msg::str("medium_index"), Msg::F64(1.0))
    });
    add("moments.veff twice", &b, "Msgpack", &|m| {
        m.at("moments").push(Msg::str("veff"), Msg::F64(0.1))
    });
    add("unknown moments field twice", &b, "Msgpack", &|m| {
        m.at("moments").push(future(), Msg::Nil);
        m.at("moments").push(future(), Msg::Nil);
    });
    add("distribution.kind twice", &b, "Msgpack", &|m| {
        m.path(&["key", "distribution"])
            .push(Msg::str("kind"), Msg::str("gamma"))
    });
    add("tolerance twice, spelled str8", &b, "Msgpack", &|m| {
        let mut k = vec![0xd9, 9];
        k.extend_from_slice(b"tolerance");
        m.push(Msg::Raw(k), Msg::F64(1e-6));
    });
    add("a duplicate inside an unknown field", &b, "Msgpack", &|m| {
        m.push(
            future(),
            Msg::Map(vec![(Msg::str("a"), Msg::Nil), (Msg::str("a"), Msg::Nil)]),
        )
    });

    // General rules, anywhere in the body.
    add("an integer map key", &b, "Msgpack", &|m| {
        m.push(Msg::UInt(0), Msg::Nil)
    });
    add("a bin map key", &b, "Msgpack", &|m| {
        m.push(Msg::Bin(b"future".to_vec()), Msg::Nil)
    });
    add("an ext value", &b, "Msgpack", &|m| {
        m.push(future(), Msg::Raw(vec![0xd4, 0x01, 0x00]))
    });
    add("a timestamp", &b, "Msgpack", &|m| {
        m.push(future(), Msg::Raw(vec![0xd6, 0xff, 0, 0, 0, 0]))
    });
    add("invalid UTF-8", &b, "Msgpack", &|m| {
        m.push(future(), Msg::Raw(vec![0xa1, 0xff]))
    });
    add("marker 0xc1", &b, "Msgpack", &|m| {
        m.push(future(), Msg::Raw(vec![0xc1]))
    });
    add("64 levels", &b, "ok", &|m| m.push(future(), nested(63)));
    add("65 levels", &b, "Msgpack", &|m| {
        m.push(future(), nested(64))
    });

    // Types: a number may be an integer or a float 32/64, nothing else; a string is a str.
    add("integer medium_index and wavelengths", &b, "ok", &|m| {
        *m.path(&["key", "medium_index"]) = Msg::UInt(1);
        *m.path(&["key", "wavelengths_nm"]) =
            Msg::Arr(vec![Msg::UInt(400), Msg::Int(600), Msg::UInt(800)]);
    });
    add("float 32 medium_index", &b, "ok", &|m| {
        *m.path(&["key", "medium_index"]) = Msg::F32(1.0)
    });
    add("integer error_estimate", &b, "ok", &|m| {
        *m.at("error_estimate") = Msg::UInt(0)
    });
    add(
        "float 32 tolerance",
        &b,
        "Invalid/ToleranceMismatch",
        &|m| *m.at("tolerance") = Msg::F32(1e-6),
    );
    add("bool medium_index", &b, "Msgpack", &|m| {
        *m.path(&["key", "medium_index"]) = Msg::Bool(true)
    });
    add("nil tolerance", &b, "Msgpack", &|m| {
        *m.at("tolerance") = Msg::Nil
    });
    add("string tolerance", &b, "Msgpack", &|m| {
        *m.at("tolerance") = Msg::str("1e-6")
    });
    add("float n_angles", &b, "Msgpack", &|m| {
        *m.at("n_angles") = Msg::F64(5.0)
    });
    add("negative n_angles", &b, "Msgpack", &|m| {
        *m.at("n_angles") = Msg::Int(-5)
    });
    add("n_angles 2^32", &b, "Msgpack", &|m| {
        *m.at("n_angles") = Msg::UInt(1 << 32)
    });
    add("n_angles as int8", &b, "ok", &|m| {
        *m.at("n_angles") = Msg::Raw(vec![0xd0, 5])
    });
    add("a blob as a string", &b, "Msgpack", &|m| {
        *m.at("g") = Msg::str("abc")
    });
    add("a grid blob as an array", &b, "Msgpack", &|m| {
        *m.at("angles_deg") = Msg::Arr(vec![Msg::F64(0.0); 5]);
    });
    add("key wavelengths as a bin", &b, "Msgpack", &|m| {
        *m.path(&["key", "wavelengths_nm"]) = Msg::Bin(vec![0; 24])
    });
    add("moments as an array", &b, "Msgpack", &|m| {
        *m.at("moments") = Msg::Arr(vec![Msg::F64(1.0); 6])
    });
    add("key as an array", &b, "Msgpack", &|m| {
        *m.at("key") = Msg::Arr(vec![Msg::Nil; 8]);
    });
    add("engine_version as a bin", &b, "Msgpack", &|m| {
        *m.path(&["key", "engine_version"]) = Msg::Bin(b"synthetic 1".to_vec())
    });
    add("id as a bin", &b, "Msgpack", &|m| {
        let Msg::Str(id) = m.at("id").clone() else {
            panic!()
        };
        *m.at("id") = Msg::Bin(id.into_bytes());
    });
    add("precision as a map", &b, "Msgpack", &|m| {
        *m.at("precision") = Msg::Map(vec![(Msg::str("f64"), Msg::Nil)])
    });
    add("distribution kind as a bin", &b, "Msgpack", &|m| {
        *m.path(&["key", "distribution", "kind"]) = Msg::Bin(b"gamma".to_vec())
    });

    // Values of the right type but not the format's: the same class, Msgpack.
    add("format GLORY-LUT", &b, "Msgpack", &|m| {
        *m.at("format") = Msg::str("GLORY-LUT")
    });
    add("format glory-lut2", &b, "Msgpack", &|m| {
        *m.at("format") = Msg::str("glory-lut2")
    });
    add("precision F64", &b, "Msgpack", &|m| {
        *m.at("precision") = Msg::str("F64")
    });
    add("key precision f16", &b, "Msgpack", &|m| {
        *m.path(&["key", "precision"]) = Msg::str("f16")
    });
    add("uppercase id", &b, "Msgpack", &|m| {
        let Msg::Str(id) = m.at("id").clone() else {
            panic!()
        };
        *m.at("id") = Msg::Str(id.to_uppercase());
    });
    add("63-digit id", &b, "Msgpack", &|m| {
        let Msg::Str(id) = m.at("id").clone() else {
            panic!()
        };
        *m.at("id") = Msg::Str(id[1..].to_string());
    });
    add("id of another key", &b, "Invalid/IdMismatch", &|m| {
        *m.at("id") = Msg::str(&"0".repeat(64))
    });
    v
}

#[test]
fn glory_classifies_body_schema_variants_as_the_spec_says() {
    assert_glory_classifies(&variants());
}

#[test]
fn unknown_key_fields_are_refused_in_json_too() {
    let k = r#"{"distribution":{"kind":"mono","r_um":10,"extra":1},"wavelengths_nm":[550],
        "index":{"kind":"constant","re":1.33,"im":0},"medium_index":1,"angles_deg":[0,180],
        "tolerance":1e-6,"precision":"f32","engine_version":"e"}"#;
    let err = serde_json::from_str::<glory_format::TableKey>(k).unwrap_err();
    assert!(err.to_string().contains("extra"), "{err}");
    assert!(
        serde_json::from_str::<glory_format::TableKey>(&k.replace(r#","extra":1"#, "")).is_ok()
    );
}
