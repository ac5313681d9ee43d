//! Convergence of each tangent estimator against closed-form normals (SPEC §3): halving the spacing cuts a
//! first-order error by about 2×, a second-order one by about 4×; `analytic` is exact to 1e-12 rad.

use glam::DVec2;
use revolve::tangent::{PointTangent, normal_of, tangents};
use revolve::{Estimator, Shape};

/// Exact outward normal of the ellipse `(a cos t, b sin t)` at a point on it: ∝ (x/a², y/b²).
fn ellipse_normal(p: DVec2, a: f64, b: f64) -> DVec2 {
    DVec2::new(p.x / (a * a), p.y / (b * b)).normalize()
}

/// Normalised angle parameters u in [0, 1] (t = −π/2 + π·u) of `n` intervals on the ellipse (a, b), spaced
/// by **arc length**: equal chords for `ratio` = 1; otherwise alternating short and long steps (h, ratio·h,
/// h, …), non-uniform at every point rather than smoothly graded. (Equal steps in the angle itself would
/// not do: central differences are exact there, by the ellipse's affine symmetry.)
fn params(n: usize, ratio: f64, a: f64, b: f64) -> Vec<f64> {
    let steps: Vec<f64> = (0..n)
        .map(|k| if k % 2 == 0 { 1.0 } else { ratio })
        .collect();
    let total: f64 = steps.iter().sum();
    let mut targets = vec![0.0];
    for st in steps {
        targets.push(targets.last().unwrap() + st / total);
    }
    // Arc length as a function of u on a fine grid, inverted by linear interpolation.
    let m = 200_000;
    let pt = |u: f64| {
        let t = -0.5 * std::f64::consts::PI + std::f64::consts::PI * u;
        DVec2::new(a * t.cos(), b * t.sin())
    };
    let mut len = vec![0.0; m + 1];
    for k in 1..=m {
        len[k] = len[k - 1] + (pt(k as f64 / m as f64) - pt((k - 1) as f64 / m as f64)).length();
    }
    let l = len[m];
    let mut k = 0;
    let mut out: Vec<f64> = targets
        .iter()
        .map(|&s| {
            let want = s * l;
            while k < m && len[k + 1] < want {
                k += 1;
            }
            let f = if k < m {
                (want - len[k]) / (len[k + 1] - len[k])
            } else {
                0.0
            };
            ((k as f64 + f) / m as f64).clamp(0.0, 1.0)
        })
        .collect();
    out[0] = 0.0;
    *out.last_mut().unwrap() = 1.0;
    out
}

/// Max angle (radians) between estimated and exact normals over the interior points.
fn max_error(shape: Shape, a: f64, b: f64, n: usize, ratio: f64, est: Estimator) -> f64 {
    let prof = shape.profile_at(&params(n, ratio, a, b));
    let prep = prof.prepare(0.0, false).unwrap();
    let ts = tangents(
        &prep.points,
        false,
        prep.derivatives.as_deref(),
        est,
        std::f64::consts::PI,
    );
    let mut worst: f64 = 0.0;
    let interior = ts
        .iter()
        .zip(&prep.points)
        .enumerate()
        .take(ts.len() - 1)
        .skip(1);
    for (i, (&pt, &p)) in interior {
        let PointTangent::Smooth(t) = pt else {
            panic!("no crease expected at {i}")
        };
        let exact = ellipse_normal(p, a, b);
        let got = normal_of(t);
        worst = worst.max(got.perp_dot(exact).atan2(got.dot(exact)).abs());
    }
    worst
}

/// Ratios err(N)/err(2N) over N = 32 … 512.
fn ratios(shape: Shape, a: f64, b: f64, ratio: f64, est: Estimator) -> Vec<f64> {
    let errs: Vec<f64> = [32, 64, 128, 256, 512]
        .iter()
        .map(|&n| max_error(shape, a, b, n, ratio, est))
        .collect();
    eprintln!("{shape:?} ratio {ratio} {est}: {errs:?}");
    errs.windows(2).map(|w| w[0] / w[1]).collect()
}

fn assert_order(r: &[f64], order: f64, what: &str) {
    let want = 2f64.powf(order);
    for &x in r {
        assert!(
            (x / want - 1.0).abs() < 0.25,
            "{what}: error ratio per halving {x:.3} is not about {want} (all: {r:.3?})"
        );
    }
}

const ELLIPSOID: Shape = Shape::Ellipsoid { a: 1.0, b: 0.6 };
const SPHERE: Shape = Shape::Sphere { radius: 1.0 };

#[test]
fn forward_is_first_order_on_uniform_and_nonuniform_ellipsoids() {
    assert_order(
        &ratios(ELLIPSOID, 1.0, 0.6, 1.0, Estimator::Forward),
        1.0,
        "forward uniform",
    );
    assert_order(
        &ratios(ELLIPSOID, 1.0, 0.6, 2.0, Estimator::Forward),
        1.0,
        "forward non-uniform",
    );
}

#[test]
fn central_is_second_order_on_uniform_spacing_only() {
    assert_order(
        &ratios(ELLIPSOID, 1.0, 0.6, 1.0, Estimator::Central),
        2.0,
        "central uniform",
    );
    assert_order(
        &ratios(ELLIPSOID, 1.0, 0.6, 2.0, Estimator::Central),
        1.0,
        "central non-uniform",
    );
    assert_order(
        &ratios(SPHERE, 1.0, 1.0, 2.0, Estimator::Central),
        1.0,
        "central non-uniform sphere",
    );
}

#[test]
fn weighted_is_second_order_on_any_spacing() {
    assert_order(
        &ratios(ELLIPSOID, 1.0, 0.6, 1.0, Estimator::Weighted),
        2.0,
        "weighted uniform",
    );
    assert_order(
        &ratios(ELLIPSOID, 1.0, 0.6, 2.0, Estimator::Weighted),
        2.0,
        "weighted non-uniform",
    );
    assert_order(
        &ratios(ELLIPSOID, 1.0, 0.6, 3.0, Estimator::Weighted),
        2.0,
        "weighted ratio 3",
    );
}

#[test]
fn weighted_is_exact_on_a_circle_whatever_the_spacing() {
    // Rounding alone limits the result to about ε/h_min: 1e-12 rad here, 1e-9 with 1000:1 spacing.
    for (ratio, tol) in [(1.0, 1e-12), (2.0, 1e-12), (7.0, 1e-12), (1e3, 1e-9)] {
        for n in [8, 33, 200] {
            let e = max_error(SPHERE, 1.0, 1.0, n, ratio, Estimator::Weighted);
            assert!(e < tol, "n {n} ratio {ratio}: {e:e}");
        }
    }
}

#[test]
fn analytic_is_exact_to_1e_12() {
    for (shape, a, b) in [
        (ELLIPSOID, 1.0, 0.6),
        (SPHERE, 1.0, 1.0),
        (Shape::Ellipsoid { a: 0.3, b: 2.0 }, 0.3, 2.0),
    ] {
        for ratio in [1.0, 2.0, 10.0] {
            for n in [4, 16, 128, 1024] {
                let e = max_error(shape, a, b, n, ratio, Estimator::Analytic);
                assert!(e < 1e-12, "{shape:?} n {n} ratio {ratio}: {e:e}");
            }
        }
    }
}

#[test]
fn on_uniformly_sampled_spheres_forward_is_first_order_and_central_exact() {
    // Equal chords on a circle: the central chord C[i+1] − C[i−1] is exactly tangent by symmetry.
    assert_order(
        &ratios(SPHERE, 1.0, 1.0, 1.0, Estimator::Forward),
        1.0,
        "forward uniform sphere",
    );
    for n in [8, 64, 512] {
        let e = max_error(SPHERE, 1.0, 1.0, n, 1.0, Estimator::Central);
        assert!(e < 1e-10, "central on a uniform sphere, n {n}: {e:e}");
    }
}
