//! Parameter sweeps for the sweep sheet (`revolve compare --vary KEY=V1,V2,…`): one column per value,
//! everything else as the scene and flags give it.
//!
//! Keys and their values (a colour is one grey level `0.5` or `r:g:b`; a vector is `x:y:z`):
//!
//! | key | values | changes |
//! | --- | --- | --- |
//! | `shininess` | numbers ≥ 0 | `n_s` |
//! | `specular`, `diffuse`, `ambient`, `emission` | colours | `k_s`, `k_d`, `k_a`, `k_e` |
//! | `ambient-light` | colours | `I_a` |
//! | `segments` | integers ≥ 3 | the mesh |
//! | `estimator` | `forward`, `central`, `weighted`, `analytic` | the mesh's normals |
//! | `crease` | degrees 0 … 180 | the mesh's creases |
//! | `viewer` | `distant`, `local` | `V` |
//! | `light.N.direction` | vectors | light N (from 1) becomes directional toward it |
//! | `light.N.position` | vectors | light N becomes a point light there |

use std::fmt;
use std::str::FromStr;

use glam::Vec3;

use crate::camera::Camera;
use crate::compare::{CompareOptions, mode_title};
use crate::image::Image;
use crate::profile::Profile;
use crate::raster::Shading;
use crate::revolve::{RevolveOptions, revolve};
use crate::shade::{LightKind, Lighting, Viewer};
use crate::tangent::Estimator;

/// The keys `--vary` takes, as the usage error lists them.
pub const KEYS: &str = "shininess, specular, diffuse, ambient, emission, ambient-light, segments, estimator, crease, \
                        viewer, light.N.direction, light.N.position";

/// What a sweep changes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Key {
    /// `n_s`.
    Shininess,
    /// `k_s`.
    Specular,
    /// `k_d`.
    Diffuse,
    /// `k_a`.
    Ambient,
    /// `k_e`.
    Emission,
    /// `I_a`.
    AmbientLight,
    /// Segments around the axis.
    Segments,
    /// The tangent estimator.
    Estimator,
    /// The crease angle, degrees.
    Crease,
    /// Distant or local viewer.
    Viewer,
    /// Light N (0-based) made directional toward a direction.
    LightDirection(usize),
    /// Light N (0-based) made a point light at a position.
    LightPosition(usize),
}

/// One value of a sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    /// A number (shininess, crease).
    Number(f32),
    /// A colour or a vector.
    Vector(Vec3),
    /// A count (segments).
    Count(u32),
    /// A tangent estimator.
    Estimator(Estimator),
    /// Distant (false) or local (true).
    Local(bool),
}

/// A parsed `--vary KEY=V1,V2,…`: the key, the values, and the text of each for the labels.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// The key as written.
    pub name: String,
    /// What it changes.
    pub key: Key,
    /// The values, in order, with their text.
    pub values: Vec<(String, Value)>,
}

impl Key {
    /// Whether the value changes the mesh (so each column revolves its own).
    pub fn changes_mesh(self) -> bool {
        matches!(self, Key::Segments | Key::Estimator | Key::Crease)
    }
}

fn parse_key(k: &str) -> Result<Key, String> {
    Ok(match k {
        "shininess" => Key::Shininess,
        "specular" => Key::Specular,
        "diffuse" => Key::Diffuse,
        "ambient" => Key::Ambient,
        "emission" => Key::Emission,
        "ambient-light" => Key::AmbientLight,
        "segments" => Key::Segments,
        "estimator" => Key::Estimator,
        "crease" => Key::Crease,
        "viewer" => Key::Viewer,
        _ => {
            let parts: Vec<&str> = k.split('.').collect();
            let n = match parts.as_slice() {
                ["light", n, _] => n.parse::<usize>().ok().filter(|&n| n >= 1),
                _ => None,
            };
            match (parts.as_slice(), n) {
                (["light", _, "direction"], Some(n)) => Key::LightDirection(n - 1),
                (["light", _, "position"], Some(n)) => Key::LightPosition(n - 1),
                _ => {
                    return Err(format!(
                        "unknown key `{}`: expected one of {KEYS} (N counts lights from 1)",
                        crate::echo::text(k)
                    ));
                }
            }
        }
    })
}

fn parse_value(key: Key, name: &str, v: &str) -> Result<Value, String> {
    let bad = |what: &str| format!("{name}: `{}` is not {what}", crate::echo::text(v));
    let number = |s: &str| s.trim().parse::<f32>().ok().filter(|x| x.is_finite());
    let vector = |grey_ok: bool| -> Option<Vec3> {
        let parts: Vec<&str> = v.split(':').collect();
        match parts.as_slice() {
            [g] if grey_ok => number(g).map(Vec3::splat),
            [x, y, z] => Some(Vec3::new(number(x)?, number(y)?, number(z)?)),
            _ => None,
        }
    };
    Ok(match key {
        Key::Shininess => match number(v) {
            Some(x) if x >= 0.0 => Value::Number(x),
            _ => return Err(bad("a shininess (a number >= 0)")),
        },
        Key::Crease => match number(v) {
            Some(x) if (0.0..=180.0).contains(&x) => Value::Number(x),
            _ => return Err(bad("a crease angle (0 to 180 degrees)")),
        },
        Key::Specular | Key::Diffuse | Key::Ambient | Key::Emission | Key::AmbientLight => {
            match vector(true) {
                Some(c) if c.min_element() >= 0.0 && c.max_element() <= crate::scene::MAX_COLOR => {
                    Value::Vector(c)
                }
                _ => return Err(bad("a colour (a grey level like 0.5, or r:g:b, each >= 0)")),
            }
        }
        Key::LightDirection(_) => match vector(false) {
            Some(d) if d.length() > 0.0 => Value::Vector(d.normalize()),
            _ => return Err(bad("a direction x:y:z (not zero)")),
        },
        Key::LightPosition(_) => match vector(false) {
            Some(p) => Value::Vector(p),
            None => return Err(bad("a position x:y:z")),
        },
        Key::Segments => match v.trim().parse::<u32>() {
            Ok(n) if (3..=RevolveOptions::MAX_SEGMENTS).contains(&n) => Value::Count(n),
            _ => {
                return Err(bad(&format!(
                    "a segment count (3 to {})",
                    RevolveOptions::MAX_SEGMENTS
                )));
            }
        },
        Key::Estimator => match v.trim().parse::<Estimator>() {
            Ok(e) => Value::Estimator(e),
            Err(_) => return Err(bad("an estimator (forward, central, weighted or analytic)")),
        },
        Key::Viewer => match v.trim() {
            "distant" => Value::Local(false),
            "local" => Value::Local(true),
            _ => return Err(bad("a viewer (distant or local)")),
        },
    })
}

impl FromStr for Sweep {
    type Err = String;

    /// Parses `KEY=V1,V2,…` (at least one value).
    fn from_str(s: &str) -> Result<Sweep, String> {
        let (name, list) = s
            .split_once('=')
            .ok_or_else(|| format!("expected KEY=V1,V2,… (keys: {KEYS})"))?;
        let name = name.trim();
        let key = parse_key(name)?;
        let values = list
            .split(',')
            .filter(|v| !v.trim().is_empty())
            .map(|v| Ok((v.trim().to_string(), parse_value(key, name, v)?)))
            .collect::<Result<Vec<_>, String>>()?;
        if values.is_empty() {
            return Err(format!("{name}: no values (expected {name}=V1,V2,…)"));
        }
        Ok(Sweep {
            name: name.to_string(),
            key,
            values,
        })
    }
}

impl fmt::Display for Sweep {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v: Vec<&str> = self.values.iter().map(|(t, _)| t.as_str()).collect();
        write!(f, "{}={}", self.name, v.join(","))
    }
}

/// Why a value cannot apply to this scene.
pub fn apply(
    key: Key,
    value: Value,
    lighting: &mut Lighting,
    revolve: &mut RevolveOptions,
    camera: &Camera,
) -> Result<(), String> {
    let m = &mut lighting.material;
    let light = |lighting: &mut Lighting, n: usize| -> Result<usize, String> {
        if n < lighting.lights.len() {
            Ok(n)
        } else {
            Err(format!(
                "light.{}: the scene has {} light(s)",
                n + 1,
                lighting.lights.len()
            ))
        }
    };
    match (key, value) {
        (Key::Shininess, Value::Number(x)) => m.shininess = x,
        (Key::Specular, Value::Vector(c)) => m.specular = c,
        (Key::Diffuse, Value::Vector(c)) => m.diffuse = c,
        (Key::Ambient, Value::Vector(c)) => m.ambient = c,
        (Key::Emission, Value::Vector(c)) => m.emission = c,
        (Key::AmbientLight, Value::Vector(c)) => lighting.ambient = c,
        (Key::Segments, Value::Count(n)) => *revolve = revolve.with_segments(n),
        (Key::Estimator, Value::Estimator(e)) => *revolve = revolve.with_estimator(e),
        (Key::Crease, Value::Number(x)) => *revolve = revolve.with_crease(f64::from(x)),
        (Key::Viewer, Value::Local(local)) => {
            lighting.viewer = if local {
                Viewer::Local(camera.eye)
            } else {
                Viewer::Distant(camera.toward_eye())
            };
        }
        (Key::LightDirection(n), Value::Vector(d)) => {
            let n = light(lighting, n)?;
            lighting.lights[n].kind = LightKind::Directional { direction: d };
        }
        (Key::LightPosition(n), Value::Vector(p)) => {
            let n = light(lighting, n)?;
            lighting.lights[n].kind = LightKind::Point {
                position: p,
                attenuation: crate::scene::DEFAULT_ATTENUATION,
            };
        }
        _ => return Err("internal: a value of the wrong kind".into()),
    }
    Ok(())
}

/// The sweep sheet: one column per value of `sweep`, one row per mode of `modes`, everything else as
/// `revolve_opts`, `camera` and `lighting` give it; each column revolves its own mesh when the key changes
/// it. Labels name the key and value, the mode and triangle count, and the render time.
#[allow(clippy::too_many_arguments)]
pub fn sweep_sheet(
    profile: &Profile,
    revolve_opts: &RevolveOptions,
    sweep: &Sweep,
    modes: &[Shading],
    camera: &Camera,
    lighting: &Lighting,
    background: Vec3,
    opts: &CompareOptions,
) -> Result<Image, String> {
    let layout = opts.layout(sweep.values.len(), modes.len(), 3);
    let mut out = layout.canvas(opts.gutter_color);
    // One mesh for every column unless the key changes it.
    let shared = if sweep.key.changes_mesh() {
        None
    } else {
        Some(revolve(profile, revolve_opts).map_err(|e| e.to_string())?.0)
    };
    for (c, (text, value)) in sweep.values.iter().enumerate() {
        let (mut l, mut r) = (lighting.clone(), *revolve_opts);
        apply(sweep.key, *value, &mut l, &mut r, camera)?;
        let own;
        let mesh = match &shared {
            Some(m) => m,
            None => {
                own = revolve(profile, &r).map_err(|e| e.to_string())?.0;
                &own
            }
        };
        for (row, &shading) in modes.iter().enumerate() {
            let ropts = CompareOptions::panel_options(&layout, background, shading);
            let ((img, _), ms) = opts.render_panel(mesh, camera, &l, &ropts);
            let time = ms.map(|ms| format!("{ms:.1} ms")).unwrap_or_default();
            let lines = vec![
                vec![format!("{} = {text}", sweep.name), text.clone()],
                vec![
                    format!(
                        "{}  {} triangles",
                        mode_title(shading),
                        mesh.triangle_count()
                    ),
                    mode_title(shading),
                ],
                vec![time],
            ];
            layout.place(&mut out, c as u32, row as u32, &img, &lines);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_and_values_parse_and_wrong_ones_are_named() {
        let s: Sweep = "shininess=1,10,100".parse().unwrap();
        assert_eq!(s.key, Key::Shininess);
        assert_eq!(s.values.len(), 3);
        assert_eq!(s.to_string(), "shininess=1,10,100");
        let s: Sweep = "diffuse=0.5,0.6:0.4:0.3".parse().unwrap();
        assert_eq!(s.values[0].1, Value::Vector(Vec3::splat(0.5)));
        assert_eq!(s.values[1].1, Value::Vector(Vec3::new(0.6, 0.4, 0.3)));
        let s: Sweep = "light.2.direction=0:1:0".parse().unwrap();
        assert_eq!(s.key, Key::LightDirection(1));
        assert_eq!(s.values[0].1, Value::Vector(Vec3::Y));
        let s: Sweep = "estimator=forward,central,weighted,analytic"
            .parse()
            .unwrap();
        assert!(s.key.changes_mesh() && s.values.len() == 4);
        for (text, needle) in [
            (
                "glossiness=1",
                "unknown key `glossiness`: expected one of shininess",
            ),
            ("light.0.direction=0:1:0", "unknown key"),
            ("shininess=abc", "shininess: `abc` is not a shininess"),
            ("shininess=-1", "is not a shininess"),
            ("segments=2", "is not a segment count"),
            ("estimator=best", "is not an estimator"),
            ("viewer=near", "is not a viewer"),
            ("light.1.position=1:2", "is not a position"),
            ("crease=200", "is not a crease angle"),
            ("shininess=", "no values"),
            ("shininess", "expected KEY=V1,V2"),
        ] {
            let e = text.parse::<Sweep>().unwrap_err();
            assert!(e.contains(needle), "{text}: {e}");
        }
    }
}
