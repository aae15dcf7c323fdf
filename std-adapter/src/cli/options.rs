//! Typed command-line values shared by the subcommands: each is checked when the command
//! line is parsed (before anything is read or written) and a bad value is answered with the
//! valid ones.
//!
//! Lengths are metres everywhere; a value may also carry a unit, `5mm`, `0.5cm` or `0.005m`.

use clap::builder::{PossibleValuesParser, RangedU64ValueParser, TypedValueParser};
use lense::{
    eval::{classifiers::Classifier, method::Method, plot::PlotFormat},
    io::Encoding,
    representation::{MemberDefaults, MemberSpec, split_outside_parentheses},
};
use lense_core::{
    Fusion, Quantization, UnknownThreshold,
    learning::{distance::Distance, knn::MAX_K},
};

/// The `--encoding` of a written point cloud.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum EncodingArg {
    /// One text line per point.
    Ascii,
    /// Packed binary records (PLY: binary_little_endian).
    Binary,
    /// LZF-compressed binary (PCD only).
    #[value(alias = "binary_compressed")]
    BinaryCompressed,
}

impl From<EncodingArg> for Encoding {
    fn from(e: EncodingArg) -> Encoding {
        match e {
            EncodingArg::Ascii => Encoding::Ascii,
            EncodingArg::Binary => Encoding::Binary,
            EncodingArg::BinaryCompressed => Encoding::BinaryCompressed,
        }
    }
}

/// `--plot-format`: the files each plot is written as.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum PlotFormatArg {
    /// PNG images.
    #[default]
    Png,
    /// SVG drawings.
    Svg,
    /// Both.
    Both,
}

impl From<PlotFormatArg> for PlotFormat {
    fn from(f: PlotFormatArg) -> PlotFormat {
        match f {
            PlotFormatArg::Png => PlotFormat::Png,
            PlotFormatArg::Svg => PlotFormat::Svg,
            PlotFormatArg::Both => PlotFormat::Both,
        }
    }
}

/// A distance function by its name; the error lists every name.
pub fn distance() -> impl TypedValueParser<Value = Distance> {
    let names: Vec<&'static str> = Distance::ALL.iter().map(|d| d.name()).collect();
    PossibleValuesParser::new(names).try_map(|name: String| {
        Distance::from_name(&name).ok_or_else(|| format!("unknown distance `{name}`"))
    })
}

/// A `--fusion` rule by its name (`lense_core::Fusion`); the error lists every rule.
pub fn fusion() -> impl TypedValueParser<Value = Fusion> {
    let names: Vec<&'static str> = Fusion::ALL.iter().map(|f| f.name()).collect();
    PossibleValuesParser::new(names).try_map(|name: String| {
        Fusion::from_name(&name).ok_or_else(|| format!("unknown fusion `{name}`"))
    })
}

/// A `--quantize` setting: `off`, `u16` or `u8`.
pub fn quantization(text: &str) -> Result<Quantization, String> {
    lense::representation::parse_quantization(text)
}

/// An `--unknown` setting: `auto` or `midpoint` (calibrated from the memory), `off` or a
/// distance.
pub fn unknown(text: &str) -> Result<UnknownThreshold, String> {
    lense::representation::parse_unknown(text)
}

/// k of a k-NN learner, 1..=16.
pub fn k() -> RangedU64ValueParser<usize> {
    RangedU64ValueParser::<usize>::new().range(1..=MAX_K as u64)
}

/// A `--method` value (a comma-separated list of methods, grids allowed), checked by the
/// registry; the error names the valid representations.
pub fn method_list(text: &str) -> Result<String, String> {
    for method in Method::parse_list(text).map_err(|e| e.to_string())? {
        method.canonical().map_err(|e| e.to_string())?;
    }
    Ok(text.to_owned())
}

/// The classifiers of one `--classifiers` value.
#[derive(Debug, Clone, PartialEq)]
pub struct Classifiers(pub Vec<Classifier>);

/// A `--classifiers` list (`knn,gnb,qda@0.1`); the error lists the classifiers.
pub fn classifiers(text: &str) -> Result<Classifiers, String> {
    text.split(',')
        .map(|c| {
            c.trim()
                .parse()
                .map_err(|e: lense::eval::EvalError| e.to_string())
        })
        .collect::<Result<_, _>>()
        .map(Classifiers)
}

/// A `--representations` value: `+`-separated members, one value per parameter, checked
/// by the registry; the error names the valid representations.
pub fn members(text: &str) -> Result<String, String> {
    for item in split_outside_parentheses(text, '+') {
        let grid =
            MemberSpec::parse_grid(item, &MemberDefaults::PAPER).map_err(|e| e.to_string())?;
        if grid.len() != 1 {
            return Err(format!("`{item}` is a grid; a memory needs one value each"));
        }
        for member in &grid {
            member.canonical().map_err(|e| e.to_string())?;
        }
    }
    Ok(text.to_owned())
}

/// A length in metres: a number (metres) or a number with a unit, `mm`, `cm` or `m`.
pub fn metres(text: &str) -> Result<f64, String> {
    let t = text.trim();
    let (number, scale) = [("mm", 1e-3), ("cm", 1e-2), ("m", 1.0)]
        .iter()
        .find_map(|&(unit, scale)| t.strip_suffix(unit).map(|n| (n, scale)))
        .unwrap_or((t, 1.0));
    match number.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v * scale),
        _ => Err(format!(
            "`{text}` is not a length: metres (0.005) or with a unit (5mm, 0.5cm, 0.005m)"
        )),
    }
}

/// The largest perturbation level (noise σ, voxel leaf) `eval` accepts: the paper goes to
/// 10 mm; a bare `5` (metres) is almost surely meant as millimetres.
const MAX_LEVEL_M: f64 = 0.1;

/// A perturbation level of `eval offline --noise/--downsample`: a length in (0, 0.1 m].
pub fn level(text: &str) -> Result<f64, String> {
    let m = metres(text)?;
    if m <= 0.0 || m > MAX_LEVEL_M {
        return Err(format!(
            "{m} m is outside (0, {MAX_LEVEL_M}] m; lengths are metres (0.005) or with a unit (5mm)"
        ));
    }
    Ok(m)
}

/// A length for `perturb` (f32 metres, positive).
pub fn positive_metres(text: &str) -> Result<f32, String> {
    match metres(text)? {
        m if m > 0.0 => Ok(m as f32),
        _ => Err(format!("`{text}` must be a positive length")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lengths_are_metres_or_carry_a_unit() {
        assert_eq!(metres("0.005"), Ok(0.005));
        assert!((metres("5mm").unwrap() - 0.005).abs() < 1e-12);
        assert!((metres("0.5cm").unwrap() - 0.005).abs() < 1e-12);
        assert_eq!(metres("0.005m"), Ok(0.005));
        for bad in ["", "mm", "x", "-1", "nan", "5 km"] {
            assert!(metres(bad).is_err(), "{bad}");
        }
        assert!(level("5").unwrap_err().contains("metres"), "5 m of noise");
        assert!(level("0").is_err());
        assert!((level("10mm").unwrap() - 0.01).abs() < 1e-12);
        assert!(positive_metres("0").is_err());
    }

    #[test]
    fn methods_and_members_are_checked_by_the_registry() {
        assert!(method_list("good,ensemble:esf+good(bins=5|9)").is_ok());
        let e = method_list("goood").unwrap_err();
        assert!(e.contains("goood") && e.contains("good, esf"), "{e}");
        assert!(members("esf+good(bins=15)").is_ok());
        let e = members("esf+fpfh").unwrap_err();
        assert!(e.contains("fpfh") && e.contains("vfh"), "{e}");
        assert!(members("good(bins=5|9)").unwrap_err().contains("grid"));
    }
}
