//! Naming rules: model names to Rust names, and the collisions that are errors.

use std::collections::HashMap;

/// `smokes` -> `Smokes`, `has_cylinder` -> `HasCylinder`, `objType_pl` -> `ObjTypePl`,
/// `"Hello world"` -> `HelloWorld`. Characters other than letters and digits separate words.
pub fn camel(name: &str) -> String {
    let mut out = String::new();
    let mut upper = true;
    for ch in name.chars() {
        if ch.is_alphanumeric() {
            if upper {
                out.extend(ch.to_uppercase());
            } else {
                out.push(ch);
            }
            upper = false;
        } else {
            upper = true;
        }
    }
    out
}

/// `HasCylinder` -> `has_cylinder`, `isLeftTo` -> `is_left_to`, `Friends` -> `friends`.
pub fn snake(name: &str) -> String {
    let mut out = String::new();
    let chars: Vec<char> = name.chars().collect();
    for (i, &ch) in chars.iter().enumerate() {
        if ch.is_uppercase() {
            let prev_lower =
                i > 0 && (chars[i - 1].is_lowercase() || chars[i - 1].is_ascii_digit());
            let next_lower = chars.get(i + 1).is_some_and(|c| c.is_lowercase());
            let prev_upper = i > 0 && chars[i - 1].is_uppercase();
            if !out.is_empty() && !out.ends_with('_') && (prev_lower || (prev_upper && next_lower))
            {
                out.push('_');
            }
            out.extend(ch.to_lowercase());
        } else if ch.is_alphanumeric() {
            out.push(ch);
        } else if !out.is_empty() && !out.ends_with('_') {
            out.push('_');
        }
    }
    while out.ends_with('_') {
        out.pop();
    }
    out
}

/// An enum variant for a constant: CamelCase, prefixed with `C` when it would not start with a
/// letter (`0` -> `C0`).
pub fn variant(constant: &str) -> String {
    let c = camel(constant);
    if c.chars().next().is_some_and(|ch| ch.is_alphabetic()) {
        c
    } else {
        format!("C{c}")
    }
}

/// Rust keywords (strict and reserved, all editions) and names that cannot be plain
/// identifiers.
pub fn is_keyword(s: &str) -> bool {
    matches!(
        s,
        "as" | "break"
            | "const"
            | "continue"
            | "crate"
            | "else"
            | "enum"
            | "extern"
            | "false"
            | "fn"
            | "for"
            | "if"
            | "impl"
            | "in"
            | "let"
            | "loop"
            | "match"
            | "mod"
            | "move"
            | "mut"
            | "pub"
            | "ref"
            | "return"
            | "self"
            | "Self"
            | "static"
            | "struct"
            | "super"
            | "trait"
            | "true"
            | "type"
            | "unsafe"
            | "use"
            | "where"
            | "while"
            | "async"
            | "await"
            | "dyn"
            | "abstract"
            | "become"
            | "box"
            | "do"
            | "final"
            | "macro"
            | "override"
            | "priv"
            | "typeof"
            | "unsized"
            | "virtual"
            | "yield"
            | "try"
            | "gen"
            | "_"
    )
}

/// Checks that a set of generated names is free of clashes: `claim(rust, what)` records that
/// `what` (e.g. "predicate `object`") wants the Rust name `rust` in one namespace.
#[derive(Default)]
pub struct Namespace {
    taken: HashMap<String, String>,
    pub errors: Vec<String>,
}

impl Namespace {
    /// A namespace with names the generated code itself uses.
    pub fn with_reserved(reserved: &[(&str, &str)]) -> Self {
        let mut ns = Namespace::default();
        for (name, what) in reserved {
            ns.taken.insert(name.to_string(), what.to_string());
        }
        ns
    }

    /// Claims `rust` for `what`; records an error naming both on a clash or a keyword.
    pub fn claim(&mut self, rust: &str, what: &str) {
        if rust.is_empty() || rust.chars().next().is_some_and(|c| c.is_ascii_digit()) {
            self.errors
                .push(format!("{what} has no usable Rust name (`{rust}`)"));
            return;
        }
        if is_keyword(rust) {
            self.errors.push(format!(
                "{what} would be named `{rust}`, which is a Rust keyword; rename it in the model"
            ));
            return;
        }
        if let Some(other) = self.taken.get(rust) {
            self.errors.push(format!(
                "{what} and {other} would both be named `{rust}` in the generated code; rename one of them in the model"
            ));
            return;
        }
        self.taken.insert(rust.to_string(), what.to_string());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cases() {
        assert_eq!(camel("hasCylinder"), "HasCylinder");
        assert_eq!(camel("objType_pl"), "ObjTypePl");
        assert_eq!(camel("Friends"), "Friends");
        assert_eq!(snake("Friends"), "friends");
        assert_eq!(snake("isLeftTo"), "is_left_to");
        assert_eq!(snake("HasCylinder"), "has_cylinder");
        assert_eq!(snake("usesAnyForIn"), "uses_any_for_in");
        assert_eq!(snake("objType_pl"), "obj_type_pl");
        assert_eq!(variant("0"), "C0");
        assert_eq!(variant("EarlyMorning"), "EarlyMorning");
    }

    #[test]
    fn clashes() {
        let mut ns = Namespace::with_reserved(&[("Model", "the generated `Model` type")]);
        ns.claim("Person", "domain `person`");
        ns.claim("Person", "predicate `Person`");
        ns.claim("Model", "domain `model`");
        ns.claim("Self", "domain `self`");
        assert_eq!(ns.errors.len(), 3, "{:?}", ns.errors);
        assert!(ns.errors[0].contains("domain `person`") && ns.errors[0].contains("predicate"));
    }
}
