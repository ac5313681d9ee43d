//! The lecture's picture of a surface of revolution's normals: the prepared profile in its `(x, y)` half-plane
//! with each point's normal `N = T_z × T` drawn as a short line, as the revolution computes it (the chosen
//! estimator; two normals at a crease, one per side), and, for a built-in shape, the exact normal beside it.
//! Rotating this picture about the y axis gives every vertex normal of the mesh (SPEC §3). An SVG drawn with
//! `plotters`.

use glam::DVec2;
use plotters::prelude::*;

use crate::plot::PlotError;
use crate::profile::{Profile, ProfileError};
use crate::revolve::RevolveOptions;
use crate::tangent::{self, PointTangent};

/// Why [`profile_normals_svg`] drew nothing.
#[derive(Debug, thiserror::Error)]
pub enum NormalsPlotError {
    /// The profile cannot be prepared as the options ask (a merge tolerance out of range, or too few points
    /// left once duplicates merge), as [`profile_normals`] reports it.
    #[error(transparent)]
    Profile(#[from] ProfileError),
    /// The plotting backend failed.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

/// Normals are drawn this fraction of the profile's size long (at most 2.5 mean segment lengths).
pub const NORMAL_LENGTH: f64 = 0.12;

/// The estimated normals of `profile` as `opts` revolves it: per prepared point, one normal (two at a crease,
/// incoming side first). Fails as [`Profile::prepare`] does with the options' merge tolerance and flip.
pub fn profile_normals(
    profile: &Profile,
    opts: &RevolveOptions,
) -> Result<Vec<(DVec2, Vec<DVec2>)>, ProfileError> {
    let prep = profile.prepare(opts.merge_tolerance, opts.flip)?;
    let tangents = tangent::tangents(
        &prep.points,
        prep.closed,
        prep.derivatives.as_deref(),
        opts.estimator,
        opts.crease_deg.to_radians(),
    );
    let n = prep.points.len();
    let crease = opts.crease_deg.to_radians();
    Ok(prep
        .points
        .iter()
        .zip(&tangents)
        .enumerate()
        .map(|(i, (&p, t))| {
            let mut normals = match *t {
                PointTangent::Smooth(t) => vec![tangent::normal_of(t)],
                PointTangent::Crease { incoming, outgoing } => {
                    vec![tangent::normal_of(incoming), tangent::normal_of(outgoing)]
                }
            };
            // A smooth pole (an end on the axis whose segment is within the crease angle of perpendicular
            // to it) gets the exact (0, ±1), as the revolution gives it.
            let end = !prep.closed && (i == 0 || i == n - 1) && n > 1;
            if p.x == 0.0 && end {
                let seg = if i == 0 {
                    prep.points[1] - p
                } else {
                    prep.points[n - 2] - p
                };
                let from_horizontal = seg.y.abs().atan2(seg.x.abs());
                if !tangent::sharper_than(from_horizontal, crease) {
                    let sign = if i == 0 { -1.0 } else { 1.0 };
                    let sign = if normals[0].y != 0.0 {
                        normals[0].y.signum()
                    } else {
                        sign
                    };
                    normals = vec![DVec2::new(0.0, sign)];
                }
            }
            (p, normals)
        })
        .collect())
}

/// The SVG of `profile` and its normals under `opts`; `exact`, when given, adds the exact normals of a
/// built-in shape (one per point, from its derivatives) in a second colour.
pub fn profile_normals_svg(
    profile: &Profile,
    opts: &RevolveOptions,
    title: &str,
) -> Result<String, NormalsPlotError> {
    let points = profile_normals(profile, opts)?;
    let exact = match profile.derivatives() {
        Some(_) => Some(profile_normals(
            profile,
            &opts.with_estimator(tangent::Estimator::Analytic),
        )?),
        None => None,
    };
    let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    for (p, _) in &points {
        (lo, hi) = (lo.min(*p), hi.max(*p));
    }
    lo.x = lo.x.min(0.0);
    let size = (hi - lo).max_element().max(f64::MIN_POSITIVE);
    // Short enough that neighbouring normals of a dense profile do not cross: at most 2.5 mean segments.
    let mean_segment = points
        .windows(2)
        .map(|w| (w[1].0 - w[0].0).length())
        .sum::<f64>()
        / (points.len().max(2) - 1) as f64;
    let len = (NORMAL_LENGTH * size)
        .min(2.5 * mean_segment)
        .max(0.01 * size);
    // Square data ranges, so normals look perpendicular to the curve.
    let pad = 0.12 * size;
    let mid = 0.5 * (lo + hi);
    let half = 0.5 * size + pad;
    let (x0, x1, y0, y1) = (mid.x - half, mid.x + half, mid.y - half, mid.y + half);
    let mut svg = String::new();
    // The drawing, whose every step can give the backend's error.
    let mut draw = || -> Result<(), PlotError> {
        let root = SVGBackend::with_string(&mut svg, (640, 640)).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 16))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(40)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .x_desc("x (radius)")
            .y_desc("y (axis)")
            .label_style(("sans-serif", 11))
            .draw()?;
        let grey = RGBColor(0x99, 0x99, 0x99);
        chart
            .draw_series(LineSeries::new(
                [(0.0, y0), (0.0, y1)],
                grey.stroke_width(1),
            ))?
            .label("axis of revolution")
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], grey));
        let mut line: Vec<(f64, f64)> = points.iter().map(|(p, _)| (p.x, p.y)).collect();
        if profile.is_closed()
            && let Some(&first) = line.first()
        {
            line.push(first);
        }
        chart
            .draw_series(LineSeries::new(line, BLACK.stroke_width(2)))?
            .label("profile")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], BLACK));
        let blue = RGBColor(0x1f, 0x77, 0xb4);
        let red = RGBColor(0xd6, 0x27, 0x28);
        let green = RGBColor(0x2c, 0xa0, 0x2c);
        let segment = |p: DVec2, n: DVec2| [(p.x, p.y), (p.x + len * n.x, p.y + len * n.y)];
        if let Some(exact) = &exact {
            chart
                .draw_series(exact.iter().flat_map(|(p, ns)| {
                    ns.iter()
                        .map(|&n| PathElement::new(segment(*p, n), green.stroke_width(3)))
                }))?
                .label("exact normal")
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], green));
        }
        chart
            .draw_series(
                points
                    .iter()
                    .filter(|(_, ns)| ns.len() == 1)
                    .map(|(p, ns)| PathElement::new(segment(*p, ns[0]), blue.stroke_width(1))),
            )?
            .label(format!("{} estimate", opts.estimator.name()))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], blue));
        chart
            .draw_series(
                points
                    .iter()
                    .filter(|(_, ns)| ns.len() == 2)
                    .flat_map(|(p, ns)| {
                        ns.iter()
                            .map(|&n| PathElement::new(segment(*p, n), red.stroke_width(1)))
                    }),
            )?
            .label("crease: one normal per side")
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], red));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 11))
            .draw()?;
        root.present()?;
        Ok(())
    };
    draw()?;
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::profile::Shape;

    #[test]
    fn smooth_poles_point_along_the_axis() {
        let sphere = Shape::parse("sphere").unwrap().profile(7);
        let ns = profile_normals(&sphere, &RevolveOptions::default()).unwrap();
        assert_eq!(ns[0].1, vec![DVec2::new(0.0, -1.0)]);
        assert_eq!(ns[6].1, vec![DVec2::new(0.0, 1.0)]);
    }

    #[test]
    fn normals_are_perpendicular_unit_and_outward() {
        // A coarse sphere: every normal is unit and, for the analytic estimator, the point itself.
        let sphere = Shape::parse("sphere").unwrap().profile(7);
        let exact = profile_normals(
            &sphere,
            &RevolveOptions::default().with_estimator(tangent::Estimator::Analytic),
        )
        .unwrap();
        assert_eq!(exact.len(), 7);
        for (p, ns) in &exact {
            assert_eq!(ns.len(), 1);
            assert!((ns[0] - *p).length() < 1e-12, "{p} {}", ns[0]);
        }
        // A cylinder's rims are creases: two normals, one per side.
        let cyl = Shape::parse("cylinder").unwrap().profile(16);
        let ns = profile_normals(&cyl, &RevolveOptions::default()).unwrap();
        assert_eq!(ns.iter().filter(|(_, n)| n.len() == 2).count(), 2);
        for (_, n) in &ns {
            assert!(n.iter().all(|v| (v.length() - 1.0).abs() < 1e-12));
        }
        let svg = profile_normals_svg(&sphere, &RevolveOptions::default(), "sphere").unwrap();
        assert!(
            svg.starts_with("<svg")
                && svg.contains("exact normal")
                && svg.contains("central estimate")
        );
        // Two lines per normal drawn: at least 7 estimated and 7 exact paths.
        assert!(
            svg.matches("<polyline").count() >= 14,
            "{}",
            svg.matches("<polyline").count()
        );
    }

    /// Options the profile cannot be prepared with are the profile's error, naming the value, from both the
    /// normals and the picture.
    #[test]
    fn a_bad_merge_tolerance_is_the_profiles_error() {
        let sphere = Shape::parse("sphere").unwrap().profile(7);
        let opts = RevolveOptions {
            merge_tolerance: 0.5,
            ..RevolveOptions::default()
        };
        let message = "merge tolerance 0.5 must be a finite number in [0, 0.01]";
        let e = profile_normals(&sphere, &opts).unwrap_err();
        assert_eq!(e, ProfileError::BadTolerance(0.5));
        assert_eq!(e.to_string(), message);
        let e = profile_normals_svg(&sphere, &opts, "sphere").unwrap_err();
        assert!(
            matches!(e, NormalsPlotError::Profile(ProfileError::BadTolerance(t)) if t == 0.5),
            "{e:?}"
        );
        assert_eq!(e.to_string(), message);
    }
}
