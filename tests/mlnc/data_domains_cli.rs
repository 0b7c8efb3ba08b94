//! Real MLN data sets leave their domains to the data (pracmln's object-recognition sets:
//! `shape(cluster, shape)` with no `shape = {...}`, evidence `shape(C1, box)`). The same data
//! with its domains declared by hand, in the order the data first mentions the constants, must
//! give the same bytes from `learnwts`, `learnstruct` and `eval`: only the printed domain
//! declarations may differ. Randomised over generated data sets of that shape and over which
//! domains are declared.

use crate::common::{TempDir, mlnc};
use mln_runtime::Rng;
use mln_runtime::learn::field_data::{FieldData, FieldSpec};

/// Every domain of the generated sets that a user might list (the item domain `cluster` is
/// each scene's own and stays undeclared).
const DOMAINS: [&str; 7] = [
    "shape", "color", "size", "text", "linemod", "scene", "object",
];

/// The printed model without its domain declarations (the one part that may differ).
fn without_domains(mln: &str) -> String {
    mln.lines()
        .filter(|l| !l.contains(" = {") && *l != "// domain declarations")
        .collect::<Vec<_>>()
        .join("\n")
        .trim()
        .to_string()
}

fn run_ok(args: &[&str]) -> String {
    let r = mlnc(args);
    assert!(r.ok(), "mlnc {args:?}\n{r}");
    r.stdout
}

#[test]
fn declared_and_data_domains_give_the_same_bytes() {
    let mut rng = Rng::new(25);
    for case in 0..4 {
        let spec = FieldSpec {
            scenes: 9 + rng.below(6) as usize,
            classes: 3 + rng.below(4) as usize,
            scene_kinds: 1 + rng.below(3) as usize,
            observe_scene: rng.chance(0.5),
            noise_texts: rng.below(12) as usize,
            items: (1 + rng.below(2) as usize, 3 + rng.below(3) as usize),
            kind_focus: 0.3 + 0.6 * rng.next_f64(),
            seed: rng.next_u64(),
        };
        let declared: Vec<&str> = DOMAINS
            .iter()
            .copied()
            .filter(|_| rng.chance(0.6))
            .collect();
        let data = FieldData::generate(&spec);
        let dir = TempDir::new(&format!("data-domains-{case}"));
        let db = dir.write("scenes.db", data.databases());
        let db = db.to_str().unwrap();
        let templates = "0 shape(c, +s) ^ object(c, +o)\n0 color(c, +k) ^ object(c, +o)\n";
        let mut outputs: Vec<Vec<String>> = Vec::new();
        for (name, decls) in [
            ("open", data.declarations(&[])),
            ("declared", data.declarations(&declared)),
        ] {
            let decls_path = dir.write(&format!("{name}.mln"), &decls);
            let with_formulas = dir.write(&format!("{name}-f.mln"), format!("{decls}{templates}"));
            let (d, f) = (
                decls_path.to_str().unwrap(),
                with_formulas.to_str().unwrap(),
            );
            let lw = dir.path(&format!("{name}-lw.mln"));
            let ls = dir.path(&format!("{name}-ls.mln"));
            let (lw, ls) = (lw.to_str().unwrap(), ls.to_str().unwrap());
            run_ok(&[
                "learnwts", "-d", "-i", f, "-t", db, "--ne", "object", "-o", lw,
            ]);
            run_ok(&["learnstruct", "-i", d, "-t", db, "--ne", "object", "-o", ls]);
            let eval = run_ok(&[
                "eval",
                "-i",
                d,
                "-t",
                db,
                "-q",
                "object",
                "--folds",
                "3",
                "--learn",
                "structure",
                "--baseline",
                "naive-bayes",
            ]);
            let read = |p: &str| without_domains(&std::fs::read_to_string(p).unwrap());
            outputs.push(vec![read(lw), read(ls), eval]);
        }
        for (what, (open, declared_out)) in ["learnwts", "learnstruct", "eval"]
            .iter()
            .zip(outputs[0].iter().zip(&outputs[1]))
        {
            assert_eq!(
                open, declared_out,
                "case {case} ({spec:?}, declared {declared:?}): `{what}` differs"
            );
        }
        // Every class of the data is in the evaluation's table, though no domain lists them.
        for class in &data.classes {
            let used = data.scenes.iter().flat_map(|s| &s.items);
            if used.clone().any(|it| data.classes[it.class] == *class) {
                assert!(
                    outputs[0][2].contains(&format!("| {class} |")),
                    "case {case}: class {class} missing from\n{}",
                    outputs[0][2]
                );
            }
        }
    }
}
