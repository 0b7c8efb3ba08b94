//! The typed API's support: the traits the generated domain and atom types implement, the
//! block distribution, and the schema (names only) a generated model describes itself with.

use mln_syntax::EvidenceError;
use std::fmt;

/// A typed ground atom of a generated model: `smoking::Friends(anna, bob)`.
///
/// Implemented by the generated predicate structs for their model's `Evidence` type `E`, so
/// that `ev.assert(..)` accepts exactly that model's atoms.
pub trait AtomOf<E> {
    /// Records the atom in `ev` with truth `value`.
    fn record(self, ev: &mut E, value: bool) -> Result<(), EvidenceError>;
}

/// A value of a domain of a generated model: an enum (closed domain) or a newtype over an
/// interned constant (open domain). Dense indices `0..size`.
pub trait DomainValue: Copy + 'static {
    /// The value with dense index `i`.
    fn from_index(i: usize) -> Self;
    /// The dense index.
    fn index(self) -> usize;
}

/// Constants of an enum domain as the model spells them.
pub trait EnumDomain: DomainValue + fmt::Display {
    /// Every value, in declaration order.
    const ALL: &'static [Self];
    /// The model's spelling of the constant.
    fn name(self) -> &'static str;
}

/// A `FromStr` failure: the text is not a constant of the domain.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{text}` is not a constant of domain `{domain}`")]
pub struct UnknownConstant {
    /// The domain's name in the model.
    pub domain: &'static str,
    /// The text that was looked up.
    pub text: String,
}

/// The marginal distribution of a `!` argument: one probability per value of its domain.
#[derive(Clone, Debug, PartialEq)]
pub struct Distribution<T> {
    probs: Vec<f64>,
    _t: std::marker::PhantomData<T>,
}

impl<T: DomainValue> Distribution<T> {
    /// A distribution from one probability per dense value index.
    pub fn from_probs(probs: Vec<f64>) -> Self {
        Distribution {
            probs,
            _t: std::marker::PhantomData,
        }
    }

    /// The probability of `value`.
    pub fn prob(&self, value: T) -> f64 {
        self.probs.get(value.index()).copied().unwrap_or(0.0)
    }

    /// The most probable value and its probability (the first on ties). Panics on an empty
    /// domain.
    pub fn argmax(&self) -> (T, f64) {
        let (i, p) =
            self.probs
                .iter()
                .copied()
                .enumerate()
                .fold(
                    (0, f64::NEG_INFINITY),
                    |b, (i, p)| if p > b.1 { (i, p) } else { b },
                );
        assert!(!self.probs.is_empty(), "argmax of an empty distribution");
        (T::from_index(i), p)
    }

    /// Every value with its probability, in domain order.
    pub fn iter(&self) -> impl Iterator<Item = (T, f64)> + '_ {
        self.probs
            .iter()
            .enumerate()
            .map(|(i, &p)| (T::from_index(i), p))
    }

    /// The probabilities by dense value index.
    pub fn probs(&self) -> &[f64] {
        &self.probs
    }
}

/// What the generated code tells the runtime about its model's names (metadata only; the
/// model's logic is compiled, not described here).
#[derive(Debug)]
pub struct Schema {
    /// Domains in the model's order.
    pub domains: &'static [DomainSchema],
    /// Predicates in the model's order.
    pub predicates: &'static [PredicateSchema],
}

/// A domain's name, and its constants if it is an enum.
#[derive(Debug)]
pub struct DomainSchema {
    /// Name in the model.
    pub name: &'static str,
    /// `Some` for an enum domain (constants fixed at compile time), `None` for an open one.
    pub constants: Option<&'static [&'static str]>,
}

/// A predicate's name, argument domains and `!` argument.
#[derive(Debug)]
pub struct PredicateSchema {
    /// Name in the model.
    pub name: &'static str,
    /// Domain index of each argument.
    pub args: &'static [usize],
    /// The `!` argument.
    pub block: Option<usize>,
}
