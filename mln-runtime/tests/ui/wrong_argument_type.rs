// An atom built with an argument of the wrong domain does not compile.
mln_runtime::mln!(mod objects {
    object = {Fork, Knife}
    shape = {Long, Flat}
    object(cluster, object!)
    shape(cluster, shape)
    1.2 shape(c, Long) ^ object(c, Fork)
}, query = [object]);

fn main() {
    let mut ev = objects::Evidence::new();
    let c = ev.cluster("c1");
    ev.assert(objects::ShapeAtom(c, objects::Object::Fork));
}
