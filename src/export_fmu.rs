//! `hmc export-fmu OUT.fmu [--scenario FILE] [--set k=v] [--fmi-version 2|3]`: the plant with its wind model as
//! an FMI 3.0 (or 2.0) co-simulation FMU (docs/fmi.md, "The plant as an FMU").
//!
//! The FMU is a zip archive of `modelDescription.xml` (generated for the scenario by `hmc-plant-fmu`), the
//! shared library of `hmc-plant-fmu` as `binaries/x86_64-linux/hmc_plant.so` (`binaries/linux64/` for FMI 2.0; found next to the `hmc` binary,
//! where `cargo build --release --workspace` puts it), and the effective scenario (every key) as
//! `resources/scenario.toml`, with the TurbSim file as `resources/wind.bts` when the wind is one. Entries are
//! stored uncompressed (FMI allows stored and deflated entries).

use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use hmc_messages::scenario::wind::WindModel;
use hmc_plant_fmu::FmiVersion;

/// Arguments of `hmc export-fmu`.
#[derive(Debug, Clone, clap::Args)]
pub struct ExportFmuArgs {
    /// The FMU to write (overwritten).
    #[arg(value_name = "OUT.fmu")]
    pub output: PathBuf,
    #[command(flatten)]
    pub scenario: hmc_messages::scenario::ScenarioArgs,
    /// FMI version of the FMU: 3 (default) or 2 (for importers without FMI 3.0, e.g. libcosim).
    #[arg(long, value_name = "2|3", default_value_t = 3, value_parser = clap::value_parser!(u8).range(2..=3))]
    pub fmi_version: u8,
    /// The plant FMU's shared library (default: libhmc_plant_fmu.so next to the hmc binary).
    #[arg(long, value_name = "FILE.so")]
    pub library: Option<PathBuf>,
}

/// The shared library next to the running `hmc`.
fn default_library() -> Result<PathBuf> {
    let exe = std::env::current_exe().context("cannot find the hmc binary's own path")?;
    let dir = exe.parent().map(Path::to_path_buf).unwrap_or_default();
    Ok(dir.join(hmc_plant_fmu::LIBRARY_FILE))
}

/// Write the FMU and print what it holds.
pub fn run(a: ExportFmuArgs) -> Result<()> {
    let version = if a.fmi_version == 2 { FmiVersion::V2 } else { FmiVersion::V3 };
    let mut s = a.scenario.load().map_err(|e| anyhow::anyhow!("{e}"))?;
    let library = match &a.library {
        Some(l) => l.clone(),
        None => default_library()?,
    };
    if !library.is_file() {
        bail!(
            "the plant FMU's shared library {} does not exist: build it with `cargo build --release --workspace` \
             (it is the cdylib of sim-server/plant-fmu, placed next to the hmc binary), or give its path with \
             --library FILE.so",
            library.display()
        );
    }
    let binary = std::fs::read(&library).with_context(|| format!("cannot read {}", library.display()))?;
    if !hmc_plant_fmu::library_matches_this_build(&binary) {
        bail!(
            "the plant FMU's shared library {} was not built from the sources this hmc was (it has no {}): \
             cargo rebuilds it only with `cargo build --release --workspace` (a plain `cargo build` leaves it \
             stale after a change to the plant); rebuild it that way, or give the matching one with --library FILE.so",
            library.display(),
            hmc_plant_fmu::SOURCE_FINGERPRINT
        );
    }
    // A TurbSim wind file travels inside the FMU; the packed scenario names it relative to resources/.
    let bts = if s.wind.model == WindModel::Bts {
        let src = PathBuf::from(&s.wind.bts_file);
        let bytes = std::fs::read(&src).with_context(|| format!("wind.bts_file {}: cannot read it", src.display()))?;
        s.wind.bts_file = hmc_plant_fmu::BTS_RESOURCE.to_string();
        Some((bytes, src))
    } else {
        None
    };
    // Build the plant and the wind field once here, so that a scenario the FMU could not instantiate is an
    // error now, not in the importer.
    let mut check = s.clone();
    if let Some((_, src)) = &bts {
        check.wind.bts_file = src.display().to_string();
    }
    hmc_plant_fmu::instance::PlantInstance::new(&check)
        .map_err(|e| anyhow::anyhow!("the scenario does not make a plant FMU: {e}"))?;
    let description = hmc_plant_fmu::description::model_description(&s, version);

    let out = &a.output;
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let tmp = out.with_extension("fmu.partial");
    let file = std::fs::File::create(&tmp).with_context(|| format!("cannot create {}", tmp.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let stored = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    let mut put = |name: &str, bytes: &[u8], mode: u32| -> Result<()> {
        zip.start_file(name, stored.unix_permissions(mode)).with_context(|| format!("{}: {name}", tmp.display()))?;
        zip.write_all(bytes).with_context(|| format!("{}: {name}", tmp.display()))?;
        Ok(())
    };
    put("modelDescription.xml", description.as_bytes(), 0o644)?;
    let so = format!("binaries/{}/{}.so", version.platform(), hmc_plant_fmu::MODEL_IDENTIFIER);
    put(&so, &binary, 0o755)?;
    put(&format!("resources/{}", hmc_plant_fmu::SCENARIO_RESOURCE), s.to_toml().as_bytes(), 0o644)?;
    if let Some((bytes, _)) = &bts {
        put(&format!("resources/{}", hmc_plant_fmu::BTS_RESOURCE), bytes, 0o644)?;
    }
    zip.finish().with_context(|| format!("cannot finish {}", tmp.display()))?;
    std::fs::rename(&tmp, out).with_context(|| format!("cannot move {} to {}", tmp.display(), out.display()))?;
    let inputs = hmc_plant_fmu::variables::inputs().count();
    let outputs = hmc_plant_fmu::variables::outputs().count();
    println!(
        "{}: FMI {} co-simulation FMU of the plant (scenario '{}', {}), {inputs} inputs, {outputs} outputs, step {} s, \
         default stop time {} s",
        out.display(),
        version.name(),
        s.run.name,
        s.plant.configuration.name(),
        s.run.exchange_interval,
        s.run.duration
    );
    Ok(())
}
