//! Category ids and the fixed-capacity category name table (paper §3.2: a category is a
//! set of stored instances under a name the user gave, or "category m+1" when the agent
//! found it on its own).

use crate::Error;
use heapless::{String, Vec};
use serde::{Deserialize, Serialize};

/// A category's id: its index in the [`Labels`] table. Ids stay stable when other
/// categories are forgotten.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct CategoryId(pub u16);

/// Up to `C` category names of at most `NAME` bytes each. A forgotten category leaves an
/// empty slot so that the ids of the others do not change.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Labels<const C: usize, const NAME: usize> {
    slots: Vec<Option<String<NAME>>, C>,
}

impl<const C: usize, const NAME: usize> Labels<C, NAME> {
    /// An empty table.
    pub const fn new() -> Self {
        Labels { slots: Vec::new() }
    }

    /// The id of `name`, if such a category exists.
    pub fn find(&self, name: &str) -> Option<CategoryId> {
        self.slots
            .iter()
            .position(|s| s.as_deref() == Some(name))
            .and_then(|i| u16::try_from(i).ok())
            .map(CategoryId)
    }

    /// The name of `id`, if it exists.
    pub fn name(&self, id: CategoryId) -> Option<&str> {
        self.slots.get(usize::from(id.0)).and_then(|s| s.as_deref())
    }

    /// The id of `name`, adding the category when it is new. Fails on an empty or too long
    /// name ([`Error::InvalidName`]) or a full table ([`Error::CapacityExceeded`]).
    pub fn get_or_insert(&mut self, name: &str) -> Result<CategoryId, Error> {
        if let Some(id) = self.find(name) {
            return Ok(id);
        }
        let name = Self::checked(name)?;
        let index = self.slots.len();
        let id = u16::try_from(index).map_err(|_| Error::CapacityExceeded { capacity: C })?;
        self.slots
            .push(Some(name))
            .map_err(|_| Error::CapacityExceeded { capacity: C })?;
        Ok(CategoryId(id))
    }

    /// Renames `id` to `name`. Fails when `id` does not exist, `name` is invalid or another
    /// category already has it.
    pub fn rename(&mut self, id: CategoryId, name: &str) -> Result<(), Error> {
        match self.find(name) {
            Some(other) if other == id => return Ok(()),
            Some(_) => return Err(Error::DuplicateName),
            None => {}
        }
        let name = Self::checked(name)?;
        match self.slots.get_mut(usize::from(id.0)) {
            Some(slot @ Some(_)) => {
                *slot = Some(name);
                Ok(())
            }
            _ => Err(Error::UnknownCategory),
        }
    }

    /// Forgets the name of `id` (its slot stays, empty).
    pub fn remove(&mut self, id: CategoryId) -> Result<(), Error> {
        match self.slots.get_mut(usize::from(id.0)) {
            Some(slot @ Some(_)) => {
                *slot = None;
                Ok(())
            }
            _ => Err(Error::UnknownCategory),
        }
    }

    /// Number of existing categories.
    pub fn len(&self) -> usize {
        self.slots.iter().filter(|s| s.is_some()).count()
    }

    /// True when no category exists.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The existing categories, in id order.
    pub fn iter(&self) -> impl Iterator<Item = (CategoryId, &str)> {
        self.slots.iter().enumerate().filter_map(|(i, s)| {
            let name = s.as_deref()?;
            Some((CategoryId(u16::try_from(i).ok()?), name))
        })
    }

    /// Every slot including forgotten ones, for persistence.
    pub(crate) fn slots(&self) -> impl Iterator<Item = Option<&str>> {
        self.slots.iter().map(|s| s.as_deref())
    }

    /// Appends a slot as read back from a saved state.
    pub(crate) fn push_slot(&mut self, name: Option<&str>) -> Result<(), Error> {
        let slot = name.map(Self::checked).transpose()?;
        self.slots
            .push(slot)
            .map_err(|_| Error::CapacityExceeded { capacity: C })
    }

    /// Undoes the [`Labels::get_or_insert`] that created `id`, freeing its slot (only
    /// possible while it is the newest slot).
    pub(crate) fn undo_insert(&mut self, id: CategoryId) {
        if usize::from(id.0) + 1 == self.slots.len() {
            self.slots.pop();
        }
    }

    /// Removes every category.
    pub fn clear(&mut self) {
        self.slots.clear();
    }

    fn checked(name: &str) -> Result<String<NAME>, Error> {
        if name.is_empty() {
            return Err(Error::InvalidName);
        }
        String::try_from(name).map_err(|_| Error::InvalidName)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn insert_find_rename_remove() {
        let mut l: Labels<2, 8> = Labels::new();
        let cup = l.get_or_insert("cup").unwrap();
        assert_eq!(l.get_or_insert("cup"), Ok(cup));
        let mug = l.get_or_insert("mug").unwrap();
        assert_eq!(
            l.get_or_insert("bowl"),
            Err(Error::CapacityExceeded { capacity: 2 })
        );
        assert_eq!(l.get_or_insert("toolongname"), Err(Error::InvalidName));
        assert_eq!(l.get_or_insert(""), Err(Error::InvalidName));
        assert_eq!(l.rename(mug, "cup"), Err(Error::DuplicateName));
        l.rename(mug, "tea").unwrap();
        assert_eq!(l.name(mug), Some("tea"));
        l.remove(cup).unwrap();
        assert_eq!(l.remove(cup), Err(Error::UnknownCategory));
        assert_eq!(l.name(cup), None);
        assert_eq!(l.find("tea"), Some(mug), "ids stay stable after a removal");
        assert_eq!(l.len(), 1);
        assert_eq!(l.iter().collect::<std::vec::Vec<_>>(), [(mug, "tea")]);
    }
}
