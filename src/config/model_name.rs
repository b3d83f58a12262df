//! The name of a model of one of the core's lists (density diffusion, viscosity), as a
//! configuration holds it: checked against the list when read, written as the name, so the
//! run id's canonical text is the name and a wrong one is refused with the valid names.

use std::fmt;
use std::marker::PhantomData;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// One of the core's lists of models.
pub trait ModelList {
    /// Its names, in the list's order.
    const NAMES: &'static [&'static str];
}

/// The name of a model of the list `L`.
pub struct ModelName<L> {
    name: &'static str,
    list: PhantomData<L>,
}

impl<L: ModelList> ModelName<L> {
    /// The model of that name, if `L` lists it.
    pub fn named(name: &str) -> Option<Self> {
        L::NAMES
            .iter()
            .find(|&&n| n == name)
            .map(|&name| ModelName {
                name,
                list: PhantomData,
            })
    }

    pub fn name(&self) -> &'static str {
        self.name
    }
}

impl<L> Clone for ModelName<L> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<L> Copy for ModelName<L> {}

impl<L> PartialEq for ModelName<L> {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name
    }
}

impl<L> Eq for ModelName<L> {}

impl<L> fmt::Debug for ModelName<L> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name)
    }
}

impl<L> Serialize for ModelName<L> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name)
    }
}

impl<'de, L: ModelList> Deserialize<'de> for ModelName<L> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        ModelName::named(&name).ok_or_else(|| serde::de::Error::unknown_variant(&name, L::NAMES))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Three;
    impl ModelList for Three {
        const NAMES: &'static [&'static str] = &["none", "one", "two"];
    }

    /// Every listed name round-trips through TOML as itself, and an unlisted one is refused
    /// naming the valid ones.
    #[test]
    fn a_name_is_written_as_itself_and_checked_against_its_list() {
        #[derive(Serialize, Deserialize)]
        struct T {
            model: ModelName<Three>,
        }
        for &name in Three::NAMES {
            let text = format!("model = \"{name}\"\n");
            let t: T = toml::from_str(&text).expect("listed");
            assert_eq!(t.model.name(), name);
            assert_eq!(toml::to_string(&t).expect("writes"), text);
        }
        let message = toml::from_str::<T>("model = \"three\"")
            .err()
            .expect("refused")
            .to_string();
        assert!(message.contains("unknown variant `three`"), "{message}");
        assert!(message.contains("`two`"), "{message}");
    }
}
