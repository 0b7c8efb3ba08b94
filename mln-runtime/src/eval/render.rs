//! A [`Report`] as Markdown tables (for people) and as JSON (for machines). Both depend only
//! on the report, so the same seed gives the same bytes.

use super::metrics::{Confusion, mean_std};
use super::run::{NAIVE_BAYES, Report, SystemResult};
use super::split::Split;
use std::fmt::Write;

fn pm(v: Option<(f64, f64)>) -> String {
    match v {
        Some((m, s)) => format!("{m:.3} ± {s:.3}"),
        None => "-".to_string(),
    }
}

fn split_text(r: &Report) -> String {
    match r.split {
        Split::KFold(k) => format!("{k}-fold cross validation"),
        Split::MonteCarlo {
            runs,
            train_fraction,
        } => {
            format!("Monte Carlo cross validation, {runs} runs, training fraction {train_fraction}")
        }
    }
}

/// The summary row values of a system: accuracy and macro precision, recall, F1 over folds.
fn summary(s: &SystemResult) -> [Option<(f64, f64)>; 4] {
    let macros: Vec<_> = s.folds.iter().map(Confusion::macro_scores).collect();
    [
        mean_std(s.folds.iter().map(Confusion::accuracy)),
        mean_std(macros.iter().map(|m| m.0)),
        mean_std(macros.iter().map(|m| m.1)),
        mean_std(macros.iter().map(|m| m.2)),
    ]
}

/// The report as Markdown.
pub fn markdown(r: &Report) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "# Evaluation of `{}`: {} scenes, {}, seed {}\n",
        r.query,
        r.scenes.len(),
        split_text(r),
        r.seed
    );
    if !r.without.is_empty() {
        let _ = writeln!(
            o,
            "Without: {} (dropped from evidence and model).\n",
            r.without.join(", ")
        );
    }
    let _ = writeln!(
        o,
        "Mean ± standard deviation over the folds; macro averages over the classes present in a fold.\n"
    );
    let _ = writeln!(
        o,
        "| system | accuracy | precision | recall | F1 |\n|---|---|---|---|---|"
    );
    for s in &r.systems {
        let v = summary(s);
        let _ = writeln!(
            o,
            "| {} | {} | {} | {} | {} |",
            s.name,
            pm(v[0]),
            pm(v[1]),
            pm(v[2]),
            pm(v[3])
        );
    }
    for s in &r.systems {
        per_class(&mut o, s);
        confusion(&mut o, s);
    }
    if !r.curve.is_empty() {
        let _ = write!(
            o,
            "\n## Learning curve (accuracy)\n\n| training fraction | training scenes |"
        );
        for s in &r.systems {
            let _ = write!(o, " {} |", s.name);
        }
        let _ = write!(o, "\n|---|---|{}\n", "---|".repeat(r.systems.len()));
        for p in &r.curve {
            let scenes =
                p.train_scenes.iter().sum::<usize>() as f64 / p.train_scenes.len().max(1) as f64;
            let _ = write!(o, "| {:.2} | {scenes:.1} |", p.fraction);
            for acc in &p.accuracy {
                let _ = write!(o, " {} |", pm(mean_std(acc.iter().copied())));
            }
            o.push('\n');
        }
    }
    learned(&mut o, r);
    let mlns = r.systems.iter().filter(|s| s.name != NAIVE_BAYES).count();
    let _ = writeln!(
        o,
        "\n{} of the {} held-out scene inferences were Gibbs-sampled (the others exact).",
        r.sampled_scenes,
        r.folds.iter().map(|f| f.test.len()).sum::<usize>() * mlns
    );
    let _ = writeln!(o, "\n## Split (test scenes per fold)\n");
    for (k, f) in r.folds.iter().enumerate() {
        let names: Vec<&str> = f.test.iter().map(|&i| r.scenes[i].as_str()).collect();
        let _ = writeln!(
            o,
            "- fold {}: {} train, {} test: {}",
            k + 1,
            f.train.len(),
            f.test.len(),
            names.join(" ")
        );
    }
    o
}

/// The clauses the structure learner kept on each fold.
fn learned(o: &mut String, r: &Report) {
    if r.learned.is_empty() {
        return;
    }
    let _ = writeln!(
        o,
        "\n## Learned structure per fold (clauses in the order they were accepted)\n"
    );
    for (k, l) in r.learned.iter().enumerate() {
        let _ = writeln!(
            o,
            "- fold {}: {} clause(s), {} weighted formula(s){}",
            k + 1,
            l.clauses.len(),
            l.formulas,
            if l.timed_out {
                " (time limit reached)"
            } else {
                ""
            }
        );
        for c in &l.clauses {
            let _ = writeln!(o, "  - `{c}`");
        }
    }
}

fn per_class(o: &mut String, s: &SystemResult) {
    let total = s.total();
    let _ = write!(
        o,
        "\n## {}: per class\n\n| class | items | precision | recall | F1 |\n|---|---|---|---|---|\n",
        s.name
    );
    for c in total.used() {
        let scores: Vec<_> = s.folds.iter().map(|f| f.scores(c)).collect();
        let _ = writeln!(
            o,
            "| {} | {} | {} | {} | {} |",
            total.classes[c],
            total.scores(c).support,
            pm(mean_std(scores.iter().map(|x| x.precision))),
            pm(mean_std(scores.iter().map(|x| x.recall))),
            pm(mean_std(scores.iter().map(|x| x.f1)))
        );
    }
}

fn confusion(o: &mut String, s: &SystemResult) {
    let t = s.total();
    let used = t.used();
    let _ = write!(
        o,
        "\n## {}: confusion matrix (all folds; rows truth, columns predicted)\n\n| |",
        s.name
    );
    for &c in &used {
        let _ = write!(o, " {} |", t.classes[c]);
    }
    let _ = write!(o, "\n|---|{}\n", "---|".repeat(used.len()));
    for &r in &used {
        let _ = write!(o, "| **{}** |", t.classes[r]);
        for &c in &used {
            let _ = write!(o, " {} |", t.counts[r][c]);
        }
        o.push('\n');
    }
}

fn json_str(s: &str) -> String {
    let mut o = String::from("\"");
    for ch in s.chars() {
        match ch {
            '"' => o.push_str("\\\""),
            '\\' => o.push_str("\\\\"),
            c if (c as u32) < 0x20 => {
                let _ = write!(o, "\\u{:04x}", c as u32);
            }
            c => o.push(c),
        }
    }
    o.push('"');
    o
}

fn json_num(v: Option<f64>) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x}"),
        _ => "null".to_string(),
    }
}

fn json_list<T>(items: impl IntoIterator<Item = T>, f: impl Fn(T) -> String) -> String {
    let v: Vec<String> = items.into_iter().map(f).collect();
    format!("[{}]", v.join(","))
}

/// The report as one JSON object (numbers unrounded; `null` for undefined ratios).
pub fn json(r: &Report) -> String {
    let split = match r.split {
        Split::KFold(k) => format!("{{\"kind\":\"k-fold\",\"folds\":{k}}}"),
        Split::MonteCarlo {
            runs,
            train_fraction,
        } => format!(
            "{{\"kind\":\"monte-carlo\",\"runs\":{runs},\"train_fraction\":{train_fraction}}}"
        ),
    };
    let systems = json_list(&r.systems, |s| {
        let t = s.total();
        let v = summary(s);
        let ms = |x: Option<(f64, f64)>| {
            format!(
                "{{\"mean\":{},\"std\":{}}}",
                json_num(x.map(|p| p.0)),
                json_num(x.map(|p| p.1))
            )
        };
        let classes = json_list(t.used(), |c| {
            let sc: Vec<_> = s.folds.iter().map(|f| f.scores(c)).collect();
            format!(
                "{{\"class\":{},\"support\":{},\"precision\":{},\"recall\":{},\"f1\":{}}}",
                json_str(&t.classes[c]),
                t.scores(c).support,
                ms(mean_std(sc.iter().map(|x| x.precision))),
                ms(mean_std(sc.iter().map(|x| x.recall))),
                ms(mean_std(sc.iter().map(|x| x.f1)))
            )
        });
        format!(
            "{{\"name\":{},\"accuracy\":{},\"precision\":{},\"recall\":{},\"f1\":{},\"fold_accuracy\":{},\"classes\":{},\"confusion\":{{\"classes\":{},\"counts\":{}}}}}",
            json_str(&s.name),
            ms(v[0]),
            ms(v[1]),
            ms(v[2]),
            ms(v[3]),
            json_list(&s.folds, |f| json_num(f.accuracy())),
            classes,
            json_list(&t.classes, |c| json_str(c)),
            json_list(&t.counts, |row| json_list(row, |x| x.to_string()))
        )
    });
    let curve = json_list(&r.curve, |p| {
        format!(
            "{{\"fraction\":{},\"train_scenes\":{},\"accuracy\":{}}}",
            p.fraction,
            json_list(&p.train_scenes, |x| x.to_string()),
            json_list(&p.accuracy, |a| json_list(a, |x| json_num(*x)))
        )
    });
    let folds = json_list(&r.folds, |f| {
        format!(
            "{{\"test\":{}}}",
            json_list(&f.test, |&i| json_str(&r.scenes[i]))
        )
    });
    let learned = json_list(&r.learned, |l| {
        format!(
            "{{\"clauses\":{},\"formulas\":{},\"timed_out\":{}}}",
            json_list(&l.clauses, |c| json_str(c)),
            l.formulas,
            l.timed_out
        )
    });
    format!(
        "{{\"query\":{},\"seed\":{},\"split\":{split},\"without\":{},\"scenes\":{},\"folds\":{folds},\"systems\":{systems},\"curve\":{curve},\"learned\":{learned},\"sampled_scenes\":{}}}\n",
        json_str(&r.query),
        r.seed,
        json_list(&r.without, |w| json_str(w)),
        r.scenes.len(),
        r.sampled_scenes
    )
}
