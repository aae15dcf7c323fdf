//! The lifelong learning agent (paper §3.2 and §4.5): an ensemble of learners with a
//! category name table, taught, asked and corrected by a user, never retrained.
//!
//! `teach(label, views)` stores every view in every member; `ask(view)` lets each member
//! answer by k-NN and the ensemble fuse the answers ([`super::ensemble`]);
//! `correct(view, true_label)` stores the view under its true label. In self-supervised mode
//! an object the ensemble judges *unknown* becomes a new category "category m+1", which the
//! user can rename later.

use super::{
    ensemble::{self, Evidence, Fusion, Verdict},
    knn::Answer,
    labels::{CategoryId, Labels},
    learner::Member,
    memory::EvictionPolicy,
    unknown::Calibration,
};
use crate::Error;
use core::fmt::Write;
use serde::{Deserialize, Serialize};

/// Most members an ensemble may have.
pub const MAX_MEMBERS: usize = 8;

/// Agent-wide settings, saved with its state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct AgentConfig {
    /// When true, an object the ensemble judges unknown becomes a new category
    /// "category m+1" (paper §3.2).
    pub self_supervised: bool,
    /// How the members' answers are combined.
    pub fusion: Fusion,
}

/// A collection of ensemble members. Implemented for slices and arrays of
/// `&mut dyn Member<V, Error = E>`; a host can implement it for its own owning collection.
pub trait Members<V: ?Sized> {
    /// The member type (usually `dyn Member<V>`).
    type Member: Member<V> + ?Sized;
    /// Number of members.
    fn count(&self) -> usize;
    /// Member `i`.
    fn get(&self, i: usize) -> Option<&Self::Member>;
    /// Member `i`, mutable.
    fn get_mut(&mut self, i: usize) -> Option<&mut Self::Member>;
}

impl<'a, V: ?Sized, E: From<Error>> Members<V> for [&'a mut dyn Member<V, Error = E>] {
    type Member = dyn Member<V, Error = E> + 'a;
    fn count(&self) -> usize {
        self.len()
    }
    fn get(&self, i: usize) -> Option<&Self::Member> {
        <[_]>::get(self, i).map(|m| &**m)
    }
    fn get_mut(&mut self, i: usize) -> Option<&mut Self::Member> {
        <[_]>::get_mut(self, i).map(|m| &mut **m)
    }
}

impl<'a, V: ?Sized, E: From<Error>, const L: usize> Members<V>
    for [&'a mut dyn Member<V, Error = E>; L]
{
    type Member = dyn Member<V, Error = E> + 'a;
    fn count(&self) -> usize {
        L
    }
    fn get(&self, i: usize) -> Option<&Self::Member> {
        self.as_slice().get(i).map(|m| &**m)
    }
    fn get_mut(&mut self, i: usize) -> Option<&mut Self::Member> {
        self.as_mut_slice().get_mut(i).map(|m| &mut **m)
    }
}

/// The result of [`Agent::ask`].
#[derive(Debug, Clone, PartialEq)]
pub struct Recognition {
    /// The ensemble's vote.
    pub verdict: Verdict,
    /// Each member's own answer, in member order.
    pub answers: heapless::Vec<Answer, MAX_MEMBERS>,
    /// In self-supervised mode: the category created for this unknown object.
    pub new_category: Option<CategoryId>,
}

/// The agent: members `M` over views `V`, up to `C` categories with names of up to `NAME`
/// bytes.
pub struct Agent<V: ?Sized, M, const C: usize, const NAME: usize> {
    // Visible to `learning::persist`, which saves and restores them.
    pub(in crate::learning) members: M,
    pub(in crate::learning) labels: Labels<C, NAME>,
    pub(in crate::learning) config: AgentConfig,
    _view: core::marker::PhantomData<fn(&V)>,
}

/// The error of the agent's members: what teaching, asking and correcting return.
pub type MemberError<V, M> = <<M as Members<V>>::Member as Member<V>>::Error;

impl<V: ?Sized, M: Members<V>, const C: usize, const NAME: usize> Agent<V, M, C, NAME> {
    /// An agent that knows nothing yet. Fails with more than [`MAX_MEMBERS`] or no members.
    pub fn new(members: M, config: AgentConfig) -> Result<Self, Error> {
        if members.count() == 0 || members.count() > MAX_MEMBERS {
            return Err(Error::InvalidParameter("an agent needs 1 to 8 members"));
        }
        Ok(Agent {
            members,
            labels: Labels::new(),
            config,
            _view: core::marker::PhantomData,
        })
    }

    /// The category names.
    pub fn labels(&self) -> &Labels<C, NAME> {
        &self.labels
    }

    /// The settings.
    pub fn config(&self) -> AgentConfig {
        self.config
    }

    /// Changes how the members' answers are combined (saved with the state).
    pub fn set_fusion(&mut self, fusion: Fusion) {
        self.config.fusion = fusion;
    }

    /// The members.
    pub fn members(&self) -> &M {
        &self.members
    }

    /// The members, mutable (e.g. to change a member's k or threshold).
    pub fn members_mut(&mut self) -> &mut M {
        &mut self.members
    }

    /// Teaches `views` as instances of the category `name` (created when new). All or
    /// nothing: when any view cannot be described or stored, every member is rolled back and
    /// a category created by this call is removed again. With no views the category is only
    /// declared: it has a name and an id but no instances, so no answer names it until a
    /// view of it is taught or corrected.
    pub fn teach(&mut self, name: &str, views: &[&V]) -> Result<CategoryId, MemberError<V, M>> {
        let existed = self.labels.find(name);
        let id = self.labels.get_or_insert(name)?;
        let mut before: heapless::Vec<(usize, Calibration), MAX_MEMBERS> = heapless::Vec::new();
        for i in 0..self.members.count() {
            let state = self.members.get(i).map_or((0, Calibration::new()), |m| {
                (m.storage().len(), *m.calibration())
            });
            before.push(state).map_err(|_| Error::CapacityExceeded {
                capacity: MAX_MEMBERS,
            })?;
        }
        let result = self.store_all(id, views);
        if result.is_err() {
            for (i, &(len, calibration)) in before.iter().enumerate() {
                if let Some(m) = self.members.get_mut(i) {
                    m.storage_mut().truncate(len);
                    *m.calibration_mut() = calibration;
                }
            }
            if existed.is_none() {
                self.labels.undo_insert(id);
            }
        }
        result.map(|()| id)
    }

    fn store_all(&mut self, id: CategoryId, views: &[&V]) -> Result<(), MemberError<V, M>> {
        for i in 0..self.members.count() {
            // A member that may evict makes room itself; the others must have it already.
            let never_evicts = self
                .members
                .get(i)
                .is_some_and(|m| m.eviction() == EvictionPolicy::Never);
            let remaining = self.members.get(i).and_then(|m| m.storage().remaining());
            if let Some(free) = remaining.filter(|&free| never_evicts && free < views.len()) {
                let capacity = self.members.get(i).map_or(0, |m| m.storage().len()) + free;
                return Err(Error::CapacityExceeded { capacity }.into());
            }
        }
        let ask_first = self.config.fusion == Fusion::Accuracy;
        for view in views {
            for i in 0..self.members.count() {
                self.describe_with(i, view)?
                    .store_described(id, ask_first)?;
            }
        }
        self.recalibrate(false);
        Ok(())
    }

    /// Rebuilds the calibration of every member that uses it (an `Auto` or `Midpoint` unknown threshold,
    /// or the `Distance` fusion) when it is stale or `force` is set; teaching, forgetting and
    /// loading call it, and a host after changing thresholds or fusion.
    pub fn recalibrate(&mut self, force: bool) {
        let fusion_needs = self.config.fusion == Fusion::Distance;
        for i in 0..self.members.count() {
            if let Some(m) = self.members.get_mut(i)
                && (fusion_needs || m.knn().unknown.is_calibrated())
            {
                m.recalibrate(force);
            }
        }
    }

    /// Member `i`, after it has described `view`.
    fn describe_with(&mut self, i: usize, view: &V) -> Result<&mut M::Member, MemberError<V, M>> {
        let m = self
            .members
            .get_mut(i)
            .ok_or(Error::InvalidParameter("member index"))?;
        m.describe(view)?;
        Ok(m)
    }

    /// Recognises `view`: every member answers by k-NN, the ensemble fuses the answers by
    /// the configured rule. In self-supervised mode an object the ensemble judges unknown is
    /// stored as a new category "category m+1".
    pub fn ask(&mut self, view: &V) -> Result<Recognition, MemberError<V, M>> {
        let mut answers: heapless::Vec<Answer, MAX_MEMBERS> = heapless::Vec::new();
        let mut evidence: heapless::Vec<Evidence, MAX_MEMBERS> = heapless::Vec::new();
        let full = || Error::CapacityExceeded {
            capacity: MAX_MEMBERS,
        };
        for i in 0..self.members.count() {
            let m = self.describe_with(i, view)?;
            let calibration = m.calibration();
            let e = Evidence {
                accuracy: calibration.accuracy(),
                weight: calibration.separation().unwrap_or(1.0),
                floor: m.knn().distance.floor(),
            };
            answers.push(m.answer_described()?).map_err(|_| full())?;
            evidence.push(e).map_err(|_| full())?;
        }
        let verdict = ensemble::fuse(&answers, &evidence, self.config.fusion, self.labels.len());
        let mut new_category = None;
        if verdict.label.is_none() && self.config.self_supervised {
            let name = self.new_category_name()?;
            new_category = Some(self.teach(&name, &[view])?);
        }
        Ok(Recognition {
            verdict,
            answers,
            new_category,
        })
    }

    /// The name of the category self-supervised mode creates next: "category m+1" for m
    /// existing categories, or the first "category n" with n > m that no category is called
    /// yet (after a category was forgotten or a user named one that way), so that an unknown
    /// object always founds a new category and is never merged into an old one.
    fn new_category_name(&self) -> Result<heapless::String<NAME>, Error> {
        // At most C names exist, so among C + 1 candidates one is free.
        let m = self.labels.len();
        for n in m.saturating_add(1)..=m.saturating_add(C).saturating_add(1) {
            let mut name: heapless::String<NAME> = heapless::String::new();
            write!(name, "category {n}").map_err(|_| Error::InvalidName)?;
            if self.labels.find(&name).is_none() {
                return Ok(name);
            }
        }
        Err(Error::CapacityExceeded { capacity: C })
    }

    /// Stores `view` under its true category `name` (created when new): the user's correction
    /// after a wrong answer.
    pub fn correct(&mut self, view: &V, name: &str) -> Result<CategoryId, MemberError<V, M>> {
        self.teach(name, &[view])
    }

    /// Renames a category, e.g. "category 3" to "mug".
    pub fn rename(&mut self, id: CategoryId, name: &str) -> Result<(), Error> {
        self.labels.rename(id, name)
    }

    /// Forgets a category and every stored instance of it; returns how many instances went.
    pub fn forget_category(&mut self, id: CategoryId) -> Result<usize, Error> {
        self.labels.remove(id)?;
        let mut removed = 0;
        for i in 0..self.members.count() {
            if let Some(m) = self.members.get_mut(i) {
                removed += m.storage_mut().forget_category(id);
            }
        }
        self.recalibrate(true);
        Ok(removed)
    }

    /// Forgets every category and instance.
    pub fn clear(&mut self) {
        self.labels.clear();
        for i in 0..self.members.count() {
            if let Some(m) = self.members.get_mut(i) {
                m.storage_mut().truncate(0);
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::{
        learning::{
            distance::Distance, knn::KnnParams, learner::Learner, memory::FixedMemory,
            unknown::UnknownThreshold,
        },
        representation::Representation,
    };

    /// A representation for tests: the view is its own 2-d feature vector, or fails on NaN.
    pub(crate) struct Identity;

    impl Representation<[f32; 2]> for Identity {
        type Error = Error;
        fn name(&self) -> &str {
            "identity"
        }
        fn dim(&self) -> usize {
            2
        }
        fn describe(&mut self, view: &[f32; 2], out: &mut [f32]) -> Result<(), Error> {
            if view.iter().any(|v| v.is_nan()) {
                return Err(Error::NonFinitePoint { index: 0 });
            }
            out.copy_from_slice(view);
            Ok(())
        }
    }

    pub(crate) type TestLearner = Learner<Identity, FixedMemory<8, 2>, [f32; 2]>;

    pub(crate) fn learner(threshold: Option<f32>) -> TestLearner {
        let params = KnnParams {
            k: 3,
            distance: Distance::Euclidean,
            unknown: threshold.map_or(UnknownThreshold::Off, UnknownThreshold::Fixed),
        };
        Learner::new(Identity, FixedMemory::new(), params, [0.0; 2]).unwrap()
    }

    const CUPS: [[f32; 2]; 3] = [[0.0, 0.0], [0.1, 0.0], [0.0, 0.1]];
    const BOWLS: [[f32; 2]; 3] = [[5.0, 5.0], [5.1, 5.0], [5.0, 5.1]];

    #[test]
    fn teach_ask_correct() {
        let (mut a, mut b) = (learner(None), learner(None));
        let members: [&mut dyn Member<[f32; 2], Error = Error>; 2] = [&mut a, &mut b];
        let mut agent: Agent<_, _, 4, 16> = Agent::new(members, AgentConfig::default()).unwrap();
        let cup = agent.teach("cup", &CUPS.each_ref()).unwrap();
        let bowl = agent.teach("bowl", &BOWLS.each_ref()).unwrap();
        let r = agent.ask(&[0.05, 0.05]).unwrap();
        assert_eq!(r.verdict.label, Some(cup));
        assert_eq!(r.verdict.votes, 2);
        assert_eq!(r.answers.len(), 2);
        assert_eq!(r.answers[0].votes, 3);
        assert_eq!(agent.ask(&[4.9, 5.0]).unwrap().verdict.label, Some(bowl));
        // A view between both, nearer the bowls, that the user says is a cup.
        assert_eq!(agent.correct(&[3.0, 3.0], "cup").unwrap(), cup);
        assert_eq!(agent.members().get(0).unwrap().storage().count(cup), 4);
        assert_eq!(agent.labels().name(bowl), Some("bowl"));
    }

    #[test]
    fn teaching_no_views_declares_the_category_only() {
        let mut a = learner(None);
        let members: [&mut dyn Member<[f32; 2], Error = Error>; 1] = [&mut a];
        let mut agent: Agent<_, _, 4, 16> = Agent::new(members, AgentConfig::default()).unwrap();
        let cup = agent.teach("cup", &[]).unwrap();
        assert_eq!(agent.labels().find("cup"), Some(cup));
        assert_eq!(agent.members().get(0).unwrap().storage().len(), 0);
        assert_eq!(agent.ask(&[0.05, 0.05]).unwrap().verdict.label, None);
        assert_eq!(agent.teach("cup", &CUPS.each_ref()).unwrap(), cup);
        assert_eq!(agent.ask(&[0.05, 0.05]).unwrap().verdict.label, Some(cup));
    }

    #[test]
    fn failed_teach_changes_nothing() {
        let mut a = learner(None);
        let members: [&mut dyn Member<[f32; 2], Error = Error>; 1] = [&mut a];
        let mut agent: Agent<_, _, 4, 16> = Agent::new(members, AgentConfig::default()).unwrap();
        agent.teach("cup", &CUPS.each_ref()).unwrap();
        // Second view fails to describe: the first must not stay stored, "mug" not created.
        assert!(
            agent
                .teach("mug", &[&[1.0, 1.0], &[f32::NAN, 0.0]])
                .is_err()
        );
        assert_eq!(agent.members().get(0).unwrap().storage().len(), 3);
        assert_eq!(agent.labels().find("mug"), None);
        assert_eq!(agent.labels().len(), 1);
        // Too many views for the memory (8): refused up front.
        let nine = [[1.0, 1.0]; 9];
        assert_eq!(
            agent.teach("cup", &nine.each_ref()),
            Err(Error::CapacityExceeded { capacity: 8 })
        );
        assert_eq!(agent.members().get(0).unwrap().storage().len(), 3);
        // The next new category gets the next id.
        assert_eq!(agent.teach("mug", &[&[2.0, 2.0]]).unwrap(), CategoryId(1));
    }

    #[test]
    fn a_full_memory_that_may_evict_still_learns() {
        let mut a = learner(None);
        a.eviction = EvictionPolicy::OldestOfLargestCategory;
        let members: [&mut dyn Member<[f32; 2], Error = Error>; 1] = [&mut a];
        let mut agent: Agent<_, _, 4, 16> = Agent::new(members, AgentConfig::default()).unwrap();
        let eight = [[0.0, 0.0]; 8];
        agent.teach("cup", &eight.each_ref()).unwrap();
        let bowl = agent.teach("bowl", &BOWLS.each_ref()).unwrap();
        let storage = agent.members().get(0).unwrap().storage();
        assert_eq!((storage.len(), storage.count(bowl)), (8, 3));
    }

    #[test]
    fn self_supervised_creates_and_renames_categories() {
        // k = 3 (the paper's): a category founded from one view is still recognised from it.
        let mut a = learner(Some(1.0));
        let members: [&mut dyn Member<[f32; 2], Error = Error>; 1] = [&mut a];
        let config = AgentConfig {
            self_supervised: true,
            ..AgentConfig::default()
        };
        let mut agent: Agent<_, _, 4, 16> = Agent::new(members, config).unwrap();
        agent.teach("cup", &CUPS.each_ref()).unwrap();
        let r = agent.ask(&[9.0, 9.0]).unwrap();
        assert_eq!(r.verdict.label, None);
        let new = r.new_category.unwrap();
        assert_eq!(agent.labels().name(new), Some("category 2"));
        // Known now: the next similar object is recognised as it.
        assert_eq!(agent.ask(&[9.0, 9.1]).unwrap().verdict.label, Some(new));
        agent.rename(new, "plate").unwrap();
        assert_eq!(agent.labels().find("plate"), Some(new));
        // A cup is still a cup and creates nothing.
        let r = agent.ask(&[0.0, 0.05]).unwrap();
        assert_eq!((r.verdict.label.is_some(), r.new_category), (true, None));
    }

    #[test]
    fn self_supervised_never_merges_into_an_existing_category() {
        let mut a = learner(Some(1.0));
        let members: [&mut dyn Member<[f32; 2], Error = Error>; 1] = [&mut a];
        let config = AgentConfig {
            self_supervised: true,
            ..AgentConfig::default()
        };
        let mut agent: Agent<_, _, 4, 16> = Agent::new(members, config).unwrap();
        let cup = agent.teach("cup", &CUPS.each_ref()).unwrap();
        let second = agent.ask(&[9.0, 9.0]).unwrap().new_category.unwrap();
        assert_eq!(agent.labels().name(second), Some("category 2"));
        // One category left, but "category 2" is taken: the next unknown gets its own.
        agent.forget_category(cup).unwrap();
        let r = agent.ask(&[-9.0, -9.0]).unwrap();
        let third = r.new_category.unwrap();
        assert_ne!(third, second);
        assert_eq!(agent.labels().name(third), Some("category 3"));
        assert_eq!(agent.members().get(0).unwrap().storage().count(second), 1);
        // A user may call a category "category 3" too; the agent skips that name as well.
        agent.rename(third, "plate").unwrap();
        agent.rename(second, "category 3").unwrap();
        let fourth = agent.ask(&[20.0, -20.0]).unwrap().new_category.unwrap();
        assert_eq!(agent.labels().name(fourth), Some("category 4"));
        assert_eq!(agent.labels().len(), 3);
    }

    #[test]
    fn forget_category() {
        let mut a = learner(None);
        let members: [&mut dyn Member<[f32; 2], Error = Error>; 1] = [&mut a];
        let mut agent: Agent<_, _, 4, 16> = Agent::new(members, AgentConfig::default()).unwrap();
        let cup = agent.teach("cup", &CUPS.each_ref()).unwrap();
        let bowl = agent.teach("bowl", &BOWLS.each_ref()).unwrap();
        assert_eq!(agent.forget_category(cup), Ok(3));
        assert_eq!(agent.ask(&[0.0, 0.0]).unwrap().verdict.label, Some(bowl));
        assert_eq!(agent.forget_category(cup), Err(Error::UnknownCategory));
    }
}
