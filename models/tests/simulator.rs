//! The simulator and the recorder: deterministic for a seed, depth consistent with the
//! geometry, truth consistent with the segments, and the committed corpus reproduced.

use models::record::{declarations, match_truth};
use models::render::truth_object;
use models::scene::{Camera, Setting, Table, scene_seed};
use models::{
    Context, Encoding, Kind, Material, Object, Scene, Sensor, Shape, generate, record, render,
};
use vision::geom::{V3, v3};
use vision::pcd::{PcdFormat, pcd_bytes};
use vision::ransac::{Data, Plane, RansacParams, ransac};
use vision::shapes::{ShapeParams, fit_shapes};
use vision::{PerceiveParams, PointCloud};

/// A scene of the given objects on a large table, the camera `distance` from the origin,
/// `pitch` degrees down.
fn staged(objects: Vec<Object>, distance: f64, pitch: f64) -> Scene {
    Scene {
        context: Context::Table,
        setting: Setting::Conventions,
        table: Table {
            x: [-3.0, 3.0],
            y: [-3.0, 3.0],
            color: [200, 180, 150],
        },
        objects,
        camera: Camera::looking_at(V3::zeros(), distance, pitch.to_radians(), 0.0, 0.0),
        view: [distance, pitch],
    }
}

fn valid(cloud: &PointCloud) -> Vec<u32> {
    (0..cloud.len() as u32)
        .filter(|&i| cloud.is_valid(i as usize))
        .collect()
}

/// The table plane in the camera frame, normal towards the camera.
fn table_in_camera(scene: &Scene) -> Plane {
    let a = &scene.camera.axes;
    Plane {
        normal: V3::new(a[0].z, a[1].z, a[2].z),
        d: scene.camera.position.z,
    }
}

#[test]
fn the_same_seed_gives_the_same_bytes() {
    let a = generate(Context::Kitchen, 11);
    assert_eq!(a, generate(Context::Kitchen, 11));
    assert_ne!(a, generate(Context::Kitchen, 12));
    let s = Sensor::default();
    let one = pcd_bytes(&render(&a, &s, 5), PcdFormat::BinaryCompressed);
    assert_eq!(
        one,
        pcd_bytes(&render(&a, &s, 5), PcdFormat::BinaryCompressed)
    );
    assert_ne!(
        one,
        pcd_bytes(&render(&a, &s, 6), PcdFormat::BinaryCompressed)
    );
    let p = PerceiveParams::default();
    let r1 = record(&a, 5, "x.pcd", Encoding::Object, &p);
    let r2 = record(&a, 5, "x.pcd", Encoding::Object, &p);
    assert_eq!(r1.db, r2.db);
}

#[test]
fn a_plane_comes_back_at_its_distance_within_the_noise_model() {
    for distance in [0.8, 1.2, 1.5] {
        let scene = staged(Vec::new(), distance, 90.0);
        let ideal = render(&scene, &Sensor::ideal(), 1);
        let pts = valid(&ideal);
        assert_eq!(pts.len(), 640 * 480, "the table fills the view");
        for &i in &pts {
            assert!((ideal.points[i as usize][2] as f64 - distance).abs() < 1e-5);
        }
        let sensor = Sensor::default();
        let cloud = render(&scene, &sensor, 1);
        let z: Vec<f64> = valid(&cloud)
            .iter()
            .map(|&i| cloud.points[i as usize][2] as f64)
            .collect();
        let n = z.len() as f64;
        let mean = z.iter().sum::<f64>() / n;
        let sd = (z.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt();
        let want =
            (sensor.sigma(distance).powi(2) + sensor.step(distance, 525.0).powi(2) / 12.0).sqrt();
        assert!((mean - distance).abs() < 1.5e-3, "{distance}: mean {mean}");
        assert!(
            sd > 0.7 * want && sd < 1.4 * want,
            "{distance}: sd {sd}, model {want}"
        );
    }
    // Seen at 45 degrees, a RANSAC plane through the noisy points passes the camera at its
    // height.
    let scene = staged(Vec::new(), 1.2, 45.0);
    let cloud = render(&scene, &Sensor::default(), 2);
    let idx = valid(&cloud);
    let data = Data {
        points: &cloud.points,
        normals: None,
        indices: &idx,
    };
    let params = RansacParams {
        threshold: 0.01,
        ..RansacParams::default()
    };
    let fit = ransac::<Plane>(&data, &params).expect("a plane");
    let height = scene.camera.position.z;
    assert!(
        (fit.model.d.abs() - height).abs() < 3e-3,
        "{} vs {height}",
        fit.model.d
    );
    assert!(fit.model.normal.dot(&table_in_camera(&scene).normal).abs() > 0.999);
}

#[test]
fn a_cylinder_fits_its_radius_within_ten_percent() {
    for (r, distance) in [(0.05, 0.9), (0.1, 1.3)] {
        let body = Object {
            kind: Kind::Pot,
            shape: Shape::Glass { r, h: 0.15 },
            pos: V3::zeros(),
            yaw: 0.0,
            color: [200, 60, 50],
            material: Material::Matte,
        };
        let scene = staged(vec![body], distance, 40.0);
        let cloud = render(&scene, &Sensor::default(), 3);
        let labels = cloud.labels.as_ref().unwrap();
        let on: Vec<u32> = (0..cloud.len() as u32)
            .filter(|&i| truth_object(labels[i as usize]) == Some(0))
            .collect();
        assert!(on.len() > 500, "{} points on the cylinder", on.len());
        // Measured points lie on the surface they came from, within the noise.
        for &i in on.iter().step_by(37) {
            let p = v3(&cloud.points[i as usize]);
            let a = &scene.camera.axes;
            let w = scene.camera.position + a[0] * p.x + a[1] * p.y + a[2] * p.z;
            assert!(scene.objects[0].sdf(&w).abs() < 0.03, "{w:?}");
        }
        let shapes = fit_shapes(
            &cloud.points,
            None,
            &on,
            &table_in_camera(&scene),
            &ShapeParams::default(),
        );
        let (c, _) = shapes.cylinder.expect("a cylinder fit");
        assert!(
            (c.radius - r).abs() < 0.1 * r,
            "radius {} for {r}",
            c.radius
        );
    }
}

#[test]
fn every_labelled_segment_is_mostly_its_object() {
    let decls = mln_syntax::parse_model(
        &declarations(Encoding::Object),
        "decls.mln",
        &Default::default(),
    )
    .expect("declarations");
    let mut labelled = 0;
    for context in Context::ALL {
        let seed = scene_seed(9, context, 1);
        let scene = generate(context, seed);
        let rec = record(
            &scene,
            seed,
            "t.pcd",
            Encoding::Object,
            &models::record::perception(),
        );
        let p = rec.perception.as_ref().expect("vision finds the table");
        let labels = rec.cloud.labels.as_ref().unwrap();
        assert_eq!(
            rec.segments,
            match_truth(&scene, labels, &p.segmentation.segments)
        );
        for (seg, t) in p.segmentation.segments.iter().zip(&rec.segments) {
            let on = |o: usize| {
                seg.points
                    .iter()
                    .filter(|&&i| labels[i as usize] == 10 * (o as u32 + 2))
                    .count()
            };
            match t.object {
                Some(o) => {
                    labelled += 1;
                    assert!(2 * on(o) > seg.points.len(), "{context:?}: {t:?}");
                    assert_eq!(t.kind, scene.objects[o].kind);
                }
                None => {
                    assert_eq!(t.kind, Kind::Other);
                    assert!((0..scene.objects.len()).all(|o| 2 * on(o) <= seg.points.len()));
                }
            }
        }
        let truths = rec.db.lines().filter(|l| l.starts_with("object(")).count();
        assert_eq!(truths, rec.segments.len());
        mln_syntax::parse_databases(&decls, &rec.db, "t.db").expect("the database checks");
        let by_pred = record(
            &scene,
            seed,
            "t.pcd",
            Encoding::ByPredicate,
            &models::record::perception(),
        );
        let d2 = mln_syntax::parse_model(
            &declarations(Encoding::ByPredicate),
            "d.mln",
            &Default::default(),
        )
        .expect("by-predicate declarations");
        mln_syntax::parse_databases(&d2, &by_pred.db, "t.db").expect("by-predicate database");
    }
    assert!(labelled >= 3, "only {labelled} labelled segments");
}

const REGENERATE: &str =
    "run `cargo run --release -p models --example record -- --out models/data --seed 1`";

/// The committed corpus is what the documented command writes (a scene re-recorded here must
/// match byte for byte; after a change to vision or the simulator, rerun the command in
/// models/README.md).
#[test]
fn the_committed_corpus_is_reproduced() {
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data");
    let decls_text = std::fs::read_to_string(data.join("decls.mln")).expect("decls.mln");
    assert_eq!(
        decls_text,
        declarations(Encoding::Object),
        "decls.mln is stale: {REGENERATE}"
    );
    let decls =
        mln_syntax::parse_model(&decls_text, "decls.mln", &Default::default()).expect("decls.mln");
    let mut n = 0;
    for entry in std::fs::read_dir(data.join("scenes")).expect("scenes/") {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        mln_syntax::parse_databases(&decls, &text, &path.display().to_string())
            .unwrap_or_else(|e| panic!("{e}"));
        n += 1;
    }
    assert!(n >= 150, "{n} scenes");
    let seed = scene_seed(1, Context::Table, 0);
    let rec = record(
        &generate(Context::Table, seed),
        seed,
        "table_000.pcd",
        Encoding::Object,
        &models::record::perception(),
    );
    let committed = std::fs::read_to_string(data.join("scenes/table_000.db")).unwrap();
    assert_eq!(
        rec.db, committed,
        "scenes/table_000.db is stale: {REGENERATE}"
    );
    let pcd = std::fs::read(data.join("clouds/table_000.pcd")).unwrap();
    let back = vision::pcd::parse_pcd(&pcd, "table_000.pcd").expect("vision reads the cloud");
    assert_eq!((back.width, back.height), (640, 480));
    assert_eq!(back.labels, rec.cloud.labels);
    assert!(
        pcd == pcd_bytes(&rec.cloud, PcdFormat::BinaryCompressed),
        "clouds/table_000.pcd is stale: {REGENERATE}"
    );
}

use models::tabletop::{self, Item};

/// The stated size ranges (metres) of the tabletop items: a box's three sides in any order
/// (its pose permutes them), a round object's radius and height.
fn box_sides(item: Item) -> Option<[[f64; 2]; 3]> {
    Some(match item {
        Item::Cereal => [[0.19, 0.3], [0.05, 0.09], [0.25, 0.35]],
        Item::Muesli => [[0.12, 0.16], [0.05, 0.07], [0.2, 0.25]],
        Item::Tea => [[0.06, 0.12], [0.05, 0.08], [0.12, 0.18]],
        Item::Cookies => [[0.14, 0.25], [0.09, 0.17], [0.035, 0.07]],
        Item::Dvd => [[0.19, 0.23], [0.04, 0.07], [0.135, 0.16]],
        Item::Carton => [[0.06, 0.09], [0.04, 0.09], [0.1, 0.25]],
        Item::Book => [[0.15, 0.25], [0.2, 0.3], [0.015, 0.05]],
        _ => return None,
    })
}

fn within(x: f64, [lo, hi]: [f64; 2]) -> bool {
    x >= lo - 1e-12 && x <= hi + 1e-12
}

#[test]
fn tabletop_objects_have_their_stated_sizes() {
    let perms = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];
    for &(item, _) in &Item::WEIGHTS {
        let mut rng = models::rng::Rng::new(item as u64);
        let (mut lying, mut upside_down, mut standing) = (0, 0, 0);
        for _ in 0..300 {
            let o = tabletop::make(item, &mut rng);
            assert_eq!(o.kind, item.kind());
            let ok = match (o.shape, box_sides(item)) {
                (Shape::Box { w, d, h } | Shape::Book { w, d, h }, Some(r)) => {
                    let s = [w, d, h];
                    standing += usize::from(h == w.max(d).max(h));
                    lying += usize::from(h == w.min(d).min(h));
                    perms.iter().any(|p| (0..3).all(|k| within(s[p[k]], r[k])))
                }
                (Shape::Cup { r, h }, _) => within(r, [0.035, 0.048]) && within(h, [0.08, 0.11]),
                (
                    Shape::DeepBowl {
                        r,
                        h,
                        upside_down: u,
                        ..
                    },
                    _,
                ) => {
                    upside_down += usize::from(u);
                    within(r, [0.06, 0.1]) && within(h, [0.07, 0.115])
                }
                (
                    Shape::Tub {
                        r,
                        h,
                        upside_down: u,
                        ..
                    },
                    _,
                ) => {
                    upside_down += usize::from(u);
                    within(r, [0.08, 0.12]) && within(h, [0.07, 0.14])
                }
                (Shape::Can { r, h }, _) => within(r, [0.032, 0.05]) && within(h, [0.1, 0.16]),
                (Shape::Bottle { r, h, neck }, _) => {
                    within(r, [0.03, 0.045])
                        && within(h, [0.18, 0.3])
                        && within(neck, [0.012, 0.018])
                }
                (Shape::Jar { r, h }, _) => within(r, [0.035, 0.055]) && within(h, [0.08, 0.15]),
                (Shape::Tin { r, h }, _) => {
                    (within(r, [0.09, 0.13]) && within(h, [0.05, 0.1]))
                        || (within(r, [0.05, 0.06]) && within(h, [0.15, 0.22]))
                }
                (Shape::Tube { r, h, lying: l }, _) => {
                    lying += usize::from(l);
                    (r - 0.037).abs() < 1e-12 && within(h, [0.23, 0.26])
                }
                _ => false,
            };
            assert!(ok, "{item:?}: {:?}", o.shape);
            if o.kind == Kind::Other {
                assert!(o.shape.fine_name().is_some() && o.name() != "Other");
            }
            // The surface spans the stated height: inside just under the top, outside over it.
            let top = o.shape.top();
            let probe = |z: f64| {
                (0..40).any(|k| {
                    let a = k as f64 * 0.157;
                    (1..100).any(|j| {
                        let [hx, hy] = o.shape.footprint();
                        let (x, y) = (
                            a.cos() * hx * j as f64 / 100.0,
                            a.sin() * hy * j as f64 / 100.0,
                        );
                        o.shape.sdf(&V3::new(x, y, z)) < 0.0
                    })
                })
            };
            assert!(
                probe(top - 0.002) && !probe(top + 0.002),
                "{item:?} top {top}"
            );
            assert!(probe(0.002) && !probe(-0.002), "{item:?} on the table");
        }
        // The poses occur, and not only one of them.
        match item {
            Item::Cereal | Item::Tea | Item::Cookies | Item::Carton | Item::Book => {
                assert!(
                    lying > 15 && standing > 15,
                    "{item:?}: {lying} lying, {standing} standing"
                )
            }
            Item::Bowl | Item::Tub => assert!(upside_down > 20, "{item:?}"),
            Item::Tube => assert!(lying > 30 && lying < 270, "{lying}"),
            _ => {}
        }
    }
}

/// Stacked objects stand on what is below them, at its top, and no two objects share space.
#[test]
fn tabletop_stacks_rest_on_their_support_and_nothing_interpenetrates() {
    let (mut stacked, mut on_box, mut on_book, mut on_tin) = (0, 0, 0, 0);
    for seed in 0..300 {
        let s = tabletop::generate(seed);
        assert!((1..=6).contains(&s.objects.len()), "seed {seed}");
        for (i, o) in s.objects.iter().enumerate() {
            if o.pos.z == 0.0 {
                continue;
            }
            stacked += 1;
            // Some object below whose top is exactly this one's bottom and whose footprint holds
            // this one's centre.
            let base = s.objects.iter().enumerate().find(|(j, b)| {
                let ([cx, cy], [hx, hy], yaw) = b.footprint();
                let (sn, cs) = yaw.sin_cos();
                let (dx, dy) = (o.pos.x - cx, o.pos.y - cy);
                *j != i
                    && (b.pos.z + b.shape.top() - o.pos.z).abs() < 1e-9
                    && (cs * dx + sn * dy).abs() <= hx
                    && (-sn * dx + cs * dy).abs() <= hy
            });
            let (_, b) = base.unwrap_or_else(|| panic!("seed {seed}: object {i} floats"));
            match b.kind {
                Kind::Box => on_box += 1,
                Kind::Book => on_book += 1,
                _ => on_tin += usize::from(b.shape.fine_name() == Some("Tin")),
            }
            // It touches its support: just under its bottom centre is the support's inside.
            let below = o.pos - V3::new(0.0, 0.0, 0.003);
            assert!(
                b.sdf(&below) < 0.0,
                "seed {seed}: object {i} off its support"
            );
        }
        // No point lies inside two objects (a grid over each pair's common bounds).
        for (i, a) in s.objects.iter().enumerate() {
            for b in &s.objects[i + 1..] {
                let ((ca, ra), (cb, rb)) = (a.bound(), b.bound());
                if (ca - cb).norm() > ra + rb {
                    continue;
                }
                let n = 14;
                for k in 0..n * n * n {
                    let g = |m: usize| (m as f64 + 0.5) / n as f64 * 2.0 - 1.0;
                    let p = ca + V3::new(g(k % n), g(k / n % n), g(k / n / n)) * ra;
                    assert!(
                        a.sdf(&p) > -0.002 || b.sdf(&p) > -0.002,
                        "seed {seed}: {} and {} overlap at {p:?}",
                        a.name(),
                        b.name()
                    );
                }
            }
        }
    }
    assert!(
        stacked > 40 && on_box > 5 && on_book > 5 && on_tin > 2,
        "{stacked} stacked: {on_box} on boxes, {on_book} on books, {on_tin} on tins"
    );
}

#[test]
fn the_tabletop_mix_of_kinds_is_close_to_its_weights() {
    let mut count = std::collections::BTreeMap::<&str, f64>::new();
    for seed in 0..1500 {
        for o in tabletop::generate(seed).objects {
            *count.entry(o.kind.name()).or_default() += 1.0;
        }
    }
    let classed: f64 = ["Box", "Book", "Cup", "Bowl", "Pot"]
        .iter()
        .map(|k| count.get(k).copied().unwrap_or(0.0))
        .sum();
    let share = |k: &str| count.get(k).copied().unwrap_or(0.0) / classed;
    for (k, want) in [
        ("Box", 0.65),
        ("Book", 0.10),
        ("Cup", 0.07),
        ("Bowl", 0.07),
        ("Pot", 0.07),
    ] {
        assert!(
            (share(k) - want).abs() < 0.2 * want + 0.01,
            "{k}: {} for {want}",
            share(k)
        );
    }
    // About half as many again without a class.
    assert!(
        (share("Other") - 0.5).abs() < 0.1,
        "Other: {}",
        share("Other")
    );
    assert!(
        count
            .keys()
            .all(|k| ["Box", "Book", "Cup", "Bowl", "Pot", "Other"].contains(k))
    );
}

#[test]
fn tabletop_scenes_are_deterministic_and_record_table_scenes() {
    let seed = tabletop::scene_seed(1, 3);
    let a = tabletop::generate(seed);
    assert_eq!(a, tabletop::generate(seed));
    assert_ne!(a, tabletop::generate(tabletop::scene_seed(1, 4)));
    assert_ne!(seed, scene_seed(1, Context::Table, 3));
    assert_eq!((a.context, a.setting), (Context::Table, Setting::Tabletop));
    let p = models::record::perception();
    let r1 = record(&a, seed, "t.pcd", Encoding::Object, &p);
    let r2 = record(&a, seed, "t.pcd", Encoding::Object, &p);
    assert_eq!(
        pcd_bytes(&r1.cloud, PcdFormat::BinaryCompressed),
        pcd_bytes(&r2.cloud, PcdFormat::BinaryCompressed)
    );
    assert_eq!(r1.db, r2.db);
    assert!(r1.db.contains("scene(Table)"));
    let decls = mln_syntax::parse_model(
        &declarations(Encoding::Object),
        "decls.mln",
        &Default::default(),
    )
    .expect("declarations");
    mln_syntax::parse_databases(&decls, &r1.db, "t.db").expect("the database checks");
    // Nothing measured beyond the tabletop sensor's 1.7 m.
    assert!(
        r1.cloud
            .points
            .iter()
            .all(|p| p[2].is_nan() || p[2] <= 1.7005)
    );
    // The camera of a robot or a hand: 0.5 to 1.5 m, 20 to 70 degrees down.
    for s in 0..200 {
        let v = tabletop::generate(s).view;
        assert!(
            (0.5..=1.5).contains(&v[0]) && (20.0..=70.0).contains(&v[1]),
            "{v:?}"
        );
    }
}

/// Flying pixels: with only them on, every pixel whose depth moved has a 4-neighbour across
/// a depth step, many of those pixels moved, and a flat table has none.
#[test]
fn flying_pixels_occur_at_depth_steps_and_nowhere_else() {
    let only_flying = Sensor {
        flying: 0.5,
        ..Sensor::ideal()
    };
    let block = Object {
        kind: Kind::Box,
        shape: Shape::Box {
            w: 0.2,
            d: 0.15,
            h: 0.12,
        },
        pos: V3::zeros(),
        yaw: 0.4,
        color: [200, 60, 50],
        material: Material::Matte,
    };
    let flat = staged(Vec::new(), 1.0, 50.0);
    let a = render(&flat, &Sensor::ideal(), 4);
    let b = render(&flat, &only_flying, 4);
    assert_eq!(a.points, b.points, "no flying pixel on a flat table");
    let scene = staged(vec![block], 1.0, 50.0);
    let ideal = render(&scene, &Sensor::ideal(), 4);
    let fly = render(&scene, &only_flying, 4);
    let (w, h) = (640usize, 480usize);
    let z = |c: &PointCloud, i: usize| c.points[i][2] as f64;
    let (mut moved, mut at_steps) = (0, 0);
    for v in 1..h - 1 {
        for u in 1..w - 1 {
            let i = v * w + u;
            if !ideal.is_valid(i) {
                continue;
            }
            let step = [i - 1, i + 1, i - w, i + w]
                .iter()
                .any(|&j| ideal.is_valid(j) && (z(&ideal, j) - z(&ideal, i)).abs() > 0.015);
            at_steps += usize::from(step);
            if (z(&fly, i) - z(&ideal, i)).abs() > 1e-4 {
                moved += 1;
                assert!(step, "pixel ({u}, {v}) moved off any depth step");
            }
        }
    }
    assert!(at_steps > 300, "{at_steps} pixels at steps");
    let share = moved as f64 / at_steps as f64;
    assert!((share - 0.5).abs() < 0.1, "{moved} of {at_steps} moved");
}
