//! FMI platforms: the `binaries/<folder>` an FMU keeps its shared library in, for each
//! operating system and architecture, as FMI 2.0 and FMI 3.0 name it. One table, read by the packaging (where to put a library)
//! and by the project's master (where to look for one).

use crate::version::FmiVersion;

/// One platform of the FMI standard (section 2.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Platform {
    /// The FMI 2.0 folder under `binaries/` (`linux64`, `win64`, …).
    pub folder: &'static str,
    /// The FMI 3.0 platform tuple, its folder under `binaries/` (`x86_64-linux`, …).
    pub fmi3_folder: &'static str,
    /// Rust's `target_os` of the platform (`std::env::consts::OS`).
    pub os: &'static str,
    /// Rust's `target_arch` of the platform (`std::env::consts::ARCH`).
    pub arch: &'static str,
    /// File name ending of a shared library there (`.so`, `.dll`, `.dylib`).
    pub library_suffix: &'static str,
}

/// Every platform the standard names.
pub const PLATFORMS: &[Platform] = &[
    Platform {
        folder: "linux64",
        fmi3_folder: "x86_64-linux",
        os: "linux",
        arch: "x86_64",
        library_suffix: ".so",
    },
    Platform {
        folder: "linux32",
        fmi3_folder: "x86-linux",
        os: "linux",
        arch: "x86",
        library_suffix: ".so",
    },
    Platform {
        folder: "win64",
        fmi3_folder: "x86_64-windows",
        os: "windows",
        arch: "x86_64",
        library_suffix: ".dll",
    },
    Platform {
        folder: "win32",
        fmi3_folder: "x86-windows",
        os: "windows",
        arch: "x86",
        library_suffix: ".dll",
    },
    Platform {
        folder: "darwin64",
        fmi3_folder: "x86_64-darwin",
        os: "macos",
        arch: "x86_64",
        library_suffix: ".dylib",
    },
];

impl Platform {
    /// The platform for `os` and `arch` (Rust's names), if the standard has one.
    pub fn of(os: &str, arch: &str) -> Option<&'static Platform> {
        PLATFORMS.iter().find(|p| p.os == os && p.arch == arch)
    }

    /// The platform this program runs on.
    pub fn host() -> Option<&'static Platform> {
        Self::of(std::env::consts::OS, std::env::consts::ARCH)
    }

    /// Path of the shared library of `model_identifier` inside an FMU archive of `version`.
    pub fn library_path(&self, version: FmiVersion, model_identifier: &str) -> String {
        let folder = match version {
            FmiVersion::V2 => self.folder,
            FmiVersion::V3 => self.fmi3_folder,
        };
        format!(
            "binaries/{folder}/{model_identifier}{}",
            self.library_suffix
        )
    }
}

/// Why no platform folder fits this machine.
pub fn unsupported_host() -> String {
    format!(
        "no FMI 2.0 platform folder for {}/{} (the standard has {})",
        std::env::consts::OS,
        std::env::consts::ARCH,
        PLATFORMS
            .iter()
            .map(|p| p.folder)
            .collect::<Vec<_>>()
            .join(", ")
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_host_and_the_standard_names_agree() {
        let linux = Platform::of("linux", "x86_64").expect("linux64");
        assert_eq!(
            linux.library_path(FmiVersion::V2, "M"),
            "binaries/linux64/M.so"
        );
        assert_eq!(
            linux.library_path(FmiVersion::V3, "M"),
            "binaries/x86_64-linux/M.so"
        );
        let windows = Platform::of("windows", "x86_64").expect("win64");
        assert_eq!(
            windows.library_path(FmiVersion::V3, "M"),
            "binaries/x86_64-windows/M.dll"
        );
        assert!(Platform::of("plan9", "mips").is_none());
        if let Some(host) = Platform::host() {
            assert_eq!(host.library_suffix, std::env::consts::DLL_SUFFIX);
        }
    }
}
