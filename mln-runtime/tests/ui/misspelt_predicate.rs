// A predicate name misspelt in `query`, and one misspelt in Rust.
mln_runtime::mln!(mod bad_query {
    Smokes(person)
    Cancer(person)
    1.5 Smokes(x) => Cancer(x)
}, query = [Cancr]);

mln_runtime::mln!(mod smoking {
    Smokes(person)
    Cancer(person)
    1.5 Smokes(x) => Cancer(x)
}, query = [Cancer]);

fn main() {
    let mut ev = smoking::Evidence::new();
    let anna = ev.person("Anna");
    ev.assert(smoking::Smoke(anna));
}
