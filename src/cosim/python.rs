//! FMUs whose binary embeds a Python interpreter, as pythonfmu builds them.
//!
//! pythonfmu's `binaries/linux64/<id>.so` is not linked against libpython: it uses the Python C API
//! (`Py_Initialize`, `_Py_NoneStruct`, ...) and expects the host to have libpython loaded with global
//! visibility, as a Python host (fmpy) has. pythonfmu's own note on it: "the loading application will
//! have to resolve the libpython symbols itself". A C host that loads the FMU with `RTLD_LOCAL`
//! fails with `undefined symbol: _Py_NoneStruct`. So before loading such a binary the master loads
//! a libpython with `RTLD_GLOBAL` (once per process, never unloaded).
//!
//! An FMU needs libpython when its archive has pythonfmu's layout (`resources/slavemodule.txt`, the
//! name of the Python module to run) or, for any other Python-embedding FMU, when loading its binary
//! fails with an undefined Python symbol. The FMU does not record which Python built it, so the
//! libpython is looked for in this order:
//!
//! 1. `COSIM_LIBPYTHON`, a path or file name of a libpython: when set, the only candidate;
//! 2. the shared library of the Python interpreter named by `COSIM_PYTHON`, else of `python3` (then
//!    `python`) on `PATH` (the interpreter pythonfmu usually ran in), from its `sysconfig` (`LIBDIR`,
//!    `INSTSONAME`, `LDLIBRARY`);
//! 3. the dynamic linker's search for `libpython3.N.so.1.0`, N = 14 down to 8.

use std::path::Path;
use std::process::Command;
use std::sync::Mutex;

use libloading::os::unix::{Library, RTLD_GLOBAL, RTLD_NOW};

/// The libpython loaded for the FMUs (its path or name), kept loaded for the life of the process.
static LOADED: Mutex<Option<(String, Option<Library>)>> = Mutex::new(None);

/// Why the FMU unpacked at `dir` needs libpython before its binary is loaded, if its layout says so.
pub fn needs_libpython(dir: &Path) -> Option<String> {
    let marker = dir.join("resources").join("slavemodule.txt");
    marker
        .is_file()
        .then(|| "it was built with pythonfmu (resources/slavemodule.txt), whose binary uses libpython without linking it".into())
}

/// The Python symbol named in a loader error such as `undefined symbol: _Py_NoneStruct`.
pub fn undefined_python_symbol(message: &str) -> Option<String> {
    let rest = &message[message.find("undefined symbol: ")? + "undefined symbol: ".len()..];
    let sym: String = rest.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect();
    (sym.starts_with("Py") || sym.starts_with("_Py")).then_some(sym)
}

/// Is a libpython already loaded with global visibility (a Python host, or an earlier FMU)?
fn python_is_global() -> bool {
    // SAFETY: looking a symbol up in the global scope runs no code.
    unsafe { Library::this().get::<*const ()>(b"Py_IsInitialized\0").is_ok() }
}

/// The candidate libpython files or names, in order, with the interpreters asked (for messages).
fn candidates(asked: &mut Vec<String>) -> Vec<String> {
    if let Some(p) = std::env::var_os("COSIM_LIBPYTHON") {
        return vec![p.to_string_lossy().into_owned()];
    }
    let mut out: Vec<String> = Vec::new();
    let interpreters: Vec<String> = match std::env::var_os("COSIM_PYTHON") {
        Some(p) => vec![p.to_string_lossy().into_owned()],
        None => vec!["python3".into(), "python".into()],
    };
    let script =
        "import sysconfig as s\nfor k in ('LIBDIR', 'INSTSONAME', 'LDLIBRARY', 'Py_ENABLE_SHARED'): print(s.get_config_var(k) or '')";
    for py in interpreters {
        match Command::new(&py).args(["-c", script]).output() {
            Ok(o) if o.status.success() => {
                let text = String::from_utf8_lossy(&o.stdout);
                let v: Vec<&str> = text.lines().collect();
                let (libdir, soname, ldlib, shared) =
                    (v.first().copied().unwrap_or(""), v.get(1).copied().unwrap_or(""), v.get(2).copied().unwrap_or(""), v.get(3).copied());
                if shared != Some("1") {
                    asked.push(format!("`{py}` (built without a shared libpython, Py_ENABLE_SHARED = {})", shared.unwrap_or("?")));
                    continue;
                }
                asked.push(format!("`{py}` (LIBDIR {libdir}, {soname})"));
                for name in [soname, ldlib] {
                    if !name.is_empty() {
                        if !libdir.is_empty() {
                            out.push(format!("{libdir}/{name}"));
                        }
                        out.push(name.to_string());
                    }
                }
            }
            Ok(o) => asked.push(format!("`{py}` (exit status {})", o.status)),
            Err(e) => asked.push(format!("`{py}` ({e})")),
        }
    }
    out.extend((8..=14).rev().map(|n| format!("libpython3.{n}.so.1.0")));
    let mut seen = Vec::new();
    out.retain(|c| {
        let new = !seen.contains(c);
        seen.push(c.clone());
        new
    });
    out
}

/// Makes sure a libpython is loaded with global visibility, loading one if needed; `reason` says
/// why the FMU needs it. Returns what was loaded (or "already loaded"), or a message that names
/// what was tried.
pub fn ensure_libpython(reason: &str) -> Result<String, String> {
    let mut loaded = LOADED.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((name, _)) = loaded.as_ref() {
        return Ok(name.clone());
    }
    if python_is_global() {
        *loaded = Some(("the libpython already loaded in this process".into(), None));
        return Ok("the libpython already loaded in this process".into());
    }
    let mut asked = Vec::new();
    let list = candidates(&mut asked);
    let mut tried = Vec::new();
    for c in &list {
        if c.contains('/') && !Path::new(c).exists() {
            tried.push(format!("{c} (no such file)"));
            continue;
        }
        // SAFETY: loading libpython runs its initialisers only (the interpreter is started by the
        // FMU); it stays loaded for the life of the process.
        match unsafe { Library::open(Some(c), RTLD_NOW | RTLD_GLOBAL) } {
            Ok(lib) => {
                *loaded = Some((c.clone(), Some(lib)));
                return Ok(c.clone());
            }
            Err(e) => tried.push(format!("{c} ({e})")),
        }
    }
    let how = if std::env::var_os("COSIM_LIBPYTHON").is_some() {
        "COSIM_LIBPYTHON names a libpython that cannot be loaded; point it to the libpython3.N.so.1.0 of the Python the FMU was built with"
            .to_string()
    } else {
        format!(
            "interpreters asked: {}; install a Python with a shared libpython (Debian: libpython3-dev) or set COSIM_LIBPYTHON=/path/to/libpython3.N.so.1.0",
            if asked.is_empty() { "none".into() } else { asked.join(", ") }
        )
    };
    Err(format!(
        "the FMU needs libpython loaded with global visibility ({reason}), but none could be loaded; tried: {}; {how}",
        tried.join(", ")
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_python_symbol_in_a_loader_message() {
        let m = "/tmp/x/binaries/linux64/M.so: undefined symbol: _Py_NoneStruct";
        assert_eq!(undefined_python_symbol(m).as_deref(), Some("_Py_NoneStruct"));
        assert_eq!(undefined_python_symbol("x.so: undefined symbol: PyErr_Print (more)").as_deref(), Some("PyErr_Print"));
        assert_eq!(undefined_python_symbol("x.so: undefined symbol: fmi2GetReal"), None);
        assert_eq!(undefined_python_symbol("x.so: cannot open shared object file"), None);
    }
}
