//! Classifying a perceived scene with one of the learned models: vision's evidence text in,
//! each item's class distribution out.
//!
//! The four compiled modules ([`crate::table`], [`crate::kitchen`], [`crate::study`],
//! [`crate::all`]) share the recorded declarations but are distinct types; [`Which`] picks one
//! at run time and [`classify`] runs its generated sampler.

use mln_runtime::GibbsConfig;
use mln_runtime::syntax::{ParseOptions, parse_databases, parse_model};
use std::fmt;

/// One of the learned models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Which {
    /// Learned from the table and tabletop scenes and the real recordings.
    Table,
    /// Learned from the kitchen scenes.
    Kitchen,
    /// Learned from the study scenes.
    Study,
    /// Learned from every scene, with the context as `scene(..)` evidence.
    All,
}

impl Which {
    /// Every model, in the order of `--model`'s help.
    pub const ALL: [Which; 4] = [Which::Table, Which::Kitchen, Which::Study, Which::All];

    /// The name `--model` takes.
    pub fn name(self) -> &'static str {
        match self {
            Which::Table => "table",
            Which::Kitchen => "kitchen",
            Which::Study => "study",
            Which::All => "all",
        }
    }

    /// The model named `name` (as [`Which::name`] spells it).
    pub fn from_name(name: &str) -> Option<Which> {
        Which::ALL.into_iter().find(|w| w.name() == name)
    }

    /// The learned `.mln` text.
    pub fn source(self) -> &'static str {
        match self {
            Which::Table => crate::table::SOURCE,
            Which::Kitchen => crate::kitchen::SOURCE,
            Which::Study => crate::study::SOURCE,
            Which::All => crate::all::SOURCE,
        }
    }

    /// The context every training scene of this model had (`scene(..)` is added to evidence
    /// that has none); `None` for the model over all contexts.
    pub fn context(self) -> Option<&'static str> {
        match self {
            Which::Table => Some("Table"),
            Which::Kitchen => Some("Kitchen"),
            Which::Study => Some("Study"),
            Which::All => None,
        }
    }
}

impl fmt::Display for Which {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// One item's classes, most probable first.
#[derive(Debug, Clone, PartialEq)]
pub struct Classified {
    /// The item (`item1`, ...).
    pub item: String,
    /// Every class with its marginal probability, most probable first (ties in the domain's
    /// order).
    pub classes: Vec<(&'static str, f64)>,
}

impl Classified {
    /// The most probable class and its probability.
    pub fn best(&self) -> (&'static str, f64) {
        self.classes[0]
    }
}

/// Runs `which`'s generated sampler on evidence text (what `mlnc perceive -o` writes; `file`
/// names it in errors) and returns the class distribution of each of `items` (items with no
/// evidence atom are classified too, from the model's priors).
pub fn classify(
    which: Which,
    evidence: &str,
    file: &str,
    items: &[String],
    config: &GibbsConfig,
) -> Result<Vec<Classified>, String> {
    let model = parse_model(
        which.source(),
        &format!("{which}.mln"),
        &ParseOptions::default(),
    )
    .map_err(|e| format!("the learned {which} model does not parse: {e}"))?;
    let dbs = parse_databases(&model, evidence, file).map_err(|e| e.to_string())?;
    let db = match &dbs[..] {
        [db] => db,
        _ => {
            return Err(format!(
                "{file}: {} scenes; a classification takes one",
                dbs.len()
            ));
        }
    };
    macro_rules! run {
        ($m:ident) => {{
            use crate::$m as m;
            let mut ev = m::Evidence::from_database(&model, db).map_err(|e| e.to_string())?;
            let handles: Vec<_> = items.iter().map(|i| ev.item(i)).collect();
            let marginals = m::Model::new().gibbs(&ev, config);
            handles
                .iter()
                .zip(items)
                .map(|(&h, name)| {
                    let mut classes: Vec<(&'static str, f64)> = marginals
                        .object(h)
                        .iter()
                        .map(|(k, p)| (k.name(), p))
                        .collect();
                    classes.sort_by(|a, b| b.1.total_cmp(&a.1));
                    Classified {
                        item: name.clone(),
                        classes,
                    }
                })
                .collect()
        }};
    }
    Ok(match which {
        Which::Table => run!(table),
        Which::Kitchen => run!(kitchen),
        Which::Study => run!(study),
        Which::All => run!(all),
    })
}
