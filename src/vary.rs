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
use crate::revolve::{RevolveError, RevolveOptions, revolve};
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

    /// The values the key takes, as [`SweepParseError::BadValue`] says them (`a shininess (a number >= 0)`).
    fn expected(self) -> String {
        match self {
            Key::Shininess => "a shininess (a number >= 0)".into(),
            Key::Crease => "a crease angle (0 to 180 degrees)".into(),
            Key::Specular | Key::Diffuse | Key::Ambient | Key::Emission | Key::AmbientLight => {
                "a colour (a grey level like 0.5, or r:g:b, each >= 0)".into()
            }
            Key::LightDirection(_) => "a direction x:y:z (not zero)".into(),
            Key::LightPosition(_) => "a position x:y:z".into(),
            Key::Segments => format!("a segment count (3 to {})", RevolveOptions::MAX_SEGMENTS),
            Key::Estimator => "an estimator (forward, central, weighted or analytic)".into(),
            Key::Viewer => "a viewer (distant or local)".into(),
        }
    }
}

/// Why a `--vary` text does not parse as a [`Sweep`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SweepParseError {
    /// No `=` between the key and the values.
    #[error("expected KEY=V1,V2,… (keys: {KEYS})")]
    NoEquals(
        /// The whole text given.
        String,
    ),
    /// A key that is none of [`KEYS`] (or a light number that is not 1 or more).
    #[error("unknown key `{}`: expected one of {KEYS} (N counts lights from 1)", crate::echo::text(.0))]
    UnknownKey(
        /// The key as written (trimmed).
        String,
    ),
    /// A value that is not one the key takes (not a number, out of range, not a name the key knows).
    #[error("{name}: `{}` is not {}", crate::echo::text(value), key.expected())]
    BadValue {
        /// The key as written (trimmed).
        name: String,
        /// The key.
        key: Key,
        /// The value as written.
        value: String,
    },
    /// Nothing but commas and spaces after the `=`.
    #[error("{name}: no values (expected {name}=V1,V2,…)")]
    NoValues {
        /// The key as written (trimmed).
        name: String,
    },
}

/// Why a value of a sweep cannot apply to a scene ([`apply`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ApplyError {
    /// `light.N.…` names a light the scene does not have.
    #[error("light.{}: the scene has {lights} light(s)", *index as u128 + 1)]
    NoSuchLight {
        /// The light's index from 0, as [`Key::LightDirection`] and [`Key::LightPosition`] hold it (`N` is one
        /// more).
        index: usize,
        /// How many lights the scene has.
        lights: usize,
    },
    /// A value of another kind than the key takes (a parsed [`Sweep`] never pairs them so).
    #[error("internal: a value of the wrong kind")]
    WrongKind {
        /// The key.
        key: Key,
        /// The value given for it.
        value: Value,
    },
}

/// Why [`sweep_sheet`] drew no sheet.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SweepSheetError {
    /// A value cannot apply to the scene (a light it does not have).
    #[error(transparent)]
    Apply(#[from] ApplyError),
    /// A column's mesh (or the shared one) could not be made.
    #[error(transparent)]
    Revolve(#[from] RevolveError),
}

fn parse_key(k: &str) -> Result<Key, SweepParseError> {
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
                _ => return Err(SweepParseError::UnknownKey(k.to_string())),
            }
        }
    })
}

fn parse_value(key: Key, name: &str, v: &str) -> Result<Value, SweepParseError> {
    let bad = || SweepParseError::BadValue {
        name: name.to_string(),
        key,
        value: v.to_string(),
    };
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
            _ => return Err(bad()),
        },
        Key::Crease => match number(v) {
            Some(x) if (0.0..=180.0).contains(&x) => Value::Number(x),
            _ => return Err(bad()),
        },
        Key::Specular | Key::Diffuse | Key::Ambient | Key::Emission | Key::AmbientLight => {
            match vector(true) {
                Some(c) if c.min_element() >= 0.0 && c.max_element() <= crate::scene::MAX_COLOR => {
                    Value::Vector(c)
                }
                _ => return Err(bad()),
            }
        }
        Key::LightDirection(_) => match vector(false) {
            Some(d) if d.length() > 0.0 => Value::Vector(d.normalize()),
            _ => return Err(bad()),
        },
        Key::LightPosition(_) => match vector(false) {
            Some(p) => Value::Vector(p),
            None => return Err(bad()),
        },
        Key::Segments => match v.trim().parse::<u32>() {
            Ok(n) if (3..=RevolveOptions::MAX_SEGMENTS).contains(&n) => Value::Count(n),
            _ => return Err(bad()),
        },
        Key::Estimator => match v.trim().parse::<Estimator>() {
            Ok(e) => Value::Estimator(e),
            Err(_) => return Err(bad()),
        },
        Key::Viewer => match v.trim() {
            "distant" => Value::Local(false),
            "local" => Value::Local(true),
            _ => return Err(bad()),
        },
    })
}

impl FromStr for Sweep {
    type Err = SweepParseError;

    /// Parses `KEY=V1,V2,…` (at least one value).
    fn from_str(s: &str) -> Result<Sweep, SweepParseError> {
        let (name, list) = s
            .split_once('=')
            .ok_or_else(|| SweepParseError::NoEquals(s.to_string()))?;
        let name = name.trim();
        let key = parse_key(name)?;
        let values = list
            .split(',')
            .filter(|v| !v.trim().is_empty())
            .map(|v| Ok((v.trim().to_string(), parse_value(key, name, v)?)))
            .collect::<Result<Vec<_>, SweepParseError>>()?;
        if values.is_empty() {
            return Err(SweepParseError::NoValues {
                name: name.to_string(),
            });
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

/// Applies one value of a sweep for `key` to `lighting` and `revolve` (a viewer's value placed with `camera`);
/// an [`ApplyError`] when it cannot apply to this scene.
pub fn apply(
    key: Key,
    value: Value,
    lighting: &mut Lighting,
    revolve: &mut RevolveOptions,
    camera: &Camera,
) -> Result<(), ApplyError> {
    let m = &mut lighting.material;
    let light = |lighting: &mut Lighting, n: usize| -> Result<usize, ApplyError> {
        if n < lighting.lights.len() {
            Ok(n)
        } else {
            Err(ApplyError::NoSuchLight {
                index: n,
                lights: lighting.lights.len(),
            })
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
        _ => return Err(ApplyError::WrongKind { key, value }),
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
) -> Result<Image, SweepSheetError> {
    let layout = opts.layout(sweep.values.len(), modes.len(), 3);
    let mut out = layout.canvas(opts.gutter_color);
    // One mesh for every column unless the key changes it.
    let shared = if sweep.key.changes_mesh() {
        None
    } else {
        Some(revolve(profile, revolve_opts)?.0)
    };
    for (c, (text, value)) in sweep.values.iter().enumerate() {
        let (mut l, mut r) = (lighting.clone(), *revolve_opts);
        apply(sweep.key, *value, &mut l, &mut r, camera)?;
        let own;
        let mesh = match &shared {
            Some(m) => m,
            None => {
                own = revolve(profile, &r)?.0;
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
        let bad = |name: &str, key, value: &str| SweepParseError::BadValue {
            name: name.into(),
            key,
            value: value.into(),
        };
        let unknown = format!("expected one of {KEYS} (N counts lights from 1)");
        for (text, want, message) in [
            (
                "glossiness=1",
                SweepParseError::UnknownKey("glossiness".into()),
                format!("unknown key `glossiness`: {unknown}"),
            ),
            (
                "light.0.direction=0:1:0",
                SweepParseError::UnknownKey("light.0.direction".into()),
                format!("unknown key `light.0.direction`: {unknown}"),
            ),
            (
                "shininess=abc",
                bad("shininess", Key::Shininess, "abc"),
                "shininess: `abc` is not a shininess (a number >= 0)".into(),
            ),
            (
                "shininess=-1",
                bad("shininess", Key::Shininess, "-1"),
                "shininess: `-1` is not a shininess (a number >= 0)".into(),
            ),
            (
                "segments=2",
                bad("segments", Key::Segments, "2"),
                format!(
                    "segments: `2` is not a segment count (3 to {})",
                    RevolveOptions::MAX_SEGMENTS
                ),
            ),
            (
                "estimator=best",
                bad("estimator", Key::Estimator, "best"),
                "estimator: `best` is not an estimator (forward, central, weighted or analytic)"
                    .into(),
            ),
            (
                "viewer=near",
                bad("viewer", Key::Viewer, "near"),
                "viewer: `near` is not a viewer (distant or local)".into(),
            ),
            (
                "light.1.position=1:2",
                bad("light.1.position", Key::LightPosition(0), "1:2"),
                "light.1.position: `1:2` is not a position x:y:z".into(),
            ),
            (
                "light.2.direction=0:0:0",
                bad("light.2.direction", Key::LightDirection(1), "0:0:0"),
                "light.2.direction: `0:0:0` is not a direction x:y:z (not zero)".into(),
            ),
            (
                "diffuse=0.5,red",
                bad("diffuse", Key::Diffuse, "red"),
                "diffuse: `red` is not a colour (a grey level like 0.5, or r:g:b, each >= 0)"
                    .into(),
            ),
            (
                "crease=200",
                bad("crease", Key::Crease, "200"),
                "crease: `200` is not a crease angle (0 to 180 degrees)".into(),
            ),
            (
                "shininess=",
                SweepParseError::NoValues {
                    name: "shininess".into(),
                },
                "shininess: no values (expected shininess=V1,V2,…)".into(),
            ),
            (
                "shininess",
                SweepParseError::NoEquals("shininess".into()),
                format!("expected KEY=V1,V2,… (keys: {KEYS})"),
            ),
        ] {
            let e = text.parse::<Sweep>().unwrap_err();
            assert_eq!(e, want, "{text}");
            assert_eq!(e.to_string(), message, "{text}");
        }
        // Control characters in a key are escaped in the message.
        let e = "glo\u{1b}ss=1".parse::<Sweep>().unwrap_err();
        assert_eq!(e, SweepParseError::UnknownKey("glo\u{1b}ss".into()));
        assert!(
            e.to_string().starts_with("unknown key `glo\\u{1b}ss`"),
            "{e}"
        );
    }

    fn scene() -> (Profile, Camera, Lighting) {
        let profile = Profile::parse("0 0\n1 0.5\n0 1\n").unwrap();
        let camera = Camera::framing(
            Vec3::ZERO,
            1.0,
            crate::camera::Projection::Perspective { fov_y_deg: 35.0 },
        );
        let lighting = crate::scene::Scene::default().lighting(&camera);
        (profile, camera, lighting)
    }

    /// A light the scene does not have, and a value of the wrong kind, are refused naming them.
    #[test]
    fn values_that_cannot_apply_are_named() {
        let (_, camera, mut lighting) = scene();
        let lights = lighting.lights.len();
        let mut r = RevolveOptions::default();
        let e = apply(
            Key::LightPosition(8),
            Value::Vector(Vec3::ONE),
            &mut lighting,
            &mut r,
            &camera,
        )
        .unwrap_err();
        assert_eq!(e, ApplyError::NoSuchLight { index: 8, lights });
        assert_eq!(
            e.to_string(),
            format!("light.9: the scene has {lights} light(s)")
        );
        let e = apply(
            Key::Shininess,
            Value::Local(true),
            &mut lighting,
            &mut r,
            &camera,
        )
        .unwrap_err();
        assert_eq!(
            e,
            ApplyError::WrongKind {
                key: Key::Shininess,
                value: Value::Local(true)
            }
        );
        assert_eq!(e.to_string(), "internal: a value of the wrong kind");
        // The last index there is is named without overflowing.
        let e = apply(
            Key::LightDirection(usize::MAX),
            Value::Vector(Vec3::Y),
            &mut lighting,
            &mut r,
            &camera,
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(
                "light.{}: the scene has {lights} light(s)",
                usize::MAX as u128 + 1
            )
        );
        apply(
            Key::Shininess,
            Value::Number(5.0),
            &mut lighting,
            &mut r,
            &camera,
        )
        .unwrap();
        assert_eq!(lighting.material.shininess, 5.0);
    }

    /// The sheet refuses a light the scene lacks, and passes a column's revolve error on as it is.
    #[test]
    fn sweep_sheet_errors_are_the_apply_or_revolve_error() {
        let (profile, camera, lighting) = scene();
        let draw = |sweep: &str| {
            sweep_sheet(
                &profile,
                &RevolveOptions::default().with_segments(8),
                &sweep.parse().unwrap(),
                &[Shading::Phong],
                &camera,
                &lighting,
                Vec3::ZERO,
                &CompareOptions::default(),
            )
            .unwrap_err()
        };
        let e = draw("light.9.direction=0:1:0");
        let lights = lighting.lights.len();
        assert_eq!(
            e,
            SweepSheetError::Apply(ApplyError::NoSuchLight { index: 8, lights })
        );
        assert_eq!(
            e.to_string(),
            format!("light.9: the scene has {lights} light(s)")
        );
        // The analytic estimator needs a built-in shape's derivatives; these are points.
        let e = draw("estimator=analytic");
        let SweepSheetError::Revolve(inner @ RevolveError::AnalyticNeedsDerivatives(_)) = &e else {
            panic!("{e:?}")
        };
        assert_eq!(e.to_string(), inner.to_string());
        assert!(
            e.to_string().contains("the analytic estimator needs"),
            "{e}"
        );
    }
}
