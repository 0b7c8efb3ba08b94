// A constant that the model's domain does not have is not a variant.
mln_runtime::mln!(mod objects {
    object = {Fork, Knife}
    object(cluster, object!)
    0.5 object(c, Fork)
}, query = [object]);

fn main() {
    let mut ev = objects::Evidence::new();
    let c = ev.cluster("c1");
    ev.assert(objects::ObjectAtom(c, objects::Object::Spoon));
}
