//! Export only the FMI API from the cdylib: `--exclude-libs=ALL` keeps the `#[no_mangle]` symbols
//! of dependency archives (fmi-sys's `callback_log`, the Rust side of its logger shim) out of the
//! dynamic symbol table, where they could clash with another FMU's in a process that loads
//! libraries with global visibility. The `fmi2*` functions are defined in this crate's own objects
//! (`export_fmi2!`), which the option does not touch. Checked by tests/python/test_archives.py.
fn main() {
    println!("cargo:rustc-cdylib-link-arg=-Wl,--exclude-libs=ALL");
}
