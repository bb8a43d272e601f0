//! Packaging of `fmu-src` models: the `.fmu` zip archives of FMI 2.0 and FMI 3.0
//! (modelDescription.xml, the shared library under `binaries/<platform>/`,
//! documentation/index.html; one library serves both, it exports both function sets) and the
//! small command-line tool each FMU ships to build them. A build-time crate: it is not linked into any FMU binary.

use std::fs::File;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use clap::{Parser, Subcommand};
use zip::write::SimpleFileOptions;

use fmu_src::platform::{self, Platform, PLATFORMS};
use fmu_src::{docs, xml, xml3, FmiVersion, FmuModel};

/// A built shared library and the FMI platform it is for.
#[derive(Clone, Debug, PartialEq)]
pub struct Binary {
    /// The platform (`binaries/<folder>/` in the archive).
    pub platform: &'static Platform,
    /// The built library (`target/release/libgimbal_azimuth_plant.so`, …`.dll`).
    pub library: PathBuf,
}

impl Binary {
    /// `FOLDER=PATH` (`win64=target/x86_64-pc-windows-gnu/release/x.dll`), or a bare `PATH`
    /// for this machine's platform.
    pub fn parse(text: &str) -> Result<Self, String> {
        let (platform, path) = match text.split_once('=') {
            Some((folder, path)) => (
                PLATFORMS
                    .iter()
                    .find(|p| p.folder == folder)
                    .ok_or_else(|| {
                        format!(
                        "--library {text}: {folder:?} is no FMI 2.0 platform (the standard has {})",
                        PLATFORMS.iter().map(|p| p.folder).collect::<Vec<_>>().join(", ")
                    )
                    })?,
                path,
            ),
            None => (
                Platform::host().ok_or_else(platform::unsupported_host)?,
                text,
            ),
        };
        Ok(Self {
            platform,
            library: PathBuf::from(path),
        })
    }
}

/// The modelDescription.xml of `version`.
pub fn description<M: FmuModel>(version: FmiVersion) -> String {
    match version {
        FmiVersion::V2 => xml::model_description::<M>(),
        FmiVersion::V3 => xml3::model_description::<M>(),
    }
}

/// Where the FMU or description of `version` goes under `dir`: FMI 2.0 in `dir` itself (as
/// before FMI 3.0 came), FMI 3.0 in `dir/fmi3`.
pub fn version_dir(dir: &Path, version: FmiVersion) -> PathBuf {
    match version {
        FmiVersion::V2 => dir.to_path_buf(),
        FmiVersion::V3 => dir.join("fmi3"),
    }
}

/// Write the `.fmu` of `version` with each of `binaries` under its platform's folder into
/// [`version_dir`] of `out_dir`.
pub fn write_fmu<M: FmuModel>(
    version: FmiVersion,
    binaries: &[Binary],
    out_dir: &Path,
) -> io::Result<PathBuf> {
    let id = M::info().model_identifier;
    let mut libraries = Vec::with_capacity(binaries.len());
    for (k, binary) in binaries.iter().enumerate() {
        if binaries[..k].iter().any(|b| b.platform == binary.platform) {
            return Err(io::Error::other(format!(
                "two libraries for {}: give one per platform",
                binary.platform.folder
            )));
        }
        let bytes = std::fs::read(&binary.library).map_err(|e| {
            io::Error::new(
                e.kind(),
                format!(
                    "cannot read the FMU library {}: {e}",
                    binary.library.display()
                ),
            )
        })?;
        libraries.push((binary.platform.library_path(version, id), bytes));
    }
    let out_dir = version_dir(out_dir, version);
    std::fs::create_dir_all(&out_dir)?;
    let path = out_dir.join(format!("{id}.fmu"));
    let mut zip = zip::ZipWriter::new(File::create(&path)?);
    let options = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    let description = description::<M>(version);
    let documentation = docs::index_html::<M>();
    let mut entries: Vec<(&str, &[u8])> = vec![
        ("modelDescription.xml", description.as_bytes()),
        ("documentation/index.html", documentation.as_bytes()),
    ];
    entries.extend(
        libraries
            .iter()
            .map(|(name, bytes)| (name.as_str(), bytes.as_slice())),
    );
    for (name, bytes) in entries {
        zip.start_file(name, options)?;
        zip.write_all(bytes)?;
    }
    zip.finish()?;
    Ok(path)
}

/// The modelDescription file name under the repository's `modelDescription/` folder.
pub fn model_description_file<M: FmuModel>() -> String {
    format!("{}.xml", M::info().model_identifier)
}

#[derive(Parser)]
#[command(about = "Build this FMU's modelDescription.xml and .fmu archive")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Write the modelDescription.xml of FMI 2.0 (into DIR) and FMI 3.0 (into DIR/fmi3)
    /// generated from the variable table.
    Describe {
        /// Folder to write `<modelIdentifier>.xml` into.
        #[arg(long)]
        out: PathBuf,
    },
    /// Zip the built shared library with its modelDescription and documentation, as an FMI 2.0
    /// FMU in OUT and an FMI 3.0 FMU in OUT/fmi3.
    Package {
        /// A built cdylib, for this machine (target/release/libgimbal_azimuth_plant.so) or as
        /// FOLDER=PATH for another platform (win64=target/x86_64-pc-windows-gnu/release/…dll);
        /// repeatable, one per platform.
        #[arg(long, required = true, value_parser = Binary::parse)]
        library: Vec<Binary>,
        /// Folder to write `<modelIdentifier>.fmu` into.
        #[arg(long)]
        out: PathBuf,
    },
}

/// `main` of an FMU crate's packaging tool.
pub fn tool_main<M: FmuModel>() -> std::process::ExitCode {
    let command = Cli::parse().command;
    for version in [FmiVersion::V2, FmiVersion::V3] {
        let result = match &command {
            Command::Describe { out } => {
                let dir = version_dir(out, version);
                std::fs::create_dir_all(&dir).and_then(|_| {
                    let path = dir.join(model_description_file::<M>());
                    std::fs::write(&path, description::<M>(version)).map(|_| path)
                })
            }
            Command::Package { library, out } => write_fmu::<M>(version, library, out),
        };
        match result {
            Ok(path) => println!("wrote {}", path.display()),
            Err(e) => {
                eprintln!("error: {e}");
                return std::process::ExitCode::FAILURE;
            }
        }
    }
    std::process::ExitCode::SUCCESS
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_library_names_its_platform_or_is_this_machines() {
        let windows = Binary::parse("win64=target/x.dll").unwrap();
        assert_eq!(
            (windows.platform.folder, windows.library),
            ("win64", PathBuf::from("target/x.dll"))
        );
        if let Some(host) = Platform::host() {
            assert_eq!(Binary::parse("lib.so").unwrap().platform, host);
        }
        let wrong = Binary::parse("amiga=x.so").unwrap_err();
        assert!(
            wrong.contains("amiga") && wrong.contains("linux64, linux32, win64"),
            "{wrong}"
        );
    }
}
