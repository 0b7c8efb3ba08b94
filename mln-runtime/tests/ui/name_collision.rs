// A predicate whose Rust name is a domain's, and a domain named like a keyword.
mln_runtime::mln!(mod clash {
    object = {Fork, Knife}
    object(cluster, object!)
    Object(cluster)
    Self(cluster)
    0.5 Object(c) => object(c, Fork)
}, query = [object]);

fn main() {}
