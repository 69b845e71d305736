//! The `glory` command line: argument parsing and the wiring of crates, nothing more.
//!
//! Every error is one line on stderr, `glory: <what is wrong and what is allowed>`, and exit code 2.

use std::fmt::Write as _;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use glory_optics::mie::{self, AngleSet};
use num_complex::Complex64;
use serde::Serialize;

/// glory: exact Lorenz–Mie scattering for fog and cloud droplets, tables of it, and pictures of the glory.
#[derive(Parser, Debug)]
#[command(name = "glory", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Scattering by one homogeneous sphere: efficiencies, asymmetry parameter and the amplitude
    /// functions S1, S2 (Bohren & Huffman convention, m = n + iκ with κ ≥ 0 absorbing).
    ///
    /// Example: glory mie --x 1000 --m 1.333+1e-8i --angles-deg 170:180:11 --json
    Mie(MieArgs),
    /// Size-averaged scattering tables (LUTs): build one, or look inside one.
    #[command(subcommand)]
    Lut(LutCommand),
    /// Render a picture of the glory and the observer's shadow on fog (the CPU reference renderer),
    /// computing the droplet table it needs first (progress on stderr).
    ///
    /// Example: glory render --preset fog --sun-elevation-deg 15 --distribution gamma:reff_um=10,veff=0.01
    ///          --width 640 --height 480 --fov-deg 40 -o fog.png
    Render(Box<RenderArgs>),
    /// Charts of speed against accuracy of the ways to compute a table, and of where each
    /// approximation holds (PNG, with the data as CSV beside it).
    ///
    /// Example: glory chart speed-accuracy -o docs/speed-accuracy.png
    #[command(subcommand)]
    Chart(ChartCommand),
    /// Plots after the seed paper's figures, as SVG.
    ///
    /// Example: glory plot fig5 -o docs/img/fig5.svg
    Plot(PlotArgs),
}

#[derive(Subcommand, Debug)]
enum ChartCommand {
    /// Build the fog preset's table by every method and setting, time each, and plot seconds
    /// against the P11 error in 170–180° and the picture's ΔE2000 (writes PATH and PATH.csv).
    SpeedAccuracy(ChartArgs),
    /// Map each method's single-sphere error in 170–180° over (x, Re m, Im m): where it holds,
    /// misses its tolerance, is refused or breaks (writes PATH and PATH.csv); and every Lorenz–Mie
    /// code (this engine and its peers) against the arbitrary-precision oracle over x 1e-6…1e5,
    /// Re m 0.5…10, Im m 0…10 (writes PATH-codes.png and PATH-codes.csv).
    Stability(StabilityArgs),
    /// Draw the table builder's CPU seconds against droplet size from the CSV beside PATH (written
    /// by bench/growth/run.sh, which measures it), the cost exponent in the legend.
    Growth(GrowthArgs),
}

#[derive(clap::Args, Debug)]
struct StabilityArgs {
    #[command(flatten)]
    chart: ChartArgs,
    /// The folder of the oracle's values and the peers' answers (oracle.csv, peers.csv, scatrs.csv).
    #[arg(long, default_value = "bench/stability")]
    data: std::path::PathBuf,
}

#[derive(clap::Args, Debug)]
struct GrowthArgs {
    /// Where to write the PNG; the CSV it reads is beside it with the extension .csv.
    #[arg(long, short)]
    out: std::path::PathBuf,
}

#[derive(clap::Args, Debug)]
struct ChartArgs {
    /// Where to write the PNG; the CSV goes beside it with the extension .csv.
    #[arg(long, short)]
    out: std::path::PathBuf,
    /// A small, fast version (for tests): a small picture, few wavelengths, a coarse grid.
    #[arg(long)]
    quick: bool,
}

#[derive(clap::Args, Debug)]
struct PlotArgs {
    /// Which plot: fig5 (a single droplet's and a population's phase function near backscatter, at
    /// a few wavelengths, no atmosphere).
    which: String,
    /// Droplet radius of the single droplet and effective radius of the population, µm.
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    radius_um: f64,
    /// Effective variance of the population (gamma distribution).
    #[arg(long, default_value_t = 0.01, allow_negative_numbers = true)]
    veff: f64,
    /// Wavelengths, nm.
    #[arg(long, default_value = "450,550,650")]
    wavelengths_nm: String,
    /// Largest angle from backscatter, degrees.
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    gamma_max_deg: f64,
    #[command(flatten)]
    tables: TableSourceArgs,
    /// Where to write the SVG.
    #[arg(long, short)]
    out: std::path::PathBuf,
}

#[derive(Subcommand, Debug)]
enum LutCommand {
    /// Compute a table for a droplet population and write it as a .glorylut file (format/SPEC.md).
    ///
    /// Example: glory lut build --distribution gamma:reff_um=10,veff=0.1 --wavelengths-nm 380:780:41
    ///          --angles-deg 150:180:601 --index water --out fog.glorylut
    Build(BuildArgs),
    /// Print what a .glorylut file holds: key, id, grids, cross-sections, P11.
    Inspect(InspectArgs),
    /// Write tables in a format their users already read: legendre (moments and δ-M, JSON, for
    /// DISORT), libradtran (netCDF water-cloud file for uvspec), mitsuba-xml / mitsuba-dict
    /// (Mitsuba 3 tabphase media), exr (linear-sRGB phase-function texture), exr-atlas (rows over
    /// r_eff). See docs/exports.md.
    ///
    /// Example: glory lut export cloud.glorylut --to legendre --streams 32 -o cloud.moments.json
    Export(ExportArgs),
    /// Fetch a table by its id from the local cache or a glory server and write it as a .glorylut
    /// file.
    ///
    /// Example: glory lut fetch 3f…(64 hex digits) --server http://127.0.0.1:8080 -o fog.glorylut
    Fetch(FetchArgs),
}

/// Where tables come from: the local cache, then a server if one is given, else a build on this
/// machine. Shared by `glory lut build`, `glory lut fetch` and `glory render`.
#[derive(clap::Args, Debug, Clone)]
pub struct TableSourceArgs {
    /// Take tables the cache lacks from this glory server (http://HOST:PORT) instead of computing
    /// them here; it is retried while busy (503, honouring Retry-After) or unreachable.
    #[arg(long, env = "GLORY_SERVER")]
    server: Option<String>,
    /// The local table cache, shared safely by concurrent glory processes (default
    /// $GLORY_CACHE_DIR, else $XDG_CACHE_HOME/glory/tables, else ~/.cache/glory/tables).
    #[arg(long)]
    cache_dir: Option<std::path::PathBuf>,
    /// Neither read nor write the local table cache.
    #[arg(long, conflicts_with = "cache_dir")]
    no_cache: bool,
    /// Bound the cache's size: after each write, the least recently used tables are removed until
    /// the cache holds at most this many bytes (default: unbounded).
    #[arg(long, env = "GLORY_CACHE_MAX_BYTES")]
    cache_max_bytes: Option<u64>,
}

#[derive(clap::Args, Debug)]
struct FetchArgs {
    /// The table's id: 64 lowercase hex digits (as `glory lut build` prints it).
    id: String,
    /// Where to write the table.
    #[arg(long, short)]
    out: std::path::PathBuf,
    #[command(flatten)]
    tables: TableSourceArgs,
}

#[derive(clap::Args, Debug)]
struct BuildArgs {
    /// Size distribution: gamma:reff_um=R,veff=V[,rmin_um=A,rmax_um=B], gamma:rc_um=R,alpha=A,
    /// modgamma:rc_um=R,alpha=A,gamma=G, lognormal:rg_um=R,sigma_g=S (or reff_um,veff), mono:r_um=R,
    /// preset:NAME (dust, smoke, black_carbon, sulfate, sea_salt, fog, cloud), or @FILE.json.
    /// Without rmin_um/rmax_um the tails are cut where they carry less than a tenth of the tolerance.
    #[arg(
        long,
        allow_hyphen_values = true,
        required_unless_present = "family_reff_um"
    )]
    distribution: Option<String>,
    /// A family of tables instead of one: gamma droplets over this r_eff range, MIN:MAX µm, on a
    /// grid chosen so that interpolating linearly between neighbours stays within
    /// --interpolation-tolerance; --out is then a folder for the members (ordinary tables, shared
    /// with single requests through the cache) and family.json, the manifest.
    #[arg(long, conflicts_with = "distribution")]
    family_reff_um: Option<String>,
    /// The family's v_eff values, A[,B…] (one r_eff grid each).
    #[arg(long, default_value = "0.1", requires = "family_reff_um")]
    family_veff: String,
    /// The family's interpolation tolerance (relative, on P11, the efficiency, ssa and g).
    #[arg(long, default_value_t = 1e-2, requires = "family_reff_um")]
    interpolation_tolerance: f64,
    /// Vacuum wavelengths in nm: START:STOP:COUNT or A,B,C.
    #[arg(long)]
    wavelengths_nm: String,
    /// Scattering angles in degrees (0–180): START:STOP:COUNT or A,B,C.
    #[arg(long)]
    angles_deg: String,
    /// Droplet refractive index: water (IAPWS R9-97 + Hale & Querry) or RE+IMi (κ ≥ 0 absorbs).
    #[arg(long, default_value = "water", allow_hyphen_values = true)]
    index: String,
    /// Water temperature in °C, −12 to 100 (with --index water; default 10).
    #[arg(long, allow_negative_numbers = true)]
    temperature_c: Option<f64>,
    /// Real refractive index of the medium (air ≈ 1.00028); x = 2πrN/λ, m relative = m/N.
    #[arg(long, allow_negative_numbers = true)]
    medium_index: Option<f64>,
    /// Relative accuracy of P11 at every angle and of the cross-sections, 1e-6 to 0.1.
    #[arg(long, default_value_t = 1e-3, allow_negative_numbers = true)]
    tolerance: f64,
    /// Storage precision of the arrays: f32 or f64.
    #[arg(long, default_value = "f32")]
    precision: String,
    /// Where to write the table.
    #[arg(long, short)]
    out: std::path::PathBuf,
    #[command(flatten)]
    tables: TableSourceArgs,
}

#[derive(clap::Args, Debug)]
struct RenderArgs {
    /// Scene preset: fog (an observer on a mountain, a fog bank 10 m below the eye, the sun low
    /// behind, the camera on the antisolar point); after the paper's figures fog-dense, fog-medium,
    /// fog-thin (Fig. 7), emei-3pm, emei-4pm, emei-5pm (Fig. 8), aircraft (Fig. 9).
    #[arg(long, default_value = "fog")]
    preset: String,
    /// Sun elevation above the horizon, degrees (0.5–89.5; preset fog: 15).
    #[arg(long, allow_negative_numbers = true)]
    sun_elevation_deg: Option<f64>,
    /// Sun azimuth east of north, degrees (0–360).
    #[arg(long, allow_negative_numbers = true)]
    sun_azimuth_deg: Option<f64>,
    /// Where the observer is, LAT,LON in degrees (north, east positive), with --local-time.
    #[arg(long, allow_hyphen_values = true)]
    place: Option<String>,
    /// When: YYYY-MM-DDTHH:MM[:SS]+HH:MM; the sun's place then follows from the NOAA solar-position
    /// algorithm at --place (or the preset's place: emei-* presets are on Mount Emei).
    #[arg(long, allow_hyphen_values = true)]
    local_time: Option<String>,
    /// Solar spectrum: etr (ASTM G173 extraterrestrial, the default) or blackbody (the paper's 5700 K).
    #[arg(long, default_value = "etr")]
    sun_spectrum: String,
    /// Droplet size distribution, as for `glory lut build` (preset fog: gamma:reff_um=10,veff=0.01).
    #[arg(long, allow_hyphen_values = true)]
    distribution: Option<String>,
    /// Droplets of the fog's second region (preset aircraft: gamma:reff_um=12,veff=0.01).
    #[arg(long, allow_hyphen_values = true)]
    second_distribution: Option<String>,
    /// Meteorological visibility in the fog, m (preset fog: 250).
    #[arg(long, allow_negative_numbers = true)]
    visibility_m: Option<f64>,
    /// Picture width, pixels.
    #[arg(long, allow_negative_numbers = true)]
    width: Option<usize>,
    /// Picture height, pixels.
    #[arg(long, allow_negative_numbers = true)]
    height: Option<usize>,
    /// Horizontal field of view, degrees (pinhole camera on the antisolar point).
    #[arg(long, allow_negative_numbers = true)]
    fov_deg: Option<f64>,
    /// Wavelengths of the table, nm: START:STOP:COUNT or A,B,C, within 380–780 (default: sized to the
    /// scene, see picture::scene_sized).
    #[arg(long)]
    wavelengths_nm: Option<String>,
    /// Relative accuracy of the table, 1e-6 to 0.1 (default: sized to the scene).
    #[arg(long, allow_negative_numbers = true)]
    tolerance: Option<f64>,
    /// Exposure: auto (the 99th percentile of luminance at 0.9) or a factor on radiance relative to
    /// the sunlight's white.
    #[arg(long, default_value = "auto", allow_negative_numbers = true)]
    exposure: String,
    /// Bits per channel of the PNG: 8 or 16.
    #[arg(long, default_value_t = 8)]
    bits: u8,
    /// How the PNG holds colours brighter than its white: compress (hue-preserving highlight
    /// compression, the default) or clip (each channel clipped at 1). OpenEXR is never tone-mapped.
    #[arg(long)]
    tone: Option<String>,
    /// The picture's white: sunlight (the sunlight at the fog, the default: a low sun's warmth is
    /// removed) or d65 (daylight: it is kept).
    #[arg(long)]
    white: Option<String>,
    /// A linear polariser on the camera: its axis in degrees anticlockwise from the picture's
    /// horizontal (0 to 180), or none (the default).
    #[arg(long, allow_negative_numbers = true)]
    polariser_deg: Option<String>,
    #[command(flatten)]
    tables: TableSourceArgs,
    /// File format: png (sRGB, the default) or exr (linear sRGB, 32-bit float OpenEXR); by default
    /// from the --out extension (.exr), else png.
    #[arg(long)]
    format: Option<String>,
    /// Where to write the picture.
    #[arg(long, short)]
    out: std::path::PathBuf,
}

#[derive(clap::Args, Debug)]
struct ExportArgs {
    /// The .glorylut file(s): one, or several for libradtran (an equidistant r_eff grid) and
    /// exr-atlas (one row each, ordered by r_eff).
    #[arg(required = true)]
    files: Vec<std::path::PathBuf>,
    /// legendre, libradtran, mitsuba-xml, mitsuba-dict, exr or exr-atlas.
    #[arg(long)]
    to: String,
    /// Where to write it.
    #[arg(long, short)]
    out: std::path::PathBuf,
    /// Streams of the discrete-ordinates solution (DISORT's NSTR, even): δ-M's f = χ_NSTR.
    #[arg(long, default_value_t = 16)]
    streams: usize,
    /// A fixed number of Legendre moments instead of the count chosen from the table.
    #[arg(long)]
    moments: Option<usize>,
    /// The moment count is where |(2l+1) χ_l| stays below this.
    #[arg(long, default_value_t = 1e-5)]
    moment_cutoff: f64,
    /// Mitsuba: droplets per cm³ (σt = N ⟨C_ext⟩).
    #[arg(long, default_value_t = 100.0)]
    number_density_cm3: f64,
    /// Mitsuba: metres per scene unit.
    #[arg(long, default_value_t = 1.0)]
    unit_m: f64,
    /// Mitsuba: relative error allowed at the table's angles (1°–179°) of the tabulation in μ.
    #[arg(long, default_value_t = 1e-2)]
    phase_tolerance: f64,
    /// Textures: the sun's spectrum, etr (ASTM G173) or blackbody:T (kelvin).
    #[arg(long, default_value = "etr")]
    sun: String,
    /// Textures: the white the colours are relative to, sun (the default) or a spectrum as --sun.
    #[arg(long, default_value = "sun")]
    white: String,
    /// Textures: uniform angles START:STOP:COUNT (default: the table's range at its finest step).
    #[arg(long)]
    angles_deg: Option<String>,
}

#[derive(clap::Args, Debug)]
struct InspectArgs {
    /// The .glorylut file.
    file: std::path::PathBuf,
    /// Print one JSON object (id, key, grids, cross-sections, p11 per wavelength, ...).
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args, Debug)]
struct MieArgs {
    /// Size parameter x = 2πrN/λ, from 1e-6 to 1e5. Or give --radius-um and --wavelength-nm.
    #[arg(long, allow_negative_numbers = true)]
    x: Option<f64>,
    /// Relative refractive index RE+IMi (e.g. 1.333+1e-8i, or 1.5 for a real index): real part 0.5–10,
    /// imaginary part 0–10 (κ ≥ 0 absorbs).
    #[arg(long, allow_hyphen_values = true)]
    m: String,
    /// Sphere radius in µm (with --wavelength-nm, instead of --x).
    #[arg(long, allow_negative_numbers = true)]
    radius_um: Option<f64>,
    /// Vacuum wavelength in nm (with --radius-um).
    #[arg(long, allow_negative_numbers = true)]
    wavelength_nm: Option<f64>,
    /// Real refractive index of the medium, N (x = 2πrN/λ; m is relative to it).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    medium_index: f64,
    /// Scattering angles in degrees, 0–180: START:STOP:COUNT (inclusive) or a list A,B,C.
    #[arg(long, default_value = "0:180:19", allow_hyphen_values = true)]
    angles_deg: String,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

/// An error for the user: printed as one line, exit code 2.
#[derive(Debug)]
pub struct UsageError(pub String);

impl std::fmt::Display for UsageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl From<glory_optics::OpticsError> for UsageError {
    fn from(e: glory_optics::OpticsError) -> Self {
        Self(e.to_string())
    }
}

/// Parse the process arguments and run; the whole of `main`.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => match e.kind() {
            clap::error::ErrorKind::DisplayHelp
            | clap::error::ErrorKind::DisplayVersion
            | clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => e.exit(),
            _ => {
                let text = e.to_string();
                let line = text
                    .lines()
                    .find(|l| !l.trim().is_empty())
                    .unwrap_or("invalid arguments")
                    .trim_start_matches("error: ");
                eprintln!("glory: {line} (see glory --help)");
                return ExitCode::from(2);
            }
        },
    };
    match run(cli) {
        Ok(out) => {
            print!("{out}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("glory: {e}");
            ExitCode::from(2)
        }
    }
}

/// Run a parsed command and return what it prints on stdout.
pub fn run(cli: Cli) -> Result<String, UsageError> {
    match cli.command {
        Command::Mie(args) => run_mie(args),
        Command::Lut(LutCommand::Build(args)) => run_lut_build(args),
        Command::Lut(LutCommand::Inspect(args)) => run_lut_inspect(args),
        Command::Lut(LutCommand::Fetch(args)) => run_lut_fetch(args),
        Command::Lut(LutCommand::Export(args)) => run_lut_export(args),
        Command::Render(args) => run_render(*args),
        Command::Chart(c) => run_chart(c),
        Command::Plot(args) => run_plot(args),
    }
}

fn run_chart(c: ChartCommand) -> Result<String, UsageError> {
    let log = |l: &str| eprintln!("{l}");
    let (out, rows) = match c {
        ChartCommand::SpeedAccuracy(a) => {
            let rows = crate::chart::speed_accuracy(&a.out, a.quick, &log).map_err(UsageError)?;
            (a.out, rows.len())
        }
        ChartCommand::Stability(a) => {
            // The stored data first: a missing folder fails before the long approximations map.
            let codes = crate::stability_codes::codes_path(&a.chart.out);
            crate::stability_codes::read_oracle(&a.data).map_err(UsageError)?;
            let rows = crate::chart::stability(&a.chart.out, a.chart.quick).map_err(UsageError)?;
            let n = crate::stability_codes::chart(&codes, &a.data)
                .map_err(UsageError)?
                .len();
            return Ok(format!(
                "{}  {}  {} rows\n{}  {}  {n} rows\n",
                a.chart.out.display(),
                crate::chart::csv_path(&a.chart.out).display(),
                rows.len(),
                codes.display(),
                crate::chart::csv_path(&codes).display(),
            ));
        }
        ChartCommand::Growth(a) => {
            let rows = crate::chart::growth(&a.out).map_err(UsageError)?;
            (a.out, rows.len())
        }
    };
    Ok(format!(
        "{}  {}  {rows} rows\n",
        out.display(),
        crate::chart::csv_path(&out).display()
    ))
}

/// `--m`: [`glory_request::parse_complex`] with the flag's one-line error.
pub fn parse_complex(s: &str) -> Result<Complex64, UsageError> {
    glory_request::parse_complex(s).ok_or_else(|| {
        UsageError(format!(
            "--m {s:?}: expected RE+IMi, e.g. 1.333+1e-8i (real part 0.5–10, imaginary part 0–10)"
        ))
    })
}

/// Parse `START:STOP:COUNT` (inclusive) or a comma-separated list (the format crate's `Grid`).
pub fn parse_grid(flag: &str, s: &str) -> Result<Vec<f64>, UsageError> {
    glory_format::Grid::parse(s)
        .map(|g| g.expand())
        .map_err(|e| {
            UsageError(format!(
                "{flag} {s:?}: {e}; expected START:STOP:COUNT or A,B,C"
            ))
        })
}

/// The JSON shape of `glory mie --json` (a contract: keep the names).
#[derive(Serialize)]
struct MieJson<'a> {
    x: f64,
    m: [f64; 2],
    terms: usize,
    qext: f64,
    qsca: f64,
    qabs: f64,
    qback: f64,
    g: f64,
    angles_deg: &'a [f64],
    s1: Vec<[f64; 2]>,
    s2: Vec<[f64; 2]>,
}

fn run_mie(a: MieArgs) -> Result<String, UsageError> {
    let m = parse_complex(&a.m)?;
    let x = match (a.x, a.radius_um, a.wavelength_nm) {
        (Some(x), None, None) => x,
        (None, Some(r), Some(l)) => {
            glory_optics::OpticsError::check_range("--radius-um", r, 1e-9, 1e7)?;
            glory_optics::OpticsError::check_range("--wavelength-nm", l, 1.0, 1e7)?;
            glory_optics::OpticsError::check_range("--medium-index", a.medium_index, 1.0, 3.0)?;
            mie::size_parameter(r * 1000.0, l, a.medium_index)
        }
        (Some(_), _, _) => {
            return Err(UsageError(
                "give either --x or --radius-um with --wavelength-nm, not both".into(),
            ));
        }
        _ => {
            return Err(UsageError(
                "give --x, or --radius-um and --wavelength-nm together".into(),
            ));
        }
    };
    let angles = AngleSet::from_degrees(&parse_grid("--angles-deg", &a.angles_deg)?)?;
    let r = mie::mie(x, m, &angles)?;
    let e = r.efficiencies;
    if a.json {
        let j = MieJson {
            x,
            m: [m.re, m.im],
            terms: r.terms,
            qext: e.qext,
            qsca: e.qsca,
            qabs: e.qabs,
            qback: e.qback,
            g: e.g,
            angles_deg: angles.degrees(),
            s1: r.s1.iter().map(|s| [s.re, s.im]).collect(),
            s2: r.s2.iter().map(|s| [s.re, s.im]).collect(),
        };
        let mut s = serde_json::to_string(&j).map_err(|e| UsageError(e.to_string()))?;
        s.push('\n');
        return Ok(s);
    }
    let mut o = String::new();
    let _ = writeln!(o, "x = {x}   m = {}{:+}i   terms = {}", m.re, m.im, r.terms);
    let _ = writeln!(
        o,
        "Qext = {:.10e}   Qsca = {:.10e}   Qabs = {:.10e}",
        e.qext, e.qsca, e.qabs
    );
    let _ = writeln!(o, "Qback = {:.10e}   g = {:.10}", e.qback, e.g);
    let _ = writeln!(o);
    let _ = writeln!(
        o,
        "{:>10}  {:>18} {:>18}  {:>18} {:>18}  {:>14}",
        "angle/°", "Re S1", "Im S1", "Re S2", "Im S2", "(|S1|²+|S2|²)/2"
    );
    for (k, &t) in angles.degrees().iter().enumerate() {
        let (s1, s2) = (r.s1[k], r.s2[k]);
        let _ = writeln!(
            o,
            "{t:>10.4}  {:>18.10e} {:>18.10e}  {:>18.10e} {:>18.10e}  {:>14.6e}",
            s1.re,
            s1.im,
            s2.re,
            s2.im,
            0.5 * (s1.norm_sqr() + s2.norm_sqr())
        );
    }
    Ok(o)
}

fn run_lut_build(a: BuildArgs) -> Result<String, UsageError> {
    use glory_request::{StrOr, TableSpec};
    let precision = match a.precision.as_str() {
        "f32" => glory_format::Precision::F32,
        "f64" => glory_format::Precision::F64,
        other => {
            return Err(UsageError(format!(
                "--precision {other:?}: allowed f32 or f64"
            )));
        }
    };
    let spec = TableSpec {
        distribution: match (a.distribution, &a.family_reff_um) {
            (Some(d), _) => distribution_arg(d)?,
            (None, _) => StrOr::Str(String::new()),
        },
        wavelengths_nm: StrOr::Str(a.wavelengths_nm),
        angles_deg: StrOr::Str(a.angles_deg),
        index: StrOr::Str(a.index),
        temperature_c: a.temperature_c,
        medium_index: a.medium_index,
        tolerance: Some(a.tolerance),
        precision: Some(precision),
    };
    if let Some(range) = &a.family_reff_um {
        return run_lut_build_family(
            range,
            &a.family_veff,
            a.interpolation_tolerance,
            spec,
            &a.tables,
            &a.out,
        );
    }
    let got = build_table(&spec, &a.tables)?;
    write_table(&got, &a.out)
}

/// `glory lut build --family-reff-um MIN:MAX`: the members through the table source (cache, server
/// or here), written to the folder `out` with the manifest `family.json`.
fn run_lut_build_family(
    range: &str,
    veff: &str,
    interpolation_tolerance: f64,
    member: glory_request::TableSpec,
    src: &TableSourceArgs,
    out: &std::path::Path,
) -> Result<String, UsageError> {
    use glory_request::family::{FamilySpec, build_family, prepare_family};
    let r: Vec<f64> = range
        .split(':')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| {
            UsageError(format!(
                "--family-reff-um {range:?}: expected MIN:MAX in µm"
            ))
        })?;
    let [lo, hi] = r[..] else {
        return Err(UsageError(format!(
            "--family-reff-um {range:?}: expected MIN:MAX in µm"
        )));
    };
    let veff: Vec<f64> = veff
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| UsageError(format!("--family-veff {veff:?}: expected A[,B…]")))?;
    let plan = prepare_family(&FamilySpec {
        reff_um: (lo, hi),
        veff,
        interpolation_tolerance,
        member,
    })
    .map_err(|mut e| {
        // The family's fields are flags of their own here.
        for (from, to) in [
            ("/family/reff_um", "/family_reff_um"),
            ("/family/veff", "/family_veff"),
            (
                "/family/interpolation_tolerance",
                "/interpolation_tolerance",
            ),
        ] {
            if e.pointer.starts_with(from) {
                e.pointer = to.to_string();
            }
        }
        flag_error(e)
    })?;
    std::fs::create_dir_all(out)
        .map_err(|e| UsageError(format!("--out {}: {e}", out.display())))?;
    let tables = src.tables()?;
    let mut written = 0usize;
    let (family, _members) = build_family(&plan, &mut |s| {
        let got = get_table(&tables, s)?;
        write_table(
            &got,
            &out.join(format!("{}.glorylut", got.table.id.as_str())),
        )?;
        written += 1;
        Ok::<_, UsageError>(got.table)
    })?;
    let json = serde_json::to_vec_pretty(&family).map_err(|e| UsageError(e.to_string()))?;
    write_atomically(&out.join("family.json"), |w| {
        std::io::Write::write_all(w, &json).map_err(|e| e.to_string())
    })?;
    let mut o = format!(
        "{}  {}  (family: {} members; estimated {:.1}–{:.1} core seconds)\n",
        family.id,
        out.join("family.json").display(),
        written,
        plan.estimate_core_seconds.0,
        plan.estimate_core_seconds.1
    );
    for row in &family.rows {
        o.push_str(&format!(
            "  v_eff {}: r_eff {:?} µm, worst accepted midpoint error {:.2e}\n",
            row.veff, row.reff_um, row.worst_accepted_error
        ));
    }
    Ok(o)
}

/// `--distribution`: written out, or `@FILE.json`, a structured distribution (the key's JSON form)
/// that the command line reads here (the request layer, which the server shares, reads no files).
fn distribution_arg(
    d: String,
) -> Result<glory_request::StrOr<glory_format::DistributionSpec>, UsageError> {
    let Some(path) = d.trim().strip_prefix('@') else {
        return Ok(glory_request::StrOr::Str(d));
    };
    let text = std::fs::read_to_string(path)
        .map_err(|e| UsageError(format!("--distribution: cannot read {path}: {e}")))?;
    serde_json::from_str(&text)
        .map(glory_request::StrOr::Value)
        .map_err(|e| UsageError(format!("--distribution: {path}: {e}")))
}

/// Writes an obtained table to `out` and says what was written.
fn write_table(
    got: &glory_client::tables::Obtained,
    out: &std::path::Path,
) -> Result<String, UsageError> {
    write_atomically(out, |w| {
        std::io::Write::write_all(w, &got.bytes).map_err(|e| e.to_string())
    })?;
    let t = &got.table;
    Ok(format!(
        "{}  {}  ({} wavelengths x {} angles, error estimate {:.2e}, {} bytes, {})\n",
        t.id.as_str(),
        out.display(),
        t.wavelengths_nm.len(),
        t.angles_deg.len(),
        t.error_estimate,
        got.bytes.len(),
        match got.origin {
            glory_client::tables::Origin::Cache => "from the cache",
            glory_client::tables::Origin::Server => "from the server",
            glory_client::tables::Origin::Built => "computed here",
        }
    ))
}

fn run_lut_fetch(a: FetchArgs) -> Result<String, UsageError> {
    let id =
        glory_format::TableId::parse(&a.id).map_err(|e| UsageError(format!("{:?}: {e}", a.id)))?;
    let tables = a.tables.tables()?;
    let progress = TableProgress::default();
    let got = tables.get_id(&id, &|p| progress.show(p));
    progress.finish();
    write_table(&got.map_err(|e| UsageError(e.to_string()))?, &a.out)
}

/// A progress bar on stderr for work estimated to take more than a moment (hidden when stderr is not
/// a terminal).
fn progress_bar(estimated_core_seconds: f64, what: &str) -> indicatif::ProgressBar {
    if estimated_core_seconds < 0.5 {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(1000),
        indicatif::ProgressDrawTarget::stderr(),
    );
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{{spinner}} {what} [{{bar:40}}] {{percent}}% ({{elapsed}}, ~{{eta}} left) {{msg}}"
        ))
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}

/// `--sun` / `--white`: etr or blackbody:T.
fn spectrum_arg(flag: &str, s: &str) -> Result<glory_optics::solar::SolarSpectrum, UsageError> {
    use glory_optics::solar::SolarSpectrum;
    if s == "etr" {
        return Ok(SolarSpectrum::AstmG173Etr);
    }
    if let Some(t) = s.strip_prefix("blackbody:") {
        if let Ok(temperature_k) = t.parse::<f64>() {
            if temperature_k.is_finite() && (1000.0..=100_000.0).contains(&temperature_k) {
                return Ok(SolarSpectrum::Blackbody { temperature_k });
            }
        }
    }
    Err(UsageError(format!(
        "{flag} {s:?}: allowed etr or blackbody:T with T in [1000, 100000] K"
    )))
}

fn run_lut_export(a: ExportArgs) -> Result<String, UsageError> {
    let mut tables = Vec::with_capacity(a.files.len());
    for f in &a.files {
        let bytes = std::fs::read(f).map_err(|e| UsageError(format!("{}: {e}", f.display())))?;
        tables.push(
            glory_format::decode(&bytes)
                .map_err(|e| UsageError(format!("{}: {e}", f.display())))?,
        );
    }
    let angles = match &a.angles_deg {
        None => None,
        Some(g) => {
            let v = parse_grid("--angles-deg", g)?;
            let uniform = v.len() >= 2
                && v.windows(2)
                    .all(|w| ((w[1] - w[0]) - (v[1] - v[0])).abs() < 1e-9 * (1.0 + w[1].abs()));
            if !uniform {
                return Err(UsageError(format!(
                    "--angles-deg {g}: a texture needs uniform angles START:STOP:COUNT"
                )));
            }
            Some((v[0], v[v.len() - 1], v.len()))
        }
    };
    let settings = glory_export::Settings {
        moments: glory_export::moments::Options {
            streams: a.streams,
            cutoff: a.moment_cutoff,
            count: a.moments,
        },
        mitsuba: glory_export::mitsuba::Options {
            number_density_cm3: a.number_density_cm3,
            unit_m: a.unit_m,
            tolerance: a.phase_tolerance,
        },
        texture: glory_export::texture::Options {
            sun: spectrum_arg("--sun", &a.sun)?,
            white: match a.white.as_str() {
                "sun" => None,
                w => Some(spectrum_arg("--white", w)?),
            },
            angles,
        },
    };
    let refs: Vec<&glory_format::Table> = tables.iter().collect();
    let bytes = glory_export::export(&a.to, &refs, &settings).map_err(|e| UsageError(e.0))?;
    write_atomically(&a.out, |w| {
        std::io::Write::write_all(w, &bytes).map_err(|e| e.to_string())
    })?;
    Ok(format!(
        "{}  {}  ({} table{}, {} bytes)\n",
        a.to,
        a.out.display(),
        tables.len(),
        if tables.len() == 1 { "" } else { "s" },
        bytes.len()
    ))
}

fn run_lut_inspect(a: InspectArgs) -> Result<String, UsageError> {
    let bytes =
        std::fs::read(&a.file).map_err(|e| UsageError(format!("{}: {e}", a.file.display())))?;
    let t = glory_format::decode(&bytes)
        .map_err(|e| UsageError(format!("{}: {e}", a.file.display())))?;
    if a.json {
        let mut s = serde_json::to_string(&glory_format::json::table_json(&t))
            .map_err(|e| UsageError(e.to_string()))?;
        s.push('\n');
        return Ok(s);
    }
    let mut o = String::new();
    let _ = writeln!(o, "id          {}", t.id.as_str());
    let _ = writeln!(o, "engine      {}", t.key.engine_version);
    let _ = writeln!(
        o,
        "grid        {} wavelengths ({}–{} nm) x {} angles ({}–{}°), {}",
        t.wavelengths_nm.len(),
        t.wavelengths_nm[0],
        t.wavelengths_nm[t.wavelengths_nm.len() - 1],
        t.angles_deg.len(),
        t.angles_deg[0],
        t.angles_deg[t.angles_deg.len() - 1],
        t.precision.as_str()
    );
    let _ = writeln!(
        o,
        "accuracy    tolerance {:e}, error estimate {:.2e}",
        t.tolerance, t.error_estimate
    );
    let _ = writeln!(
        o,
        "droplets    r_eff {:.4} µm, v_eff {:.4}, <r> {:.4} µm",
        t.moments.reff_um, t.moments.veff, t.moments.mean_radius_um
    );
    let _ = writeln!(o);
    let _ = writeln!(
        o,
        "{:>10} {:>14} {:>14} {:>10} {:>10} {:>14} {:>14}",
        "λ/nm", "Cext/µm²", "Csca/µm²", "ssa", "g", "Cback/µm²sr⁻¹", "P11(last θ)"
    );
    let na = t.angles_deg.len();
    for i in 0..t.wavelengths_nm.len() {
        let _ = writeln!(
            o,
            "{:>10.2} {:>14.6e} {:>14.6e} {:>10.7} {:>10.6} {:>14.6e} {:>14.6e}",
            t.wavelengths_nm[i],
            t.cext_um2[i],
            t.csca_um2[i],
            t.ssa[i],
            t.g[i],
            t.cback_um2_sr[i],
            t.p11[i * na + na - 1]
        );
    }
    Ok(o)
}

fn run_render(a: RenderArgs) -> Result<String, UsageError> {
    let tables = a.tables.tables()?;
    let exr = match a.format.as_deref() {
        Some("png") => false,
        Some("exr") => true,
        None => a
            .out
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("exr")),
        Some(f) => {
            return Err(UsageError(format!(
                "--format: {f:?} is not a format (allowed: png, exr)"
            )));
        }
    };
    let spec = glory_render::picture::PictureSpec {
        preset: Some(a.preset),
        sun_elevation_deg: a.sun_elevation_deg,
        sun_azimuth_deg: a.sun_azimuth_deg,
        place: a.place,
        local_time: a.local_time,
        sun_spectrum: Some(a.sun_spectrum),
        distribution: a.distribution,
        second_distribution: a.second_distribution,
        visibility_m: a.visibility_m,
        width: a.width,
        height: a.height,
        fov_deg: a.fov_deg,
        wavelengths_nm: a.wavelengths_nm,
        tolerance: a.tolerance,
        exposure: Some(a.exposure),
        bits: Some(a.bits),
        tone: a.tone,
        white: a.white,
        polariser_deg: a.polariser_deg,
    };
    let plan = glory_render::picture::plan(&spec).map_err(flag_error)?;
    let all = plan
        .tables()
        .into_iter()
        .map(|spec| Ok(get_table(&tables, spec)?.table))
        .collect::<Result<Vec<_>, UsageError>>()?;
    let table = &all[0];
    let refs: Vec<&glory_format::Table> = all.iter().collect();
    let img =
        glory_render::picture::render_image(&plan, &refs, &|_| {}).map_err(|e| UsageError(e.0))?;
    let bytes = if exr {
        glory_render::exr::exr_bytes(&img)
    } else {
        let mut out = Vec::new();
        glory_render::png::write_png(&img, plan.bits, plan.tone, &mut out).map(|_| out)
    }
    .map_err(|e| UsageError(e.0))?;
    write_atomically(&a.out, |w| {
        use std::io::Write as _;
        w.write_all(&bytes).map_err(|e| e.to_string())
    })?;
    Ok(format!(
        "{}  {}x{}  sun {:.2}° high, azimuth {:.2}°  table {}\n",
        a.out.display(),
        plan.scene.camera.width,
        plan.scene.camera.height,
        plan.scene.sun.elevation_deg,
        plan.scene.sun.azimuth_deg,
        table.id.as_str(),
    ))
}

fn run_plot(a: PlotArgs) -> Result<String, UsageError> {
    if a.which != "fig5" {
        return Err(UsageError(format!(
            "{:?} is not a plot (allowed: fig5)",
            a.which
        )));
    }
    if !(a.gamma_max_deg.is_finite() && (0.5..=30.0).contains(&a.gamma_max_deg)) {
        return Err(UsageError(format!(
            "--gamma-max-deg: {} is out of range (allowed: 0.5 to 30 degrees)",
            a.gamma_max_deg
        )));
    }
    let n = (a.gamma_max_deg / 0.02).ceil() as usize + 1;
    let angles = format!("{}:180:{n}", 180.0 - 0.02 * (n - 1) as f64);
    let tables = a.tables.tables()?;
    let table = |distribution: String| -> Result<glory_render::Droplets, UsageError> {
        let spec = glory_request::TableSpec {
            distribution: glory_request::StrOr::Str(distribution),
            wavelengths_nm: glory_request::StrOr::Str(a.wavelengths_nm.clone()),
            angles_deg: glory_request::StrOr::Str(angles.clone()),
            index: glory_request::StrOr::Str("water".into()),
            temperature_c: None,
            medium_index: None,
            tolerance: Some(1e-3),
            precision: None,
        };
        let t = get_table(&tables, &spec)?.table;
        glory_render::Droplets::from_table(&t).map_err(|e| UsageError(e.0))
    };
    let r = a.radius_um;
    let single = table(format!("mono:r_um={r}"))?;
    let population = table(format!("gamma:reff_um={r},veff={}", a.veff))?;
    crate::plot_font::register().map_err(UsageError)?;
    let svg = crate::fig5::fig5_svg(
        (&format!("one droplet, r = {r} µm"), &single),
        (
            &format!("gamma population, r_eff = {r} µm, v_eff = {}", a.veff),
            &population,
        ),
        a.gamma_max_deg,
    )
    .map_err(|e| UsageError(e.0))?;
    write_atomically(&a.out, |w| {
        use std::io::Write as _;
        w.write_all(svg.as_bytes()).map_err(|e| e.to_string())
    })?;
    Ok(format!("{}\n", a.out.display()))
}

/// A request-layer error as the CLI says it: the JSON pointer "/wavelengths_nm" becomes the flag
/// "--wavelengths-nm".
fn flag_error(e: glory_request::FieldError) -> UsageError {
    let field = e.pointer.trim_start_matches('/');
    let flag = field.split('/').next().unwrap_or(field).replace('_', "-");
    let allowed = e
        .allowed
        .map(|a| format!(" (allowed: {a})"))
        .unwrap_or_default();
    if flag.is_empty() {
        UsageError(format!("{}{allowed}", e.message))
    } else {
        UsageError(format!("--{flag}: {}{allowed}", e.message))
    }
}

impl TableSourceArgs {
    /// The table front these flags describe. An unusable `--server` or `--cache-dir` is an error;
    /// a default cache directory that cannot be made is skipped with a warning.
    pub fn tables(&self) -> Result<glory_client::Tables, UsageError> {
        let mut t = glory_client::Tables::offline();
        if !self.no_cache {
            let cache = match &self.cache_dir {
                Some(dir) => Some(glory_client::TableCache::open(dir).map_err(|e| {
                    UsageError(format!("--cache-dir {}: {}", dir.display(), e.error))
                })?),
                None => glory_client::TableCache::open_default()
                    .map_err(|e| eprintln!("glory: warning: {e}; going without a table cache"))
                    .ok(),
            };
            if let Some(c) = cache {
                t = t.with_cache(match self.cache_max_bytes {
                    Some(max) => c.with_max_bytes(max),
                    None => c,
                });
            }
        }
        if let Some(url) = &self.server {
            let server =
                glory_client::Server::new(url, glory_client::remote::ServerOptions::default())
                    .map_err(|e| UsageError(format!("--server: {e}")))?;
            t = t.with_server(server);
        }
        Ok(t)
    }
}

/// The progress display of table work on stderr: a bar for a long local build or a server's
/// job, retry notices in the bar's message (all hidden when stderr is not a terminal), and
/// warnings as lines.
#[derive(Default)]
struct TableProgress {
    bar: std::sync::OnceLock<indicatif::ProgressBar>,
}

impl TableProgress {
    fn bar(&self, what: &str, estimated_core_seconds: f64) -> &indicatif::ProgressBar {
        self.bar
            .get_or_init(|| progress_bar(estimated_core_seconds, what))
    }

    fn show(&self, p: glory_client::tables::Progress) {
        use glory_client::remote::Event;
        use glory_client::tables::Progress;
        match p {
            Progress::Building {
                fraction,
                estimated_core_seconds,
            } => self
                .bar("computing table", estimated_core_seconds)
                .set_position((fraction * 1000.0) as u64),
            Progress::Server(Event::Job {
                state,
                fraction,
                eta_seconds,
            }) => {
                let b = self.bar("server computing table", f64::INFINITY);
                b.set_position((fraction * 1000.0) as u64);
                b.set_message(format!("{state}, ~{eta_seconds:.0} s left"));
            }
            Progress::Server(Event::Retrying {
                next_try,
                wait,
                reason,
            }) => self
                .bar("waiting for the server", f64::INFINITY)
                .set_message(format!(
                    "{reason}; try {next_try} in {:.1} s",
                    wait.as_secs_f64()
                )),
            Progress::Note(n) => match self.bar.get() {
                Some(b) => b.suspend(|| eprintln!("glory: warning: {n}")),
                None => eprintln!("glory: warning: {n}"),
            },
        }
    }

    fn finish(&self) {
        if let Some(b) = self.bar.get() {
            b.finish_and_clear();
        }
    }
}

/// Prepare a table request (errors name the flag: "/wavelengths_nm" → "--wavelengths-nm") and get
/// its table from `tables` (the cache, a server, or a build here), with progress on stderr.
fn get_table(
    tables: &glory_client::Tables,
    spec: &glory_request::TableSpec,
) -> Result<glory_client::tables::Obtained, UsageError> {
    let prepared = glory_request::prepare(spec).map_err(flag_error)?;
    let progress = TableProgress::default();
    let got = tables.get_prepared(&prepared, &|p| progress.show(p));
    progress.finish();
    got.map_err(|e| UsageError(e.to_string()))
}

/// [`get_table`] with the tables that `src` describes.
fn build_table(
    spec: &glory_request::TableSpec,
    src: &TableSourceArgs,
) -> Result<glory_client::tables::Obtained, UsageError> {
    get_table(&src.tables()?, spec)
}

/// Write `out` through a temporary file beside it and a rename, so that no reader ever sees a
/// partial file; on failure the temporary file is removed and the error names `--out`.
fn write_atomically(
    out: &std::path::Path,
    write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> Result<(), String>,
) -> Result<(), UsageError> {
    use std::io::Write as _;
    let tmp = out.with_extension(format!("tmp-{}", std::process::id()));
    let written = std::fs::File::create(&tmp)
        .map_err(|e| e.to_string())
        .and_then(|f| {
            let mut buf = std::io::BufWriter::new(f);
            write(&mut buf)?;
            buf.flush().map_err(|e| e.to_string())
        })
        .and_then(|_| std::fs::rename(&tmp, out).map_err(|e| e.to_string()));
    written.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        UsageError(format!("--out {}: {e}", out.display()))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn complex_indices_parse_in_every_usual_spelling() {
        let c = |s| parse_complex(s).unwrap();
        assert_eq!(c("1.333+1e-8i"), Complex64::new(1.333, 1e-8));
        assert_eq!(c("1.5"), Complex64::new(1.5, 0.0));
        assert_eq!(c("1.5-0.1i"), Complex64::new(1.5, -0.1));
        assert_eq!(c("1.5+0.1j"), Complex64::new(1.5, 0.1));
        assert_eq!(c("1e0+1E-3i"), Complex64::new(1.0, 1e-3));
        assert_eq!(c("2+i"), Complex64::new(2.0, 1.0));
        for bad in ["", "i", "1.5+", "x+yi", "1.5+0.1k", "1.5++1i"] {
            assert!(parse_complex(bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn grids_parse_as_ranges_or_lists() {
        assert_eq!(parse_grid("g", "0:180:3").unwrap(), vec![0.0, 90.0, 180.0]);
        assert_eq!(parse_grid("g", "1, 2.5,3").unwrap(), vec![1.0, 2.5, 3.0]);
        assert!(parse_grid("g", "0:1").is_err());
        assert!(parse_grid("g", "0:1:x").is_err());
        assert!(parse_grid("g", "a,b").is_err());
    }
}
