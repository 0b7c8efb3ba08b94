//! The whole expansion as a plain function on `proc_macro2` tokens (what unit tests call).

use crate::codegen::Gen;
use crate::input::{MacroInput, Source};
use crate::source::{self, Env};
use proc_macro2::{Span, TokenStream};
use quote::quote;

/// Expands one `mln!` call.
pub fn expand(input: TokenStream, env: &Env) -> TokenStream {
    let parsed: MacroInput = match syn::parse2(input) {
        Ok(p) => p,
        Err(e) => return e.to_compile_error(),
    };
    let attrs = &parsed.attrs;
    let vis = &parsed.vis;
    let name = &parsed.name;
    match body(&parsed, env) {
        Ok(body) => quote! { #(#attrs)* #vis mod #name { #body } },
        // The module still exists, so that uses of it report only this error's consequences.
        Err(e) => {
            let e = e.to_compile_error();
            quote! { #(#attrs)* #vis mod #name { #e } }
        }
    }
}

fn body(parsed: &MacroInput, env: &Env) -> Result<TokenStream, syn::Error> {
    let loaded = source::load(&parsed.source, env)?;
    let at = match &parsed.source {
        Source::File(l) | Source::OutDir(l) => l.span(),
        Source::Inline(_, s) => *s,
    };
    // `+x` formulas become one formula per constant, each with its own weight. The constants
    // must be known at compile time: the domain has to be an enum (constants in the model).
    let expanded;
    let model = if loaded
        .model
        .formulas
        .iter()
        .any(|f| f.has_per_constant_variables())
    {
        for f in &loaded.model.formulas {
            for v in f.variables.iter().filter(|v| v.per_constant) {
                if loaded.model.domain(v.domain).is_empty() {
                    return Err(syn::Error::new(
                        at,
                        format!(
                            "`+{}` ranges over domain `{}`, which has no constants in the model:                              mln! expands `+` variables at compile time, so declare the domain's                              constants (`{} = {{..}}`)",
                            v.name,
                            loaded.model.domain(v.domain).name(),
                            loaded.model.domain(v.domain).name()
                        ),
                    ));
                }
            }
        }
        expanded = mln_syntax::expand_per_constant(&loaded.model, loaded.model.domains())
            .map_err(|e| syn::Error::new(at, e.to_string()))?;
        &expanded
    } else {
        &loaded.model
    };
    let mut query = Vec::new();
    let mut errors: Option<syn::Error> = None;
    for q in &parsed.query {
        let s = q.to_string();
        let s = s.strip_prefix("r#").unwrap_or(&s).to_string();
        if model.predicate_id(&s).is_none() {
            let known: Vec<&str> = model.predicates().iter().map(|p| p.name.as_str()).collect();
            push(
                &mut errors,
                syn::Error::new(
                    q.span(),
                    format!(
                        "`{s}` in `query` is not a predicate of the model (it declares: {})",
                        known.join(", ")
                    ),
                ),
            );
        }
        query.push(s);
    }
    let generator = match Gen::new(model, &query) {
        Ok(g) => Some(g),
        Err(list) => {
            for m in list {
                push(&mut errors, syn::Error::new(at, m));
            }
            None
        }
    };
    if let Some(e) = errors {
        return Err(e);
    }
    let generator = generator.expect("no errors");
    Ok(generator.module(&loaded.text, &loaded.tracked))
}

fn push(acc: &mut Option<syn::Error>, e: syn::Error) {
    match acc {
        Some(a) => a.combine(e),
        None => *acc = Some(e),
    }
}

/// Expands with the process environment (the proc-macro entry point).
pub fn expand_here(input: TokenStream) -> TokenStream {
    expand(input, &Env::from_process())
}

#[allow(dead_code)]
fn _span() -> Span {
    Span::call_site()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env() -> Env {
        Env {
            manifest_dir: Some(std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))),
            out_dir: None,
        }
    }

    fn expand_str(s: &str) -> String {
        expand(s.parse().unwrap(), &env()).to_string()
    }

    #[test]
    fn smokers_expands() {
        let out = expand_str(
            r#"pub mod smoking = "../../shared/data/bench/smokers/smokers.mln", query = [Smokes, Cancer]"#,
        );
        assert!(!out.contains("compile_error"), "{out}");
        assert!(out.contains("pub struct Friends"));
        if let Ok(p) = std::env::var("MLN_DUMP") {
            std::fs::write(p, &out).unwrap();
        }
    }

    #[test]
    fn unknown_query_is_an_error() {
        let out = expand_str("mod m { P(a)\n 1 P(x) }, query = [Q]");
        assert!(out.contains("compile_error"), "{out}");
        assert!(out.contains("not a predicate of the model"), "{out}");
    }

    #[test]
    fn syntax_error_names_line_and_column() {
        let out = expand_str("mod m { P(a)\n 1 P(x) => }, query = [P]");
        assert!(out.contains("compile_error"), "{out}");
        assert!(out.contains(":2:"), "{out}");
    }

    #[test]
    fn per_constant_formulas_are_expanded() {
        let out = expand_str(
            "mod m { shape = {Long, Flat}\n object = {Fork, Knife}\n shape(cluster, shape)\n object(cluster, object!)\n 1.5 shape(c, +s) ^ object(c, +o)\n }, query = [object]",
        );
        assert!(!out.contains("compile_error"), "{out}");
        // 2 x 2 formulas of one shape: a family of four members.
        assert!(
            out.contains("static __K0 : [[u32 ; 2usize] ; 4usize]"),
            "{out}"
        );
        let open = expand_str("mod m { P(thing)\n 1 P(+x)\n }, query = [P]");
        assert!(open.contains("has no constants in the model"), "{open}");
    }

    #[test]
    fn clash_names_both() {
        let out = expand_str(
            "mod m { object(cluster, object!)\n Object(cluster)\n 1 Object(c)\n }, query = [object]",
        );
        assert!(out.contains("compile_error"), "{out}");
        assert!(
            out.contains("ObjectAtom") || out.contains("both be named"),
            "{out}"
        );
    }
}

/// The large-model requirement: `meals_any_for.mln` expands, and the generated code grows
/// linearly in the number of formulas (code per formula shape; constants and weights in tables).
#[cfg(test)]
mod large {
    use super::*;

    const MEALS: &str = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../shared/data/mln-examples/meals/mlns/meals_any_for.mln"
    );

    /// (formulas, functions, bytes of code outside the tables and the embedded model text,
    /// bytes of tables, seconds).
    fn expand_prefix(
        text: &str,
        formulas: usize,
        dir: &std::path::Path,
    ) -> (usize, usize, usize, usize, f64) {
        // Declarations first, then the first `formulas` formula lines.
        let mut out = String::new();
        let mut n = 0;
        for line in text.lines() {
            let t = line.trim();
            let is_formula = !t.is_empty()
                && !t.starts_with("//")
                && (t.ends_with('.')
                    || t.starts_with("logx")
                    || t.starts_with(|c: char| c.is_ascii_digit() || c == '-'));
            if is_formula {
                if n == formulas {
                    continue;
                }
                n += 1;
            }
            out.push_str(line);
            out.push('\n');
        }
        let name = format!("meals_{formulas}.mln");
        std::fs::write(dir.join(&name), out).unwrap();
        let env = Env {
            manifest_dir: None,
            out_dir: Some(dir.to_path_buf()),
        };
        let call = format!(
            "mod meals = out_dir \"{name}\", query = [usesAnyForIn, consumesAnyIn, usesAnyIn, sitsAtIn, day, timeT]"
        );
        let t = std::time::Instant::now();
        let code = expand(call.parse().unwrap(), &env).to_string();
        let secs = t.elapsed().as_secs_f64();
        assert!(
            !code.contains("compile_error"),
            "{}",
            &code[..code.len().min(3000)]
        );
        let fns = code.matches(" fn ").count();
        // A table is `static __K3 : [[u32 ; 3usize] ; 2106usize] = [[..] , ..] ;`.
        let tables: usize = code
            .split("static ")
            .skip(1)
            .map(|s| {
                let start = s.find("= [").unwrap_or(0);
                start + s[start..].find("] ;").unwrap_or(0)
            })
            .sum();
        // `SOURCE`, the model text as a string literal, grows with the file, like the tables.
        let source = code
            .find("pub const SOURCE")
            .and_then(|i| code[i..].find("\" ;"))
            .unwrap_or(0);
        (n, fns, code.len() - tables - source, tables, secs)
    }

    #[test]
    fn out_dir_models_are_read_from_out_dir_and_tracked() {
        // What a build script that (re)learns a model does: write it into OUT_DIR, then
        // `mln!(mod m = out_dir "x.mln", ..)` in the crate.
        let dir = std::env::temp_dir().join(format!("mln-macros-outdir-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("table.mln");
        std::fs::write(
            &file,
            "object = {Fork, Knife}\nobject(cluster, object!)\nhasLong(cluster)\n\
             1.2 hasLong(c) ^ object(c, Knife)\n",
        )
        .unwrap();
        let with = Env {
            manifest_dir: Some(std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))),
            out_dir: Some(dir.clone()),
        };
        let call = r#"mod table = out_dir "table.mln", query = [object]"#;
        let out = expand(call.parse().unwrap(), &with).to_string();
        assert!(!out.contains("compile_error"), "{out}");
        assert!(out.contains("pub enum Object"));
        // The file itself is tracked, so a build script rewriting it rebuilds the crate.
        let tracked = format!("include_bytes ! ({:?})", file.to_string_lossy());
        assert!(out.contains(&tracked), "{tracked} not in the expansion");
        // An error in the written model names it as `$OUT_DIR/...`, with line and column.
        std::fs::write(&file, "object(cluster, object!)\n1.2 object(c, Knife) ^\n").unwrap();
        let out = expand(call.parse().unwrap(), &with).to_string();
        assert!(
            out.contains("compile_error") && out.contains("$OUT_DIR/table.mln:2:"),
            "{out}"
        );
        // Without a build script there is no OUT_DIR: the error says so.
        let without = Env {
            out_dir: None,
            ..with
        };
        let out = expand(call.parse().unwrap(), &without).to_string();
        assert!(
            out.contains("compile_error") && out.contains("OUT_DIR"),
            "{out}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn meals_expands_and_grows_linearly() {
        let text = std::fs::read_to_string(MEALS).unwrap();
        let dir = std::env::temp_dir().join(format!("mln-macros-large-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut rows = Vec::new();
        for n in [2_500, 5_000, 10_000, usize::MAX] {
            rows.push(expand_prefix(&text, n, &dir));
        }
        for (n, fns, code, tables, secs) in &rows {
            eprintln!(
                "meals prefix: {n:>6} formulas -> {fns:>5} fns, {code:>8} B code (no tables, no SOURCE), {tables:>8} B tables ({:.1} B/formula), expansion {secs:.2} s",
                *tables as f64 / *n as f64
            );
        }
        let full = rows.last().unwrap();
        assert!(full.0 > 19_000, "{full:?}");
        // Tables per formula stay flat; code does not grow with the formula count past the
        // point where every shape has appeared.
        let per = |r: &(usize, usize, usize, usize, f64)| r.3 as f64 / r.0 as f64;
        assert!(per(full) < 2.0 * per(&rows[1]) && per(&rows[1]) < 2.0 * per(full));
        assert!(
            2 * full.2 < 3 * rows[1].2,
            "code {} vs {}",
            full.2,
            rows[1].2
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}
