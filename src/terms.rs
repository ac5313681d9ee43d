//! The terms of Blinn-Phong one by one, for the term sheet (`revolve compare --terms`):
//!
//! ```text
//! I = k_e + k_a·I_a + Σ_j A_j·B_j·I_j·k_d·(N·L_j) + Σ_j A_j·B_j·I_j·k_s·(N·H_j)^n_s
//! ```
//!
//! Each term is the scene's lighting with every other term's coefficient set to zero: emission keeps only
//! `k_e`, ambient only `k_a` (and `I_a`), diffuse only `k_d` and the lights, specular only `k_s`, `n_s` and the
//! lights (one light at a time with `per_light`). The model is a sum, so the term images add up to the total
//! image, pixel for pixel, to rounding (before any clamp: the renderer's image is linear and unclamped), in
//! every mode: Gouraud interpolates colours linearly and faceted lights once per face. The frame plan then
//! simulates only the term a panel shows (a zero `k_s` skips the highlight, no lights skip both light terms).

use glam::Vec3;

use crate::camera::Camera;
use crate::compare::{CompareOptions, mode_title};
use crate::image::Image;
use crate::mesh::Mesh;
use crate::raster::Shading;
use crate::shade::{Lighting, Material};

/// One term of the model: its name, its formula in plain text (the label font is ASCII), and the lighting
/// that renders it alone.
#[derive(Debug, Clone, PartialEq)]
pub struct Term {
    /// `emission`, `ambient`, `diffuse`, `specular` (with ` L2` for one light), or `total`.
    pub name: String,
    /// The formula, e.g. `kd * sum Bj Ij (N.Lj)`.
    pub formula: String,
    /// The lighting with only this term.
    pub lighting: Lighting,
    /// Whether this is the whole model (the sum of the others).
    pub total: bool,
}

/// The terms of `lighting` in order (emission, ambient, diffuse, specular, then the total); with `per_light`
/// diffuse and specular are split into one term per light.
pub fn terms(lighting: &Lighting, per_light: bool) -> Vec<Term> {
    let m = lighting.material;
    let zero = Material {
        emission: Vec3::ZERO,
        ambient: Vec3::ZERO,
        diffuse: Vec3::ZERO,
        specular: Vec3::ZERO,
        shininess: m.shininess,
    };
    let with = |material: Material, lights: Vec<crate::shade::Light>| Lighting {
        material,
        ambient: lighting.ambient,
        lights,
        viewer: lighting.viewer,
    };
    let term = |name: String, formula: &str, l: Lighting| Term {
        name,
        formula: formula.to_string(),
        lighting: l,
        total: false,
    };
    let mut out = vec![
        term(
            "emission".into(),
            "ke",
            with(
                Material {
                    emission: m.emission,
                    ..zero
                },
                Vec::new(),
            ),
        ),
        term(
            "ambient".into(),
            "ka * Ia",
            with(
                Material {
                    ambient: m.ambient,
                    ..zero
                },
                Vec::new(),
            ),
        ),
    ];
    let diffuse = Material {
        diffuse: m.diffuse,
        ..zero
    };
    let specular = Material {
        specular: m.specular,
        ..zero
    };
    if per_light && lighting.lights.len() > 1 {
        for (kind, material, formula) in [
            ("diffuse", diffuse, "kd * Aj Bj Ij (N.Lj)"),
            ("specular", specular, "ks * Aj Bj Ij (N.Hj)^ns"),
        ] {
            for (j, light) in lighting.lights.iter().enumerate() {
                out.push(term(
                    format!("{kind} L{}", j + 1),
                    &formula.replace('j', &(j + 1).to_string()),
                    with(material, vec![*light]),
                ));
            }
        }
    } else {
        out.push(term(
            "diffuse".into(),
            "kd * sum Aj Bj Ij (N.Lj)",
            with(diffuse, lighting.lights.clone()),
        ));
        out.push(term(
            "specular".into(),
            "ks * sum Aj Bj Ij (N.Hj)^ns",
            with(specular, lighting.lights.clone()),
        ));
    }
    out.push(Term {
        name: "total".into(),
        formula: "the sum of the terms".into(),
        lighting: lighting.clone(),
        total: true,
    });
    out
}

/// The term sheet: one column per term of [`terms`] (the total last), one row per mode of `modes`, each panel
/// labelled with its term, mode, formula and (with [`CompareOptions::times`]) render time.
pub fn term_sheet(
    mesh: &Mesh,
    camera: &Camera,
    lighting: &Lighting,
    modes: &[Shading],
    per_light: bool,
    background: Vec3,
    opts: &CompareOptions,
) -> Image {
    let terms = terms(lighting, per_light);
    let layout = opts.layout(terms.len(), modes.len(), 3);
    let mut out = layout.canvas(opts.gutter_color);
    for (r, &shading) in modes.iter().enumerate() {
        for (c, t) in terms.iter().enumerate() {
            let ropts = CompareOptions::panel_options(&layout, background, shading);
            let ((img, _), ms) = opts.render_panel(mesh, camera, &t.lighting, &ropts);
            let mode = mode_title(shading);
            let time = ms.map(|ms| format!("{ms:.1} ms")).unwrap_or_default();
            let lines = vec![
                vec![format!("{}  {mode}", t.name), t.name.clone()],
                vec![t.formula.clone()],
                vec![time],
            ];
            layout.place(&mut out, c as u32, r as u32, &img, &lines);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::raster::{RenderOptions, Shading, render};
    use crate::revolve::{RevolveOptions, revolve};
    use crate::scene::Scene;
    use crate::shade::{Light, LightKind};

    /// Before the clamp, the term images add up to the total image, pixel for pixel, in every mode and with
    /// terms per light; the emission and every light of the scene are on, so each term is non-zero.
    #[test]
    fn the_term_images_add_up_to_the_total() {
        let mesh = revolve(
            &crate::profile::Shape::parse("torus").unwrap().profile(16),
            &RevolveOptions::default().with_segments(24),
        )
        .unwrap()
        .0;
        let scene = Scene::default();
        let (camera, mut lighting, _) = scene.resolve_mesh(&mesh);
        lighting.material.emission = Vec3::new(0.05, 0.02, 0.0);
        lighting.lights.push(Light {
            kind: LightKind::Point {
                position: camera.eye + Vec3::new(0.5, 1.0, 0.0),
                attenuation: [1.0, 0.1, 0.05],
            },
            color: Vec3::splat(0.5),
        });
        let background = Vec3::ZERO;
        for per_light in [false, true] {
            let terms = terms(&lighting, per_light);
            assert_eq!(terms.len(), if per_light { 2 + 2 * 4 + 1 } else { 5 });
            for mode in Shading::ALL {
                let opts = RenderOptions {
                    width: 64,
                    height: 64,
                    background,
                    shading: mode,
                    ..RenderOptions::default()
                };
                let imgs: Vec<_> = terms
                    .iter()
                    .map(|t| render(&mesh, &camera, &t.lighting, &opts).0)
                    .collect();
                let (total, parts) = imgs.split_last().unwrap();
                let mut worst = 0.0f32;
                for (i, want) in total.pixels.iter().enumerate() {
                    let sum = parts
                        .iter()
                        .fold(Vec3::ZERO, |s, p| s + Vec3::from(p.pixels[i]));
                    let err = (sum - Vec3::from(*want)).abs().max_element();
                    worst = worst.max(err / Vec3::from(*want).max_element().max(1e-3));
                }
                assert!(
                    worst < 1e-5,
                    "{mode} per_light {per_light}: relative error {worst}"
                );
                for (t, img) in terms.iter().zip(&imgs) {
                    let lit = img.pixels.iter().any(|p| p.iter().any(|&c| c > 1e-4));
                    assert!(lit, "{mode}: the {} term is black", t.name);
                }
            }
        }
    }
}
