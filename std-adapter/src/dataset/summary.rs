//! What `lense dataset info` reports: the layout, and views per category and points per view
//! as min / median / max.

use std::fmt;

use super::{Dataset, DatasetError, Layout};

/// Smallest, median (the lower one of an even count) and largest of some counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Spread {
    /// Smallest value.
    pub min: usize,
    /// Median (lower median for an even count).
    pub median: usize,
    /// Largest value.
    pub max: usize,
}

impl Spread {
    /// The spread of `values`, or `None` when there are none.
    pub fn of(mut values: Vec<usize>) -> Option<Spread> {
        values.sort_unstable();
        let mid = values.len().checked_sub(1)? / 2;
        Some(Spread {
            min: *values.first()?,
            median: *values.get(mid)?,
            max: *values.last()?,
        })
    }
}

impl fmt::Display for Spread {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "min {} / median {} / max {}",
            self.min, self.median, self.max
        )
    }
}

/// One category's line of the summary.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct CategorySummary {
    /// Category name.
    pub name: String,
    /// Number of views.
    pub views: usize,
    /// Distinct instances (Washington), 0 where the layout has none.
    pub instances: usize,
    /// Points per view in this category.
    pub points: Spread,
}

/// A dataset's shape, computed by loading every view.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct Summary {
    /// The layout in use.
    pub layout: Layout,
    /// Archives holding the views (0 for plain files).
    pub archives: usize,
    /// Cloud files that do not follow the layout.
    pub ignored: usize,
    /// Total views.
    pub views: usize,
    /// Views per category.
    pub views_per_category: Spread,
    /// Points per view over the whole dataset.
    pub points_per_view: Spread,
    /// Non-finite points dropped while reading, over all views.
    pub dropped_non_finite: usize,
    /// Per category, in order.
    pub categories: Vec<CategorySummary>,
}

impl Dataset {
    /// Loads every view (in parallel) and summarises the dataset.
    pub fn summary(&self) -> Result<Summary, DatasetError> {
        let clouds = self.load_all()?;
        let empty = Spread {
            min: 0,
            median: 0,
            max: 0,
        };
        let categories: Vec<CategorySummary> = self
            .categories()
            .iter()
            .map(|name| {
                let of_cat = || {
                    self.views()
                        .iter()
                        .zip(&clouds)
                        .filter(|(v, _)| &v.category == name)
                };
                let mut instances: Vec<&str> = of_cat()
                    .filter_map(|(v, _)| v.instance.as_deref())
                    .collect();
                instances.dedup();
                CategorySummary {
                    name: name.clone(),
                    views: of_cat().count(),
                    instances: instances.len(),
                    points: Spread::of(of_cat().map(|(_, c)| c.points.len()).collect())
                        .unwrap_or(empty),
                }
            })
            .collect();
        Ok(Summary {
            layout: self.layout(),
            archives: self.archives(),
            ignored: self.ignored(),
            views: clouds.len(),
            views_per_category: Spread::of(categories.iter().map(|c| c.views).collect())
                .unwrap_or(empty),
            points_per_view: Spread::of(clouds.iter().map(|c| c.points.len()).collect())
                .unwrap_or(empty),
            dropped_non_finite: clouds.iter().map(|c| c.dropped_non_finite).sum(),
            categories,
        })
    }
}

impl fmt::Display for Summary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let container = match self.archives {
            0 => String::new(),
            n => format!(", in {n} .tar.xz archive{}", if n == 1 { "" } else { "s" }),
        };
        writeln!(f, "layout: {}{container}", self.layout)?;
        writeln!(f, "categories: {}", self.categories.len())?;
        writeln!(
            f,
            "views: {} ({} other cloud files ignored)",
            self.views, self.ignored
        )?;
        writeln!(f, "views per category: {}", self.views_per_category)?;
        writeln!(f, "points per view: {}", self.points_per_view)?;
        writeln!(f, "non-finite points dropped: {}", self.dropped_non_finite)?;
        let width = self
            .categories
            .iter()
            .map(|c| c.name.len())
            .max()
            .unwrap_or(0)
            .max(8);
        // The instances column only for layouts that name instances (Washington).
        let instances = self.categories.iter().any(|c| c.instances > 0);
        let head = if instances { "  instances" } else { "" };
        writeln!(f, "\n{:width$}  views{head}  points per view", "category")?;
        for c in &self.categories {
            write!(f, "{:width$}  {:>5}", c.name, c.views)?;
            if instances {
                write!(f, "  {:>9}", c.instances)?;
            }
            writeln!(f, "  {}", c.points)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_takes_the_lower_median() {
        assert_eq!(Spread::of(vec![]), None);
        assert_eq!(
            Spread::of(vec![7]),
            Some(Spread {
                min: 7,
                median: 7,
                max: 7
            })
        );
        assert_eq!(
            Spread::of(vec![9, 1, 5, 3]),
            Some(Spread {
                min: 1,
                median: 3,
                max: 9
            })
        );
        assert_eq!(
            Spread::of(vec![9, 1, 5]).unwrap().to_string(),
            "min 1 / median 5 / max 9"
        );
    }
}
