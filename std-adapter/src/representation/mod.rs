//! Representations by name and parameters (paper §3.1): the one registry that `teach`, the
//! memory file, `describe`, `bench` and `eval` use to turn a member's text into a
//! representation of point-cloud views.
//!
//! A representation is written `name[(key=value,...)]`, e.g. `good(bins=15)`,
//! `vfh(radius=0.006)`, `deep(model=models/efficientnet_lite1.toml,pooling=concat)`. Every
//! parameter is typed and has a default; [`Spec`] prints the parameters that differ from their
//! defaults (so `good` stays `good`), [`Spec::full`] prints all of them, which is what a memory
//! file records (a later change of a default never changes what a saved member means). A
//! built [`ViewRepresentation`]'s name is the full specification plus what identifies the
//! values it computes beyond its parameters (for `deep`, the model's ONNX sha256 and the
//! config values that change embeddings).
//!
//! Adding a representation: write its [`Kind`] (name, parameters, a `build` function) and put
//! it in [`KINDS`]; nothing else lists representation names.

mod deep;
mod handcrafted;
mod member;
#[cfg(test)]
mod toy;

pub use handcrafted::{Normals, describe_raw};
pub use member::{
    DEFAULT_DISTANCE, DEFAULT_K, MemberDefaults, MemberSpec, parse_quantization, parse_unknown,
    split_outside_parentheses, unknown_name,
};

use crate::{deep::DeepError, io::PointCloud};
use lense_core::{Point, Representation};
use rayon::prelude::*;
#[cfg(feature = "cnn")]
use std::{
    collections::HashMap,
    sync::{Arc, Mutex},
};
use std::{fmt, path::PathBuf, str::FromStr};

/// Every representation lense knows, in the order `--help` lists them. The one list of
/// representation names.
pub static KINDS: &[&Kind] = &[
    &handcrafted::GOOD,
    &handcrafted::ESF,
    &handcrafted::VFH,
    &handcrafted::GRSD,
    &deep::DEEP,
    #[cfg(test)]
    &toy::TOY,
];

/// The kind called `name`.
pub fn kind(name: &str) -> Option<&'static Kind> {
    KINDS.iter().copied().find(|k| k.name == name)
}

/// The names of every kind, comma-separated (for messages and `--help`).
pub fn kind_names() -> String {
    let names: Vec<&str> = KINDS.iter().map(|k| k.name).collect();
    names.join(", ")
}

/// Every kind with its parameters and their defaults, one per line (for `--help`):
/// `good(bins=9): GOOD, ...`.
pub fn catalogue() -> String {
    let mut lines = Vec::new();
    for kind in KINDS {
        let params: Vec<String> = kind
            .params
            .iter()
            .filter(|p| !matches!(p.default, DefaultValue::Derived))
            .map(|p| match p.default {
                DefaultValue::Value(v) => format!("{}={v}", p.key),
                _ => format!("{}=…", p.key),
            })
            .collect();
        let spec = if params.is_empty() {
            kind.name.to_string()
        } else {
            format!("{}({})", kind.name, params.join(","))
        };
        lines.push(format!("  {spec}: {}", kind.about));
    }
    lines.join("\n")
}

/// A kind of representation: its name, typed parameters and how to build it.
pub struct Kind {
    /// Lower-case name, as written in a member.
    pub name: &'static str,
    /// One line for `--help`.
    pub about: &'static str,
    /// Its parameters, in canonical order.
    pub params: &'static [Param],
    /// Builds the representation of `spec` (every parameter checked already).
    pub build: Build,
}

/// How a [`Kind`] builds the representation of a specification.
pub type Build = fn(&Spec, &Context) -> Result<Box<dyn Describe>, RepresentationError>;

impl fmt::Debug for Kind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name)
    }
}

impl Kind {
    fn param(&self, key: &str) -> Option<(usize, &'static Param)> {
        self.params.iter().enumerate().find(|(_, p)| p.key == key)
    }

    fn keys(&self) -> String {
        let keys: Vec<&str> = self.params.iter().map(|p| p.key).collect();
        if keys.is_empty() {
            "none".into()
        } else {
            keys.join(", ")
        }
    }
}

/// One parameter of a [`Kind`].
#[derive(Debug)]
pub struct Param {
    /// Key, as written in `key=value`.
    pub key: &'static str,
    /// What values it takes.
    pub ty: ParamType,
    /// Its value when not given.
    pub default: DefaultValue,
    /// What a memory file written before parameters were recorded (a bare name such as
    /// `vfh`) meant: the defaults of that release, frozen here. `None`: such files never had
    /// this kind.
    pub legacy: Option<&'static str>,
    /// One line of documentation.
    pub about: &'static str,
}

/// The values a [`Param`] takes.
#[derive(Debug, Clone, Copy)]
pub enum ParamType {
    /// A whole number in `min..=max`.
    Count {
        /// Smallest value.
        min: u64,
        /// Largest value.
        max: u64,
    },
    /// A length in metres, finite and positive.
    Metres,
    /// One of these words.
    Choice(&'static [&'static str]),
    /// Any text without `,`, `(`, `)` or `|` (a path, a hash...).
    Text,
}

/// Where a parameter's value comes from when not given.
#[derive(Debug, Clone, Copy)]
pub enum DefaultValue {
    /// This value.
    Value(&'static str),
    /// The [`Context`] decides (e.g. the `--model` of the command).
    Context,
    /// Derived when the representation is built (e.g. a model's sha256); when given, the
    /// built representation must agree.
    Derived,
}

impl Param {
    /// The canonical form of `value`, or why it is not valid.
    fn check(&self, value: &str) -> Result<String, String> {
        match self.ty {
            ParamType::Count { min, max } => match value.parse::<u64>() {
                Ok(v) if (min..=max).contains(&v) => Ok(v.to_string()),
                _ => Err(format!("a whole number in {min}..={max}")),
            },
            ParamType::Metres => match value.parse::<f64>() {
                Ok(v) if v.is_finite() && v > 0.0 => Ok(v.to_string()),
                _ => Err("a positive length in metres".into()),
            },
            ParamType::Choice(words) => match words.iter().find(|w| **w == value) {
                Some(w) => Ok((*w).to_string()),
                None => Err(format!("one of {}", words.join(", "))),
            },
            ParamType::Text => {
                if value.is_empty() || value.contains([',', '(', ')', '|']) {
                    Err("non-empty text without , ( ) or |".into())
                } else {
                    Ok(value.to_string())
                }
            }
        }
    }

    fn static_default(&self) -> Option<&'static str> {
        match self.default {
            DefaultValue::Value(v) => Some(v),
            DefaultValue::Context | DefaultValue::Derived => None,
        }
    }
}

/// Why a representation could not be named, parsed or built, or could not describe a view.
#[derive(Debug, thiserror::Error)]
pub enum RepresentationError {
    /// The text is not `name[(key=value,...)]`.
    #[error("`{text}`: {reason}")]
    Syntax {
        /// The text given.
        text: String,
        /// What is wrong.
        reason: String,
    },
    /// No kind has this name.
    #[error("unknown representation `{name}` (known: {known})")]
    UnknownKind {
        /// The name given.
        name: String,
        /// The known names.
        known: String,
    },
    /// The kind has no such parameter.
    #[error("{kind} has no parameter `{key}` (its parameters: {keys})")]
    UnknownKey {
        /// The kind.
        kind: &'static str,
        /// The key given.
        key: String,
        /// Its keys.
        keys: String,
    },
    /// A parameter's value is not valid.
    #[error("{kind}({key}={value}): expected {expected}")]
    BadValue {
        /// The kind.
        kind: &'static str,
        /// The key.
        key: &'static str,
        /// The value given.
        value: String,
        /// What it must be.
        expected: String,
    },
    /// The specification differs from what the representation actually computes (a memory
    /// made with another model, for example).
    #[error("{wanted} was asked for, but {found}")]
    Mismatch {
        /// The specification asked for (e.g. a memory file's member).
        wanted: String,
        /// What was found instead.
        found: String,
    },
    /// No model was named and the default one cannot be loaded.
    #[error(
        "deep: no model given and the default {} cannot be loaded ({cause}); give one with \
         --model CONFIG or deep(model=CONFIG) (scripts/setup-model.sh installs the default)",
        config.display()
    )]
    NoModel {
        /// The default model config.
        config: PathBuf,
        /// Why it cannot be loaded.
        cause: DeepError,
    },
    /// A batched computation failed for every view; its message.
    #[error("{0}")]
    Batch(String),
    /// The member needs a part of lense this build left out (a cargo feature).
    #[error("member `{member}` needs lense built with `--features {feature}`")]
    NeedsFeature {
        /// The member's specification.
        member: String,
        /// The cargo feature.
        feature: &'static str,
    },
    /// The CNN side failed (model files, inference).
    #[error(transparent)]
    Deep(#[from] DeepError),
    /// The core refused (the view, or a buffer).
    #[error(transparent)]
    Core(#[from] lense_core::Error),
}

/// A representation kind with its parameters: `good(bins=15)`. Only valid values are held;
/// parameters not given take their defaults.
#[derive(Clone)]
pub struct Spec {
    kind: &'static Kind,
    /// Per parameter of the kind (same order): its canonical value when given.
    values: Vec<Option<String>>,
}

impl fmt::Debug for Spec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Spec({self})")
    }
}

impl PartialEq for Spec {
    fn eq(&self, other: &Self) -> bool {
        self.to_string() == other.to_string()
    }
}

impl Eq for Spec {}

impl std::hash::Hash for Spec {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.to_string().hash(state);
    }
}

impl Spec {
    /// `kind` with every parameter at its default.
    pub fn new(kind: &'static Kind) -> Self {
        Spec {
            kind,
            values: vec![None; kind.params.len()],
        }
    }

    /// The kind.
    pub fn kind(&self) -> &'static Kind {
        self.kind
    }

    /// The kind's name.
    pub fn name(&self) -> &'static str {
        self.kind.name
    }

    /// Sets parameter `key` to `value` (checked).
    pub fn with(mut self, key: &str, value: &str) -> Result<Self, RepresentationError> {
        let kind = self.kind;
        let (i, param) = kind
            .param(key)
            .ok_or_else(|| RepresentationError::UnknownKey {
                kind: kind.name,
                key: key.to_string(),
                keys: kind.keys(),
            })?;
        let canonical = param
            .check(value)
            .map_err(|expected| RepresentationError::BadValue {
                kind: kind.name,
                key: param.key,
                value: value.to_string(),
                expected,
            })?;
        if let Some(slot) = self.values.get_mut(i) {
            *slot = Some(canonical);
        }
        Ok(self)
    }

    /// Parameter `key`'s value: given, else its default (`None` for a context or derived
    /// default that was not given, and for a key the kind does not have).
    pub fn value(&self, key: &str) -> Option<&str> {
        let (i, param) = self.kind.param(key)?;
        match self.values.get(i).and_then(Option::as_deref) {
            Some(v) => Some(v),
            None => param.static_default(),
        }
    }

    /// The same specification with `key` set to `value` when the kind has that parameter
    /// and it was not given (a command's `--pooling` for every `deep`, say).
    pub fn or_default(self, key: &str, value: &str) -> Result<Self, RepresentationError> {
        if self.kind.param(key).is_some() && !self.is_given(key) {
            self.with(key, value)
        } else {
            Ok(self)
        }
    }

    /// Whether `key` was given explicitly.
    pub fn is_given(&self, key: &str) -> bool {
        self.kind
            .param(key)
            .and_then(|(i, _)| self.values.get(i))
            .is_some_and(Option::is_some)
    }

    /// Parameter `key` as a whole number.
    pub fn count(&self, key: &str) -> Result<u64, RepresentationError> {
        self.typed(key, |v| v.parse().ok())
    }

    /// Parameter `key` as a length in metres.
    pub fn metres(&self, key: &str) -> Result<f64, RepresentationError> {
        self.typed(key, |v| v.parse().ok())
    }

    fn typed<T>(&self, key: &str, parse: fn(&str) -> Option<T>) -> Result<T, RepresentationError> {
        let value = self.value(key);
        value
            .and_then(parse)
            .ok_or_else(|| RepresentationError::Syntax {
                text: self.to_string(),
                reason: format!("parameter `{key}` has no valid value"),
            })
    }

    /// The name and the parameters with a fixed default that differ from it (no model path,
    /// no derived value): a short label, e.g. `good(bins=15)` or `deep(pooling=concat)`.
    pub fn short(&self) -> String {
        let pairs = self.kind.params.iter().filter_map(|p| {
            let v = self.value(p.key)?;
            let default = p.static_default()?;
            (default != v).then(|| (p.key, v.to_string()))
        });
        write_spec(self.kind.name, pairs)
    }

    /// Every parameter with a known value, in canonical order: what a memory file records.
    pub fn full(&self) -> String {
        let pairs = self
            .kind
            .params
            .iter()
            .filter_map(|p| Some((p.key, self.value(p.key)?.to_string())));
        write_spec(self.kind.name, pairs)
    }

    /// Builds the representation, with the parameters a memory file records as its name.
    pub fn build(&self, context: &Context) -> Result<ViewRepresentation, RepresentationError> {
        let describe = (self.kind.build)(self, context)?;
        let derived = describe.derived();
        let mut resolved = self.clone();
        for (key, value) in &derived {
            let fixed = self
                .kind
                .param(key)
                .is_some_and(|(_, p)| matches!(p.default, DefaultValue::Derived));
            match self.value(key).filter(|_| self.is_given(key)) {
                Some(given) if fixed && given != value => {
                    return Err(RepresentationError::Mismatch {
                        wanted: self.full(),
                        found: format!("it has {key}={value}"),
                    });
                }
                // A context default given explicitly (a model config path) stays as given.
                Some(_) => {}
                None => resolved = resolved.with(key, value)?,
            }
        }
        Ok(ViewRepresentation {
            name: resolved.full(),
            spec: self.clone(),
            resolved,
            describe,
        })
    }

    /// Parses a specification with grids: `good(bins=5|9|15)` is three specifications.
    pub fn parse_grid(text: &str) -> Result<Vec<Spec>, RepresentationError> {
        expand_grid(text)?.iter().map(|t| t.parse()).collect()
    }

    /// Parses a member name saved in a memory file. A bare name written before parameters
    /// were recorded (`good`, `esf`, `vfh`, `grsd`) means that release's defaults.
    pub fn from_saved(name: &str) -> Result<Spec, RepresentationError> {
        if name.contains('(') {
            return name.parse();
        }
        let kind = kind(name).ok_or_else(|| RepresentationError::UnknownKind {
            name: name.to_string(),
            known: kind_names(),
        })?;
        let mut spec = Spec::new(kind);
        for p in kind.params {
            let legacy = p.legacy.ok_or_else(|| RepresentationError::Syntax {
                text: name.to_string(),
                reason: format!("a saved {} member must record its parameters", kind.name),
            })?;
            spec = spec.with(p.key, legacy)?;
        }
        Ok(spec)
    }
}

impl fmt::Display for Spec {
    /// The name and the parameters given with a value other than their default.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let pairs = self
            .kind
            .params
            .iter()
            .zip(&self.values)
            .filter_map(|(p, v)| {
                let v = v.as_deref()?;
                (p.static_default() != Some(v)).then(|| (p.key, v.to_string()))
            });
        f.write_str(&write_spec(self.kind.name, pairs))
    }
}

impl FromStr for Spec {
    type Err = RepresentationError;

    /// One specification (no grid).
    fn from_str(text: &str) -> Result<Self, RepresentationError> {
        let (name, pairs) = split_spec(text)?;
        let kind = kind(name).ok_or_else(|| RepresentationError::UnknownKind {
            name: name.to_string(),
            known: kind_names(),
        })?;
        let mut spec = Spec::new(kind);
        for (key, value) in pairs {
            if value.contains('|') {
                return Err(RepresentationError::Syntax {
                    text: text.trim().to_string(),
                    reason: "a grid (`a|b`) names several representations; give one value".into(),
                });
            }
            spec = spec.with(key, value)?;
        }
        Ok(spec)
    }
}

/// The texts a grid stands for: `good(bins=5|9)` is `good(bins=5)` and `good(bins=9)`
/// (every combination when several parameters have lists). Checks the syntax only.
pub fn expand_grid(text: &str) -> Result<Vec<String>, RepresentationError> {
    let (name, pairs) = split_spec(text)?;
    let mut combinations: Vec<Vec<(&str, String)>> = vec![Vec::new()];
    for (key, values) in pairs {
        let mut next = Vec::new();
        for combination in &combinations {
            for value in values.split('|') {
                let mut c = combination.clone();
                c.push((key, value.trim().to_string()));
                next.push(c);
            }
        }
        combinations = next;
    }
    Ok(combinations
        .into_iter()
        .map(|pairs| {
            let pairs: Vec<String> = pairs.iter().map(|(k, v)| format!("{k}={v}")).collect();
            if pairs.is_empty() {
                name.to_string()
            } else {
                format!("{name}({})", pairs.join(","))
            }
        })
        .collect())
}

fn write_spec(name: &str, pairs: impl Iterator<Item = (&'static str, String)>) -> String {
    let pairs: Vec<String> = pairs.map(|(k, v)| format!("{k}={v}")).collect();
    if pairs.is_empty() {
        name.to_string()
    } else {
        format!("{name}({})", pairs.join(","))
    }
}

/// `(key, value)` pairs as written.
type Pairs<'a> = Vec<(&'a str, &'a str)>;

/// `name(k=v,k=v)` into the name and its `(key, value)` pairs (values unchecked).
fn split_spec(text: &str) -> Result<(&str, Pairs<'_>), RepresentationError> {
    let text = text.trim();
    let syntax = |reason: &str| RepresentationError::Syntax {
        text: text.to_string(),
        reason: reason.to_string(),
    };
    let (name, rest) = match text.split_once('(') {
        None => (text, None),
        Some((name, rest)) => {
            let inner = rest
                .strip_suffix(')')
                .ok_or_else(|| syntax("parameters must end with `)`"))?;
            (name.trim(), Some(inner))
        }
    };
    if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return Err(syntax(
            "expected a representation name, e.g. good or good(bins=15)",
        ));
    }
    let mut pairs = Vec::new();
    for item in rest.into_iter().flat_map(|r| r.split(',')) {
        let (key, value) = item
            .split_once('=')
            .ok_or_else(|| syntax("parameters are key=value, separated by commas"))?;
        let (key, value) = (key.trim(), value.trim());
        if pairs.iter().any(|(k, _)| *k == key) {
            return Err(syntax(&format!("parameter `{key}` given twice")));
        }
        pairs.push((key, value));
    }
    Ok((name, pairs))
}

/// What building a representation may need from the command: the CNN models given
/// (`--model`, the first is the default of `deep`), an embedding cache, and the models already
/// loaded (several members share one).
#[derive(Debug, Default)]
pub struct Context {
    /// Model configs given on the command line; the first is `deep`'s default model.
    pub models: Vec<PathBuf>,
    /// Where CNN embeddings are cached, if anywhere.
    pub embedding_cache: Option<PathBuf>,
    #[cfg(feature = "cnn")]
    loaded: Mutex<HashMap<PathBuf, Arc<crate::deep::Model>>>,
}

impl Context {
    /// A context with these model configs and embedding cache.
    pub fn new(models: Vec<PathBuf>, embedding_cache: Option<PathBuf>) -> Self {
        Context {
            models,
            embedding_cache,
            #[cfg(feature = "cnn")]
            loaded: Mutex::default(),
        }
    }

    /// A context with these model configs and no cache.
    pub fn with_models(models: Vec<PathBuf>) -> Self {
        Context::new(models, None)
    }
}

/// What a built representation does: the length of its vectors, how it describes views,
/// and the values it derives that identify it (a model's sha256...).
pub trait Describe: Send + Sync {
    /// Length of the feature vector.
    fn dim(&self) -> usize;
    /// Parameters the representation derived when built, as `(key, canonical value)`.
    fn derived(&self) -> Vec<(&'static str, String)> {
        Vec::new()
    }
    /// Describes the view `points` (sensor at `viewpoint`, metres) into `out` (length
    /// [`Describe::dim`]).
    fn describe(
        &self,
        points: &[Point],
        viewpoint: [f32; 3],
        out: &mut [f32],
    ) -> Result<(), RepresentationError>;
    /// Describes many views (in parallel), calling `progress` once per view done.
    fn describe_all(
        &self,
        views: &[&PointCloud],
        progress: &(dyn Fn() + Sync),
    ) -> Vec<Result<Vec<f32>, RepresentationError>> {
        views
            .par_iter()
            .map(|v| {
                let mut out = vec![0.0; self.dim()];
                let r = self
                    .describe(&v.points, v.viewpoint, &mut out)
                    .map(|()| out);
                progress();
                r
            })
            .collect()
    }
}

/// A built representation of point-cloud views, named by its full specification; an
/// ensemble member's representation (views in the sensor frame, sensor at the origin).
pub struct ViewRepresentation {
    name: String,
    spec: Spec,
    resolved: Spec,
    describe: Box<dyn Describe>,
}

impl fmt::Debug for ViewRepresentation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name)
    }
}

impl ViewRepresentation {
    /// The full specification, derived values included: what a memory file records.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The specification it was built from.
    pub fn spec(&self) -> &Spec {
        &self.spec
    }

    /// The specification with every value the build derived (a model's path and identity).
    pub fn resolved(&self) -> &Spec {
        &self.resolved
    }

    /// Length of the feature vector.
    pub fn dim(&self) -> usize {
        self.describe.dim()
    }

    /// Renames the representation (a member loaded under a memory file's older name keeps
    /// that name until the file is saved again).
    pub(crate) fn set_name(&mut self, name: String) {
        self.name = name;
    }

    /// Describes `points` (sensor at `viewpoint`) into `out`.
    pub fn describe_into(
        &self,
        points: &[Point],
        viewpoint: [f32; 3],
        out: &mut [f32],
    ) -> Result<(), RepresentationError> {
        if out.len() != self.dim() {
            return Err(lense_core::Error::DimensionMismatch {
                expected: self.dim(),
                got: out.len(),
            }
            .into());
        }
        self.describe.describe(points, viewpoint, out)
    }

    /// Describes `points` (sensor at `viewpoint`) into a new vector.
    pub fn describe(
        &self,
        points: &[Point],
        viewpoint: [f32; 3],
    ) -> Result<Vec<f32>, RepresentationError> {
        let mut out = vec![0.0; self.dim()];
        self.describe_into(points, viewpoint, &mut out)?;
        Ok(out)
    }

    /// Describes many views (in parallel, or batched for a CNN); `progress` is called once
    /// per view.
    pub fn describe_all(
        &self,
        views: &[&PointCloud],
        progress: &(dyn Fn() + Sync),
    ) -> Vec<Result<Vec<f32>, RepresentationError>> {
        self.describe.describe_all(views, progress)
    }
}

impl Representation<[Point]> for ViewRepresentation {
    type Error = RepresentationError;
    fn name(&self) -> &str {
        &self.name
    }
    fn dim(&self) -> usize {
        self.describe.dim()
    }
    fn describe(&mut self, view: &[Point], out: &mut [f32]) -> Result<(), RepresentationError> {
        self.describe_into(view, [0.0; 3], out)
    }
}

#[cfg(test)]
mod tests;
