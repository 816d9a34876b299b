//! The names of the kernel's switches on the command line and in Python: the
//! kernel's serde names (`tension-only`, `end-bending`, ...), so that a flag,
//! a keyword and a file key take the same words, without a host copy of the
//! kernel's enum to carry them.

use std::ffi::OsStr;
use std::marker::PhantomData;

use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use serde::Serialize;
use serde::de::DeserializeOwned;
use shatter_kernel::params::{AngleRule, BeamLaw, BondedContact, HertzPrefactor, StrainRule};

/// `value` with a name's `_` read as `-` (`tension_only` for
/// `tension-only`), as the command line and Python take a switch's name;
/// anything but a string unchanged.
pub fn spelt(value: &serde_json::Value) -> serde_json::Value {
    match value {
        serde_json::Value::String(s) => serde_json::Value::String(s.replace('_', "-")),
        other => other.clone(),
    }
}

/// The name a unit value has in files, flags and Python keywords: its serde
/// name (a value that is not a unit switch prints as its JSON).
pub fn serde_name<T: Serialize>(value: &T) -> String {
    match serde_json::to_value(value) {
        Ok(serde_json::Value::String(s)) => s,
        Ok(other) => other.to_string(),
        Err(e) => format!("({e})"),
    }
}

/// A kernel switch with a name for each of its values (its serde name).
pub trait Named: Copy + Serialize + DeserializeOwned + Send + Sync + 'static {
    /// Every value, in the kernel's order.
    fn all() -> &'static [Self];

    /// The name of `self`, as files spell it.
    fn name(self) -> String {
        serde_name(&self)
    }

    /// The value named `text`, if any.
    fn from_name(text: &str) -> Option<Self> {
        serde_json::from_value(serde_json::Value::String(text.to_owned())).ok()
    }
}

/// `Named` for kernel switches with an `ALL` of their values.
macro_rules! named_by_all {
    ($($t:ty),*) => {$(
        impl Named for $t {
            fn all() -> &'static [Self] {
                &Self::ALL
            }
        }
    )*};
}

named_by_all!(StrainRule, AngleRule, HertzPrefactor, BondedContact, BeamLaw);

/// The names of every value of `T`.
pub fn names<T: Named>() -> Vec<String> {
    T::all().iter().map(|v| v.name()).collect()
}

/// The value named `text` for the flag or keyword `what`; the error lists
/// the names.
pub fn parse<T: Named>(what: &str, text: &str) -> Result<T, String> {
    T::from_name(text).ok_or_else(|| format!("{what}: unknown value {text:?} (one of {})", names::<T>().join(", ")))
}

/// The clap parser of a [`Named`] flag: clap's own checks and help for the
/// possible values, then the kernel's value.
#[derive(Clone)]
pub struct NameParser<T>(PossibleValuesParser, PhantomData<T>);

/// The parser of a flag whose value is a kernel switch `T`
/// (`#[arg(value_parser = named::<T>())]`).
pub fn named<T: Named>() -> NameParser<T> {
    NameParser(PossibleValuesParser::new(names::<T>()), PhantomData)
}

impl<T: Named> TypedValueParser for NameParser<T> {
    type Value = T;

    fn parse_ref(&self, cmd: &clap::Command, arg: Option<&clap::Arg>, value: &OsStr) -> Result<T, clap::Error> {
        let text = self.0.parse_ref(cmd, arg, value)?;
        // The possible values are T's names, so the name was checked.
        T::from_name(&text).ok_or_else(|| clap::Error::new(clap::error::ErrorKind::InvalidValue).with_cmd(cmd))
    }

    fn possible_values(&self) -> Option<Box<dyn Iterator<Item = PossibleValue> + '_>> {
        self.0.possible_values()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_switch_has_its_name_and_back() {
        fn round_trip<T: Named + PartialEq + std::fmt::Debug>() {
            for &v in T::all() {
                assert_eq!(T::from_name(&v.name()), Some(v));
            }
            assert!(T::from_name("no-such-value").is_none());
        }
        round_trip::<StrainRule>();
        round_trip::<AngleRule>();
        round_trip::<HertzPrefactor>();
        round_trip::<BondedContact>();
        round_trip::<BeamLaw>();
        assert_eq!(names::<AngleRule>(), ["end-bending", "bending-and-twist", "curvature", "moment"]);
        assert_eq!(names::<BeamLaw>(), ["timoshenko", "euler-bernoulli"]);
        let e = parse::<StrainRule>("breaking_rule", "tension").unwrap_err();
        assert!(e.contains("tension-only, squared"), "{e}");
    }
}
