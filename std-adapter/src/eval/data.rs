//! The views of an evaluation (paper §4.3): a dataset's clouds grouped by category, loaded
//! once, with the methods to run on them and the representations those methods need.

use super::{EvalError, data_warnings, features, method::Method};
use crate::{
    dataset::{Dataset, Layout},
    io::PointCloud,
    representation::{Context, ViewRepresentation},
};
use std::path::Path;

/// What to load: the dataset, the methods, and how their representations are built.
#[derive(Debug, Clone, Copy)]
pub struct DataSpec<'a> {
    /// A folder of category folders or of `.tar.xz` archives (layout detected).
    pub dataset: &'a Path,
    /// The methods, grids already expanded.
    pub methods: &'a [Method],
    /// Parameters set on every member whose kind has them and does not give them.
    pub defaults: &'a [(&'static str, String)],
    /// What building the representations needs (models, embedding cache).
    pub context: &'a Context,
    /// Use only the first N views of each category (dataset order).
    pub views_per_category: Option<usize>,
}

/// A loaded evaluation.
pub struct EvalData {
    /// Category names, in dataset order.
    pub categories: Vec<String>,
    /// `clouds[c]`: the views of category `c`.
    pub clouds: Vec<Vec<PointCloud>>,
    /// The methods, each member's parameters completed.
    pub methods: Vec<Method>,
    /// Every distinct representation the methods use, each computed once per view.
    pub representations: Vec<ViewRepresentation>,
    /// What may make the results misleading (one category, single-view categories, files
    /// skipped), for the caller to show.
    pub warnings: Vec<String>,
}

impl EvalData {
    /// Loads every view of `spec.dataset` and builds the representations of `spec.methods`.
    pub fn load(spec: &DataSpec<'_>) -> Result<EvalData, EvalError> {
        let (methods, representations) =
            features::prepare(spec.methods, spec.defaults, spec.context)?;
        let data_error = |e: &dyn std::fmt::Display| EvalError::Data(e.to_string());
        let dataset = Dataset::open(spec.dataset, Layout::Auto).map_err(|e| data_error(&e))?;
        let categories = dataset.categories().to_vec();
        let limit = spec.views_per_category.unwrap_or(usize::MAX);
        let mut clouds: Vec<Vec<PointCloud>> = vec![Vec::new(); categories.len()];
        let all = dataset
            .load_all()
            .map_err(|e| EvalError::Data(format!("loading {}: {e}", spec.dataset.display())))?;
        for (view, cloud) in dataset.views().iter().zip(all) {
            if let Some(c) = categories.iter().position(|n| n == &view.category)
                && let Some(list) = clouds.get_mut(c)
                && list.len() < limit
            {
                list.push(cloud);
            }
        }
        let counts: Vec<usize> = clouds.iter().map(Vec::len).collect();
        let warnings = data_warnings(&categories, &counts, dataset.ignored());
        Ok(EvalData {
            categories,
            clouds,
            methods,
            representations,
            warnings,
        })
    }
}
