//! CNN embeddings (`lense::deep`): a tiny ONNX model this test writes itself proves that a
//! second model works by config alone (layout, channel order, normalisation, outputs), the
//! cache, the batch path and the view order of the concatenation; the real EfficientNet-Lite0,
//! Lite1 and Lite2 (installed by `scripts/setup-model.sh`) are checked against onnxruntime's
//! golden values and on photos.

use image::RgbImage;
use lense::agent;
use lense::deep::{DeepError, DeepRepresentation, EmbeddingCache, Model, ModelConfig, Pooling};
use lense::eval::{features, method::Method};
use lense::representation::{Context, MemberSpec, split_outside_parentheses};
use lense_core::geometry::views::{ViewOrder, ViewParams};
use lense_core::{Cloud, Point};
use lense_core::{learning::agent::AgentConfig, learning::persist::SavedState};
use prost::Message;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use tract_onnx::pb;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

// ---------------------------------------------------------------- the tiny model

fn value_info(name: &str, dims: &[&str]) -> pb::ValueInfoProto {
    use pb::tensor_shape_proto::{Dimension, dimension::Value};
    let dim = dims
        .iter()
        .map(|d| Dimension {
            value: Some(match d.parse::<i64>() {
                Ok(v) => Value::DimValue(v),
                Err(_) => Value::DimParam((*d).to_string()),
            }),
            ..Dimension::default()
        })
        .collect();
    pb::ValueInfoProto {
        name: name.into(),
        r#type: Some(pb::TypeProto {
            value: Some(pb::type_proto::Value::TensorType(pb::type_proto::Tensor {
                elem_type: pb::tensor_proto::DataType::Float as i32,
                shape: Some(pb::TensorShapeProto { dim }),
            })),
            ..pb::TypeProto::default()
        }),
        ..pb::ValueInfoProto::default()
    }
}

fn node(
    op: &str,
    inputs: &[&str],
    output: &str,
    attribute: Vec<pb::AttributeProto>,
) -> pb::NodeProto {
    pb::NodeProto {
        op_type: op.into(),
        name: output.into(),
        input: inputs.iter().map(|s| (*s).to_string()).collect(),
        output: vec![output.into()],
        attribute,
        ..pb::NodeProto::default()
    }
}

fn ints(name: &str, values: &[i64]) -> pb::AttributeProto {
    pb::AttributeProto {
        name: name.into(),
        r#type: pb::attribute_proto::AttributeType::Ints as i32,
        ints: values.to_vec(),
        ..pb::AttributeProto::default()
    }
}

fn int(name: &str, value: i64) -> pb::AttributeProto {
    pb::AttributeProto {
        name: name.into(),
        r#type: pb::attribute_proto::AttributeType::Int as i32,
        i: value,
        ..pb::AttributeProto::default()
    }
}

/// Weights of the tiny model's `cls` output: `cls = emb · W`, W is 3 × 2 row-major.
const W: [f32; 6] = [1.0, 0.5, -1.0, 0.25, 2.0, 0.0];

/// An NHWC image model: x [N,H,W,3] → Transpose → GlobalAveragePool → Flatten = `emb` [N,3]
/// (the per-channel means), then MatMul with [`W`] = `cls` [N,2].
fn write_tiny_model(dir: &Path) -> PathBuf {
    write_tiny_model_documented(dir, "")
}

/// [`write_tiny_model`] with `doc` as the model's doc string: the same network in another
/// file (another sha256).
fn write_tiny_model_documented(dir: &Path, doc: &str) -> PathBuf {
    let weights = pb::TensorProto {
        name: "w".into(),
        dims: vec![3, 2],
        data_type: pb::tensor_proto::DataType::Float as i32,
        float_data: W.to_vec(),
        ..pb::TensorProto::default()
    };
    let graph = pb::GraphProto {
        name: "tiny".into(),
        node: vec![
            node("Transpose", &["x"], "t", vec![ints("perm", &[0, 3, 1, 2])]),
            node("GlobalAveragePool", &["t"], "g", vec![]),
            node("Flatten", &["g"], "emb", vec![int("axis", 1)]),
            node("MatMul", &["emb", "w"], "cls", vec![]),
        ],
        initializer: vec![weights],
        input: vec![value_info("x", &["N", "H", "W", "3"])],
        output: vec![
            value_info("emb", &["N", "3"]),
            value_info("cls", &["N", "2"]),
        ],
        ..pb::GraphProto::default()
    };
    let model = pb::ModelProto {
        ir_version: 8,
        opset_import: vec![pb::OperatorSetIdProto {
            domain: String::new(),
            version: 13,
        }],
        graph: Some(graph),
        doc_string: doc.into(),
        ..pb::ModelProto::default()
    };
    let path = dir.join("tiny.onnx");
    std::fs::write(&path, model.encode_to_vec()).unwrap();
    path
}

const TINY_CONFIG: &str = r#"
path = "tiny.onnx"
input_size = 8
layout = "nhwc"
channels = "bgr"
mean = [10.0, 20.0, 30.0]
std = [2.0, 4.0, 8.0]
output = "emb"
logits = "cls"
"#;

fn tiny_model(dir: &Path) -> Model {
    write_tiny_model(dir);
    std::fs::write(dir.join("tiny.toml"), TINY_CONFIG).unwrap();
    Model::load(ModelConfig::load(&dir.join("tiny.toml")).unwrap()).unwrap()
}

/// `emb` of a uniform (r, g, b) image: BGR order, (v − mean) / std.
fn tiny_expected(rgb: [u8; 3]) -> [f32; 3] {
    let bgr = [rgb[2], rgb[1], rgb[0]].map(f32::from);
    [
        (bgr[0] - 10.0) / 2.0,
        (bgr[1] - 20.0) / 4.0,
        (bgr[2] - 30.0) / 8.0,
    ]
}

#[test]
fn a_second_model_works_by_config_alone() {
    let dir = tempfile::tempdir().unwrap();
    let model = tiny_model(dir.path());
    assert_eq!(model.dim(), 3);
    // A 5 × 5 image is resized to the 8 × 8 input; a uniform image stays uniform.
    let a = RgbImage::from_pixel(5, 5, image::Rgb([100, 150, 200]));
    let b = RgbImage::from_pixel(8, 8, image::Rgb([0, 255, 30]));
    let emb = model.embed(&[a, b.clone()]).unwrap();
    for (got, rgb) in emb.iter().zip([[100, 150, 200], [0, 255, 30]]) {
        let want = tiny_expected(rgb);
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() < 1e-4, "{got:?} vs {want:?}");
        }
    }
    let logits = model.logits(&[b]).unwrap();
    let e = &emb[1];
    let want = [0, 1].map(|j| (0..3).map(|i| e[i] * W[i * 2 + j]).sum::<f32>());
    assert!(
        logits[0]
            .iter()
            .zip(want)
            .all(|(g, w)| (g - w).abs() < 1e-4),
        "{logits:?} {want:?}"
    );
}

#[test]
fn a_wrong_checksum_or_missing_output_is_an_error_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    write_tiny_model(dir.path());
    let mut cfg = ModelConfig::parse(TINY_CONFIG, dir.path()).unwrap();
    cfg.sha256 = Some("00".repeat(32));
    let err = Model::load(cfg.clone()).unwrap_err();
    assert!(matches!(err, DeepError::Checksum { .. }), "{err}");
    assert!(err.to_string().contains("tiny.onnx"), "{err}");
    cfg.sha256 = None;
    cfg.output = "nope".into();
    let err = Model::load(cfg).unwrap_err();
    assert!(
        matches!(err, DeepError::Model { .. }) && err.to_string().contains("nope"),
        "{err}"
    );
}

/// A small coloured box of points.
fn object(seed: u32) -> Vec<Point> {
    (0..600u32)
        .map(|i| {
            let f = |k: u32| {
                ((i.wrapping_mul(2654435761).wrapping_add(k * 97 + seed)) % 1000) as f32 / 1000.0
            };
            Point::xyz_rgb(
                0.1 * f(1),
                0.06 * f(2),
                0.03 * f(3),
                (i % 200) as u8,
                80,
                seed as u8,
            )
        })
        .collect()
}

#[test]
fn deep_representation_pools_batches_and_caches() {
    let dir = tempfile::tempdir().unwrap();
    let model = Arc::new(tiny_model(dir.path()));
    let views = ViewParams {
        resolution: 16,
        ..ViewParams::default()
    };
    let objects = [object(1), object(2), object(3)];
    let clouds: Vec<Cloud<'_>> = objects.iter().map(|o| Cloud::new(o).unwrap()).collect();

    let mut concat = DeepRepresentation::new(model.clone(), views, Pooling::Concat);
    assert_eq!(concat.dim(), 18);
    let mut one = vec![0.0; 18];
    concat.describe(&clouds[0], &mut one).unwrap();
    let batch = concat.describe_batch(&clouds).unwrap();
    assert_eq!(batch.len(), 3);
    assert_eq!(batch[0], one);
    assert_ne!(batch[0], batch[1]);
    let mut short = vec![0.0; 17];
    assert!(matches!(
        concat.describe(&clouds[0], &mut short),
        Err(DeepError::Dimension { .. })
    ));

    // Max over the six image embeddings of the concatenation.
    let mut max = DeepRepresentation::new(model.clone(), views, Pooling::Max);
    let mut m = vec![0.0; 3];
    max.describe(&clouds[0], &mut m).unwrap();
    for (c, got) in m.iter().enumerate() {
        let want = one.chunks(3).map(|e| e[c]).fold(f32::MIN, f32::max);
        assert_eq!(*got, want);
    }

    // The cache: one entry per object, and its content is what describe returns.
    let cache_dir = dir.path().join("cache");
    let cached = DeepRepresentation::new(model, views, Pooling::Avg)
        .with_cache(EmbeddingCache::open(&cache_dir).unwrap());
    let first = cached.describe_batch(&clouds[..1]).unwrap();
    let entries: Vec<_> = std::fs::read_dir(&cache_dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(entries.len(), 1);
    let mut avg = [0.0f32; 3];
    for e in one.chunks(3) {
        avg.iter_mut().zip(e).for_each(|(a, v)| *a += v / 6.0);
    }
    assert!(first[0].iter().zip(avg).all(|(g, w)| (g - w).abs() < 1e-5));
    let fake: Vec<u8> = (0..18).flat_map(|i| (i as f32).to_le_bytes()).collect();
    std::fs::write(&entries[0], fake).unwrap();
    let again = cached.describe_batch(&clouds[..1]).unwrap();
    assert_eq!(
        again[0],
        vec![7.5, 8.5, 9.5],
        "a cache hit must not re-embed"
    );
}

#[test]
fn concatenation_follows_the_view_order_and_one_cache_entry_serves_every_order() {
    let dir = tempfile::tempdir().unwrap();
    let model = Arc::new(tiny_model(dir.path()));
    let views = ViewParams {
        resolution: 16,
        ..ViewParams::default()
    };
    let points = object(1);
    let cloud = Cloud::new(&points).unwrap();
    let cache_dir = dir.path().join("cache");
    let deep = |order, pooling| {
        DeepRepresentation::new(model.clone(), views, pooling)
            .with_order(order)
            .with_cache(EmbeddingCache::open(&cache_dir).unwrap())
    };
    let axes = deep(ViewOrder::Axes, Pooling::Concat);
    axes.view_embeddings(&cloud).unwrap();
    let entries: Vec<_> = std::fs::read_dir(&cache_dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(entries.len(), 1);
    // Cached per-view embeddings 0, 1, ..., 17 (grey YoZ, XoZ, XoY, then RGB) make the
    // permutation visible.
    let fake: Vec<u8> = (0..18).flat_map(|i| (i as f32).to_le_bytes()).collect();
    std::fs::write(&entries[0], fake).unwrap();
    let describe = |order, pooling| {
        let mut d = deep(order, pooling);
        let mut out = vec![0.0; d.dim()];
        d.describe(&cloud, &mut out).unwrap();
        out
    };
    let identity: Vec<f32> = (0..18).map(|i| i as f32).collect();
    assert_eq!(describe(ViewOrder::Axes, Pooling::Concat), identity);
    // The object is a 0.10 × 0.06 × 0.03 m box: XoY (0.10 × 0.06) covers the most pixels,
    // then YoZ, whose rows run along the 0.06 m axis, before XoZ, whose rows run along the
    // 0.10 m axis (a smaller spread of the row-major pixel index).
    let xoy_yoz_xoz = [
        6.0, 7.0, 8.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 15.0, 16.0, 17.0, 9.0, 10.0, 11.0, 12.0, 13.0,
        14.0,
    ];
    assert_eq!(describe(ViewOrder::Occupancy, Pooling::Concat), xoy_yoz_xoz);
    assert_eq!(describe(ViewOrder::Entropy, Pooling::Concat), xoy_yoz_xoz);
    // Element-wise pooling does not depend on the order.
    assert_eq!(
        describe(ViewOrder::Occupancy, Pooling::Max),
        describe(ViewOrder::Axes, Pooling::Max)
    );
    assert_eq!(describe(ViewOrder::Axes, Pooling::Max), [15.0, 16.0, 17.0]);
    assert_eq!(std::fs::read_dir(&cache_dir).unwrap().count(), 1);
}

// ---------------------------------------------------------------- deep members of a memory

/// The tiny model under two configs that embed differently (another mean): two models.
fn two_tiny_configs(dir: &Path) -> (String, String) {
    write_tiny_model(dir);
    std::fs::write(dir.join("tiny.toml"), TINY_CONFIG).unwrap();
    let other = TINY_CONFIG.replace("[10.0, 20.0, 30.0]", "[0.0, 5.0, 0.0]");
    std::fs::write(dir.join("other.toml"), other).unwrap();
    let s = |name: &str| dir.join(name).to_string_lossy().into_owned();
    (s("tiny.toml"), s("other.toml"))
}

fn deep_members(text: &str) -> Vec<MemberSpec> {
    split_outside_parentheses(text, '+')
        .into_iter()
        .map(|m| m.parse().unwrap())
        .collect()
}

#[test]
fn deep_members_of_two_models_share_one_memory_file() {
    let dir = tempfile::tempdir().unwrap();
    let (tiny, other) = two_tiny_configs(dir.path());
    let members = deep_members(&format!(
        "deep(model={tiny},resolution=16)+deep(model={other},resolution=16,pooling=concat):cosine+good"
    ));
    let mut agent =
        agent::new_agent(&members, AgentConfig::default(), &Context::default()).unwrap();
    let (a, b) = (object(1), object(2));
    agent.teach("a", &[&a]).unwrap();
    agent.teach("b", &[&b]).unwrap();
    let file = dir.path().join("deep.lense");
    agent::save(&file, &agent).unwrap();
    let bytes = std::fs::read(&file).unwrap();
    let state = SavedState::parse(&bytes).unwrap();
    let names: Vec<&str> = state.members().map(|m| m.header.name).collect();
    let sha = Model::load(ModelConfig::load(Path::new(&tiny)).unwrap())
        .unwrap()
        .sha256()
        .to_owned();
    assert_eq!(
        names[0],
        format!(
            "deep(model={tiny},resolution=16,input=100,pooling=avg,order=occupancy,sha256={sha},\
             layout=nhwc,channels=bgr,mean=10/20/30,std=2/4/8,output=emb)"
        )
    );
    assert!(names[1].contains("mean=0/5/0") && names[1].contains("pooling=concat"));
    assert_eq!(names[2], "good(bins=9)");
    assert_eq!(state.members().nth(1).unwrap().header.dim, 18);

    // The configs the memory file names, or the same models given in any order.
    for models in [vec![], vec![other.clone().into(), tiny.clone().into()]] {
        let mut back = agent::load(&file, &Context::with_models(models)).unwrap();
        for q in [object(1), object(2)] {
            assert_eq!(agent.ask(&q).unwrap(), back.ask(&q).unwrap());
        }
    }

    // In an evaluation: two networks in one ensemble, each representation computed once.
    let methods = Method::parse_list(&format!(
        "ensemble:deep(model={tiny},resolution=16)+deep(model={other},resolution=16):cosine,\
         deep(model={tiny},resolution=16):euclidean"
    ))
    .unwrap();
    let (methods, reps) = features::prepare(&methods, &[], &Context::default()).unwrap();
    assert_eq!((methods.len(), reps.len()), (2, 2));
    let embedded: Vec<Vec<f32>> = reps
        .iter()
        .map(|r| r.describe(&a, [0.0; 3]).unwrap())
        .collect();
    assert_ne!(embedded[0], embedded[1], "two models, two embeddings");
    // `deep` with the context's model is `deep(model=...)` of that model: one representation.
    let same = Method::parse_list(&format!(
        "deep(model={tiny},resolution=16),deep(resolution=16):cosine"
    ))
    .unwrap();
    let context = Context::with_models(vec![tiny.clone().into()]);
    let (same, reps) = features::prepare(&same, &[], &context).unwrap();
    assert_eq!(reps.len(), 1);
    assert_eq!(
        same[1].members[0].representation,
        same[0].members[0].representation
    );

    // A memory made with `tiny` is refused with only `other`: the error names both.
    let err = agent::load(&file, &Context::with_models(vec![other.clone().into()]))
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("deep.lense")
            && err.contains("member 0")
            && err.contains("mean=10/20/30")
            && err.contains(&format!("{other} has mean=0/5/0")),
        "{err}"
    );
}

#[test]
fn a_memory_refuses_a_model_file_that_changed() {
    let dir = tempfile::tempdir().unwrap();
    let (tiny, _) = two_tiny_configs(dir.path());
    let members = deep_members(&format!("deep(model={tiny},resolution=16)"));
    let mut agent =
        agent::new_agent(&members, AgentConfig::default(), &Context::default()).unwrap();
    agent.teach("a", &[&object(1)]).unwrap();
    let file = dir.path().join("m.lense");
    agent::save(&file, &agent).unwrap();
    write_tiny_model_documented(dir.path(), "retrained");
    let err = agent::load(&file, &Context::default())
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("m.lense") && err.contains(&format!("{tiny} has sha256=")),
        "{err}"
    );
    // A deep member must say which model it was made with.
    let plain: MemberSpec = "deep(model=x.toml)".parse().unwrap();
    assert!(
        plain
            .spec()
            .unwrap()
            .full()
            .starts_with("deep(model=x.toml,")
    );
}

// ---------------------------------------------------------------- the real model

/// The ImageNet networks `scripts/setup-model.sh` converts, by file stem (`models/<stem>.toml`,
/// `tests/fixtures/<stem>_golden.json`).
const LITE0: &str = "efficientnet_lite0";
const LITE1: &str = "efficientnet_lite1";
const LITE2: &str = "efficientnet_lite2";

/// The config of a real network. A missing model fails loudly: these tests only run when
/// asked for (CI installs the models first).
fn real_config(stem: &str) -> ModelConfig {
    let path = repo().join(format!("models/{stem}.toml"));
    assert!(
        path.is_file(),
        "{} is missing: run scripts/setup-model.sh",
        path.display()
    );
    ModelConfig::load(&path).unwrap()
}

fn real_model(stem: &str, input_size: usize) -> Model {
    let mut cfg = real_config(stem);
    cfg.input_size = input_size;
    Model::load(cfg).unwrap()
}

/// The golden input image formula of scripts/golden.py.
fn golden_image(size: u32, k: u32) -> RgbImage {
    RgbImage::from_fn(size, size, |x, y| {
        image::Rgb([0, 1, 2].map(|c| ((x * (7 + k) + y * 13 + c * 50 + x * y * k) % 256) as u8))
    })
}

/// tract's `features` of network `stem` equal onnxruntime's (scripts/golden.py) within 1e-4,
/// at the network's native input size (the one its config names) and at 100.
fn assert_matches_onnxruntime(stem: &str) {
    let text =
        std::fs::read_to_string(repo().join(format!("tests/fixtures/{stem}_golden.json"))).unwrap();
    let golden: serde_json::Value = serde_json::from_str(&text).unwrap();
    let cases = golden["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2);
    assert_eq!(
        cases[0]["size"].as_u64(),
        Some(real_config(stem).input_size as u64),
        "{stem}: the config's input size is the network's native one"
    );
    for case in cases {
        let size = case["size"].as_u64().unwrap() as u32;
        let model = real_model(stem, size as usize);
        assert_eq!(model.dim(), 1280);
        let images: Vec<RgbImage> = case["k"]
            .as_array()
            .unwrap()
            .iter()
            .map(|k| golden_image(size, k.as_u64().unwrap() as u32))
            .collect();
        let features = model.embed(&images).unwrap();
        let mut worst = 0.0f32;
        for (got, want) in features.iter().zip(case["features"].as_array().unwrap()) {
            let want: Vec<f32> = want
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap() as f32)
                .collect();
            assert_eq!(got.len(), want.len());
            for (g, w) in got.iter().zip(&want) {
                worst = worst.max((g - w).abs());
            }
        }
        assert!(
            worst <= 1e-4,
            "{stem} at {size}: max |tract − onnxruntime| = {worst}"
        );
    }
}

#[test]
#[ignore = "needs the real model: scripts/setup-model.sh"]
fn lite0_features_equal_onnxruntime_golden_values() {
    assert_matches_onnxruntime(LITE0);
}

#[test]
#[ignore = "needs the real model: scripts/setup-model.sh"]
fn lite1_features_equal_onnxruntime_golden_values() {
    assert_matches_onnxruntime(LITE1);
}

#[test]
#[ignore = "needs the real model: scripts/setup-model.sh"]
fn lite2_features_equal_onnxruntime_golden_values() {
    assert_matches_onnxruntime(LITE2);
}

/// The ImageNet evaluation protocol at input size `size`: resize the shorter side to
/// size · 256 / 224 and centre-crop `size` (256 and 224 for Lite0).
fn imagenet_crop(path: &Path, size: u32) -> RgbImage {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e} (run scripts/setup-model.sh)", path.display()))
        .to_rgb8();
    let (w, h) = img.dimensions();
    let scale = (size as f32 * 256.0 / 224.0).round() / w.min(h) as f32;
    let (nw, nh) = (
        (w as f32 * scale).round() as u32,
        (h as f32 * scale).round() as u32,
    );
    let img = image::imageops::resize(&img, nw, nh, image::imageops::FilterType::Triangle);
    image::imageops::crop_imm(&img, (nw - size) / 2, (nh - size) / 2, size, size).to_image()
}

/// Network `stem`, at its native input size, ranks exactly `classes` (ImageNet indices) as
/// its top `classes.len()` on each darknet photo.
fn assert_recognises_photos(stem: &str, expected: &[(&str, &[usize])]) {
    let model = Model::load(real_config(stem)).unwrap();
    let photos = repo().join(".cache/darknet/usr/share/darknet/data");
    for (photo, classes) in expected {
        let image = imagenet_crop(&photos.join(photo), model.config().input_size as u32);
        let logits = model.logits(&[image]).unwrap();
        let mut order: Vec<usize> = (0..logits[0].len()).collect();
        order.sort_by(|&a, &b| logits[0][b].total_cmp(&logits[0][a]));
        let mut top = order[..classes.len()].to_vec();
        top.sort_unstable();
        assert_eq!(top, *classes, "{stem}, {photo}: top-5 {:?}", &order[..5]);
    }
}

/// Classes: 21 kite (the bird), 22 bald eagle, 235 German shepherd, 249 malamute. The photo
/// of a dog beside a bicycle: Lite0 is surer of the breed (0.40 / 0.28 for its top two),
/// Lite1 and Lite2 name the malamute first (0.13–0.19) with the tandem bicycle or mountain
/// bike second (measured with onnxruntime on the same crops).
#[test]
#[ignore = "needs the real model: scripts/setup-model.sh"]
fn imagenet_weights_recognise_the_darknet_photos() {
    let eagle = ("eagle.jpg", &[21, 22][..]);
    assert_recognises_photos(LITE0, &[eagle, ("dog.jpg", &[235, 249])]);
    assert_recognises_photos(LITE1, &[eagle, ("dog.jpg", &[249])]);
    assert_recognises_photos(LITE2, &[eagle, ("dog.jpg", &[249])]);
}

#[test]
#[ignore = "needs the real model: scripts/setup-model.sh"]
fn the_default_model_embeds_an_object_into_six_1280_d_features() {
    let path = repo().join("models/efficientnet_lite0.toml");
    assert!(
        path.is_file(),
        "{} is missing: run scripts/setup-model.sh",
        path.display()
    );
    let mut deep =
        DeepRepresentation::from_config(&path, ViewParams::default(), Pooling::Concat).unwrap();
    assert_eq!(deep.dim(), 6 * 1280);
    let pts = object(9);
    let mut out = vec![0.0; deep.dim()];
    deep.describe(&Cloud::new(&pts).unwrap(), &mut out).unwrap();
    assert!(out.iter().all(|v| v.is_finite()));
    for image in out.chunks(1280) {
        assert!(
            image.iter().any(|&v| v > 0.0),
            "every view gets a non-zero embedding"
        );
    }
}
