//! Choices made by name: the fieldless enums that robot configs, ROS parameters and the `cdpm`
//! command select (`method`, `objective`, `policy`, `on_limit`, …), with one spelling each.
//!
//! The spelling is the ROS parameter's: snake_case (`min_norm`, `fast`). An enum lists its
//! variants in [`Choice::ALL`] and names each in [`Choice::name`]; the provided
//! [`Choice::names`] and [`Choice::from_name`] then give the allowed values for parameter
//! declarations and help texts, and turn a name back into its variant with an error that names
//! the bad value and lists the choices:
//!
//! ```
//! use cdpm_core::choice::Choice;
//! use cdpm_core::tension::Objective;
//!
//! assert_eq!(Objective::names(), ["min_norm", "centered"]);
//! assert_eq!(Objective::from_name("centered"), Ok(Objective::Centered));
//! assert_eq!(
//!     Objective::from_name("min-norm").unwrap_err().to_string(),
//!     "\"min-norm\" is not one of min_norm, centered"
//! );
//! ```
//!
//! To make an enum a choice, list every variant once and name it with an exhaustive `match`,
//! so that a new variant does not compile until it has a name:
//!
//! ```
//! use cdpm_core::choice::Choice;
//!
//! #[derive(Debug, Clone, Copy, PartialEq)]
//! enum Mode {
//!     Ideal,
//!     SecondOrder,
//! }
//!
//! impl Choice for Mode {
//!     const ALL: &'static [Self] = &[Self::Ideal, Self::SecondOrder];
//!
//!     fn name(self) -> &'static str {
//!         match self {
//!             Self::Ideal => "ideal",
//!             Self::SecondOrder => "second_order",
//!         }
//!     }
//! }
//!
//! assert_eq!(Mode::from_name("second_order"), Ok(Mode::SecondOrder));
//! ```
//!
//! An enum whose variants carry settings is chosen through a fieldless companion that names
//! only the variant: [`crate::reconfig::OnLimitKind`] for `OnLimit`, whose `Repulsive` carries
//! its gains, and [`crate::simulate::PolicyKind`] for `Policy`, which carries the rule's config.

/// A fieldless enum chosen by name.
pub trait Choice: Copy + 'static {
    /// Every variant, each once, in the order help texts list them (the default first).
    const ALL: &'static [Self];

    /// The variant's one spelling: snake_case, as ROS parameters and config files write it.
    fn name(self) -> &'static str;

    /// Every name, in the order of [`Self::ALL`]: a parameter's allowed values.
    fn names() -> Vec<&'static str> {
        Self::ALL.iter().map(|choice| choice.name()).collect()
    }

    /// The variant spelled `name` exactly, or an error that names `name` and lists the choices.
    fn from_name(name: &str) -> Result<Self, UnknownChoice> {
        Self::ALL
            .iter()
            .copied()
            .find(|choice| choice.name() == name)
            .ok_or_else(|| UnknownChoice {
                value: name.to_owned(),
                choices: Self::names(),
            })
    }
}

/// A name that is none of a choice's, e.g. `"min-nom" is not one of min_norm, centered`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{value:?} is not one of {}", .choices.join(", "))]
pub struct UnknownChoice {
    /// The name given.
    pub value: String,
    /// The names it could have been, in the order of [`Choice::ALL`].
    pub choices: Vec<&'static str>,
}

#[cfg(test)]
mod tests {
    use std::fmt::Debug;

    use super::*;
    use crate::reconfig::OnLimitKind;
    use crate::simulate::PolicyKind;
    use crate::tension::{Method, Objective};

    /// Each variant listed and named once, in snake_case, every name parsing back to its
    /// variant, and a bad name refused with every choice listed.
    fn check<T: Choice + Debug + PartialEq>(expected: &[(T, &str)]) {
        let listed: Vec<(T, &str)> = T::ALL.iter().map(|&c| (c, c.name())).collect();
        assert_eq!(listed, expected);
        for (variant, name) in expected {
            assert!(
                name.chars().all(|c| c.is_ascii_lowercase() || c == '_'),
                "{name} is not snake_case"
            );
            assert_eq!(T::from_name(name).as_ref(), Ok(variant));
        }
        let names: Vec<&str> = expected.iter().map(|&(_, name)| name).collect();
        assert_eq!(T::names(), names);
        let error = T::from_name("bogus").unwrap_err();
        assert_eq!(
            error.to_string(),
            format!("\"bogus\" is not one of {}", names.join(", "))
        );
    }

    // Each match is exhaustive: a new variant fails to compile here until it is checked too.

    #[test]
    fn methods_are_fast_qp_and_lp() {
        let _ = |m: Method| match m {
            Method::Fast | Method::Qp | Method::Lp => (),
        };
        check(&[
            (Method::Fast, "fast"),
            (Method::Qp, "qp"),
            (Method::Lp, "lp"),
        ]);
    }

    #[test]
    fn objectives_are_min_norm_and_centered() {
        let _ = |o: Objective| match o {
            Objective::MinimumNorm | Objective::Centered => (),
        };
        check(&[
            (Objective::MinimumNorm, "min_norm"),
            (Objective::Centered, "centered"),
        ]);
    }

    #[test]
    fn policies_are_thesis_and_predictive() {
        let _ = |p: PolicyKind| match p {
            PolicyKind::Thesis | PolicyKind::Predictive => (),
        };
        check(&[
            (PolicyKind::Thesis, "thesis"),
            (PolicyKind::Predictive, "predictive"),
        ]);
    }

    #[test]
    fn limit_behaviours_are_hold_and_repulsive() {
        let _ = |k: OnLimitKind| match k {
            OnLimitKind::Hold | OnLimitKind::Repulsive => (),
        };
        check(&[
            (OnLimitKind::Hold, "hold"),
            (OnLimitKind::Repulsive, "repulsive"),
        ]);
    }

    #[test]
    fn a_near_miss_is_refused_with_the_value_quoted() {
        // One spelling: the kebab-case form is the CLI's to accept, not the library's.
        let error = Objective::from_name("min-norm").unwrap_err();
        assert_eq!(error.value, "min-norm");
        assert_eq!(error.choices, ["min_norm", "centered"]);
        assert_eq!(
            Method::from_name("").unwrap_err().to_string(),
            "\"\" is not one of fast, qp, lp"
        );
    }
}
