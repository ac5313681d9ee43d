//! The `revolve` command line: a thin layer that parses flags into the library's option types, calls the
//! library, and turns errors into a message and a non-zero exit code.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand};

use revolve::Mesh;
use revolve::profile::{self, Profile, Shape};
use revolve::revolve::{Report, RevolveOptions, revolve};
use revolve::tangent::Estimator;

/// Surfaces of revolution: profile curves to meshes with accurate normals, glTF/OBJ files, and
/// faceted / Gouraud / Phong renderings.
#[derive(Parser, Debug)]
#[command(name = "revolve", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Revolve a profile into a mesh and write it as .glb, .gltf (+ .bin) or .obj.
    Mesh(MeshCmd),
}

/// Where the profile comes from and how it is revolved (shared by every subcommand).
#[derive(Args, Debug, Clone)]
struct ProfileArgs {
    /// Profile file (one `x y` point per line, `#` comments, `closed`), or a built-in analytic shape:
    /// @sphere, @ellipsoid, @torus, @cylinder, @cone, with optional parameters such as @torus:R=1,r=0.25.
    profile: String,

    /// Segments around the axis (>= 3).
    #[arg(long, short = 's', default_value_t = RevolveOptions::DEFAULT_SEGMENTS)]
    segments: u32,

    /// Sweep angle in degrees (0 < sweep <= 360); a partial sweep of a solid gets flat cut faces.
    #[arg(long, default_value_t = RevolveOptions::DEFAULT_SWEEP_DEG)]
    sweep: f64,

    /// Start angle in degrees.
    #[arg(long, default_value_t = RevolveOptions::DEFAULT_START_DEG, allow_hyphen_values = true)]
    start: f64,

    /// Tangent estimator: forward, central (the lecture's), weighted, or analytic (built-in shapes only).
    #[arg(long, short = 'e', default_value_t = Estimator::Central)]
    estimator: Estimator,

    /// Crease angle in degrees: sharper turns split the vertex (180 = never).
    #[arg(long, default_value_t = RevolveOptions::DEFAULT_CREASE_DEG)]
    crease: f64,

    /// Leave out texture coordinates (the seam is then shared and the surface watertight).
    #[arg(long)]
    no_uvs: bool,

    /// Close an open profile's off-axis ends with flat disks.
    #[arg(long)]
    caps: bool,

    /// Reverse an open profile (turn the surface inside out); solids are oriented automatically.
    #[arg(long)]
    flip: bool,

    /// Merge points closer than this fraction of the profile's size.
    #[arg(long, default_value_t = RevolveOptions::DEFAULT_MERGE_TOLERANCE)]
    merge_tolerance: f64,

    /// Number of points sampled on a built-in @shape.
    #[arg(long, default_value_t = 64)]
    points: usize,
}

impl ProfileArgs {
    fn options(&self) -> RevolveOptions {
        RevolveOptions {
            segments: self.segments,
            sweep_deg: self.sweep,
            start_deg: self.start,
            estimator: self.estimator,
            crease_deg: self.crease,
            uvs: !self.no_uvs,
            caps: self.caps,
            flip: self.flip,
            merge_tolerance: self.merge_tolerance,
        }
    }

    /// The input file, if the profile is one (not a built-in shape).
    fn input_path(&self) -> Option<&Path> {
        (!self.profile.starts_with('@')).then(|| Path::new(&self.profile))
    }

    fn load(&self) -> Result<Profile> {
        if let Some(spec) = self.profile.strip_prefix('@') {
            let shape = Shape::parse(spec).map_err(anyhow::Error::msg)?;
            if self.points < 3 {
                bail!(
                    "--points {} is too few: a shape needs at least 3",
                    self.points
                );
            }
            return Ok(shape.profile(self.points).with_source(self.profile.clone()));
        }
        Ok(profile::load(Path::new(&self.profile))?)
    }

    fn revolve(&self) -> Result<(Mesh, Report)> {
        let prof = self.load()?;
        revolve(&prof, &self.options()).with_context(|| format!("cannot revolve {}", self.profile))
    }
}

#[derive(Args, Debug)]
struct MeshCmd {
    #[command(flatten)]
    profile: ProfileArgs,

    /// Output file: .glb, .gltf (writes a .bin beside it) or .obj.
    #[arg(long, short = 'o')]
    output: PathBuf,

    /// Print nothing on success.
    #[arg(long, short = 'q')]
    quiet: bool,
}

fn refuse_overwriting_input(input: Option<&Path>, output: &Path) -> Result<()> {
    if let Some(input) = input
        && revolve::output::same_file(input, output)
    {
        bail!(
            "{}: output would replace the input profile; choose another -o",
            output.display()
        );
    }
    Ok(())
}

fn run_mesh(cmd: &MeshCmd) -> Result<()> {
    // Check the output format before any work.
    revolve::export::Format::from_path(&cmd.output)?;
    refuse_overwriting_input(cmd.profile.input_path(), &cmd.output)?;
    let (mesh, report) = cmd.profile.revolve()?;
    revolve::export::save(&mesh, &cmd.output)?;
    if !cmd.quiet {
        println!(
            "{} -> {}: {report}",
            cmd.profile.profile,
            cmd.output.display()
        );
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Mesh(cmd) => run_mesh(cmd),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
