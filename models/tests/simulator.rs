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
