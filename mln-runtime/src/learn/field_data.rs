//! Seeded data sets in the shape of real MLN data sets from the field (pracmln's object
//! recognition sets): no domain declared in the `.mln` (each is the set of constants the
//! evidence uses), evidence with constant arguments (`shape(C1, box)`), a text domain of
//! hundreds of mostly unique constants, scenes separated by `---` in one `.db`, and classes that
//! co-occur by the kind of scene (cereal with milk and a bowl at breakfast).
//!
//! The generator is a known directed model, so the best any learner can do is known too:
//! [`FieldData::optimal`] is the Bayes-optimal class of each item under the generating
//! probabilities (summing out the scene kind when it is not observed). With the scene kind
//! observed, the generating model is exactly an MLN of per-constant unit templates
//! (`shape(c, +s) ^ object(c, +o)` with weight `ln P(s | o)`, `scene(+t) ^ object(c, +o)` with
//! `ln P(o | t)`), the structure a learner should find. Generated here, so no third-party
//! data is shipped.

use crate::rng::Rng;
use std::fmt::Write;

const CLASS_NAMES: [&str; 21] = [
    "bowl", "cup", "plate", "fork", "knife", "spoon", "cereal", "milk", "juice", "coffee", "sugar",
    "salt", "pepper", "ketchup", "mustard", "butter", "bread", "jam", "tea", "water", "yogurt",
];
const SHAPES: [&str; 4] = ["box", "cylinder", "flat", "round"];
const COLORS: [&str; 8] = [
    "red", "green", "blue", "white", "black", "yellow", "brown", "silver",
];
const SIZES: [&str; 3] = ["small", "medium", "large"];
const SCENE_KINDS: [&str; 5] = ["breakfast", "lunch", "baking", "dinner", "cleanup"];

/// The shape of a generated data set.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldSpec {
    /// Worlds in the `.db`.
    pub scenes: usize,
    /// Object classes (the first 21 have kitchen names, the rest `object21`, ...).
    pub classes: usize,
    /// Kinds of scene; each favours a few classes.
    pub scene_kinds: usize,
    /// Whether `scene(kind)` is evidence. Off: the kind is hidden, and only the other items'
    /// classes tell it (what a clause linking two query atoms can learn).
    pub observe_scene: bool,
    /// Noise constants of the text domain besides each class's two brand texts.
    pub noise_texts: usize,
    /// The least and most items per scene.
    pub items: (usize, usize),
    /// The share of a kind's class distribution on its four favoured classes (0.5: a scene's
    /// items say little about each other; 0.95: cereal comes with milk and a bowl).
    pub kind_focus: f64,
    /// The seed: the same spec gives the same text.
    pub seed: u64,
}

impl Default for FieldSpec {
    /// The design's second data set's shape: 50 scenes, 21 classes.
    fn default() -> Self {
        FieldSpec {
            scenes: 50,
            classes: 21,
            scene_kinds: 5,
            observe_scene: true,
            noise_texts: 300,
            items: (3, 8),
            kind_focus: 0.5,
            seed: 1,
        }
    }
}

/// One item's hidden class and its evidence (indices into the value lists).
#[derive(Debug, Clone, PartialEq)]
pub struct Item {
    /// The class.
    pub class: usize,
    /// Shape, colour and size values.
    pub shape: usize,
    /// The colour.
    pub color: usize,
    /// The size.
    pub size: usize,
    /// The class a template matcher reported, if it reported one.
    pub linemod: Option<usize>,
    /// The text read on the item, if any (an index into [`FieldData::texts`]).
    pub text: Option<usize>,
}

/// One generated scene.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldScene {
    /// Its kind.
    pub kind: usize,
    /// Its items, named `C1`, `C2`, ... in every scene.
    pub items: Vec<Item>,
}

/// A generated data set and the probabilities that generated it.
#[derive(Debug, Clone)]
pub struct FieldData {
    /// The spec it was made from.
    pub spec: FieldSpec,
    /// The scenes.
    pub scenes: Vec<FieldScene>,
    /// Class names.
    pub classes: Vec<String>,
    /// Text constants (brand texts first, two per class, then noise).
    pub texts: Vec<String>,
    /// `P(class | kind)`.
    class_given_kind: Vec<Vec<f64>>,
    /// Per class: `P(shape)`, `P(color)`, `P(size)`.
    shape: Vec<Vec<f64>>,
    color: Vec<Vec<f64>>,
    size: Vec<Vec<f64>>,
    /// Probability that the matcher reports a class at all, and that it reports the right one.
    linemod_seen: f64,
    linemod_right: f64,
    /// Probability that an item shows text, and that the text is one of its class's brands.
    text_seen: f64,
    text_brand: f64,
}

/// A distribution over `n` values peaked on `typical` (mass `p`), the rest spread evenly.
fn peaked(n: usize, typical: usize, p: f64) -> Vec<f64> {
    let rest = (1.0 - p) / (n - 1) as f64;
    (0..n)
        .map(|i| if i == typical { p } else { rest })
        .collect()
}

fn draw(rng: &mut Rng, dist: &[f64]) -> usize {
    let mut u = rng.next_f64();
    for (i, &p) in dist.iter().enumerate() {
        if u < p {
            return i;
        }
        u -= p;
    }
    dist.len() - 1
}

impl FieldData {
    /// Generates the data set of `spec`.
    ///
    /// Panics if `spec` has no class, no scene kind, an empty item range or a focus outside (0, 1).
    pub fn generate(spec: &FieldSpec) -> FieldData {
        assert!(spec.classes >= 2 && spec.scene_kinds >= 1 && spec.items.0 >= 1);
        assert!(spec.items.0 <= spec.items.1);
        assert!(spec.kind_focus > 0.0 && spec.kind_focus < 1.0);
        let mut profile = Rng::new(spec.seed ^ 0xf1e1_d5e7);
        let classes: Vec<String> = (0..spec.classes)
            .map(|k| {
                CLASS_NAMES
                    .get(k)
                    .map_or_else(|| format!("object{k}"), |s| s.to_string())
            })
            .collect();
        let mut texts: Vec<String> = Vec::new();
        for c in &classes {
            texts.push(format!("{c}_brand"));
            texts.push(format!("{}_label", c.to_uppercase()));
        }
        for k in 0..spec.noise_texts {
            texts.push(format!("t{k:03}"));
        }
        // Each kind favours four classes (`kind_focus` of the mass), the rest share the rest.
        let favoured = spec.classes as f64 * spec.kind_focus / ((1.0 - spec.kind_focus) * 4.0);
        let class_given_kind = (0..spec.scene_kinds)
            .map(|_| {
                let mut w = vec![1.0; spec.classes];
                for _ in 0..4 {
                    w[profile.below(spec.classes as u32) as usize] += favoured;
                }
                let total: f64 = w.iter().sum();
                w.iter().map(|x| x / total).collect()
            })
            .collect();
        let mut per_class = |n: usize, p: f64| -> Vec<Vec<f64>> {
            (0..spec.classes)
                .map(|_| peaked(n, profile.below(n as u32) as usize, p))
                .collect()
        };
        let shape = per_class(SHAPES.len(), 0.85);
        let color = per_class(COLORS.len(), 0.8);
        let size = per_class(SIZES.len(), 0.7);
        let mut data = FieldData {
            spec: spec.clone(),
            scenes: Vec::new(),
            classes,
            texts,
            class_given_kind,
            shape,
            color,
            size,
            linemod_seen: 0.6,
            linemod_right: 0.5,
            text_seen: 0.4,
            text_brand: 0.6,
        };
        let mut rng = Rng::new(spec.seed);
        for _ in 0..spec.scenes {
            let kind = rng.below(spec.scene_kinds as u32) as usize;
            let span = (spec.items.1 - spec.items.0 + 1) as u32;
            let n = spec.items.0 + rng.below(span) as usize;
            let items = (0..n).map(|_| data.draw_item(&mut rng, kind)).collect();
            data.scenes.push(FieldScene { kind, items });
        }
        data
    }

    fn draw_item(&self, rng: &mut Rng, kind: usize) -> Item {
        let class = draw(rng, &self.class_given_kind[kind]);
        let shape = draw(rng, &self.shape[class]);
        let color = draw(rng, &self.color[class]);
        let size = draw(rng, &self.size[class]);
        let linemod = rng.chance(self.linemod_seen).then(|| {
            if rng.chance(self.linemod_right) {
                class
            } else {
                rng.below(self.spec.classes as u32) as usize
            }
        });
        let text = rng.chance(self.text_seen).then(|| {
            if rng.chance(self.text_brand) {
                2 * class + rng.below(2) as usize
            } else {
                2 * self.spec.classes + rng.below(self.spec.noise_texts.max(1) as u32) as usize
            }
        });
        Item {
            class,
            shape,
            color,
            size,
            linemod,
            text: text.filter(|&t| t < self.texts.len()),
        }
    }

    /// The predicate declarations (pracmln's data sets' own), with no domain declared unless
    /// `declared` lists domains to declare (`shape`, `color`, `size`, `text`, `linemod`,
    /// `scene`, `object`, `cluster`): those are written out with exactly the constants the
    /// data uses, in the order the `.db` first mentions them, so that declared and undeclared
    /// domains hold the same constants in the same order.
    pub fn declarations(&self, declared: &[&str]) -> String {
        let mut out = String::new();
        let order = self.first_mentions();
        for (domain, constants) in &order {
            if declared.contains(&domain.as_str()) && !constants.is_empty() {
                let _ = writeln!(out, "{domain} = {{{}}}", constants.join(", "));
            }
        }
        out.push_str(
            "shape(cluster, shape)\ncolor(cluster, color)\nsize(cluster, size)\n\
             goggles_Text(cluster, text)\nlinemod(cluster, linemod)\n",
        );
        if self.spec.observe_scene {
            out.push_str("scene(scene)\n");
        }
        out.push_str("object(cluster, object!)\n");
        out
    }

    /// Every domain's constants in the order the `.db` text first mentions them.
    fn first_mentions(&self) -> Vec<(String, Vec<String>)> {
        let names = [
            "cluster", "object", "shape", "color", "size", "linemod", "text", "scene",
        ];
        let mut seen: Vec<(String, Vec<String>)> =
            names.iter().map(|n| (n.to_string(), Vec::new())).collect();
        for s in 0..self.scenes.len() {
            for (pred, args) in self.atoms(s) {
                let domains: &[&str] = match pred {
                    "object" => &["cluster", "object"],
                    "shape" => &["cluster", "shape"],
                    "color" => &["cluster", "color"],
                    "size" => &["cluster", "size"],
                    "linemod" => &["cluster", "linemod"],
                    "goggles_Text" => &["cluster", "text"],
                    _ => &["scene"],
                };
                for (d, a) in domains.iter().zip(args) {
                    let list = &mut seen.iter_mut().find(|(n, _)| n == d).expect("known").1;
                    if !list.contains(&a) {
                        list.push(a);
                    }
                }
            }
        }
        seen
    }

    /// The true atoms of scene `s`, in the order the `.db` writes them: its kind (if
    /// observed), then per item its class and evidence.
    fn atoms(&self, s: usize) -> Vec<(&'static str, Vec<String>)> {
        let scene = &self.scenes[s];
        let mut out = Vec::new();
        if self.spec.observe_scene {
            out.push(("scene", vec![self.kind_name(scene.kind)]));
        }
        for (i, it) in scene.items.iter().enumerate() {
            let c = format!("C{}", i + 1);
            let mut add = |p: &'static str, v: &str| out.push((p, vec![c.clone(), v.to_string()]));
            add("object", &self.classes[it.class]);
            add("shape", SHAPES[it.shape]);
            add("color", COLORS[it.color]);
            add("size", SIZES[it.size]);
            if let Some(l) = it.linemod {
                add("linemod", &self.classes[l]);
            }
            if let Some(t) = it.text {
                add("goggles_Text", &self.texts[t]);
            }
        }
        out
    }

    /// The worlds, separated by `---` lines: per scene its kind (if observed), then per item
    /// its class and evidence.
    pub fn databases(&self) -> String {
        let mut out = String::new();
        for s in 0..self.scenes.len() {
            if s > 0 {
                out.push_str("---\n");
            }
            for (pred, args) in self.atoms(s) {
                let _ = writeln!(out, "{pred}({})", args.join(", "));
            }
        }
        out
    }

    fn kind_name(&self, k: usize) -> String {
        SCENE_KINDS
            .get(k)
            .map_or_else(|| format!("kind{k}"), |s| s.to_string())
    }

    /// `ln P(evidence of item | class)` for every class.
    fn evidence_log_likelihood(&self, it: &Item) -> Vec<f64> {
        let n = self.spec.classes;
        let noise = (1.0 - self.text_brand) / self.spec.noise_texts.max(1) as f64;
        (0..n)
            .map(|o| {
                let mut lp = self.shape[o][it.shape].ln()
                    + self.color[o][it.color].ln()
                    + self.size[o][it.size].ln();
                if let Some(l) = it.linemod {
                    let right = if l == o { self.linemod_right } else { 0.0 };
                    lp += (right + (1.0 - self.linemod_right) / n as f64).ln();
                }
                if let Some(t) = it.text {
                    let brand = if t / 2 == o && t < 2 * n {
                        self.text_brand / 2.0
                    } else {
                        0.0
                    };
                    let p = brand + if t >= 2 * n { noise } else { 0.0 };
                    lp += p.max(1e-300).ln();
                }
                lp
            })
            .collect()
    }

    /// The Bayes-optimal class of every item of scene `s` given its evidence (the most
    /// probable class under the generating model; the scene kind summed out when hidden).
    pub fn optimal(&self, s: usize) -> Vec<usize> {
        self.optimal_given(s, true)
    }

    /// The Bayes-optimal class of every item of scene `s` given its own evidence alone: what
    /// the best classifier that does not look at the other items (nor at an observed scene
    /// kind) reaches. Its gap to [`FieldData::optimal`] is what context can be worth.
    pub fn optimal_alone(&self, s: usize) -> Vec<usize> {
        self.optimal_given(s, false)
    }

    fn optimal_given(&self, s: usize, context: bool) -> Vec<usize> {
        let scene = &self.scenes[s];
        let lik: Vec<Vec<f64>> = scene
            .items
            .iter()
            .map(|it| self.evidence_log_likelihood(it))
            .collect();
        let kinds = self.spec.scene_kinds;
        // `ln P(item's evidence | kind)`, the class summed out.
        let given_kind = |l: &[f64], k: usize| -> Vec<f64> {
            l.iter()
                .enumerate()
                .map(|(o, x)| x + self.class_given_kind[k][o].ln())
                .collect()
        };
        // P(kind | the evidence read): the observed kind, or the posterior over the hidden one.
        let posterior = |items: &[&Vec<f64>]| -> Vec<f64> {
            let mut post = vec![0.0; kinds];
            if context && self.spec.observe_scene {
                post[scene.kind] = 1.0;
                return post;
            }
            let lp: Vec<f64> = (0..kinds)
                .map(|k| items.iter().map(|l| log_sum_exp(&given_kind(l, k))).sum())
                .collect();
            let z = log_sum_exp(&lp);
            for (p, x) in post.iter_mut().zip(&lp) {
                *p = (x - z).exp();
            }
            post
        };
        let everyone: Vec<&Vec<f64>> = lik.iter().collect();
        let scene_post = posterior(&everyone);
        lik.iter()
            .map(|l| {
                let post = if context {
                    scene_post.clone()
                } else {
                    posterior(&[l])
                };
                // Given the kind the items are independent, so P(class | evidence) is
                // Σ_k P(k | evidence) P(class | k, the item's own evidence).
                let own: Vec<Vec<f64>> = (0..kinds).map(|k| given_kind(l, k)).collect();
                let score: Vec<f64> = (0..self.spec.classes)
                    .map(|o| {
                        (0..kinds)
                            .map(|k| post[k] * (own[k][o] - log_sum_exp(&own[k])).exp())
                            .sum()
                    })
                    .collect();
                crate::eval::bayes::argmax(&score)
            })
            .collect()
    }

    /// The share of the items of `scenes` that [`FieldData::optimal`] classifies right.
    pub fn optimal_accuracy(&self, scenes: &[usize]) -> f64 {
        self.accuracy_of(scenes, true)
    }

    /// The share of the items of `scenes` that [`FieldData::optimal_alone`] classifies right.
    pub fn optimal_alone_accuracy(&self, scenes: &[usize]) -> f64 {
        self.accuracy_of(scenes, false)
    }

    fn accuracy_of(&self, scenes: &[usize], context: bool) -> f64 {
        let (mut right, mut total) = (0usize, 0usize);
        for &s in scenes {
            let best = self.optimal_given(s, context);
            for (it, best) in self.scenes[s].items.iter().zip(best) {
                right += (it.class == best) as usize;
                total += 1;
            }
        }
        right as f64 / total.max(1) as f64
    }
}

fn log_sum_exp(v: &[f64]) -> f64 {
    let m = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if m == f64::NEG_INFINITY {
        return m;
    }
    m + v.iter().map(|x| (x - m).exp()).sum::<f64>().ln()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The most probable class of each item by brute force: every joint assignment of the
    /// scene's classes (or the item's own class alone), the hidden kind summed out.
    fn brute_force(data: &FieldData, s: usize, alone: bool) -> Vec<usize> {
        let items = &data.scenes[s].items;
        let lik: Vec<Vec<f64>> = items
            .iter()
            .map(|it| data.evidence_log_likelihood(it))
            .collect();
        let (n, classes, kinds) = (items.len(), data.spec.classes, data.spec.scene_kinds);
        let mut marginal = vec![vec![0.0; classes]; n];
        if alone {
            for (i, l) in lik.iter().enumerate() {
                for o in 0..classes {
                    let prior: f64 = (0..kinds).map(|k| data.class_given_kind[k][o]).sum();
                    marginal[i][o] = l[o].exp() * prior;
                }
            }
        } else {
            let mut joint = vec![0usize; n];
            loop {
                let p: f64 = (0..kinds)
                    .map(|k| {
                        (0..n)
                            .map(|i| data.class_given_kind[k][joint[i]] * lik[i][joint[i]].exp())
                            .product::<f64>()
                    })
                    .sum();
                for i in 0..n {
                    marginal[i][joint[i]] += p;
                }
                // The next assignment, as an odometer.
                let Some(i) = (0..n).find(|&i| joint[i] + 1 < classes) else {
                    break;
                };
                joint[i] += 1;
                joint[..i].iter_mut().for_each(|o| *o = 0);
            }
        }
        marginal
            .iter()
            .map(|m| crate::eval::bayes::argmax(m))
            .collect()
    }

    #[test]
    fn the_optima_match_brute_force_enumeration() {
        for (seed, focus) in [(1, 0.5), (2, 0.8), (3, 0.95)] {
            let data = FieldData::generate(&FieldSpec {
                scenes: 12,
                classes: 9,
                scene_kinds: 3,
                observe_scene: false,
                items: (1, 4),
                kind_focus: focus,
                seed,
                ..FieldSpec::default()
            });
            for s in 0..data.scenes.len() {
                assert_eq!(
                    data.optimal(s),
                    brute_force(&data, s, false),
                    "seed {seed}, scene {s}"
                );
                assert_eq!(
                    data.optimal_alone(s),
                    brute_force(&data, s, true),
                    "seed {seed}, scene {s}"
                );
            }
        }
    }

    #[test]
    fn the_focus_sets_what_the_hidden_context_is_worth() {
        let gap = |kind_focus: f64| {
            let data = FieldData::generate(&FieldSpec {
                scenes: 400,
                observe_scene: false,
                kind_focus,
                seed: 7,
                ..FieldSpec::default()
            });
            let all: Vec<usize> = (0..data.scenes.len()).collect();
            data.optimal_accuracy(&all) - data.optimal_alone_accuracy(&all)
        };
        let (weak, strong) = (gap(0.5), gap(0.9));
        // The scene-wide optimum never loses to the item-wise one by more than chance, and a
        // focused kind makes the other items worth several points.
        assert!(weak > -0.01, "weak context: {weak}");
        assert!(
            strong > weak + 0.04,
            "focus 0.9: {strong}, focus 0.5: {weak}"
        );
    }
}
