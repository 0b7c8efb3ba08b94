//! Formula families: formulas that differ only in constants and weights, compiled once (no
//! tokens here).

use super::*;

/// How a compiled formula counts.
#[derive(Clone, Copy, PartialEq)]
pub(super) enum Kind {
    /// Soft, with this weight.
    Soft(f64),
    /// Must be true.
    HardTrue,
    /// Must be false (a `-inf` weight).
    HardFalse,
    /// Soft, one weight per member of a formula family (`__W{f}[member]`).
    SoftTable,
}

/// An atom occurrence in a formula, in pre-order.
pub(super) struct Occ {
    /// The predicate (model index).
    pub(super) pred: usize,
    /// Its arguments.
    pub(super) args: Vec<Term>,
    /// Inside `EXIST`/`FORALL`.
    pub(super) quantified: bool,
}

impl Occ {
    /// The occurrence as an atom (for the guard test).
    pub(super) fn atom(&self) -> Atom {
        Atom {
            predicate: PredicateId(self.pred as u32),
            args: self.args.clone(),
        }
    }
}

/// A compiled formula: one of the model's, or a family of them.
pub(super) struct Form {
    /// The formula (for a family: its shape, constants replaced by the `pseudo` variables,
    /// plus the `member` variable).
    pub(super) def: FormulaDef,
    /// How it counts.
    pub(super) kind: Kind,
    /// Its atom occurrences, in pre-order.
    pub(super) occs: Vec<Occ>,
    /// A family of formulas that differ only in constants (and weights): compiled once, the
    /// constants read from a table per member.
    pub(super) members: Option<Members>,
}

/// The members of a formula family.
pub(super) struct Members {
    /// Each member's constants, one per constant slot (in order of appearance).
    pub(super) consts: Vec<Vec<u32>>,
    /// Each member's weight (soft families).
    pub(super) weights: Vec<f64>,
    /// The variables standing for the constant slots.
    pub(super) pseudo: Vec<VarId>,
    /// The variable holding the member index.
    pub(super) member: VarId,
}

/// A family being collected.
struct Group {
    /// The first member's kind.
    kind: Kind,
    /// The shared shape (see [`abstract_constants`]).
    abstracted: FormulaDef,
    /// Each member's constants.
    consts: Vec<Vec<u32>>,
    /// Each member's weight (0 for hard members).
    weights: Vec<f64>,
    /// Each member's index among the model's formulas.
    members: Vec<usize>,
}

/// The model's formulas as compiled: those with a weight that counts, formulas that differ only
/// in their constants and weights grouped into families, in order of first appearance.
pub(super) fn forms(model: &Model) -> Vec<Form> {
    groups(model)
        .into_iter()
        .map(|g| {
            let (def, kind, members) = if g.members.len() == 1 {
                (model.formulas[g.members[0]].clone(), g.kind, None)
            } else {
                family(model, g)
            };
            let mut occs = Vec::new();
            collect_occs(&def.formula, false, &mut occs);
            Form {
                def,
                kind,
                occs,
                members,
            }
        })
        .collect()
}

/// Groups the formulas by shape (kind, formula with constants abstracted, variable domains).
fn groups(model: &Model) -> Vec<Group> {
    let mut groups: Vec<Group> = Vec::new();
    let mut by_key: std::collections::HashMap<String, usize> = Default::default();
    for (fi, def) in model.formulas.iter().enumerate() {
        let kind = match def.weight {
            Weight::Hard => Kind::HardTrue,
            Weight::Unspecified => continue,
            Weight::Soft(w) if w == 0.0 || w.is_nan() => continue,
            Weight::Soft(w) if w == f64::INFINITY => Kind::HardTrue,
            Weight::Soft(w) if w == f64::NEG_INFINITY => Kind::HardFalse,
            Weight::Soft(w) => Kind::Soft(w),
        };
        let (abstracted, consts) = abstract_constants(def);
        let tag = match kind {
            Kind::Soft(_) | Kind::SoftTable => 0,
            Kind::HardTrue => 1,
            Kind::HardFalse => 2,
        };
        let key = format!(
            "{tag}|{:?}|{:?}",
            abstracted.formula,
            abstracted
                .variables
                .iter()
                .map(|v| (v.domain, v.quantified))
                .collect::<Vec<_>>()
        );
        let w = match kind {
            Kind::Soft(w) => w,
            _ => 0.0,
        };
        match by_key.get(&key) {
            Some(&gi) => {
                groups[gi].consts.push(consts);
                groups[gi].weights.push(w);
                groups[gi].members.push(fi);
            }
            None => {
                by_key.insert(key, groups.len());
                groups.push(Group {
                    kind,
                    abstracted,
                    consts: vec![consts],
                    weights: vec![w],
                    members: vec![fi],
                });
            }
        }
    }
    groups
}

/// A group of two or more formulas as one family: the shape with a `member` variable.
fn family(model: &Model, g: Group) -> (FormulaDef, Kind, Option<Members>) {
    let n = model.formulas[g.members[0]].variables.len() as u32;
    let slots = g.consts[0].len() as u32;
    let mut def = g.abstracted;
    let member = VarId(n + slots);
    def.variables.push(mln_syntax::Variable {
        name: "member".into(),
        domain: mln_syntax::DomainId(0),
        per_constant: false,
        quantified: false,
    });
    let kind = if matches!(g.kind, Kind::Soft(_)) {
        Kind::SoftTable
    } else {
        g.kind
    };
    let members = Members {
        consts: g.consts,
        weights: g.weights,
        pseudo: (n..n + slots).map(VarId).collect(),
        member,
    };
    (def, kind, Some(members))
}

/// `def` with each constant replaced by a fresh free variable (appended to its variables, in
/// order of appearance), and the constants' ids: the shape shared by a formula family.
pub(super) fn abstract_constants(def: &FormulaDef) -> (FormulaDef, Vec<u32>) {
    let mut out = def.clone();
    let mut consts = Vec::new();
    let vars = &mut out.variables;
    visit::for_each_term_mut(&mut out.formula, &mut |t| {
        if let Term::Const { domain, id } = *t {
            *t = Term::Var(VarId(vars.len() as u32));
            vars.push(mln_syntax::Variable {
                name: format!("k{}", consts.len()),
                domain,
                per_constant: false,
                quantified: false,
            });
            consts.push(id.0);
        }
    });
    out.weight = Weight::Unspecified;
    out.span = None;
    (out, consts)
}

/// Appends the atom occurrences of `f` to `out`, in pre-order.
pub(super) fn collect_occs(f: &Formula, quantified: bool, out: &mut Vec<Occ>) {
    struct Occs<'o>(bool, &'o mut Vec<Occ>);
    impl Visitor<'_> for Occs<'_> {
        fn atom(&mut self, a: &Atom, bound: &[VarId]) {
            self.1.push(Occ {
                pred: a.predicate.index(),
                args: a.args.clone(),
                quantified: self.0 || !bound.is_empty(),
            });
        }
    }
    visit::walk(f, &mut Occs(quantified, out));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formulas_differing_in_constants_and_weights_share_one_form() {
        let text = "object = {Fork, Knife, Plate}\nobject(c, object!)\nlong(c)\n\
                    1.5 long(c) ^ object(c, Fork)\n-1.2 long(c) ^ object(c, Knife)\n\
                    0.3 object(c, Plate)\n2 long(c) ^ object(c, Plate)\nlong(c) => object(c, Fork).\n";
        let model = mln_syntax::parse_model(text, "t.mln", &Default::default()).expect("parses");
        let forms = forms(&model);
        // The three soft conjunctions are one family; the unit clause and the hard one alone.
        assert_eq!(forms.len(), 3);
        let fam = &forms[0];
        assert!(matches!(fam.kind, Kind::SoftTable));
        let m = fam.members.as_ref().expect("a family");
        assert_eq!(m.consts, vec![vec![0], vec![1], vec![2]]);
        assert_eq!(m.weights, vec![1.5, -1.2, 2.0]);
        // The constant became a variable after the formula's own; the member index follows.
        assert_eq!((m.pseudo.clone(), m.member), (vec![VarId(1)], VarId(2)));
        assert_eq!(fam.occs.len(), 2);
        assert!(matches!(forms[1].kind, Kind::Soft(w) if w == 0.3) && forms[1].members.is_none());
        assert!(matches!(forms[2].kind, Kind::HardTrue));
    }
}
