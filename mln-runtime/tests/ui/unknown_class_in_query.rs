// Asking a query result for a class the model's domain does not have: the model's kinds are
// an enum, so `Spork` is not a value to ask about (as for `models::table::Kind`).
mln_runtime::mln!(mod table {
    kind = {Plate, Fork, Knife}
    hasPlane(item)
    isLeftTo(item, item)
    object(item, kind!)
    1.2 hasPlane(c) ^ object(c, Plate)
    0.8 isLeftTo(c, d) ^ hasPlane(d) ^ object(c, Fork)
}, query = [object]);

fn main() {
    let mut ev = table::Evidence::new();
    let fork = ev.item("item1");
    let plate = ev.item("item2");
    ev.assert(table::HasPlane(plate));
    ev.assert(table::IsLeftTo(fork, plate));
    let marginals = table::Model::new().gibbs(&ev, &mln_runtime::GibbsConfig::default());
    let p = marginals.object(fork).prob(table::Kind::Spork);
    println!("{p}");
}
