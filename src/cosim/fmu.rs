//! Importing an FMI 2.0 co-simulation FMU: unzip the archive to a temporary folder, read its
//! model description, load `binaries/linux64/<modelIdentifier>.so` through fmi-sys's libloading
//! bindings, and wrap the C instance in a safe [`Instance`] whose `Drop` frees what the C side owns.

use std::ffi::{CString, c_void};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use fmi_sys::fmi2::*;

use super::error::{CosimError, Result};
use super::logging;
use super::md::ModelDescription;
use super::python;

/// The platform folder this master loads binaries from.
pub const PLATFORM: &str = "linux64";

/// An unpacked, loaded FMU. Fields drop in order: the library is unloaded before the folder goes.
pub struct Fmu {
    pub path: PathBuf,
    pub md: ModelDescription,
    binding: Fmi2Binding,
    _dir: tempfile::TempDir,
}

unsafe extern "C" {
    fn calloc(nobj: usize, size: usize) -> *mut c_void;
    fn free(obj: *mut c_void);
}

unsafe extern "C" fn fmu_calloc(nobj: usize, size: usize) -> *mut c_void {
    unsafe { calloc(nobj, size) }
}
unsafe extern "C" fn fmu_free(obj: *mut c_void) {
    unsafe { free(obj) }
}

/// Checks that every function the master calls was found in the library, so no call can panic.
macro_rules! require_symbols {
    ($b:expr, $path:expr, $($f:ident),* $(,)?) => {
        $(
            if let Err(e) = &$b.$f {
                return Err(CosimError::Load { path: $path.to_path_buf(), message: format!("the library does not export {}: {e}", stringify!($f)) });
            }
        )*
    };
}

impl Fmu {
    /// Unzips and loads the FMU at `path`.
    pub fn load(path: &Path) -> Result<Arc<Fmu>> {
        let not_fmu = |message: String| CosimError::NotAnFmu { path: path.to_path_buf(), message };
        let dir = unpack(path, "cosim-fmu-").map_err(|e| match e {
            Unpack::Io(e) => e,
            Unpack::Bad(message) => not_fmu(message),
        })?;

        let md_path = dir.path().join("modelDescription.xml");
        if !md_path.is_file() {
            return Err(not_fmu("the archive has no modelDescription.xml at its root".into()));
        }
        let text = std::fs::read_to_string(&md_path).map_err(|e| not_fmu(format!("cannot read modelDescription.xml: {e}")))?;
        let md = ModelDescription::parse(&text, &format!("{}!modelDescription.xml", path.display()))?;

        let rel = format!("binaries/{PLATFORM}/{}.so", md.model_identifier);
        let so = dir.path().join(&rel);
        if !so.is_file() {
            let mut found = Vec::new();
            if let Ok(rd) = std::fs::read_dir(dir.path().join("binaries")) {
                for platform in rd.flatten() {
                    if let Ok(files) = std::fs::read_dir(platform.path()) {
                        for f in files.flatten() {
                            found.push(format!("binaries/{}/{}", platform.file_name().to_string_lossy(), f.file_name().to_string_lossy()));
                        }
                    }
                }
            }
            found.sort();
            return Err(CosimError::NoBinary { path: path.to_path_buf(), expected: rel, found });
        }
        // A binary that embeds Python (pythonfmu) needs libpython loaded with global visibility
        // first: when the archive's layout says so, before loading; else when loading fails with an
        // undefined Python symbol (src/cosim/python.rs).
        let load_err = |message: String| CosimError::Load { path: path.to_path_buf(), message };
        let needs_python = python::needs_libpython(dir.path());
        if let Some(reason) = &needs_python {
            let lib = python::ensure_libpython(reason).map_err(load_err)?;
            log::debug!(target: "cosim", "{}: {reason}: using {lib}", path.display());
        }
        // SAFETY: loading a shared library runs its initialisers; an FMU is trusted code by nature.
        let binding = match unsafe { Fmi2Binding::new(&so) } {
            Ok(b) => b,
            Err(e) => {
                let message = e.to_string();
                match python::undefined_python_symbol(&message) {
                    Some(sym) if needs_python.is_none() => {
                        let reason = format!("its binary has the undefined symbol {sym}");
                        let lib = python::ensure_libpython(&reason).map_err(load_err)?;
                        log::debug!(target: "cosim", "{}: {reason}: using {lib}", path.display());
                        // SAFETY: as above.
                        unsafe { Fmi2Binding::new(&so) }.map_err(|e| load_err(format!("{e} (after loading {lib})")))?
                    }
                    _ => return Err(load_err(message)),
                }
            }
        };
        require_symbols!(
            binding,
            path,
            fmi2GetVersion,
            fmi2Instantiate,
            fmi2FreeInstance,
            fmi2SetupExperiment,
            fmi2EnterInitializationMode,
            fmi2ExitInitializationMode,
            fmi2Terminate,
            fmi2GetReal,
            fmi2GetInteger,
            fmi2GetBoolean,
            fmi2SetReal,
            fmi2SetInteger,
            fmi2SetBoolean,
            fmi2DoStep,
            fmi2GetRealStatus,
        );
        Ok(Arc::new(Fmu { path: path.to_path_buf(), md, binding, _dir: dir }))
    }

    /// The folder the archive was unpacked to.
    pub fn unpacked_dir(&self) -> &Path {
        self._dir.path()
    }
}

/// Why [`unpack`] failed: the file could not be read or a folder made ([`CosimError`] as is), or the
/// archive is not acceptable (the message says why; the caller names the kind of archive).
pub enum Unpack {
    Io(CosimError),
    Bad(String),
}

/// Where a reference `target` made from the file `entry` (a relative path inside an archive: a
/// symbolic link entry, or the .ssd of an .ssp) ends up, lexically; `None` when it leaves the
/// archive's folder or is absolute.
pub fn enclosed(entry: &Path, target: &str) -> Option<PathBuf> {
    let target = Path::new(target);
    if target.is_absolute() {
        return None;
    }
    let mut parts: Vec<std::ffi::OsString> = entry.parent().map(|p| p.iter().map(|c| c.to_os_string()).collect()).unwrap_or_default();
    for c in target.components() {
        match c {
            std::path::Component::Normal(n) => parts.push(n.to_os_string()),
            std::path::Component::CurDir => {}
            std::path::Component::ParentDir => {
                parts.pop()?;
            }
            _ => return None,
        }
    }
    Some(parts.iter().collect())
}

/// Unzips the archive at `path` (an FMU or an SSP) into a new temporary folder, refusing entries that
/// would be written outside it: a name with `..` that climbs out of the folder, an absolute name, or
/// a symbolic link whose target is absolute or climbs out. Every entry is checked before anything is
/// written, and each refusal names the entry; the zip crate's own extraction checks the same again.
pub fn unpack(path: &Path, prefix: &str) -> Result<tempfile::TempDir, Unpack> {
    if !path.exists() {
        return Err(Unpack::Io(CosimError::MissingFile { path: path.to_path_buf() }));
    }
    let file = std::fs::File::open(path).map_err(|e| Unpack::Io(CosimError::Io { path: path.to_path_buf(), message: e.to_string() }))?;
    let mut zip = zip::ZipArchive::new(file).map_err(|e| Unpack::Bad(format!("not a zip archive ({e})")))?;
    for i in 0..zip.len() {
        let mut entry = zip.by_index(i).map_err(|e| Unpack::Bad(format!("cannot read entry {i} of the archive: {e}")))?;
        let name = entry.name().map(|n| n.to_string()).unwrap_or_else(|_| format!("#{i}"));
        // (the zip crate would unpack `/x` as `x`, inside; an absolute name is refused all the same)
        let absolute = name.starts_with('/') || name.starts_with('\\') || name.get(1..3) == Some(":\\") || name.get(1..3) == Some(":/");
        if absolute {
            return Err(Unpack::Bad(format!("the archive entry `{name}` is an absolute path: refused")));
        }
        let Some(rel) = entry.enclosed_name() else {
            return Err(Unpack::Bad(format!(
                "the archive entry `{name}` is a path that leaves the folder it is unpacked to: refused (path traversal)"
            )));
        };
        if entry.is_symlink() {
            let mut target = String::new();
            std::io::Read::read_to_string(&mut entry, &mut target)
                .map_err(|e| Unpack::Bad(format!("cannot read the target of the symbolic link `{name}`: {e}")))?;
            if enclosed(&rel, &target).is_none() {
                return Err(Unpack::Bad(format!(
                    "the archive entry `{name}` is a symbolic link to `{target}`, outside the archive: refused"
                )));
            }
        }
    }
    let dir = tempfile::Builder::new().prefix(prefix).tempdir().map_err(|e| {
        Unpack::Io(CosimError::Io { path: std::env::temp_dir(), message: format!("cannot create a temporary folder: {e}") })
    })?;
    zip.extract(dir.path()).map_err(|e| Unpack::Bad(format!("cannot unpack the archive: {e}")))?;
    Ok(dir)
}

#[allow(non_upper_case_globals)]
fn status_name(s: fmi2Status) -> &'static str {
    match s {
        fmi2Status_fmi2OK => "fmi2OK",
        fmi2Status_fmi2Warning => "fmi2Warning",
        fmi2Status_fmi2Discard => "fmi2Discard",
        fmi2Status_fmi2Error => "fmi2Error",
        fmi2Status_fmi2Fatal => "fmi2Fatal",
        fmi2Status_fmi2Pending => "fmi2Pending",
        _ => "an unknown status",
    }
}

/// One instance of an [`Fmu`]. All calls check the returned status: OK and Warning pass (warnings
/// were printed by the logger), anything else is a [`CosimError::Call`] with the FMU's message.
pub struct Instance {
    pub name: String,
    pub fmu: Arc<Fmu>,
    component: fmi2Component,
    // Kept alive (at a fixed address) for the life of the instance.
    _callbacks: Box<fmi2CallbackFunctions>,
    _cname: CString,
    saved_state: fmi2FMUstate,
    /// Wall time spent inside this FMU's functions.
    pub busy: Duration,
    /// The time of the last communication point reached (for messages).
    pub time: f64,
}

impl Instance {
    /// fmi2Instantiate (co-simulation, not visible) with the master's logger.
    pub fn new(fmu: Arc<Fmu>, name: &str, logging_on: bool) -> Result<Instance> {
        let cname = CString::new(name).map_err(|_| CosimError::Config(format!("instance name {name:?} contains a NUL byte")))?;
        let guid = CString::new(fmu.md.guid.as_str()).map_err(|_| CosimError::Config("GUID contains a NUL byte".into()))?;
        let dir = fmu.unpacked_dir().join("resources");
        let uri = CString::new(format!("file://{}", dir.display())).unwrap_or_default();
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger: Some(fmi_sys::fmi2::logger::callback_logger_handler),
            allocateMemory: Some(fmu_calloc),
            freeMemory: Some(fmu_free),
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        });
        logging::clear_messages(name);
        // SAFETY: all strings are NUL-terminated and outlive the call; the callbacks outlive the
        // instance (owned by it); the function was checked to exist at load time.
        let component = unsafe {
            fmu.binding.fmi2Instantiate(
                cname.as_ptr(),
                fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                uri.as_ptr(),
                &*callbacks,
                0,
                logging_on as fmi2Boolean,
            )
        };
        if component.is_null() {
            let msgs = logging::take_messages(name);
            let message = if msgs.is_empty() {
                "the FMU returned NULL without a message (a GUID mismatch between modelDescription.xml and the binary is the usual cause)"
                    .to_string()
            } else {
                msgs.join(" | ")
            };
            return Err(CosimError::Instantiate { instance: name.to_string(), guid: fmu.md.guid.clone(), message });
        }
        Ok(Instance {
            name: name.to_string(),
            fmu,
            component,
            _callbacks: callbacks,
            _cname: cname,
            saved_state: std::ptr::null_mut(),
            busy: Duration::ZERO,
            time: 0.0,
        })
    }

    fn check(&self, function: &str, status: fmi2Status) -> Result<()> {
        if status == fmi2Status_fmi2OK || status == fmi2Status_fmi2Warning {
            return Ok(());
        }
        Err(self.failure(function, status, self.time))
    }

    fn failure(&self, function: &str, status: fmi2Status, time: f64) -> CosimError {
        let msgs = logging::take_messages(&self.name);
        let last: Vec<String> = msgs.iter().rev().take(3).rev().cloned().collect();
        let message = if last.is_empty() { "(the FMU logged no message)".to_string() } else { last.join(" | ") };
        CosimError::Call {
            instance: self.name.clone(),
            function: function.to_string(),
            status: status_name(status).to_string(),
            time,
            message,
        }
    }

    /// Runs one C call. Setup, initialisation and state calls are timed here; the hot-path calls
    /// (get/set/doStep) are timed by the master around each FMU's whole exchange, so a step does
    /// not pay two clock reads per C call.
    #[inline]
    fn timed<T>(&mut self, f: impl FnOnce(&Fmi2Binding, fmi2Component) -> T) -> T {
        let t0 = Instant::now();
        let r = f(&self.fmu.binding, self.component);
        self.busy += t0.elapsed();
        r
    }

    #[inline]
    fn call<T>(&self, f: impl FnOnce(&Fmi2Binding, fmi2Component) -> T) -> T {
        f(&self.fmu.binding, self.component)
    }

    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<()> {
        self.time = start;
        let s = self.timed(|b, c| unsafe { b.fmi2SetupExperiment(c, 0, 0.0, start, stop.is_some() as fmi2Boolean, stop.unwrap_or(0.0)) });
        self.check("fmi2SetupExperiment", s)
    }

    pub fn enter_initialization_mode(&mut self) -> Result<()> {
        let s = self.timed(|b, c| unsafe { b.fmi2EnterInitializationMode(c) });
        self.check("fmi2EnterInitializationMode", s)
    }

    pub fn exit_initialization_mode(&mut self) -> Result<()> {
        let s = self.timed(|b, c| unsafe { b.fmi2ExitInitializationMode(c) });
        self.check("fmi2ExitInitializationMode", s)
    }

    pub fn terminate(&mut self) -> Result<()> {
        let s = self.timed(|b, c| unsafe { b.fmi2Terminate(c) });
        self.check("fmi2Terminate", s)
    }

    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<()> {
        if vrs.is_empty() {
            return Ok(());
        }
        debug_assert_eq!(vrs.len(), out.len());
        let n = vrs.len().min(out.len());
        let s = self.call(|b, c| unsafe { b.fmi2GetReal(c, vrs.as_ptr(), n, out.as_mut_ptr()) });
        self.check("fmi2GetReal", s)
    }

    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<()> {
        if vrs.is_empty() {
            return Ok(());
        }
        let n = vrs.len().min(values.len());
        let s = self.call(|b, c| unsafe { b.fmi2SetReal(c, vrs.as_ptr(), n, values.as_ptr()) });
        self.check("fmi2SetReal", s)
    }

    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<()> {
        if vrs.is_empty() {
            return Ok(());
        }
        let n = vrs.len().min(out.len());
        let s = self.call(|b, c| unsafe { b.fmi2GetInteger(c, vrs.as_ptr(), n, out.as_mut_ptr()) });
        self.check("fmi2GetInteger", s)
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        if vrs.is_empty() {
            return Ok(());
        }
        let n = vrs.len().min(values.len());
        let s = self.call(|b, c| unsafe { b.fmi2SetInteger(c, vrs.as_ptr(), n, values.as_ptr()) });
        self.check("fmi2SetInteger", s)
    }

    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<()> {
        if vrs.is_empty() {
            return Ok(());
        }
        let n = vrs.len().min(out.len());
        let s = self.call(|b, c| unsafe { b.fmi2GetBoolean(c, vrs.as_ptr(), n, out.as_mut_ptr()) });
        self.check("fmi2GetBoolean", s)
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        if vrs.is_empty() {
            return Ok(());
        }
        let n = vrs.len().min(values.len());
        let s = self.call(|b, c| unsafe { b.fmi2SetBoolean(c, vrs.as_ptr(), n, values.as_ptr()) });
        self.check("fmi2SetBoolean", s)
    }

    /// fmi2SetRealInputDerivatives with order 1 for every `vrs[i]`: the input follows
    /// u + `slopes[i]` (t - t_c) over the next step. Only for FMUs with `canInterpolateInputs`.
    pub fn set_real_input_slopes(&mut self, vrs: &[u32], slopes: &[f64], orders: &mut Vec<i32>) -> Result<()> {
        if vrs.is_empty() {
            return Ok(());
        }
        let Ok(f) = self.fmu.binding.fmi2SetRealInputDerivatives.as_ref() else {
            return Err(CosimError::Config(format!(
                "{}: the FMU declares canInterpolateInputs but does not export fmi2SetRealInputDerivatives",
                self.name
            )));
        };
        let f = *f;
        orders.clear();
        orders.resize(vrs.len(), 1);
        let n = vrs.len().min(slopes.len());
        let s = self.call(|_, c| unsafe { f(c, vrs.as_ptr(), n, orders.as_ptr(), slopes.as_ptr()) });
        self.check("fmi2SetRealInputDerivatives", s)
    }

    /// fmi2GetRealOutputDerivatives with order 1: dy/dt of `vrs` at the FMU's current time. Only
    /// for FMUs with `maxOutputDerivativeOrder` >= 1.
    pub fn get_real_output_slopes(&mut self, vrs: &[u32], out: &mut [f64], orders: &mut Vec<i32>) -> Result<()> {
        if vrs.is_empty() {
            return Ok(());
        }
        let Ok(f) = self.fmu.binding.fmi2GetRealOutputDerivatives.as_ref() else {
            return Err(CosimError::Config(format!(
                "{}: the FMU declares maxOutputDerivativeOrder >= 1 but does not export fmi2GetRealOutputDerivatives",
                self.name
            )));
        };
        let f = *f;
        orders.clear();
        orders.resize(vrs.len(), 1);
        let n = vrs.len().min(out.len());
        let s = self.call(|_, c| unsafe { f(c, vrs.as_ptr(), n, orders.as_ptr(), out.as_mut_ptr()) });
        self.check("fmi2GetRealOutputDerivatives", s)
    }

    /// fmi2DoStep from `t` by `h`. On Discard or worse the error carries the step's start time,
    /// the FMU's last successful time when it answers it, and the FMU's own message.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<()> {
        let s = self.call(|b, c| unsafe { b.fmi2DoStep(c, t, h, 0) });
        if s == fmi2Status_fmi2OK || s == fmi2Status_fmi2Warning {
            self.time = t + h;
            return Ok(());
        }
        let mut err = self.failure("fmi2DoStep", s, t);
        if let CosimError::Call { message, .. } = &mut err {
            if s == fmi2Status_fmi2Discard {
                let mut last = f64::NAN;
                // SAFETY: checked to exist at load time; allowed after a Discard.
                let q = unsafe { self.fmu.binding.fmi2GetRealStatus(self.component, fmi2StatusKind_fmi2LastSuccessfulTime, &mut last) };
                let last =
                    if q == fmi2Status_fmi2OK && last.is_finite() { format!("; last successful time {last} s") } else { String::new() };
                *message = format!("step of {h} s not completed{last}; the FMU says: {message}");
            } else {
                *message = format!("step of {h} s failed; the FMU says: {message}");
            }
        }
        Err(err)
    }

    /// fmi2GetFMUstate into the instance's own saved state (allocated on first use, then reused).
    pub fn save_state(&mut self) -> Result<()> {
        let Ok(f) = self.fmu.binding.fmi2GetFMUstate.as_ref() else {
            return Err(CosimError::Config(format!("{}: the FMU does not export fmi2GetFMUstate", self.name)));
        };
        let f = *f;
        let mut st = self.saved_state;
        let s = self.timed(|_, c| unsafe { f(c, &mut st) });
        self.saved_state = st;
        self.check("fmi2GetFMUstate", s)
    }

    /// fmi2SetFMUstate from the state saved by [`Instance::save_state`].
    pub fn restore_state(&mut self) -> Result<()> {
        let Ok(f) = self.fmu.binding.fmi2SetFMUstate.as_ref() else {
            return Err(CosimError::Config(format!("{}: the FMU does not export fmi2SetFMUstate", self.name)));
        };
        if self.saved_state.is_null() {
            return Err(CosimError::Config(format!("{}: no saved FMU state to restore", self.name)));
        }
        let f = *f;
        let st = self.saved_state;
        let s = self.timed(|_, c| unsafe { f(c, st) });
        self.check("fmi2SetFMUstate", s)
    }
}

impl Instance {
    /// The FMU's current state as bytes (fmi2GetFMUstate into a state of its own, then
    /// fmi2SerializedFMUstateSize and fmi2SerializeFMUstate; that state is freed). The saved state
    /// of [`Instance::save_state`] is not touched.
    pub fn serialized_state(&mut self) -> Result<Vec<u8>> {
        let b = &self.fmu.binding;
        let missing = |f: &str| CosimError::Config(format!("{}: the FMU does not export {f}", self.name));
        let get = *b.fmi2GetFMUstate.as_ref().map_err(|_| missing("fmi2GetFMUstate"))?;
        let size_of = *b.fmi2SerializedFMUstateSize.as_ref().map_err(|_| missing("fmi2SerializedFMUstateSize"))?;
        let ser = *b.fmi2SerializeFMUstate.as_ref().map_err(|_| missing("fmi2SerializeFMUstate"))?;
        let free = *b.fmi2FreeFMUstate.as_ref().map_err(|_| missing("fmi2FreeFMUstate"))?;
        let mut st: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: the functions were checked to exist; `st` is a fresh state of this instance, freed below.
        let s = self.timed(|_, c| unsafe { get(c, &mut st) });
        self.check("fmi2GetFMUstate", s)?;
        let mut n = 0usize;
        // SAFETY: `st` is a live state of this instance; `n` outlives the call.
        let s = self.timed(|_, c| unsafe { size_of(c, st, &mut n) });
        let mut buf = vec![0u8; n];
        let r = self.check("fmi2SerializedFMUstateSize", s).and_then(|()| {
            // SAFETY: `buf` holds `n` bytes, as the FMU asked.
            let s = self.timed(|_, c| unsafe { ser(c, st, buf.as_mut_ptr() as *mut fmi2Byte, n) });
            self.check("fmi2SerializeFMUstate", s)
        });
        // SAFETY: `st` came from fmi2GetFMUstate of this instance and is freed once.
        self.timed(|_, c| unsafe { free(c, &mut st) });
        r.map(|()| buf)
    }

    /// Puts the FMU into the state `bytes` (from [`Instance::serialized_state`], possibly edited):
    /// fmi2DeSerializeFMUstate, fmi2SetFMUstate, and that state freed.
    pub fn set_serialized_state(&mut self, bytes: &[u8]) -> Result<()> {
        let b = &self.fmu.binding;
        let missing = |f: &str| CosimError::Config(format!("{}: the FMU does not export {f}", self.name));
        let de = *b.fmi2DeSerializeFMUstate.as_ref().map_err(|_| missing("fmi2DeSerializeFMUstate"))?;
        let set = *b.fmi2SetFMUstate.as_ref().map_err(|_| missing("fmi2SetFMUstate"))?;
        let free = *b.fmi2FreeFMUstate.as_ref().map_err(|_| missing("fmi2FreeFMUstate"))?;
        let mut st: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: the functions were checked to exist; `bytes` outlives the call.
        let s = self.timed(|_, c| unsafe { de(c, bytes.as_ptr() as *const fmi2Byte, bytes.len(), &mut st) });
        self.check("fmi2DeSerializeFMUstate", s)?;
        // SAFETY: `st` is the state just made by this instance.
        let s = self.timed(|_, c| unsafe { set(c, st) });
        let r = self.check("fmi2SetFMUstate", s);
        // SAFETY: freed once.
        self.timed(|_, c| unsafe { free(c, &mut st) });
        r
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: the component came from fmi2Instantiate of this library and is freed once; the
        // saved state belongs to it.
        unsafe {
            if !self.saved_state.is_null()
                && let Ok(f) = self.fmu.binding.fmi2FreeFMUstate.as_ref()
            {
                f(self.component, &mut self.saved_state);
            }
            self.fmu.binding.fmi2FreeInstance(self.component);
        }
    }
}
