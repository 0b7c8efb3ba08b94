//! Snapshot tests of the whole expansion: each fixture model is expanded, formatted with
//! prettyplease and compared line by line with `src/snapshots/*.snap` (insta). A refactoring
//! of the generator leaves every snapshot unchanged; a change of the generated code updates the
//! snapshot in the same commit (`INSTA_UPDATE=always cargo test -p mln-macros snapshots`, then
//! review the diff).

use crate::expand::expand;
use crate::source::Env;

/// The expansion of `call` as formatted Rust, with the absolute paths of tracked files made
/// relative to the crate (so that a clone elsewhere gives the same text).
fn expansion(call: &str) -> String {
    let dir = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let env = Env {
        manifest_dir: Some(dir.clone()),
        out_dir: None,
    };
    let tokens = expand(call.parse().expect("the call is tokens"), &env);
    let text = tokens.to_string();
    assert!(!text.contains("compile_error"), "{text}");
    let file: syn::File = syn::parse2(tokens).expect("the expansion parses as a file");
    prettyplease::unparse(&file).replace(&*dir.to_string_lossy(), "$CARGO_MANIFEST_DIR")
}

fn snapshot(name: &str, call: &str) {
    let text = expansion(call);
    insta::with_settings!({ prepend_module_to_snapshot => false, omit_expression => true }, {
        insta::assert_snapshot!(name, text);
    });
}

/// Single atoms only: linear neighbours, threshold tables, the smokers benchmark's model.
#[test]
fn smokers() {
    snapshot(
        "smokers",
        r#"pub mod smokers = "../../shared/data/bench/smokers/smokers.mln", query = [Smokes, Cancer]"#,
    );
}

/// `!` blocks: two block predicates with pair tables between them, and a single atom that
/// reads both.
#[test]
fn blocks() {
    snapshot(
        "blocks",
        "mod two_blocks {
            object = {Cup, Plate, Fork}
            spot = {Table, Shelf}
            object(item, object!)
            place(item, spot!)
            near(item, item)
            moved(item)
            0.7 object(x, Cup) ^ place(x, Shelf)
            -0.4 object(x, Plate) ^ place(x, Shelf)
            0.9 near(x, y) ^ place(x, Table) ^ object(y, Fork)
            0.5 near(x, y) ^ place(x, s) ^ place(y, s)
            1.2 moved(x) => place(x, Shelf)
            -0.3 moved(x)
        }, query = [object, place, moved]",
    );
}

/// Hard formulas between unknown atoms: hard clusters resampled jointly, a `-inf` formula and
/// a hard formula that folds into constant flags.
#[test]
fn hard_clusters() {
    snapshot(
        "hard_clusters",
        "mod hard {
            on(thing)
            lit(thing)
            wired(thing, thing)
            broken(thing)
            0.5 on(x)
            -0.2 lit(x)
            on(x) ^ !broken(x) => lit(x).
            wired(x, y) ^ lit(x) => lit(y).
            -inf lit(x) ^ broken(x)
            0.8 wired(x, y) ^ on(x) => on(y)
        }, query = [on, lit]",
    );
}

/// Formula families: formulas that differ only in constants and weights, compiled once over a
/// table of constants and weights, next to a block and an `EXIST`.
#[test]
fn families() {
    snapshot(
        "families",
        "mod objects {
            object = {Fork, Knife, Plate}
            shape = {Long, Flat}
            object(cluster, object!)
            shape(cluster, shape)
            isNextTo(cluster, cluster)
            seen(cluster)
            0.3 object(c, Fork)
            -0.2 object(c, Knife)
            1.5 shape(c, Long) ^ object(c, Fork)
            1.2 shape(c, Long) ^ object(c, Knife)
            2.0 shape(c, Flat) ^ object(c, Plate)
            0.8 isNextTo(c, d) ^ object(c, Plate) ^ object(d, Fork)
            0.6 isNextTo(c, d) ^ object(c, Fork) ^ object(d, Knife)
            1.0 isNextTo(c, d) ^ object(c, o) ^ object(d, o)
            0.7 seen(c) => EXIST d (isNextTo(c, d) ^ seen(d))
            0.4 seen(c) ^ object(c, Knife)
            -0.3 seen(c) ^ object(c, Fork)
        }, query = [object, seen]",
    );
}

/// Every path of the update at once (the `mixed` model of the equivalence tests): linear
/// neighbours, pair tables, log-odds groups of block atoms, generic groundings and a hard
/// formula over three predicates.
#[test]
fn mixed() {
    snapshot(
        "mixed",
        "mod mixed {
            kind = {A, B, C}
            label(item, kind!)
            flag(item)
            hot(item)
            near(item, item)
            0.4 flag(x)
            -0.3 hot(x)
            0.9 near(x, y) ^ flag(x) => flag(y)
            0.7 near(x, y) ^ flag(x) ^ flag(y) => hot(x)
            1.1 label(x, A) => flag(x)
            0.6 flag(x) ^ label(x, B)
            -0.4 flag(x) ^ label(x, C)
            0.8 near(x, y) ^ label(x, A) ^ label(y, A)
            0.5 near(x, y) ^ label(x, B) ^ label(y, C)
            -0.6 near(x, y) ^ label(x, C) ^ label(y, C)
            -0.5 label(x, B) ^ hot(x)
            0.6 (EXIST y (near(x, y) ^ hot(y))) => flag(x)
            flag(x) ^ hot(x) => !label(x, C).
        }, query = [label, flag, hot]",
    );
}
