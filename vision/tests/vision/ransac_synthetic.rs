//! RANSAC on synthetic shapes with known parameters, Gaussian noise and 30-50% outliers.

use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use vision::ransac::{
    Circle, Cylinder, Data, Line, Plane, RansacParams, Sphere, fit_plane, ransac, ransac_with,
};

type V = Vector3<f64>;

fn gauss(rng: &mut Pcg64Mcg) -> f64 {
    // Box-Muller.
    let u1: f64 = rng.random_range(1e-12..1.0);
    let u2: f64 = rng.random_range(0.0..1.0);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

fn unit(rng: &mut Pcg64Mcg) -> V {
    loop {
        let v = V::new(gauss(rng), gauss(rng), gauss(rng));
        if v.norm() > 1e-6 {
            return v.normalize();
        }
    }
}

fn ortho(n: &V) -> (V, V) {
    let a = if n.x.abs() < 0.9 { V::x() } else { V::y() };
    let u = n.cross(&a).normalize();
    (u, n.cross(&u))
}

fn f32p(v: &V) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

/// Adds `share` outliers uniform in a 1 m box around `c` (with random normals).
fn add_outliers(
    rng: &mut Pcg64Mcg,
    pts: &mut Vec<[f32; 3]>,
    nrm: &mut Vec<[f32; 3]>,
    share: f64,
    c: &V,
) {
    let n_in = pts.len();
    let n_out = (n_in as f64 * share / (1.0 - share)) as usize;
    for _ in 0..n_out {
        let p = c + V::new(
            rng.random_range(-0.5..0.5),
            rng.random_range(-0.5..0.5),
            rng.random_range(-0.5..0.5),
        );
        pts.push(f32p(&p));
        nrm.push(f32p(&unit(rng)));
    }
}

fn params(seed: u64) -> RansacParams {
    RansacParams {
        threshold: 0.01,
        max_iterations: 5000,
        min_iterations: 50,
        confidence: 0.999,
        seed,
        refits: 3,
    }
}

fn angle_deg(a: &V, b: &V) -> f64 {
    a.dot(b).abs().min(1.0).acos().to_degrees()
}

#[test]
fn plane_normal_within_two_degrees() {
    for (seed, share) in [(1u64, 0.3), (2, 0.4), (3, 0.5)] {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let n = unit(&mut rng);
        let c = V::new(0.1, -0.2, 1.0);
        let (u, v) = ortho(&n);
        let (mut pts, mut nrm) = (Vec::new(), Vec::new());
        for _ in 0..3000 {
            let p = c
                + u * rng.random_range(-0.4..0.4)
                + v * rng.random_range(-0.4..0.4)
                + n * (0.003 * gauss(&mut rng));
            pts.push(f32p(&p));
            nrm.push(f32p(&n));
        }
        add_outliers(&mut rng, &mut pts, &mut nrm, share, &c);
        let idx: Vec<u32> = (0..pts.len() as u32).collect();
        let data = Data {
            points: &pts,
            normals: None,
            indices: &idx,
        };
        let f = ransac::<Plane>(&data, &params(seed)).unwrap();
        assert!(
            angle_deg(&f.model.normal, &n) < 2.0,
            "generic: {:?} vs {n:?}",
            f.model.normal
        );
        let g = fit_plane(&pts, &idx, &params(seed)).unwrap();
        assert!(
            angle_deg(&g.model.normal, &n) < 2.0,
            "fast: {:?}",
            g.model.normal
        );
        assert!(
            g.inliers.len() >= 2800,
            "{} of 3000 inliers",
            g.inliers.len()
        );
        // Deterministic: the same seed gives the same model.
        let g2 = fit_plane(&pts, &idx, &params(seed)).unwrap();
        assert_eq!(g.inliers, g2.inliers);
    }
}

#[test]
fn sphere_radius_within_five_percent() {
    for (seed, share, r) in [(4u64, 0.3, 0.08), (5, 0.5, 0.15)] {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let c = V::new(0.0, 0.1, 0.9);
        let (mut pts, mut nrm) = (Vec::new(), Vec::new());
        for _ in 0..2000 {
            let mut d = unit(&mut rng);
            // The half facing the camera (as a depth sensor sees it).
            if d.z > 0.0 {
                d.z = -d.z;
            }
            pts.push(f32p(&(c + d * (r + 0.002 * gauss(&mut rng)))));
            nrm.push(f32p(&d));
        }
        add_outliers(&mut rng, &mut pts, &mut nrm, share, &c);
        let idx: Vec<u32> = (0..pts.len() as u32).collect();
        let mut p = params(seed);
        p.threshold = 0.005;
        for normals in [None, Some(&nrm[..])] {
            let data = Data {
                points: &pts,
                normals,
                indices: &idx,
            };
            let f = ransac_with::<Sphere>(&data, &p, |s| s.radius < 1.0).unwrap();
            let err = (f.model.radius - r).abs() / r;
            assert!(err < 0.05, "radius {} vs {r}", f.model.radius);
            assert!((f.model.center - c).norm() < 0.01);
        }
    }
}

#[test]
fn cylinder_radius_within_five_percent() {
    for (seed, share, r) in [(6u64, 0.3, 0.04), (7, 0.5, 0.1)] {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let axis = V::new(0.1, -1.0, 0.2).normalize();
        let c = V::new(0.05, 0.0, 1.0);
        let (u, v) = ortho(&axis);
        let (mut pts, mut nrm) = (Vec::new(), Vec::new());
        for _ in 0..2000 {
            let t: f64 = rng.random_range(-std::f64::consts::PI..0.0);
            let radial = u * t.cos() + v * t.sin();
            let h: f64 = rng.random_range(-0.1..0.1);
            let p = c + axis * h + radial * (r + 0.002 * gauss(&mut rng));
            pts.push(f32p(&p));
            nrm.push(f32p(&radial));
        }
        add_outliers(&mut rng, &mut pts, &mut nrm, share, &c);
        let idx: Vec<u32> = (0..pts.len() as u32).collect();
        let data = Data {
            points: &pts,
            normals: Some(&nrm),
            indices: &idx,
        };
        let mut p = params(seed);
        p.threshold = 0.005;
        let f = ransac_with::<Cylinder>(&data, &p, |c| c.radius < 0.5).unwrap();
        let err = (f.model.radius - r).abs() / r;
        assert!(err < 0.05, "radius {} vs {r}", f.model.radius);
        assert!(angle_deg(&f.model.axis, &axis) < 2.0);
    }
}

#[test]
fn circle_in_a_plane_and_line() {
    let mut rng = Pcg64Mcg::seed_from_u64(8);
    let n = V::new(0.0, -0.8, -0.6).normalize();
    let c = V::new(0.0, 0.1, 1.0);
    let (u, v) = ortho(&n);
    let r = 0.06;
    let (mut pts, mut nrm) = (Vec::new(), Vec::new());
    for _ in 0..500 {
        let t: f64 = rng.random_range(0.0..std::f64::consts::TAU);
        let p = c + (u * t.cos() + v * t.sin()) * (r + 0.001 * gauss(&mut rng));
        pts.push(f32p(&p));
        nrm.push(f32p(&n));
    }
    add_outliers(&mut rng, &mut pts, &mut nrm, 0.4, &c);
    let idx: Vec<u32> = (0..pts.len() as u32).collect();
    let data = Data {
        points: &pts,
        normals: None,
        indices: &idx,
    };
    let mut p = params(8);
    p.threshold = 0.004;
    let f = ransac::<Circle>(&data, &p).unwrap();
    assert!(
        (f.model.radius - r).abs() / r < 0.05,
        "radius {}",
        f.model.radius
    );
    assert!(angle_deg(&f.model.normal, &n) < 2.0);

    let dir = V::new(1.0, 0.2, -0.1).normalize();
    let (mut lp, mut ln) = (Vec::new(), Vec::new());
    for _ in 0..500 {
        let p = c + dir * rng.random_range(-0.3..0.3) + unit(&mut rng) * 0.002;
        lp.push(f32p(&p));
        ln.push(f32p(&n));
    }
    add_outliers(&mut rng, &mut lp, &mut ln, 0.5, &c);
    let idx: Vec<u32> = (0..lp.len() as u32).collect();
    let data = Data {
        points: &lp,
        normals: None,
        indices: &idx,
    };
    let f = ransac::<Line>(&data, &params(9)).unwrap();
    assert!(angle_deg(&f.model.dir, &dir) < 2.0);
}

#[test]
fn too_few_points_give_none() {
    let pts = vec![[0.0f32, 0.0, 1.0], [1.0, 0.0, 1.0]];
    let idx = [0u32, 1];
    let data = Data {
        points: &pts,
        normals: None,
        indices: &idx,
    };
    assert!(ransac::<Plane>(&data, &params(1)).is_none());
    assert!(fit_plane(&pts, &idx, &params(1)).is_none());
    assert!(ransac::<Sphere>(&data, &params(1)).is_none());
}
