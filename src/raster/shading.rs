//! The shading mode (SPEC §6): what is interpolated across a triangle, and its names on the command line.

use std::fmt;
use std::str::FromStr;

/// Which quantity is interpolated across a triangle (SPEC §6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Shading {
    /// One colour per triangle: the geometric face normal lit once at the centroid.
    Faceted,
    /// Lighting at the three vertices, colours interpolated perspective-correct.
    Gouraud,
    /// Normals (and positions when needed) interpolated perspective-correct, renormalised, lit per pixel.
    Phong,
}

impl Shading {
    /// Every mode, in the order faceted, Gouraud, Phong.
    pub const ALL: [Shading; 3] = [Shading::Faceted, Shading::Gouraud, Shading::Phong];

    /// The lower-case name used on the command line and in file names.
    pub fn name(self) -> &'static str {
        match self {
            Shading::Faceted => "faceted",
            Shading::Gouraud => "gouraud",
            Shading::Phong => "phong",
        }
    }
}

impl fmt::Display for Shading {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Shading {
    type Err = crate::names::UnknownName;

    /// Parses `faceted`, `gouraud` or `phong` (case-insensitive).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let all = Shading::ALL;
        crate::names::find(
            &all,
            Shading::name,
            s,
            "shading mode",
            "faceted, gouraud or phong",
        )
    }
}
