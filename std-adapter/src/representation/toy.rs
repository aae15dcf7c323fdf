//! A test-only representation, registered in [`super::KINDS`] and nowhere else: adding a
//! representation is this file and one line there.

use super::{Context, DefaultValue, Describe, Kind, Param, ParamType, RepresentationError};
use lense_core::Point;

/// The view's centroid times `scale`, and its point count.
pub static TOY: Kind = Kind {
    name: "toy",
    about: "centroid × scale and point count (tests only)",
    params: &[Param {
        key: "scale",
        ty: ParamType::Count { min: 1, max: 100 },
        default: DefaultValue::Value("1"),
        legacy: Some("1"),
        about: "factor on the centroid",
    }],
    build: |spec, _: &Context| {
        Ok(Box::new(Toy {
            scale: spec.count("scale")? as f32,
        }))
    },
};

struct Toy {
    scale: f32,
}

impl Describe for Toy {
    fn dim(&self) -> usize {
        4
    }

    fn describe(
        &self,
        points: &[Point],
        _viewpoint: [f32; 3],
        out: &mut [f32],
    ) -> Result<(), RepresentationError> {
        let cloud = lense_core::Cloud::new(points)?;
        let n = cloud.len() as f32;
        let mut c = [0.0f32; 3];
        for p in cloud.points() {
            for (c, v) in c.iter_mut().zip(p.position()) {
                *c += v / n;
            }
        }
        out.copy_from_slice(&[c[0] * self.scale, c[1] * self.scale, c[2] * self.scale, n]);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::{
        agent,
        eval::{features, method::Method},
        representation::{Context, MemberSpec, Spec},
    };
    use lense_core::{Point, learning::agent::AgentConfig};

    fn blob(x: f32, n: usize) -> Vec<Point> {
        (0..n)
            .map(|i| Point::xyz(x + i as f32 * 1e-3, 0.0, 1.0))
            .collect()
    }

    #[test]
    fn a_toy_representation_works_through_the_registry() {
        let toy: Spec = "toy(scale=2)".parse().unwrap();
        assert_eq!(toy.to_string(), "toy(scale=2)");
        let built = toy.build(&Context::default()).unwrap();
        assert_eq!(built.name(), "toy(scale=2)");
        let v = built.describe(&blob(1.0, 3), [0.0; 3]).unwrap();
        assert!((v[0] - 2.002).abs() < 1e-5 && v[3] == 3.0, "{v:?}");
        let e = "toy(scale=0)".parse::<Spec>().unwrap_err().to_string();
        assert!(e.contains("1..=100"), "{e}");

        // A member of a memory: taught, saved, loaded back, recognising.
        let members: Vec<MemberSpec> = vec!["toy(scale=3):manhattan:1".parse().unwrap()];
        let mut a =
            agent::new_agent(&members, AgentConfig::default(), &Context::default()).unwrap();
        a.teach("left", &[&blob(-1.0, 5)]).unwrap();
        a.teach("right", &[&blob(1.0, 5)]).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("toy.lense");
        agent::save(&path, &a).unwrap();
        let mut back = agent::load(&path, &Context::default()).unwrap();
        let answer = back.ask(&blob(0.8, 5)).unwrap().verdict.label.unwrap();
        assert_eq!(back.labels().name(answer), Some("right"));
        assert_eq!(back.members().0[0].representation.name(), "toy(scale=3)");

        // And in an evaluation: a grid over its parameter.
        let methods = Method::parse_list("toy(scale=1|2)").unwrap();
        let (methods, reps) = features::prepare(&methods, &[], &Context::default()).unwrap();
        assert_eq!(methods[0].name(), "toy:motyka:3");
        assert_eq!(methods[1].name(), "toy(scale=2):motyka:3");
        assert_eq!(reps.len(), 2);
    }
}
