//! Packaging of `fmu-src` models: the `.fmu` zip archive (modelDescription.xml, the shared
//! library under `binaries/<platform>/`, documentation/index.html) and the small command-line
//! tool each FMU ships to build it. A build-time crate: it is not linked into any FMU binary.

use std::fs::File;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use clap::{Parser, Subcommand};
use zip::write::SimpleFileOptions;

use fmu_src::platform::{self, Platform};
use fmu_src::{docs, xml, FmuModel};

/// Write `<out_dir>/<modelIdentifier>.fmu` from the built shared library at `library`.
pub fn write_fmu<M: FmuModel>(library: &Path, out_dir: &Path) -> io::Result<PathBuf> {
    let id = M::info().model_identifier;
    let so = std::fs::read(library).map_err(|e| {
        io::Error::new(
            e.kind(),
            format!("cannot read the FMU library {}: {e}", library.display()),
        )
    })?;
    std::fs::create_dir_all(out_dir)?;
    let path = out_dir.join(format!("{id}.fmu"));
    let mut zip = zip::ZipWriter::new(File::create(&path)?);
    let options = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    let host = Platform::host().ok_or_else(|| io::Error::other(platform::unsupported_host()))?;
    let library_name = host.library_path(id);
    let description = xml::model_description::<M>();
    let documentation = docs::index_html::<M>();
    let entries: [(&str, &[u8]); 3] = [
        ("modelDescription.xml", description.as_bytes()),
        (&library_name, &so),
        ("documentation/index.html", documentation.as_bytes()),
    ];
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
    /// Write the modelDescription.xml generated from the variable table into DIR.
    Describe {
        /// Folder to write `<modelIdentifier>.xml` into.
        #[arg(long)]
        out: PathBuf,
    },
    /// Zip the built shared library with its modelDescription and documentation.
    Package {
        /// The built cdylib (for example target/release/libgimbal_azimuth_plant.so).
        #[arg(long)]
        library: PathBuf,
        /// Folder to write `<modelIdentifier>.fmu` into.
        #[arg(long)]
        out: PathBuf,
    },
}

/// `main` of an FMU crate's packaging tool.
pub fn tool_main<M: FmuModel>() -> std::process::ExitCode {
    let result = match Cli::parse().command {
        Command::Describe { out } => std::fs::create_dir_all(&out).and_then(|_| {
            let path = out.join(model_description_file::<M>());
            std::fs::write(&path, xml::model_description::<M>()).map(|_| path)
        }),
        Command::Package { library, out } => write_fmu::<M>(&library, &out),
    };
    match result {
        Ok(path) => {
            println!("wrote {}", path.display());
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
