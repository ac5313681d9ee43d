//! The lane width: how many pixels, vertices or triangles a kernel handles at once ([`Lanes`]), the CPU's
//! widest (asked once per process, [`Lanes::cpu`]) and the choice of one for a frame ([`LaneChoice`],
//! the `REVOLVE_LANES` environment variable).

use std::fmt;
use std::str::FromStr;
use std::sync::OnceLock;

/// How many pixels (or vertices, or triangles) a kernel handles at once.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Lanes {
    /// One at a time: the scalar stages, the reference every wider kernel equals.
    Scalar,
    /// Four at a time in glam's `Vec4` (SSE on x86-64): the resolve and lighting; other stages scalar.
    Four,
    /// Eight at a time in AVX2 lanes: every stage that has a lane kernel.
    Eight,
    /// Sixteen at a time in AVX-512 lanes: the resolve of normal planes; other stages at eight.
    Sixteen,
}

impl Lanes {
    /// Every width, narrowest first.
    pub const ALL: [Lanes; 4] = [Lanes::Scalar, Lanes::Four, Lanes::Eight, Lanes::Sixteen];

    /// The widest width this CPU runs, detected once per process (the crate's one run-time CPU check).
    pub fn cpu() -> Lanes {
        static CPU: OnceLock<Lanes> = OnceLock::new();
        *CPU.get_or_init(|| {
            #[cfg(target_arch = "x86_64")]
            {
                if std::arch::is_x86_feature_detected!("avx512f") {
                    return Lanes::Sixteen;
                }
                if std::arch::is_x86_feature_detected!("avx2") {
                    return Lanes::Eight;
                }
            }
            Lanes::Four
        })
    }

    /// The widths this CPU runs, narrowest first.
    pub fn supported() -> Vec<Lanes> {
        Lanes::ALL
            .into_iter()
            .filter(|&l| l <= Lanes::cpu())
            .collect()
    }

    /// The name `REVOLVE_LANES` and `--explain` use: `scalar`, `4`, `8` or `16`.
    pub fn name(self) -> &'static str {
        match self {
            Lanes::Scalar => "scalar",
            Lanes::Four => "4",
            Lanes::Eight => "8",
            Lanes::Sixteen => "16",
        }
    }

    /// The instruction set behind the width.
    fn isa(self) -> &'static str {
        match self {
            Lanes::Scalar => "scalar",
            Lanes::Four => "SSE",
            Lanes::Eight => "AVX2",
            Lanes::Sixteen => "AVX-512",
        }
    }

    /// Whether the AVX2 kernels (vertex, binning, setup, the depth stamp, eight-lane lighting) run: this width
    /// is eight or more and the CPU has AVX2 (so a kernel called when this is true may assume AVX2).
    pub(crate) fn avx2(self) -> bool {
        self >= Lanes::Eight && Lanes::cpu() >= Lanes::Eight
    }

    /// This width in the lane layer, for [`crate::wide::run`] (which checks the CPU again).
    pub(crate) fn wide(self) -> crate::wide::Width {
        use crate::wide::Width;
        match self {
            Lanes::Scalar => Width::One,
            Lanes::Four => Width::Four,
            Lanes::Eight => Width::Eight,
            Lanes::Sixteen => Width::Sixteen,
        }
    }
}

impl fmt::Display for Lanes {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Lanes::Scalar => f.write_str("scalar"),
            l => write!(f, "{} lanes ({})", l.name(), l.isa()),
        }
    }
}

/// Which lane width a frame uses: the CPU's widest, or a forced one (for tests and measurements).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LaneChoice {
    /// The `REVOLVE_LANES` environment variable if it is set, else the CPU's widest.
    #[default]
    Auto,
    /// This width; one the CPU lacks is refused by [`LaneChoice::resolve`].
    Force(Lanes),
}

/// A lane width that cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LaneError {
    /// Not one of the names.
    #[error("unknown lane width {0:?}{1}: expected scalar, 4, 8, 16 or auto")]
    Unknown(String, &'static str),
    /// The CPU lacks the instructions.
    #[error("{asked} lanes{from} need {isa}, which this CPU lacks (it runs up to {best})")]
    Unsupported {
        /// The width asked for.
        asked: &'static str,
        /// Where it was asked (`" (REVOLVE_LANES)"` or empty).
        from: &'static str,
        /// The instruction set it needs.
        isa: &'static str,
        /// The widest this CPU runs.
        best: &'static str,
    },
}

/// The environment variable that forces a lane width for [`LaneChoice::Auto`].
pub const LANES_ENV: &str = "REVOLVE_LANES";

impl FromStr for LaneChoice {
    type Err = LaneError;

    /// Parses `scalar`, `4`, `8`, `16` or `auto` (case-insensitive, surrounding blanks ignored).
    fn from_str(s: &str) -> Result<Self, LaneError> {
        let t = s.trim().to_ascii_lowercase();
        if t == "auto" {
            return Ok(LaneChoice::Auto);
        }
        Lanes::ALL
            .into_iter()
            .find(|l| l.name() == t)
            .map(LaneChoice::Force)
            .ok_or_else(|| LaneError::Unknown(crate::echo::text(s), ""))
    }
}

/// Where a frame's lane width came from, for `--explain`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LaneSource {
    /// The CPU's widest.
    Cpu,
    /// [`LaneChoice::Force`].
    Forced,
    /// The `REVOLVE_LANES` environment variable.
    Environment,
}

impl LaneChoice {
    /// The width this choice gives on this CPU, and where it came from; a forced width (or a
    /// `REVOLVE_LANES` value) the CPU lacks, or an unknown `REVOLVE_LANES` value, is an error.
    pub fn resolve(self) -> Result<(Lanes, LaneSource), LaneError> {
        let check = |l: Lanes, from: &'static str| {
            if l <= Lanes::cpu() {
                Ok(l)
            } else {
                Err(LaneError::Unsupported {
                    asked: l.name(),
                    from,
                    isa: l.isa(),
                    best: Lanes::cpu().name(),
                })
            }
        };
        match self {
            LaneChoice::Force(l) => Ok((check(l, "")?, LaneSource::Forced)),
            LaneChoice::Auto => match std::env::var(LANES_ENV) {
                Ok(v) if !v.trim().is_empty() => match v.parse::<LaneChoice>() {
                    Ok(LaneChoice::Force(l)) => {
                        Ok((check(l, " (REVOLVE_LANES)")?, LaneSource::Environment))
                    }
                    Ok(LaneChoice::Auto) => Ok((Lanes::cpu(), LaneSource::Cpu)),
                    Err(_) => Err(LaneError::Unknown(
                        crate::echo::text(&v),
                        " in REVOLVE_LANES",
                    )),
                },
                _ => Ok((Lanes::cpu(), LaneSource::Cpu)),
            },
        }
    }

    /// [`LaneChoice::resolve`] for a renderer that cannot fail: an unusable choice falls back to the CPU's
    /// widest (the error is [`super::RenderOptions::validate`]'s to report).
    pub(crate) fn resolve_or_cpu(self) -> (Lanes, LaneSource) {
        self.resolve().unwrap_or((Lanes::cpu(), LaneSource::Cpu))
    }
}
