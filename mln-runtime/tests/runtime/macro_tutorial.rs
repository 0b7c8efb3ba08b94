//! The tutorial of `mln!` (the documentation of `mln_runtime::mln`, also run there as a
//! doctest), run as a test.

mln_runtime::mln!(pub mod smoking {
    Friends(person, person)
    Smokes(person)
    Cancer(person)
    0.65 Smokes(x) => Cancer(x)
    1.52 Friends(x, y) => (Smokes(x) <=> Smokes(y))
}, query = [Smokes, Cancer]);

#[test]
fn tutorial() {
    let mut ev = smoking::Evidence::new();
    let anna = ev.person("Anna"); // `person` is an open domain: constants come with evidence
    let bob = ev.person("Bob");
    assert_eq!(ev.person("Anna"), anna);
    ev.assert(smoking::Friends(anna, bob));
    ev.assert(smoking::Friends(bob, anna));
    ev.assert(smoking::Smokes(anna));
    let model = smoking::Model::new();
    let cfg = mln_runtime::GibbsConfig {
        samples: 5_000,
        seed: 7,
        ..Default::default()
    };
    let m = model.gibbs(&ev, &cfg);
    assert!(m.cancer(anna) > m.cancer(bob)); // Anna smokes; Bob only has a smoking friend
    assert_eq!(m.smokes(anna), 1.0); // evidence stays evidence
    let world = model.map(&ev);
    assert!(world.smokes(bob)); // friends agree in the most probable world
}
