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
    let vis = &parsed.vis;
    let name = &parsed.name;
    match body(&parsed, env) {
        Ok(body) => quote! { #vis mod #name { #body } },
        // The module still exists, so that uses of it report only this error's consequences.
        Err(e) => {
            let e = e.to_compile_error();
            quote! { #vis mod #name { #e } }
        }
    }
}

fn body(parsed: &MacroInput, env: &Env) -> Result<TokenStream, syn::Error> {
    let loaded = source::load(&parsed.source, env)?;
    let model = &loaded.model;
    let at = match &parsed.source {
        Source::File(l) | Source::OutDir(l) => l.span(),
        Source::Inline(_, s) => *s,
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
            r#"pub mod smoking = "../../../shared/data/bench/smokers/smokers.mln", query = [Smokes, Cancer]"#,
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
