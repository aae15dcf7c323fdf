//! Where GOOD loses its robustness to Gaussian noise (REPRODUCTION.md, "Robustness"): its
//! local reference frame, or its projection histograms?
//!
//! For every view of a dataset and each σ, the noisy view is described twice — in its own
//! frame (what `lense eval` does) and in the *clean* view's frame
//! ([`good::describe_in_frame`]) — and recognised by 3-NN (Motyka) among the clean views of
//! the other nine folds (fold = view index mod 10, categories in dataset order). Printed
//! beside the accuracies: how often the noisy frame's axes turn by more than 25°, how often
//! the sign vote or the projection order changes, how much the grid side grows, and the
//! median L1 change of the descriptor (at most 6: three projections summing to 1 each),
//! after the median side of GOOD's grid and of one of its cells.
//!
//! `cargo run --release -p lense --example good_noise -- DATASET [SIGMA_MM ...]`

use anyhow::{Context, Result, bail};
use lense::{
    agent::VecMemory,
    dataset::{Dataset, Layout},
    io::PointCloud,
    perturb::gaussian_noise,
};
use lense_core::{
    descriptor::good::{self, GoodParams, GoodSummary},
    geometry::frame::LocalFrame,
    learning::distance::Distance,
    learning::knn::{self, KnnParams},
    learning::labels::CategoryId,
    learning::memory::Storage,
};
use std::path::PathBuf;

const FOLDS: usize = 10;

/// One view: its category, its cloud, its clean GOOD and what GOOD decided for it.
struct View {
    category: u16,
    cloud: PointCloud,
    frame: LocalFrame,
    good: Vec<f32>,
    summary: GoodSummary,
}

/// An axis turned by more than 25° has |cos| below this.
const TURNED_COS: f32 = 0.9063;

/// The cloud's own frame, and GOOD of the cloud in `frame` (its own frame when `None`, which
/// is what `good::describe` computes).
fn describe(
    cloud: &PointCloud,
    frame: Option<&LocalFrame>,
) -> Result<(LocalFrame, Vec<f32>, GoodSummary)> {
    let params = GoodParams::default();
    let mut out = vec![0.0; good::len(params.bins)];
    let c = cloud.cloud()?;
    let own = LocalFrame::of(&c)?;
    let summary = good::describe_in_frame(&c, frame.unwrap_or(&own), &params, &mut out)?;
    Ok((own, out, summary))
}

/// The smallest |cos| between corresponding axes of two frames.
fn axis_agreement(a: &LocalFrame, b: &LocalFrame) -> f32 {
    a.axes
        .iter()
        .zip(&b.axes)
        .map(|(u, v)| u.iter().zip(v).map(|(x, y)| x * y).sum::<f32>().abs())
        .fold(1.0, f32::min)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

fn main() -> Result<()> {
    let mut args = std::env::args().skip(1);
    let Some(root) = args.next().map(PathBuf::from) else {
        bail!("usage: good_noise DATASET [SIGMA_MM ...]");
    };
    let sigmas: Vec<f32> = args.map(|s| s.parse()).collect::<Result<_, _>>()?;
    let sigmas = if sigmas.is_empty() {
        vec![0.0, 3.0, 5.0, 10.0]
    } else {
        sigmas
    };
    let dataset = Dataset::open(&root, Layout::Auto)?;
    let mut views = Vec::new();
    for (v, cloud) in dataset.views().iter().zip(dataset.load_all()?) {
        let category = dataset
            .categories()
            .iter()
            .position(|c| *c == v.category)
            .context("view of an unlisted category")?;
        let (frame, good, summary) = describe(&cloud, None)?;
        views.push(View {
            category: u16::try_from(category)?,
            cloud,
            frame,
            good,
            summary,
        });
    }
    let dim = views.first().context("empty dataset")?.good.len();
    let mut memories = Vec::new();
    for fold in 0..FOLDS {
        let mut m = VecMemory::new(dim);
        for (i, v) in views.iter().enumerate().filter(|(i, _)| i % FOLDS != fold) {
            m.push(CategoryId(v.category), &v.good)
                .with_context(|| format!("view {i}"))?;
        }
        memories.push(m);
    }
    let side = median(views.iter().map(|v| v.summary.grid_side_m).collect());
    println!(
        "{} views; median GOOD grid side {:.1} mm, cell {:.1} mm",
        views.len(),
        side * 1000.0,
        side * 1000.0 / GoodParams::default().bins as f64
    );
    let params = KnnParams {
        k: 3,
        distance: Distance::Motyka,
        unknown: lense_core::UnknownThreshold::Off,
    };
    let right = |i: usize, v: &View, features: &[f32]| -> Result<bool> {
        let answer = knn::classify(
            &memories[i % FOLDS],
            features,
            &params,
            &lense_core::Calibration::new(),
        )?;
        Ok(answer.label == Some(CategoryId(v.category)))
    };
    println!(
        "sigma_mm  acc_own_frame  acc_clean_frame  axes>25deg  sign_changed  order_changed  \
         grid_growth_median  L1_change_median"
    );
    for &sigma_mm in &sigmas {
        let (mut own, mut clean, mut turned, mut sign, mut order) = (0, 0, 0, 0, 0);
        let (mut growth, mut l1) = (Vec::new(), Vec::new());
        for (i, v) in views.iter().enumerate() {
            let noisy = gaussian_noise(&v.cloud, sigma_mm / 1000.0, i as u64)?;
            let (noisy_frame, g, s) = describe(&noisy, None)?;
            own += usize::from(right(i, v, &g)?);
            let (_, g_clean_frame, _) = describe(&noisy, Some(&v.frame))?;
            clean += usize::from(right(i, v, &g_clean_frame)?);
            turned += usize::from(axis_agreement(&noisy_frame, &v.frame) < TURNED_COS);
            sign += usize::from(s.sign != v.summary.sign);
            order += usize::from(s.order != v.summary.order);
            growth.push(s.grid_side_m / v.summary.grid_side_m);
            l1.push(
                g.iter()
                    .zip(&v.good)
                    .map(|(a, b)| f64::from((a - b).abs()))
                    .sum(),
            );
        }
        let share = |n: usize| n as f64 / views.len() as f64;
        println!(
            "{sigma_mm:8}  {:13.4}  {:15.4}  {:10.4}  {:12.4}  {:13.4}  {:18.3}  {:16.3}",
            share(own),
            share(clean),
            share(turned),
            share(sign),
            share(order),
            median(growth),
            median(l1)
        );
    }
    Ok(())
}
