use super::*;
use lense_core::{
    Cloud,
    descriptor::good,
    geometry::views::{DEFAULT_RESOLUTION, ViewOrder},
};

/// A 6 cm × 4 cm box surface sampled every 5 mm, as a sensor 1 m away sees it.
pub(crate) fn box_view() -> Vec<Point> {
    let mut pts = Vec::new();
    for i in 0..=12 {
        for j in 0..=8 {
            let (x, y) = (i as f32 * 0.005 - 0.03, j as f32 * 0.005 - 0.02);
            pts.push(Point::xyz(x, y, 1.0));
            pts.push(Point::xyz(x, 0.02, 1.0 + j as f32 * 0.005));
        }
    }
    pts
}

fn spec(text: &str) -> Spec {
    text.parse().unwrap()
}

fn handcrafted() -> Vec<ViewRepresentation> {
    ["good", "esf", "vfh", "grsd"]
        .iter()
        .map(|n| spec(n).build(&Context::default()).unwrap())
        .collect()
}

#[test]
fn specs_print_canonically_and_parse_back() {
    let cases = [
        ("good", "good", "good(bins=9)"),
        ("good(bins=9)", "good", "good(bins=9)"),
        (" good( bins = 15 ) ", "good(bins=15)", "good(bins=15)"),
        ("vfh(radius=0.0060)", "vfh", "vfh(radius=0.006)"),
        ("vfh(radius=0.030)", "vfh(radius=0.03)", "vfh(radius=0.03)"),
        (
            "grsd(grsd_radius=0.04)",
            "grsd(grsd_radius=0.04)",
            "grsd(radius=0.03,grsd_radius=0.04)",
        ),
        ("esf(seed=7)", "esf(seed=7)", "esf(seed=7)"),
        (
            "deep(resolution=64,pooling=concat)",
            "deep(resolution=64,pooling=concat)",
            "deep(resolution=64,pooling=concat,order=occupancy)",
        ),
    ];
    for (text, short, full) in cases {
        let s = spec(text);
        assert_eq!(s.to_string(), short, "{text}");
        assert_eq!(s.full(), full, "{text}");
        assert_eq!(spec(short), s, "{short} parses back");
        assert_eq!(spec(full), s, "{full} parses back");
    }
    assert_eq!(
        spec("deep(model=m/a.toml)").to_string(),
        "deep(model=m/a.toml)"
    );
    assert_eq!(spec("deep(model=m/a.toml)").short(), "deep");
    assert_eq!(spec("good(bins=15)").count("bins").unwrap(), 15);
    assert_eq!(spec("vfh").metres("radius").unwrap(), 0.006);
    assert_eq!(spec("grsd").metres("radius").unwrap(), 0.03);
}

#[test]
fn errors_list_the_valid_names_keys_and_values() {
    let err = |text: &str| text.parse::<Spec>().unwrap_err().to_string();
    let e = err("sift");
    assert!(
        e.contains("`sift`") && e.contains("good, esf, vfh, grsd, deep"),
        "{e}"
    );
    let e = err("good(radius=1)");
    assert!(
        e.contains("`radius`") && e.contains("its parameters: bins"),
        "{e}"
    );
    let e = err("good(bins=0)");
    assert!(e.contains("good(bins=0)") && e.contains("1..=64"), "{e}");
    let e = err("vfh(radius=-1)");
    assert!(e.contains("positive length in metres"), "{e}");
    let e = err("deep(pooling=sum)");
    assert!(e.contains("one of concat, max, avg"), "{e}");
    for bad in [
        "",
        "good(",
        "good(bins)",
        "good(bins=9,bins=5)",
        "good bins",
        "good(bins=5|9)",
    ] {
        assert!(bad.parse::<Spec>().is_err(), "{bad:?}");
    }
}

#[test]
fn grids_expand_into_every_combination() {
    let names = |text: &str| -> Vec<String> {
        Spec::parse_grid(text)
            .unwrap()
            .iter()
            .map(ToString::to_string)
            .collect()
    };
    assert_eq!(
        names("good(bins=5|9|15)"),
        ["good(bins=5)", "good", "good(bins=15)"]
    );
    assert_eq!(
        names("grsd(radius=0.006|0.03,grsd_radius=0.05|0.1)"),
        [
            "grsd(radius=0.006)",
            "grsd(radius=0.006,grsd_radius=0.1)",
            "grsd",
            "grsd(grsd_radius=0.1)"
        ]
    );
    assert!(Spec::parse_grid("good(bins=5|x)").is_err());
}

#[test]
fn saved_bare_names_mean_the_first_release_defaults() {
    for (bare, full) in [
        ("good", "good(bins=9)"),
        ("esf", "esf(seed=1704067200)"),
        ("vfh", "vfh(radius=0.03)"),
        ("grsd", "grsd(radius=0.03,grsd_radius=0.05)"),
    ] {
        assert_eq!(Spec::from_saved(bare).unwrap().full(), full);
    }
    assert_eq!(
        Spec::from_saved("good(bins=15)").unwrap(),
        spec("good(bins=15)")
    );
    let e = Spec::from_saved("deep").unwrap_err().to_string();
    assert!(e.contains("must record its parameters"), "{e}");
    assert!(Spec::from_saved("sift").is_err());
}

#[test]
fn defaults_of_the_table_are_the_library_defaults() {
    let deep = spec("deep");
    assert_eq!(
        deep.count("resolution").unwrap() as usize,
        DEFAULT_RESOLUTION
    );
    assert_eq!(deep.value("order"), Some("occupancy"));
    assert_eq!(ViewOrder::default(), ViewOrder::Occupancy);
    assert_eq!(deep.value("pooling"), Some("avg"));
    assert_eq!(crate::deep::Pooling::default(), crate::deep::Pooling::Avg);
    assert_eq!(
        spec("good").count("bins").unwrap() as usize,
        good::GoodParams::default().bins
    );
    assert_eq!(
        spec("esf").count("seed").unwrap(),
        u64::from(lense_core::descriptor::esf::REFERENCE_SEED)
    );
    let d = spec("deep").or_default("pooling", "max").unwrap();
    assert_eq!(d.to_string(), "deep(pooling=max)");
    let kept = spec("deep(pooling=concat)")
        .or_default("pooling", "max")
        .unwrap();
    assert_eq!(kept.to_string(), "deep(pooling=concat)");
    assert_eq!(
        spec("good").or_default("pooling", "max").unwrap(),
        spec("good")
    );
}

#[test]
fn handcrafted_names_dims_and_agreement_with_the_core() {
    let pts = box_view();
    for (r, dim) in handcrafted().iter().zip([243, 640, 308, 21]) {
        assert_eq!(r.dim(), dim, "{}", r.name());
        let v = r.describe(&pts, [0.0; 3]).unwrap();
        assert!(v.iter().all(|x| x.is_finite()), "{}", r.name());
    }
    let names: Vec<String> = handcrafted().iter().map(|r| r.name().to_string()).collect();
    assert_eq!(
        names,
        [
            "good(bins=9)",
            "esf(seed=1704067200)",
            "vfh(radius=0.006)",
            "grsd(radius=0.03,grsd_radius=0.05)"
        ]
    );
    let mut direct = vec![0.0; 243];
    good::describe(
        &Cloud::new(&pts).unwrap(),
        &good::GoodParams::default(),
        &mut direct,
    )
    .unwrap();
    assert_eq!(handcrafted()[0].describe(&pts, [0.0; 3]).unwrap(), direct);
    let fifteen = spec("good(bins=15)").build(&Context::default()).unwrap();
    assert_eq!(fifteen.describe(&pts, [0.0; 3]).unwrap().len(), 675);
}

#[test]
fn vfh_and_grsd_are_normalised_and_their_radius_matters() {
    let pts = box_view();
    for r in &handcrafted()[2..] {
        let v = r.describe(&pts, [0.0; 3]).unwrap();
        let sum: f32 = v.iter().sum();
        assert!((sum - 1.0).abs() < 1e-4, "{}: {sum}", r.name());
    }
    let of = |text: &str| {
        spec(text)
            .build(&Context::default())
            .unwrap()
            .describe(&pts, [0.0; 3])
            .unwrap()
    };
    assert_ne!(of("vfh(radius=0.03)"), of("vfh"));
    assert_ne!(of("grsd(grsd_radius=0.02)"), of("grsd"));
}

/// Without the `cnn` feature a `deep` member (from the command line or a memory file) still
/// parses, and building it names the member and the feature.
#[cfg(not(feature = "cnn"))]
#[test]
fn a_deep_member_names_the_feature_it_needs() {
    let e = spec("deep(pooling=max)")
        .build(&Context::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("member `deep(") && e.contains("pooling=max") && e.contains("--features cnn"),
        "{e}"
    );
}

#[test]
fn bad_views_are_errors_not_panics() {
    for r in handcrafted() {
        assert!(r.describe(&[], [0.0; 3]).is_err(), "{}", r.name());
        let nan = [Point::xyz(f32::NAN, 0.0, 0.0)];
        assert!(r.describe(&nan, [0.0; 3]).is_err(), "{}", r.name());
        let mut short = [0.0f32; 3];
        assert!(r.describe_into(&box_view(), [0.0; 3], &mut short).is_err());
    }
}

#[cfg(feature = "cnn")]
#[test]
fn a_missing_model_is_an_error_naming_the_config() {
    let e = spec("deep(model=/nonexistent/m.toml)")
        .build(&Context::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("/nonexistent/m.toml"), "{e}");
    let e = spec("deep")
        .build(&Context::with_models(vec!["/nowhere/x.toml".into()]))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("/nowhere/x.toml"),
        "the --model default is used: {e}"
    );
}

#[test]
fn a_memory_s_members_take_the_defaults_and_refuse_grids() {
    use super::{MemberDefaults, MemberSpec};
    use lense_core::learning::{distance::Distance, unknown::UnknownThreshold};
    let defaults = MemberDefaults {
        distance: Distance::Motyka,
        k: 5,
        unknown: UnknownThreshold::Auto,
        quantization: lense_core::Quantization::U16,
    };
    let members = MemberSpec::parse_members(
        "good + esf:euclidean:1:off + vfh:motyka:3:auto:u8",
        &defaults,
    )
    .expect("parses");
    assert_eq!(members.len(), 3);
    assert_eq!(
        members.iter().map(|m| m.quantization).collect::<Vec<_>>(),
        [
            lense_core::Quantization::U16,
            lense_core::Quantization::U16,
            lense_core::Quantization::U8
        ]
    );
    assert_eq!(members[2].to_string(), "vfh:motyka:3:auto:u8");
    let err = MemberSpec::parse_members("esf:motyka:3:off:u4", &defaults).unwrap_err();
    assert!(
        err.to_string()
            .contains("the quantisation is `off`, `u16` or `u8`, got `u4`"),
        "{err}"
    );
    assert!(MemberSpec::parse_members("esf:motyka:3:off:u8:x", &defaults).is_err());
    assert_eq!(members[0].representation, "good");
    assert_eq!((members[0].distance, members[0].k), (Distance::Motyka, 5));
    assert_eq!(members[0].unknown, UnknownThreshold::Auto);
    assert_eq!(
        (members[1].distance, members[1].k),
        (Distance::Euclidean, 1)
    );
    assert_eq!(members[1].unknown, UnknownThreshold::Off);
    let grid =
        MemberSpec::parse_members("esf+good(bins=5|9)", &defaults).expect_err("a grid is refused");
    assert!(
        grid.to_string().contains("`good(bins=5|9)`: is a grid"),
        "{grid}"
    );
    assert!(MemberSpec::parse_members("esf:nodistance", &defaults).is_err());
}
