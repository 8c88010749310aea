//! A value per category and per declared region of a vocabulary ([`DeclTable`]), computed
//! once per vocabulary and looked up by name as `Vocabulary::category` and
//! `Category::region` look up (the first declaration of a name wins).

use crate::vocab::{Category, RegionDecl, Vocabulary};
use foldhash::fast::FixedState;
use std::collections::HashMap;

#[derive(Clone, Debug)]
pub struct DeclTable<T> {
    /// Category -> (its value, [(region, the region's value)]).
    categories: HashMap<String, (T, Vec<(String, T)>), FixedState>,
}

impl<T> Default for DeclTable<T> {
    fn default() -> Self {
        DeclTable {
            categories: HashMap::with_hasher(FixedState::default()),
        }
    }
}

impl<T> DeclTable<T> {
    /// `category` of every category of `vocab`, `region` of each of its regions.
    pub fn of(
        vocab: &Vocabulary,
        mut category: impl FnMut(&Category) -> T,
        mut region: impl FnMut(&RegionDecl) -> T,
    ) -> Self {
        let mut categories = HashMap::with_hasher(FixedState::default());
        for c in &vocab.categories {
            categories.entry(c.name.clone()).or_insert_with(|| {
                let regions = c
                    .regions
                    .iter()
                    .map(|r| (r.name.clone(), region(r)))
                    .collect();
                (category(c), regions)
            });
        }
        DeclTable { categories }
    }

    /// The value of category `name`.
    pub fn category(&self, name: &str) -> Option<&T> {
        self.categories.get(name).map(|(v, _)| v)
    }

    /// The value of the region `local` that category `category` declares.
    pub fn region(&self, category: &str, local: &str) -> Option<&T> {
        let (_, regions) = self.categories.get(category)?;
        regions.iter().find(|(n, _)| n == local).map(|(_, v)| v)
    }
}
