//! The macro's own arguments: `[pub] mod name = "file.mln" | = out_dir "file.mln" | { .. }`,
//! then `, query = [Pred, ..]`.

use proc_macro2::{Span, TokenStream};
use syn::ext::IdentExt;
use syn::parse::{Parse, ParseStream};
use syn::{Ident, LitStr, Token, Visibility, braced, bracketed};

/// Where the model's text comes from.
pub enum Source {
    /// A path relative to `CARGO_MANIFEST_DIR`.
    File(LitStr),
    /// A path relative to `OUT_DIR` (written by a build script).
    OutDir(LitStr),
    /// The model written inside the macro call.
    Inline(TokenStream, Span),
}

/// The parsed macro call.
pub struct MacroInput {
    /// Outer attributes of the module (doc comments, `#[allow(..)]`), put on it as written.
    pub attrs: Vec<syn::Attribute>,
    pub vis: Visibility,
    pub name: Ident,
    pub source: Source,
    /// `query = [..]`: the open-world predicates, as written.
    pub query: Vec<Ident>,
}

impl Parse for MacroInput {
    fn parse(input: ParseStream) -> syn::Result<Self> {
        let attrs = input.call(syn::Attribute::parse_outer)?;
        let vis: Visibility = input.parse()?;
        input.parse::<Token![mod]>()?;
        let name: Ident = input.parse()?;
        let source = if input.peek(Token![=]) {
            input.parse::<Token![=]>()?;
            if input.peek(LitStr) {
                Source::File(input.parse()?)
            } else {
                let kw: Ident = input.parse()?;
                if kw != "out_dir" {
                    return Err(syn::Error::new(
                        kw.span(),
                        "expected a path string, or `out_dir \"file.mln\"`",
                    ));
                }
                Source::OutDir(input.parse()?)
            }
        } else if input.peek(syn::token::Brace) {
            let content;
            let brace = braced!(content in input);
            Source::Inline(content.parse()?, brace.span.join())
        } else {
            return Err(input
                .error("expected `= \"file.mln\"`, `= out_dir \"file.mln\"` or `{ model text }`"));
        };
        let mut query = Vec::new();
        let mut seen_query = false;
        while input.peek(Token![,]) {
            input.parse::<Token![,]>()?;
            if input.is_empty() {
                break;
            }
            let key: Ident = input.parse()?;
            if key != "query" {
                return Err(syn::Error::new(
                    key.span(),
                    format!("unknown option `{key}`; expected `query = [Pred, ..]`"),
                ));
            }
            if seen_query {
                return Err(syn::Error::new(key.span(), "`query` is given twice"));
            }
            seen_query = true;
            input.parse::<Token![=]>()?;
            let content;
            bracketed!(content in input);
            let list = content.parse_terminated(Ident::parse_any, Token![,])?;
            query.extend(list);
        }
        if !input.is_empty() {
            return Err(input.error("unexpected tokens after the macro's arguments"));
        }
        Ok(MacroInput {
            attrs,
            vis,
            name,
            source,
            query,
        })
    }
}
