//! Export only the fmi2 functions from the cdylib. rustc exports every `#[no_mangle]` item of
//! every linked crate, including fmi-sys's `callback_log` helper; `--exclude-libs,ALL` makes
//! the symbols that come from dependency archives local, leaving this crate's fmi2 functions.

fn main() {
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux") {
        println!("cargo:rustc-cdylib-link-arg=-Wl,--exclude-libs,ALL");
    }
}
