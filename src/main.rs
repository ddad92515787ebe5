//! The `rtx` command line: a thin layer over the `rtx` library.
//!
//! Exit status: 0 on success, 2 on usage or scene errors (the input needs
//! fixing), 1 on any other failure.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use rtx::accel::AcceleratorChoice;
use rtx::analysis::convergence::{ConvergenceOptions, run_convergence};
use rtx::analysis::diff::{DiffReport, DiffTolerance, diff_images, read_image};
use rtx::farm::{FarmError, TileIndex, TileSplit, merge_tiles, plan_tiles, read_tile};
use rtx::output::{OutputError, OutputFormat, write_image_atomically};
use rtx::provenance::Provenance;
use rtx::render::{PixelRect, RenderError, RenderOptions};
use rtx::sampling::SamplerKind;
use rtx::scene::description::ModeFlag;
use rtx::scene::diagnostics::{MessageFormat, collapse_repeats, sorted_by_position};
use rtx::scene::{Diagnostic, LoadedScene, SceneError, SceneOverrides, Severity, load_scene_file};
use rtx::watch::WatchEvent;

/// `eprintln!` that does not panic when stderr is closed.
macro_rules! tell {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr().lock(), $($arg)*);
    }};
}

#[derive(Parser)]
#[command(
    name = "rtx",
    version,
    about = "Render declarative RON scene files with a Whitted ray tracer"
)]
struct Cli {
    /// How scene errors and warnings are printed: human (the source line
    /// underlined), short (one line each) or json (one object per line);
    /// auto is human on a terminal and short otherwise.
    #[arg(long, global = true, value_parser = parse_message_format, default_value = "auto")]
    message_format: FormatChoice,
    #[command(subcommand)]
    command: Command,
}

/// `--message-format`, before the terminal is looked at.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum FormatChoice {
    Auto,
    Human,
    Short,
    Json,
}

fn parse_message_format(name: &str) -> Result<FormatChoice, String> {
    match name {
        "auto" => Ok(FormatChoice::Auto),
        "human" => Ok(FormatChoice::Human),
        "short" => Ok(FormatChoice::Short),
        "json" => Ok(FormatChoice::Json),
        _ => Err(format!(
            "unknown message format {name:?}; formats are auto, human, short, json"
        )),
    }
}

/// The message format of this run, decided once in `main`.
static MESSAGE_FORMAT: std::sync::OnceLock<MessageFormat> = std::sync::OnceLock::new();

fn message_format() -> MessageFormat {
    *MESSAGE_FORMAT.get().unwrap_or(&MessageFormat::Short)
}

/// Prints diagnostics in file order, repeats collapsed, in this run's
/// format (the human one shows the source lines, read from the file).
fn print_diagnostics(diagnostics: &[Diagnostic]) {
    let format = message_format();
    let sorted = collapse_repeats(&sorted_by_position(diagnostics));
    let mut sources: std::collections::HashMap<String, Option<String>> = std::collections::HashMap::new();
    for diagnostic in &sorted {
        let source = match format {
            MessageFormat::Human { .. } => sources
                .entry(diagnostic.file.clone())
                .or_insert_with(|| rtx::scene::read_scene_file(Path::new(&diagnostic.file)).ok())
                .as_deref(),
            _ => None,
        };
        let text = diagnostic.formatted(format, source);
        tell!("{}", text.trim_end_matches('\n'));
    }
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene to a .png or .bmp image.
    Render(RenderArgs),
    /// Measure error against run time for anti-aliasing and soft shadows.
    Converge(ConvergeArgs),
    /// Compare two images (exit 0 within tolerance, 1 beyond it, 2 on error).
    Diff(DiffArgs),
    /// Re-render whenever the scene or a file it uses changes, with an
    /// optional live preview page.
    Watch(WatchArgs),
    /// The ray tree of one pixel, and its colour as a sum of terms.
    Explain(ExplainArgs),
    /// List the tiles of a farm render and the job-array range.
    Plan(PlanArgs),
    /// Merge farm tiles into the full image, byte-identical to one render.
    Merge(MergeArgs),
    /// Validate a scene without rendering it (exit 0 if valid, 2 if not).
    Check {
        /// Scene file (.ron).
        scene: PathBuf,
    },
}

#[derive(clap::Args)]
struct RenderArgs {
    /// Scene file (.ron).
    scene: PathBuf,
    /// Output image; the extension picks the format: .png (8-bit sRGB),
    /// .bmp, .exr (linear float).
    #[arg(short, long)]
    output: PathBuf,
    /// Output format regardless of the extension: png, png16 (16-bit
    /// sRGB), bmp, exr (linear 32-bit float).
    #[arg(long, value_parser = parse_output_format)]
    format: Option<OutputFormat>,
    /// Worker threads (default: all cores with Multithread on, else 1).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
    threads: Option<u32>,
    #[command(flatten)]
    overrides: OverrideArgs,
    /// Render only X,Y,WIDTH,HEIGHT of the image (same pixels as the full render).
    #[arg(long, value_name = "X,Y,W,H", value_parser = parse_crop, conflicts_with = "tile")]
    crop: Option<PixelRect>,
    /// Render tile K of N (counted from 0) of a farm render: the band of
    /// rows that `rtx plan` lists for K. Merge the tiles with `rtx merge`.
    #[arg(long, value_name = "K/N", value_parser = parse_tile)]
    tile: Option<TileIndex>,
    /// How --tile shares out the rows: cost (bands of equal estimated
    /// rays, the default) or rows (bands of equal height).
    #[arg(long, value_parser = parse_split, default_value = "cost")]
    split: TileSplit,
    #[command(flatten)]
    budget: BudgetArgs,
    /// Also write each pixel's sample count as a grey PNG (black: the
    /// fewest samples, white: the most, on a log scale).
    #[arg(long, value_name = "FILE.png")]
    spp_map: Option<PathBuf>,
    /// Also write each pixel's estimated standard error as a grey PNG
    /// (mid-grey: the noise target, or the render's RMS noise; white: twice that or more).
    #[arg(long, value_name = "FILE.png")]
    noise_map: Option<PathBuf>,
    /// Print nothing but errors and warnings.
    #[arg(short, long)]
    quiet: bool,
}

/// Adaptive sampling: a noise target or a time budget.
#[derive(clap::Args, Clone, Default)]
struct BudgetArgs {
    /// Sample each pixel until its estimated standard error (linear units,
    /// RMS over R, G, B) is at most E.
    #[arg(
        long,
        value_name = "E",
        conflicts_with = "time_budget",
        allow_negative_numbers = true
    )]
    target_noise: Option<f64>,
    /// Render passes of doubling samples over the whole image while the next
    /// one is predicted to end within SECONDS; the image is the last complete pass.
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    time_budget: Option<f64>,
    /// Fewest samples a pixel takes under --target-noise (default 2 per replicate).
    #[arg(long, value_name = "N")]
    min_spp: Option<u32>,
    /// Most samples a pixel takes under --target-noise or --time-budget
    /// (default 128 per replicate).
    #[arg(long, value_name = "N")]
    max_spp: Option<u32>,
}

impl BudgetArgs {
    fn request(&self) -> rtx::render::settings::BudgetRequest {
        rtx::render::settings::BudgetRequest {
            target_noise: self.target_noise,
            time_budget_seconds: self.time_budget,
            min_samples_per_pixel: self.min_spp,
            max_samples_per_pixel: self.max_spp,
        }
    }
}

/// The scene settings a render, a plan and a watch can override.
#[derive(clap::Args, Clone, Default)]
struct OverrideArgs {
    /// Override the image width in pixels.
    #[arg(long)]
    width: Option<u32>,
    /// Override the image height in pixels.
    #[arg(long)]
    height: Option<u32>,
    /// Override render.reflection_depth.
    #[arg(long)]
    reflection_depth: Option<u32>,
    /// Turn a mode flag on (repeatable), e.g. --enable reflection.
    #[arg(long, value_name = "FLAG", value_parser = parse_mode_flag)]
    enable: Vec<ModeFlag>,
    /// Turn a mode flag off (repeatable), e.g. --disable shadow.
    #[arg(long, value_name = "FLAG", value_parser = parse_mode_flag)]
    disable: Vec<ModeFlag>,
    /// Samples per pixel, overriding any SSAA flag (a square N stratifies
    /// on an sqrt(N) x sqrt(N) grid; other N use N-rooks sampling).
    #[arg(long, value_name = "N")]
    spp: Option<u32>,
    /// Pixel sampler: stratified (the report's) or sobol (Owen-scrambled).
    #[arg(long, value_parser = parse_sampler)]
    sampler: Option<SamplerKind>,
    /// Turn off the soft-shadow early exit (15 lit / 40 dark first rays).
    #[arg(long)]
    no_early_exit: bool,
    /// Split each pixel's samples into R independent sets, for an unbiased
    /// noise estimate (R must divide the samples per pixel).
    #[arg(long, value_name = "R")]
    replicates: Option<u32>,
    /// Override render.seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Ray-query accelerator: auto (the linear scan up to 8 bounded primitives,
    /// rtx's BVH up to 2,000, the wide tree above), bvh, linear or wide (the
    /// obvhs crate's 8-wide BVH). The image is the same with each.
    #[arg(long, value_parser = parse_accelerator, default_value = "auto")]
    accel: AcceleratorChoice,
}

impl OverrideArgs {
    fn scene_overrides(&self) -> SceneOverrides {
        SceneOverrides {
            width: self.width,
            height: self.height,
            reflection_depth: self.reflection_depth,
            enable: self.enable.clone(),
            disable: self.disable.clone(),
            samples_per_pixel: self.spp,
            sampler: self.sampler,
            early_exit: self.no_early_exit.then_some(false),
            replicates: self.replicates,
            seed: self.seed,
            accelerator: self.accel,
        }
    }
}

#[derive(clap::Args)]
struct WatchArgs {
    /// Scene file (.ron).
    scene: PathBuf,
    /// Output image, rewritten after every pass (.png, .bmp or .exr).
    #[arg(short, long)]
    output: PathBuf,
    /// Serve a live preview page at ADDRESS (default 127.0.0.1:8080; a
    /// bare port means 127.0.0.1:PORT; port 0 picks a free one).
    #[arg(long, value_name = "ADDRESS", num_args = 0..=1, default_missing_value = "127.0.0.1:8080", value_parser = parse_serve_address)]
    serve: Option<std::net::SocketAddr>,
    /// Worker threads (default: all cores).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
    threads: Option<u32>,
    /// Quiet time after a change before reloading, in milliseconds.
    #[arg(long, default_value_t = 150, value_parser = clap::value_parser!(u64).range(1..=60_000))]
    debounce_ms: u64,
    #[command(flatten)]
    overrides: OverrideArgs,
}

fn parse_serve_address(text: &str) -> Result<std::net::SocketAddr, String> {
    if let Ok(port) = text.parse::<u16>() {
        return Ok(std::net::SocketAddr::from(([127, 0, 0, 1], port)));
    }
    text.parse()
        .map_err(|_| format!("expected ADDRESS:PORT (such as 127.0.0.1:8080) or a port, got {text:?}"))
}

#[derive(clap::Args)]
struct ExplainArgs {
    /// Scene file (.ron).
    scene: PathBuf,
    /// The pixel, X,Y from the top-left corner of the full image.
    #[arg(long, value_name = "X,Y", value_parser = parse_pixel)]
    pixel: (u32, u32),
    /// Print JSON (one object) instead of text.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    overrides: OverrideArgs,
}

fn parse_pixel(text: &str) -> Result<(u32, u32), String> {
    match text
        .split_once(',')
        .map(|(x, y)| (x.trim().parse::<u32>(), y.trim().parse::<u32>()))
    {
        Some((Ok(x), Ok(y))) => Ok((x, y)),
        _ => Err(format!("expected X,Y as two whole numbers, got {text:?}")),
    }
}

#[derive(clap::Args)]
struct PlanArgs {
    /// Scene file (.ron).
    scene: PathBuf,
    /// Number of tiles (at most the image height).
    #[arg(long, value_name = "N")]
    tiles: u32,
    /// How the rows are shared out: cost (the default) or rows.
    #[arg(long, value_parser = parse_split, default_value = "cost")]
    split: TileSplit,
    /// Print only the job-array range (`0-7`), for `sbatch --array=$(...)`.
    #[arg(long)]
    array: bool,
    /// Worker threads for the cost probe (the plan is the same for any).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
    threads: Option<u32>,
    #[command(flatten)]
    overrides: OverrideArgs,
}

#[derive(clap::Args)]
struct MergeArgs {
    /// Tile images written by `rtx render --tile K/N` (or --crop).
    #[arg(required = true)]
    tiles: Vec<PathBuf>,
    /// The merged image (.png).
    #[arg(short, long)]
    output: PathBuf,
    /// Print nothing but errors.
    #[arg(short, long)]
    quiet: bool,
}

#[derive(clap::Args)]
struct DiffArgs {
    /// The reference image.
    expected: PathBuf,
    /// The image to check.
    actual: PathBuf,
    /// Write a heat map of the differences (.png or .bmp).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Largest accepted RMSE (255 = 1).
    #[arg(long, value_parser = parse_limit)]
    max_rmse: Option<f64>,
    /// Largest accepted channel difference in 8-bit steps.
    #[arg(long)]
    max_abs: Option<u8>,
    /// Largest accepted fraction of pixels differing by more than --pixel-threshold.
    #[arg(long, value_parser = parse_limit)]
    max_fraction: Option<f64>,
    /// Steps a pixel may differ by before it counts towards the fraction.
    #[arg(long, default_value_t = 0)]
    pixel_threshold: u8,
}

#[derive(clap::Args)]
struct ConvergeArgs {
    /// Scene file (.ron).
    scene: PathBuf,
    /// Folder for convergence.csv, convergence.md and convergence.png.
    #[arg(long)]
    out: PathBuf,
    /// Override the image width (the sweep renders many times: keep it small).
    #[arg(long)]
    width: Option<u32>,
    /// Override the image height.
    #[arg(long)]
    height: Option<u32>,
    /// Samples per pixel of the reference (2 to 65536).
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u32).range(2..=65_536))]
    reference_spp: u32,
    /// Timed renders per setting, the fastest reported (3 to 1000).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(3..=1000))]
    runs: u32,
    /// --min-spp of the adaptive (--target-noise) lines.
    #[arg(long, value_name = "N")]
    adaptive_min_spp: Option<u32>,
    /// Worker threads.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
    threads: Option<u32>,
    /// Print nothing but errors and warnings.
    #[arg(short, long)]
    quiet: bool,
}

fn parse_sampler(name: &str) -> Result<SamplerKind, String> {
    match name.to_ascii_lowercase().as_str() {
        "stratified" => Ok(SamplerKind::Stratified),
        "sobol" => Ok(SamplerKind::Sobol),
        _ => Err(format!(
            "unknown sampler {name:?}; samplers are stratified, sobol"
        )),
    }
}

/// A tolerance limit: a finite number, zero or more.
fn parse_limit(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(value) if value.is_finite() && value >= 0.0 => Ok(value),
        Ok(value) => Err(format!("must be a finite number >= 0, got {value}")),
        Err(_) => Err(format!("expected a number, got {text:?}")),
    }
}

fn parse_output_format(name: &str) -> Result<OutputFormat, String> {
    match name.to_ascii_lowercase().as_str() {
        "png" => Ok(OutputFormat::Png),
        "png16" => Ok(OutputFormat::Png16),
        "bmp" => Ok(OutputFormat::Bmp),
        "exr" => Ok(OutputFormat::Exr),
        _ => Err(format!(
            "unknown format {name:?}; formats are png, png16, bmp, exr"
        )),
    }
}

fn parse_accelerator(name: &str) -> Result<AcceleratorChoice, String> {
    match name.to_ascii_lowercase().as_str() {
        "auto" => Ok(AcceleratorChoice::Auto),
        "bvh" => Ok(AcceleratorChoice::Bvh),
        "linear" => Ok(AcceleratorChoice::Linear),
        "wide" => Ok(AcceleratorChoice::Wide),
        _ => Err(format!(
            "unknown accelerator {name:?}; accelerators are auto, bvh, linear, wide"
        )),
    }
}

fn parse_tile(text: &str) -> Result<TileIndex, String> {
    match TileIndex::parse(text) {
        Some(tile) if tile.index < tile.count => Ok(tile),
        Some(tile) => Err(format!(
            "tile {} of {}: K counts from 0, so K must be below N",
            tile.index, tile.count
        )),
        None => Err(format!("expected K/N (tile K of N, from 0), got {text:?}")),
    }
}

fn parse_split(name: &str) -> Result<TileSplit, String> {
    match name.to_ascii_lowercase().as_str() {
        "cost" => Ok(TileSplit::Cost),
        "rows" => Ok(TileSplit::Rows),
        _ => Err(format!("unknown split {name:?}; splits are cost, rows")),
    }
}

fn parse_crop(text: &str) -> Result<PixelRect, String> {
    let parts: Vec<Result<u32, _>> = text.split(',').map(|p| p.trim().parse::<u32>()).collect();
    match parts.as_slice() {
        [Ok(x), Ok(y), Ok(width), Ok(height)] => Ok(PixelRect {
            x: *x,
            y: *y,
            width: *width,
            height: *height,
        }),
        _ => Err(format!(
            "expected X,Y,WIDTH,HEIGHT as four whole numbers, got {text:?}"
        )),
    }
}

/// `println!` that does not panic when stdout is closed (`rtx diff a b | head`):
/// the output is informational, so a vanished reader is not an error.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout().lock(), $($arg)*);
    }};
}

fn parse_mode_flag(name: &str) -> Result<ModeFlag, String> {
    ModeFlag::from_name(name).ok_or_else(|| {
        let names: Vec<&str> = ModeFlag::ALL.iter().map(|f| f.name()).collect();
        format!("unknown mode flag {name:?}; flags are {}", names.join(", "))
    })
}

fn main() -> ExitCode {
    // A panic is a bug in rtx: say so, and exit 1 as documented (not 101).
    std::panic::set_hook(Box::new(|info| {
        tell!("rtx: internal error (this is a bug in rtx, please report it): {info}");
        std::process::exit(1);
    }));
    // Ctrl-C or SIGTERM during a write: remove its temporary file, then
    // stop (130, the shell's code for an interrupt).
    let _ = ctrlc::set_handler(|| {
        rtx::output::remove_live_temporaries();
        std::process::exit(130);
    });
    let cli = Cli::parse();
    let format = match cli.message_format {
        FormatChoice::Auto if std::io::stderr().is_terminal() => MessageFormat::Human {
            color: std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty()),
        },
        FormatChoice::Auto | FormatChoice::Short => MessageFormat::Short,
        FormatChoice::Human => MessageFormat::Human {
            color: std::io::stderr().is_terminal()
                && std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty()),
        },
        FormatChoice::Json => MessageFormat::Json,
    };
    let _ = MESSAGE_FORMAT.set(format);
    let result = match cli.command {
        Command::Render(args) => run_render(args),
        Command::Converge(args) => run_converge(args),
        Command::Check { scene } => run_check(&scene),
        Command::Plan(args) => run_plan(args),
        Command::Explain(args) => run_explain(args),
        Command::Watch(args) => run_watch(args),
        Command::Merge(args) => run_merge(args),
        Command::Diff(args) => return run_diff(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            let scene_error = error.chain().find_map(|cause| cause.downcast_ref::<SceneError>());
            match scene_error {
                Some(SceneError::Invalid { diagnostics }) => {
                    print_diagnostics(diagnostics);
                    if message_format() != MessageFormat::Json {
                        let errors = diagnostics
                            .iter()
                            .filter(|d| d.severity == Severity::Error)
                            .count();
                        tell!(
                            "rtx: {errors} error{} in scene",
                            if errors == 1 { "" } else { "s" }
                        );
                    }
                }
                Some(SceneError::Syntax {
                    file,
                    location,
                    message,
                }) if message_format() != MessageFormat::Short => print_diagnostics(&[Diagnostic {
                    severity: Severity::Error,
                    file: file.clone(),
                    path: String::new(),
                    location: Some(*location),
                    end: None,
                    message: message.clone(),
                }]),
                _ => tell!("rtx: {error:#}"),
            }
            ExitCode::from(exit_status(&error))
        }
    }
}

/// Estimated rays above which `rtx render` warns before starting.
const ENORMOUS_RENDER_RAYS: f64 = 1e11;

/// 2 for problems in the user's input, 1 for everything else.
fn exit_status(error: &anyhow::Error) -> u8 {
    for cause in error.chain() {
        if cause.downcast_ref::<SceneError>().is_some() {
            return 2;
        }
        if let Some(OutputError::UnsupportedExtension { .. }) = cause.downcast_ref::<OutputError>() {
            return 2;
        }
        if let Some(RenderError::CropOutsideImage { .. } | RenderError::PixelOutsideImage { .. }) =
            cause.downcast_ref::<RenderError>()
        {
            return 2;
        }
        if let Some(error) = cause.downcast_ref::<FarmError>() {
            return if matches!(error, FarmError::Render(_)) {
                1
            } else {
                2
            };
        }
    }
    1
}

fn print_warnings(loaded: &LoadedScene) {
    print_diagnostics(&loaded.warnings);
}

/// `rtx diff`: exit 0 within tolerance, 1 beyond, 2 when it cannot compare.
/// With no limits given the images must be identical.
fn run_diff(args: DiffArgs) -> ExitCode {
    let failure = |error: &dyn std::fmt::Display| {
        tell!("rtx: {error}");
        ExitCode::from(2)
    };
    if let Some(output) = &args.output
        && let Err(error) = OutputFormat::from_path(output)
    {
        return failure(&error);
    }
    let (expected, expected_provenance) = match read_image(&args.expected) {
        Ok(read) => read,
        Err(error) => return failure(&error),
    };
    let (actual, actual_provenance) = match read_image(&args.actual) {
        Ok(read) => read,
        Err(error) => return failure(&error),
    };
    let (metrics, heat) = match diff_images(&expected, &actual, args.pixel_threshold) {
        Ok(result) => result,
        Err(error) => return failure(&error),
    };
    let tolerance = DiffTolerance {
        max_rmse: args.max_rmse,
        max_abs: args.max_abs,
        max_fraction: args.max_fraction,
    }
    .or_exact();
    let report = DiffReport::new(metrics, tolerance, expected_provenance, actual_provenance);
    say!("{}", report.metrics.summary());
    if let Some(output) = &args.output {
        if let Err(error) = write_image_atomically(output, heat.width(), heat.height(), heat.as_raw(), None) {
            // Exit 1 means "beyond tolerance"; failing to write is 2.
            tell!("rtx: {error}");
            return ExitCode::from(2);
        }
        say!("difference image: {}", output.display());
    }
    for line in report.provenance_lines().iter().chain(&report.verdict_lines()) {
        say!("{line}");
    }
    if report.within_tolerance() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}

fn run_check(scene: &Path) -> anyhow::Result<()> {
    let loaded = load_scene_file(scene, &SceneOverrides::default())?;
    print_warnings(&loaded);
    let (world, camera) = (&loaded.world, &loaded.settings.camera);
    say!(
        "{}: ok ({} primitives, {} materials, {} lights, {}x{})",
        scene.display(),
        world.primitives.len(),
        world.materials.len(),
        world.lights.len(),
        camera.width,
        camera.height
    );
    Ok(())
}

fn run_render(args: RenderArgs) -> anyhow::Result<()> {
    // Refuse a bad output name before any work is done.
    if args.format.is_none() {
        OutputFormat::from_path(&args.output)?;
    }
    let overrides = args.overrides.scene_overrides();
    let mut loaded = load_scene_file(&args.scene, &overrides)?;
    print_warnings(&loaded);
    loaded.settings.sampling = loaded.settings.sampling.with_budget(&args.budget.request())?;
    let (world, settings) = (&loaded.world, &loaded.settings);
    let estimate = rtx::render::estimated_rays(world, settings);
    if estimate > ENORMOUS_RENDER_RAYS {
        tell!(
            "rtx: warning: this render may cast up to {estimate:.2e} rays (at 10 Mrays/s, {:.1} hours); lower spp, depth, soft-shadow rays or the size to shorten it",
            estimate / 1e7 / 3600.0
        );
    }

    let show_progress = !args.quiet && std::io::stderr().is_terminal();
    let progress = if show_progress {
        let bar = ProgressBar::new(u64::from(settings.camera.height));
        if let Ok(style) = ProgressStyle::with_template("{bar:40} {pos}/{len} rows  {elapsed} (eta {eta})") {
            bar.set_style(style);
        }
        bar
    } else {
        ProgressBar::hidden()
    };
    let threads = args.threads.map(|t| t as usize);
    let crop = match args.tile {
        Some(tile) => {
            let plan = plan_tiles(world, settings, tile.count, args.split, threads)?;
            Some(plan.tiles[tile.index as usize].rect)
        }
        None => args.crop,
    };
    let options = RenderOptions {
        threads,
        crop,
        pixel_maps: args.spp_map.is_some() || args.noise_map.is_some(),
    };
    let never = std::sync::atomic::AtomicBool::new(false);
    let rendered = rtx::render::render_image(world, settings, &options, &|| progress.inc(1), &never)
        .context("render failed")?
        .expect("a render that nobody cancels finishes");
    progress.finish_and_clear();
    let (framebuffer, stats) = (&rendered.film, &rendered.stats);
    if stats.budget.unmet_pixels > 0 {
        tell!(
            "rtx: warning: {} pixels ({:.1}%) are still above the noise target at the {} spp cap; raise --max-spp or the target",
            stats.budget.unmet_pixels,
            100.0 * stats.budget.unmet_pixels as f64 / (f64::from(stats.width) * f64::from(stats.height)),
            stats.samples_per_pixel
        );
    }

    let full_image = PixelRect {
        x: 0,
        y: 0,
        width: settings.camera.width,
        height: settings.camera.height,
    };
    // A time budget's image is the uniform render at the count its passes
    // reached, and its provenance says so.
    let reached = match settings.sampling.budget {
        rtx::render::SampleBudget::TimeBudget { .. } => {
            let mut reached = settings.clone();
            reached.sampling.budget = rtx::render::SampleBudget::Fixed;
            reached.sampling.samples_per_pixel = stats.samples_per_pixel;
            reached
        }
        _ => settings.clone(),
    };
    let provenance = Provenance::new(loaded.source_hash, &reached)
        .with_assets_hash(loaded.assets_hash)
        .with_region(crop.unwrap_or(full_image), args.tile.map(|t| (t.index, t.count)));
    rtx::output::write_film_atomically(&args.output, args.format, framebuffer, Some(&provenance))?;
    if !args.quiet {
        say!("{}: {stats}", args.output.display());
    }
    if let Some(maps) = &rendered.maps {
        if let Some(path) = &args.spp_map {
            let (fewest, most) = rtx::output::write_samples_map_atomically(path, maps)?;
            if !args.quiet {
                say!(
                    "{}: samples per pixel, black {fewest} to white {most} (log scale)",
                    path.display()
                );
            }
        }
        if let Some(path) = &args.noise_map {
            let scale = match settings.sampling.budget {
                rtx::render::SampleBudget::TargetNoise { noise, .. } => noise,
                _ => stats.noise.rms(),
            };
            rtx::output::write_noise_map_atomically(path, maps, scale)?;
            if !args.quiet {
                say!(
                    "{}: standard error per pixel, mid-grey {scale:.3e}, white {:.3e} or more",
                    path.display(),
                    2.0 * scale
                );
            }
        }
    }
    Ok(())
}

fn run_watch(args: WatchArgs) -> anyhow::Result<()> {
    OutputFormat::from_path(&args.output)?;
    if let Some(address) = args.serve
        && !address.ip().is_loopback()
    {
        tell!("rtx: warning: the preview page is served on {address}, which other machines can reach");
    }
    let options = rtx::watch::WatchOptions {
        scene: args.scene.clone(),
        output: args.output.clone(),
        overrides: args.overrides.scene_overrides(),
        threads: args.threads.map(|t| t as usize),
        serve: args.serve,
        debounce: std::time::Duration::from_millis(args.debounce_ms),
    };
    let output = args.output.display().to_string();
    rtx::watch::watch(&options, &mut |event| match event {
        WatchEvent::Serving(address) => say!("preview: http://{address}/"),
        WatchEvent::Loaded { warnings } => print_diagnostics(warnings),
        WatchEvent::Invalid(error) => {
            match error {
                SceneError::Invalid { diagnostics } => print_diagnostics(diagnostics),
                other => tell!("rtx: {other}"),
            }
            tell!("rtx: the scene does not load; keeping the last good image until the next save");
        }
        WatchEvent::PassDone { pass, stats } => say!("{output}: {stats} ({pass})"),
        WatchEvent::Cancelled => say!("a newer save: the render in progress is cancelled"),
        WatchEvent::WriteFailed(error) => tell!("rtx: {error}"),
        WatchEvent::RenderFailed(error) => tell!("rtx: render failed: {error}"),
    })?;
    Ok(())
}

fn run_explain(args: ExplainArgs) -> anyhow::Result<()> {
    let loaded = load_scene_file(&args.scene, &args.overrides.scene_overrides())?;
    print_warnings(&loaded);
    let (world, settings) = (&loaded.world, &loaded.settings);
    let (x, y) = args.pixel;
    if x >= settings.camera.width || y >= settings.camera.height {
        anyhow::bail!(RenderError::PixelOutsideImage {
            x,
            y,
            image_width: settings.camera.width,
            image_height: settings.camera.height,
        });
    }
    let explanation = rtx::analysis::explain::explain_pixel(world, settings, x, y);
    if args.json {
        say!("{}", serde_json::to_string_pretty(&explanation)?);
    } else {
        let text = explanation.to_text();
        say!("{}", text.trim_end());
    }
    Ok(())
}

fn run_plan(args: PlanArgs) -> anyhow::Result<()> {
    let loaded = load_scene_file(&args.scene, &args.overrides.scene_overrides())?;
    print_warnings(&loaded);
    let (world, settings) = (&loaded.world, &loaded.settings);
    let plan = plan_tiles(
        world,
        settings,
        args.tiles,
        args.split,
        args.threads.map(|t| t as usize),
    )?;
    let last = plan.tiles.len() - 1;
    if args.array {
        say!("0-{last}");
        return Ok(());
    }
    let how = match args.split {
        TileSplit::Cost => format!(
            "bands of equal estimated rays, from a 1-spp probe of {} pixels",
            plan.probe_pixels
        ),
        TileSplit::Rows => "bands of equal height".to_string(),
    };
    say!(
        "# {}: {}x{}, {} tiles ({how})",
        args.scene.display(),
        settings.camera.width,
        settings.camera.height,
        plan.tiles.len()
    );
    for (index, tile) in plan.tiles.iter().enumerate() {
        let r = tile.rect;
        say!(
            "tile {index}/{}: --crop {},{},{},{}  rows {}..{}  estimated share {:.1}%",
            plan.tiles.len(),
            r.x,
            r.y,
            r.width,
            r.height,
            r.y,
            r.y + r.height,
            100.0 * tile.estimated_share
        );
    }
    say!("#SBATCH --array=0-{last}");
    Ok(())
}

fn run_merge(args: MergeArgs) -> anyhow::Result<()> {
    if OutputFormat::from_path(&args.output)? != OutputFormat::Png {
        anyhow::bail!(FarmError::MergeFormat {
            path: args.output.clone(),
        });
    }
    let tiles = args
        .tiles
        .iter()
        .map(|path| read_tile(path))
        .collect::<Result<Vec<_>, _>>()?;
    let merged = merge_tiles(&tiles)?;
    rtx::output::write_png_samples_atomically(
        &args.output,
        merged.width,
        merged.height,
        merged.sixteen_bit,
        &merged.samples,
        Some(&merged.provenance),
    )?;
    if !args.quiet {
        say!(
            "{}: {} tiles merged, {}x{}",
            args.output.display(),
            tiles.len(),
            merged.width,
            merged.height
        );
    }
    Ok(())
}

fn run_converge(args: ConvergeArgs) -> anyhow::Result<()> {
    // Refuse an unwritable --out before the (long) sweep.
    std::fs::create_dir_all(&args.out)
        .and_then(|()| {
            let probe = args.out.join(".rtx-write-check");
            std::fs::write(&probe, b"")?;
            std::fs::remove_file(&probe)
        })
        .with_context(|| format!("cannot write to --out {}", args.out.display()))?;
    let overrides = SceneOverrides {
        width: args.width,
        height: args.height,
        ..SceneOverrides::default()
    };
    let loaded = load_scene_file(&args.scene, &overrides)?;
    print_warnings(&loaded);
    let options = ConvergenceOptions {
        reference_spp: args.reference_spp,
        runs: args.runs as usize,
        threads: args.threads.map(|t| t as usize),
        adaptive_min_spp: args.adaptive_min_spp,
    };
    let bar = if !args.quiet && std::io::stderr().is_terminal() {
        let bar = ProgressBar::new(1);
        if let Ok(style) = ProgressStyle::with_template("{bar:40} {pos}/{len} renders  {elapsed} (eta {eta})")
        {
            bar.set_style(style);
        }
        bar
    } else {
        ProgressBar::hidden()
    };
    let name = args
        .scene
        .file_stem()
        .map_or_else(|| "scene".to_string(), |s| s.to_string_lossy().into_owned());
    let report = run_convergence(
        &loaded.world,
        &loaded.settings,
        &name,
        &options,
        &|done, total| {
            bar.set_length(total as u64);
            bar.set_position(done as u64);
        },
    )
    .context("convergence sweep failed")?;
    bar.finish_and_clear();
    let written = report.write(&args.out)?;
    if !args.quiet {
        for ((method, slope), (_, ray_slope)) in report.slopes().into_iter().zip(report.slopes_against_rays())
        {
            let show = |slope: Option<f64>| slope.map_or("n/a".to_string(), |s| format!("{s:.2}"));
            say!(
                "{method}: slope of log RMSE against log seconds {}, against log rays per pixel {}",
                show(slope),
                show(ray_slope)
            );
        }
        for path in written {
            say!("wrote {}", path.display());
        }
    }
    Ok(())
}
