//! FMU controllers (`controller.kind = "fmu"`): an FMI 2.0 or FMI 3.0 co-simulation FMU stepped by the
//! controller node.
//!
//! [`FmuController`] unpacks the `.fmu` (a zip archive) into a temporary directory, reads its
//! `modelDescription.xml`, checks `[controller.fmu_mapping]` against it (every name, causality and type), loads
//! `binaries/<platform>/<modelIdentifier>.<so|dylib|dll>` and instantiates it through the binding of its FMI
//! version (fmi2.rs, fmi3.rs; what they share, and the `api::Fmi` calls the controller makes, in api.rs).
//! Timing (docs/fmi.md): for plant state k at time t_k the controller sets the mapped inputs from state k,
//! calls `DoStep(t_k, Δ)` with Δ = (k − k_prev)·h (h the exchange interval; Δ = h for the first state and when
//! steps follow each other) and reads the mapped outputs as command k — the zero-delay timing of the built-in
//! controller. The FMU is initialised at the first state (start time t_k0; parameters set before, inputs of
//! state k0 during the initialisation); a state of an earlier step (the plant was reset) resets it with
//! `Reset` and starts again; a state delivered twice gets the same command without a step.
//!
//! [`FmuWorker`] runs the controller on a thread of its own and answers the async node with a time bound:
//! an FMU that hangs in a call cannot hang the node (docs/fmi.md, "Faults").

mod api;
mod fmi2;
mod fmi3;
pub mod model;

use std::io::Read;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use hmc_messages::scenario::controller::FmuValue;
use hmc_messages::scenario::Scenario;
use hmc_messages::{Command, PlantState, SCHEMA_VERSION};

pub use model::{FmiVersion, ModelDescription, VarType};

/// Largest total size of the files unpacked from one `.fmu` \[bytes\] (a zip bomb stops here).
pub const MAX_UNPACKED_BYTES: u64 = 1 << 30;

/// What can go wrong with an FMU.
#[derive(Debug, Clone, thiserror::Error)]
pub enum FmuError {
    /// The `.fmu` file cannot be read or unpacked.
    #[error("FMU archive: {0}")]
    Archive(String),
    /// `modelDescription.xml` is missing or malformed.
    #[error("FMU modelDescription.xml: {0}")]
    ModelDescription(String),
    /// The FMU is of a kind the controller node does not run.
    #[error("FMU not supported: {0}")]
    Unsupported(String),
    /// The shared library cannot be loaded or lacks an FMI function.
    #[error("FMU shared library: {0}")]
    Library(String),
    /// `[controller.fmu_mapping]` does not fit the FMU.
    #[error("controller.fmu_mapping: {0}")]
    Mapping(String),
    /// An FMI call returned `Error`/`Fatal` (or instantiation failed, or an FMI 3.0 step asked to terminate):
    /// the instance is unusable.
    #[error("FMU call failed: {0}")]
    Call(String),
    /// `DoStep` returned `Discard`: this step has no command (a counted fault; the next state steps again).
    #[error("FMU step discarded: {0}")]
    Discard(String),
    /// An output the mapping reads is not finite: this step has no command (a counted fault).
    #[error("FMU output: {0}")]
    Output(String),
    /// A call did not return within `controller.fmu_mapping.step_timeout`.
    #[error("FMU did not answer: {0}")]
    Timeout(String),
}

impl FmuError {
    /// True when the controller can go on with the next state (a discarded step, a non-finite output).
    pub fn is_step_fault(&self) -> bool {
        matches!(self, FmuError::Discard(_) | FmuError::Output(_))
    }
}

/// One segment of a plant-state path (`measurement.root_position[0]`).
#[derive(Debug, Clone, PartialEq)]
enum Segment {
    Key(String),
    Index(usize),
}

/// A path into the JSON form of `PlantState` (docs/messages.md), e.g. `measurement.root_position[0]`.
#[derive(Debug, Clone, PartialEq)]
pub struct StatePath {
    text: String,
    segments: Vec<Segment>,
}

impl StatePath {
    /// Parse `a.b[2].c` and check that it names a number in a `PlantState`.
    pub fn parse(text: &str) -> Result<Self, FmuError> {
        let bad = |m: &str| FmuError::Mapping(format!("plant-state field \"{text}\": {m}"));
        let mut segments = Vec::new();
        for part in text.split('.') {
            let (name, mut rest) = match part.find('[') {
                Some(i) => (&part[..i], &part[i..]),
                None => (part, ""),
            };
            if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
                return Err(bad(
                    "expected dotted field names with optional [index], e.g. measurement.root_position[0]",
                ));
            }
            segments.push(Segment::Key(name.to_string()));
            while !rest.is_empty() {
                let close = rest.find(']').ok_or_else(|| bad("unclosed ["))?;
                let idx: usize = rest[1..close].parse().map_err(|_| bad("index is not a non-negative integer"))?;
                segments.push(Segment::Index(idx));
                rest = &rest[close + 1..];
                if !rest.is_empty() && !rest.starts_with('[') {
                    return Err(bad("unexpected text after ]"));
                }
            }
        }
        let path = Self { text: text.to_string(), segments };
        let sample = serde_json::to_value(PlantState::default()).map_err(|e| bad(&e.to_string()))?;
        match path.lookup(&sample) {
            Some(v) if v.is_number() => Ok(path),
            Some(v) => Err(bad(&format!("is not a number in plant/state (it is {})", hmc_messages::json_kind(v)))),
            None => Err(bad("no such field in plant/state (docs/messages.md lists them)")),
        }
    }

    fn lookup<'a>(&self, mut v: &'a serde_json::Value) -> Option<&'a serde_json::Value> {
        for s in &self.segments {
            v = match s {
                Segment::Key(k) => v.get(k)?,
                Segment::Index(i) => v.get(*i)?,
            };
        }
        Some(v)
    }

    /// The value in a state's JSON form (a null, i.e. a non-finite number, reads as NaN).
    fn value(&self, state: &serde_json::Value) -> Option<f64> {
        match self.lookup(state)? {
            serde_json::Value::Null => Some(f64::NAN),
            v => v.as_f64(),
        }
    }
}

/// A command field an FMU output can feed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CommandField {
    /// `xy_table[0]` \[m\]
    XyTableX,
    /// `xy_table[1]` \[m\]
    XyTableY,
    /// `gyro_rate` [rad/s]
    GyroRate,
    /// `cog_shift` \[m\]
    CogShift,
    /// `power_swivel_angle` \[rad\] (the power swivel's default position loop)
    PowerSwivelAngle,
    /// `power_swivel_rate` [rad/s] (`plant.power_swivel.inner_loop = "speed"`)
    PowerSwivelRate,
    /// `wind_vane_angle` \[rad\]
    WindVaneAngle,
}

impl CommandField {
    /// Every field with its name in the mapping.
    pub const ALL: [(&'static str, CommandField); 7] = [
        ("xy_table[0]", CommandField::XyTableX),
        ("xy_table[1]", CommandField::XyTableY),
        ("gyro_rate", CommandField::GyroRate),
        ("cog_shift", CommandField::CogShift),
        ("power_swivel_angle", CommandField::PowerSwivelAngle),
        ("power_swivel_rate", CommandField::PowerSwivelRate),
        ("wind_vane_angle", CommandField::WindVaneAngle),
    ];

    /// Parse a name of [`CommandField::ALL`].
    pub fn parse(name: &str) -> Result<Self, FmuError> {
        Self::ALL.iter().find(|(n, _)| *n == name).map(|(_, f)| *f).ok_or_else(|| {
            let names: Vec<&str> = Self::ALL.iter().map(|(n, _)| *n).collect();
            FmuError::Mapping(format!("\"{name}\" is not a command field (one of: {})", names.join(", ")))
        })
    }

    fn set(self, cmd: &mut Command, v: f64) {
        match self {
            CommandField::XyTableX => cmd.xy_table[0] = v,
            CommandField::XyTableY => cmd.xy_table[1] = v,
            CommandField::GyroRate => cmd.gyro_rate = v,
            CommandField::CogShift => cmd.cog_shift = v,
            CommandField::PowerSwivelAngle => cmd.power_swivel_angle = v,
            CommandField::PowerSwivelRate => cmd.power_swivel_rate = v,
            CommandField::WindVaneAngle => cmd.wind_vane_angle = v,
        }
    }
}

/// A parameter value ready for its FMI setter.
#[derive(Debug, Clone, Copy)]
enum ParamSet {
    Real(u32, f64),
    Integer(u32, i32),
    Boolean(u32, bool),
}

/// The FMU's library file inside the archive for this platform: FMI 2.0 `binaries/linux64/…`, FMI 3.0 platform
/// tuples `binaries/x86_64-linux/…`.
fn platform_binary(version: FmiVersion, identifier: &str) -> Result<(String, &'static str), FmuError> {
    let (os, arch) = (std::env::consts::OS, std::env::consts::ARCH);
    let (dir, ext) = match (version, os, arch) {
        (FmiVersion::V2, "linux", "x86_64") => ("linux64", "so"),
        (FmiVersion::V2, "linux", "x86") => ("linux32", "so"),
        (FmiVersion::V2, "macos", _) => ("darwin64", "dylib"),
        (FmiVersion::V2, "windows", "x86_64") => ("win64", "dll"),
        (FmiVersion::V2, "windows", "x86") => ("win32", "dll"),
        (FmiVersion::V3, "linux", "x86_64") => ("x86_64-linux", "so"),
        (FmiVersion::V3, "linux", "aarch64") => ("aarch64-linux", "so"),
        (FmiVersion::V3, "linux", "x86") => ("x86-linux", "so"),
        (FmiVersion::V3, "macos", "x86_64") => ("x86_64-darwin", "dylib"),
        (FmiVersion::V3, "macos", "aarch64") => ("aarch64-darwin", "dylib"),
        (FmiVersion::V3, "windows", "x86_64") => ("x86_64-windows", "dll"),
        (FmiVersion::V3, "windows", "x86") => ("x86-windows", "dll"),
        (v, os, arch) => return Err(FmuError::Unsupported(format!("no {} platform name for {os}/{arch}", v.prefix()))),
    };
    Ok((format!("binaries/{dir}/{identifier}.{ext}"), dir))
}

/// The resource location an FMU is instantiated with: FMI 2.0 a `file://` URI of `resources/`, FMI 3.0 its
/// absolute path with a trailing separator.
fn resource_location(version: FmiVersion, resources: &Path) -> String {
    match version {
        FmiVersion::V2 => file_uri(resources),
        FmiVersion::V3 => format!("{}{}", resources.display(), std::path::MAIN_SEPARATOR),
    }
}

/// `file:///…` URI of a directory (FMI 2.0 `fmuResourceLocation`), with the characters that need it escaped.
fn file_uri(dir: &Path) -> String {
    let mut s = String::from("file://");
    for b in dir.to_string_lossy().bytes() {
        if b.is_ascii_alphanumeric() || b"/-._~".contains(&b) {
            s.push(b as char);
        } else {
            s.push_str(&format!("%{b:02X}"));
        }
    }
    s
}

/// Unpack `fmu` into `dir` (entries outside `dir` and oversized archives refused). Stored and deflated entries
/// (what FMU exporters write) are read; each is checked against its CRC-32.
fn unpack(fmu: &Path, dir: &Path) -> Result<(), FmuError> {
    let err = |m: String| FmuError::Archive(format!("{}: {m}", fmu.display()));
    let file = std::fs::File::open(fmu).map_err(|e| err(format!("cannot open ({e}); check controller.fmu")))?;
    let mut zip = zip::ZipArchive::new(file).map_err(|e| err(format!("not a zip archive ({e}); an .fmu is a zip")))?;
    let mut total = 0u64;
    for i in 0..zip.len() {
        let entry = zip.by_index_raw(i).map_err(|e| err(format!("entry {i}: {e}")))?;
        let name = entry.name().to_string();
        let Some(rel) = entry.enclosed_name() else {
            return Err(err(format!("entry \"{name}\" points outside the archive")));
        };
        let out = dir.join(rel);
        if entry.is_dir() {
            std::fs::create_dir_all(&out).map_err(|e| err(format!("{}: {e}", out.display())))?;
            continue;
        }
        if let Some(parent) = out.parent() {
            std::fs::create_dir_all(parent).map_err(|e| err(format!("{}: {e}", parent.display())))?;
        }
        let (method, crc) = (entry.compression(), entry.crc32());
        let limit = MAX_UNPACKED_BYTES - total;
        // zip is built without codecs: method 8 (deflate) arrives as `Unsupported(8)`.
        #[allow(deprecated)]
        let code = method.to_u16();
        let mut reader: Box<dyn Read> = match code {
            0 => Box::new(entry),
            8 => Box::new(flate2::read::DeflateDecoder::new(entry)),
            other => {
                return Err(err(format!("entry \"{name}\" uses compression method {other}; re-zip it with deflate")))
            }
        };
        let mut data = Vec::new();
        (&mut reader).take(limit + 1).read_to_end(&mut data).map_err(|e| err(format!("entry \"{name}\": {e}")))?;
        if data.len() as u64 > limit {
            return Err(err(format!("unpacks to more than {MAX_UNPACKED_BYTES} bytes")));
        }
        if crc32fast::hash(&data) != crc {
            return Err(err(format!("entry \"{name}\" is damaged (CRC-32 mismatch)")));
        }
        total += data.len() as u64;
        std::fs::write(&out, &data).map_err(|e| err(format!("{}: {e}", out.display())))?;
    }
    Ok(())
}

/// The FMU controller: one instance, stepped once per plant state (see the module docs for the timing).
pub struct FmuController {
    id: String,
    h: f64,
    md: ModelDescription,
    inst: Box<dyn api::Fmi>,
    inputs: Vec<(u32, StatePath)>,
    input_vrs: Vec<u32>,
    input_values: Vec<f64>,
    outputs: Vec<(String, CommandField)>,
    output_vrs: Vec<u32>,
    output_values: Vec<f64>,
    params: Vec<ParamSet>,
    /// Start time t_k0 and first step k0 of the running experiment (None: not initialised).
    start: Option<(f64, u64)>,
    last_step: Option<u64>,
    last_command: Option<Command>,
    // Dropped after `inst`: the library file lives in it.
    _dir: tempfile::TempDir,
}

impl FmuController {
    /// Unpack, check and instantiate the FMU the scenario names (`controller.fmu`, `[controller.fmu_mapping]`).
    pub fn load(s: &Scenario) -> Result<Self, FmuError> {
        let c = &s.controller;
        let path = PathBuf::from(c.fmu.trim());
        if c.fmu.trim().is_empty() {
            return Err(FmuError::Archive("controller.fmu is empty: give the path of the .fmu file".into()));
        }
        let dir = tempfile::Builder::new()
            .prefix("hmc-fmu-")
            .tempdir()
            .map_err(|e| FmuError::Archive(format!("cannot create a temporary directory: {e}")))?;
        unpack(&path, dir.path())?;
        let md_path = dir.path().join("modelDescription.xml");
        let xml = std::fs::read_to_string(&md_path).map_err(|e| {
            FmuError::ModelDescription(format!(
                "{}: no readable modelDescription.xml at its root ({e})",
                path.display()
            ))
        })?;
        let md = ModelDescription::parse(&xml)?;
        let (bin_rel, platform) = platform_binary(md.version, &md.model_identifier)?;
        let bin = dir.path().join(&bin_rel);
        if !bin.is_file() {
            let have: Vec<String> = std::fs::read_dir(dir.path().join("binaries"))
                .map(|rd| rd.filter_map(|e| e.ok()).map(|e| e.file_name().to_string_lossy().into_owned()).collect())
                .unwrap_or_default();
            return Err(FmuError::Unsupported(format!(
                "{} has no {bin_rel} (binaries for: {}); export the FMU for {platform}, or build it from its sources",
                path.display(),
                if have.is_empty() { "none".to_string() } else { have.join(", ") }
            )));
        }
        let m = &c.fmu_mapping;
        let mut inputs = Vec::new();
        for (name, field) in &m.inputs {
            let key = format!("inputs.\"{name}\"");
            let v = md.variable(name, "input", Some(VarType::Real), &key)?;
            let p = StatePath::parse(field).map_err(|e| FmuError::Mapping(format!("{key}: {e}")))?;
            inputs.push((v.value_reference, p));
        }
        let mut outputs = Vec::new();
        let mut fed: Vec<CommandField> = Vec::new();
        for (name, field) in &m.outputs {
            let key = format!("outputs.\"{name}\"");
            let v = md.variable(name, "output", Some(VarType::Real), &key)?;
            let f = CommandField::parse(field).map_err(|e| FmuError::Mapping(format!("{key}: {e}")))?;
            if fed.contains(&f) {
                return Err(FmuError::Mapping(format!("{key}: command field \"{field}\" is fed by two outputs")));
            }
            fed.push(f);
            outputs.push((name.clone(), f, v.value_reference));
        }
        let mut params = Vec::new();
        for (name, value) in &m.parameters {
            let key = format!("parameters.\"{name}\"");
            let v = md.variable(name, "parameter", None, &key)?;
            let vr = v.value_reference;
            let set = match (v.ty, value) {
                (VarType::Real, FmuValue::Real(x)) => ParamSet::Real(vr, *x),
                (VarType::Real, FmuValue::Integer(i)) => ParamSet::Real(vr, *i as f64),
                (VarType::Integer, FmuValue::Integer(i)) => ParamSet::Integer(
                    vr,
                    i32::try_from(*i).map_err(|_| {
                        FmuError::Mapping(format!(
                            "{key}: {i} does not fit an {}",
                            md.version.type_name(VarType::Integer)
                        ))
                    })?,
                ),
                (VarType::Boolean, FmuValue::Boolean(b)) => ParamSet::Boolean(vr, *b),
                (_, given) => {
                    return Err(FmuError::Mapping(format!(
                        "{key}: the FMU parameter is {}, the value given is {given:?} (the controller node sets \
                         {}, {} and Boolean parameters)",
                        v.type_name,
                        md.version.type_name(VarType::Real),
                        md.version.type_name(VarType::Integer),
                    )))
                }
            };
            params.push(set);
        }
        let resources = resource_location(md.version, &dir.path().join("resources"));
        let inst: Box<dyn api::Fmi> = match md.version {
            FmiVersion::V2 => {
                Box::new(fmi2::Instance::new(fmi2::Library::load(&bin)?, &c.id, &md.instantiation_token, &resources)?)
            }
            FmiVersion::V3 => {
                Box::new(fmi3::Instance::new(fmi3::Library::load(&bin)?, &c.id, &md.instantiation_token, &resources)?)
            }
        };
        tracing::info!(
            fmu = %path.display(),
            model = md.model_name,
            fmi_version = md.fmi_version,
            inputs = inputs.len(),
            outputs = outputs.len(),
            parameters = params.len(),
            "FMU instantiated"
        );
        for v in md.variables.values().filter(|v| v.causality == "input" && !m.inputs.contains_key(&v.name)) {
            tracing::info!("FMU input \"{}\" is not mapped: it keeps its start value", v.name);
        }
        let input_vrs = inputs.iter().map(|i| i.0).collect::<Vec<_>>();
        let output_vrs = outputs.iter().map(|o| o.2).collect::<Vec<_>>();
        Ok(Self {
            id: c.id.clone(),
            h: s.run.exchange_interval,
            input_values: vec![0.0; inputs.len()],
            output_values: vec![0.0; outputs.len()],
            md,
            inst,
            inputs,
            input_vrs,
            outputs: outputs.into_iter().map(|(n, f, _)| (n, f)).collect(),
            output_vrs,
            params,
            start: None,
            last_step: None,
            last_command: None,
            _dir: dir,
        })
    }

    /// The FMU's model description.
    pub fn model_description(&self) -> &ModelDescription {
        &self.md
    }

    /// Controller identity (`Command.controller_id`).
    pub fn id(&self) -> &str {
        &self.id
    }

    /// Reset the FMU (`Reset`); the next state initialises it again.
    pub fn reset(&mut self) -> Result<(), FmuError> {
        self.last_step = None;
        self.last_command = None;
        if self.start.take().is_some() {
            self.inst.reset()?;
        }
        Ok(())
    }

    fn read_inputs(&mut self, state: &PlantState) -> Result<(), FmuError> {
        let json = serde_json::to_value(state).map_err(|e| FmuError::Output(format!("plant state: {e}")))?;
        for (slot, (_, p)) in self.input_values.iter_mut().zip(&self.inputs) {
            *slot = p.value(&json).ok_or_else(|| FmuError::Output(format!("plant state has no {}", p.text)))?;
        }
        Ok(())
    }

    fn initialise(&mut self, state: &PlantState) -> Result<(), FmuError> {
        for p in &self.params {
            match *p {
                ParamSet::Real(vr, v) => self.inst.set_real(&[vr], &[v])?,
                ParamSet::Integer(vr, v) => self.inst.set_integer(vr, v)?,
                ParamSet::Boolean(vr, v) => self.inst.set_boolean(vr, v)?,
            }
        }
        self.inst.enter_initialization(state.sim_time)?;
        self.inst.set_real(&self.input_vrs, &self.input_values)?;
        self.inst.exit_initialization()?;
        self.start = Some((state.sim_time, state.step));
        Ok(())
    }

    /// The command answering `state` (see the module docs for the timing).
    pub fn update(&mut self, state: &PlantState) -> Result<Option<Command>, FmuError> {
        match self.last_step {
            Some(k) if k == state.step => return Ok(self.last_command.clone()),
            Some(k) if state.step < k => self.reset()?,
            _ => {}
        }
        self.read_inputs(state)?;
        if self.start.is_none() {
            self.initialise(state)?;
        }
        let (t0, k0) = self.start.unwrap_or((state.sim_time, state.step));
        // The FMU's time after the step answering state k is t_k0 + (k − k0 + 1) h; a step spans the steps since
        // the last answered state.
        let (from, dt) = match self.last_step {
            Some(k) => (t0 + (k - k0 + 1) as f64 * self.h, (state.step - k) as f64 * self.h),
            None => (t0, self.h),
        };
        self.inst.set_real(&self.input_vrs, &self.input_values)?;
        self.inst.do_step(from, dt)?;
        self.inst.get_real(&self.output_vrs, &mut self.output_values)?;
        self.last_step = Some(state.step);
        let mut cmd = Command {
            schema_version: SCHEMA_VERSION,
            step: state.step,
            controller_id: self.id.clone(),
            ..Command::default()
        };
        for ((name, field), v) in self.outputs.iter().zip(&self.output_values) {
            if !v.is_finite() {
                self.last_command = None;
                return Err(FmuError::Output(format!("\"{name}\" = {v} at step {}", state.step)));
            }
            field.set(&mut cmd, *v);
        }
        self.last_command = Some(cmd.clone());
        Ok(Some(cmd))
    }
}

enum Request {
    Update(Box<PlantState>, tokio::sync::oneshot::Sender<Result<Option<Command>, FmuError>>),
    Reset(tokio::sync::oneshot::Sender<Result<(), FmuError>>),
}

/// An [`FmuController`] on a thread of its own, answering within `step_timeout`.
pub struct FmuWorker {
    tx: std::sync::mpsc::Sender<Request>,
    id: String,
    version: FmiVersion,
    timeout: Duration,
}

/// One answered step: the command (None: none for this step) and how long the FMU took.
pub struct Answer {
    /// The command answering the state.
    pub command: Option<Command>,
    /// Wall-clock time of the FMU's work for this state.
    pub elapsed: Duration,
}

impl FmuWorker {
    /// The call time bound of a scenario: `controller.fmu_mapping.step_timeout`, or `run.lockstep_timeout`.
    pub fn timeout_of(s: &Scenario) -> Duration {
        let t = s.controller.fmu_mapping.step_timeout;
        Duration::from_secs_f64(if t > 0.0 { t } else { s.run.lockstep_timeout.max(0.001) })
    }

    /// Start the thread and load the FMU on it (within the call time bound).
    pub async fn start(s: &Scenario) -> Result<Self, FmuError> {
        let timeout = Self::timeout_of(s);
        let (tx, rx) = std::sync::mpsc::channel::<Request>();
        let (ready_tx, ready_rx) = tokio::sync::oneshot::channel();
        let scenario = s.clone();
        std::thread::Builder::new()
            .name("fmu".into())
            .spawn(move || {
                let mut c = match FmuController::load(&scenario) {
                    Ok(c) => {
                        let _ = ready_tx.send(Ok(c.model_description().version));
                        c
                    }
                    Err(e) => {
                        let _ = ready_tx.send(Err(e));
                        return;
                    }
                };
                while let Ok(r) = rx.recv() {
                    match r {
                        Request::Update(st, reply) => {
                            let _ = reply.send(c.update(&st));
                        }
                        Request::Reset(reply) => {
                            let _ = reply.send(c.reset());
                        }
                    }
                }
            })
            .map_err(|e| FmuError::Call(format!("cannot start the FMU thread: {e}")))?;
        // A fast timeout for loading would refuse slow-to-load FMUs: loading gets 10× the step bound.
        match tokio::time::timeout(timeout * 10, ready_rx).await {
            Ok(Ok(Ok(version))) => Ok(Self { tx, id: s.controller.id.clone(), version, timeout }),
            Ok(Ok(Err(e))) => Err(e),
            Ok(Err(_)) => Err(FmuError::Call("the FMU thread ended while loading (did the FMU crash?)".into())),
            Err(_) => Err(FmuError::Timeout(format!(
                "loading and instantiating took longer than {:.1} s",
                (timeout * 10).as_secs_f64()
            ))),
        }
    }

    /// Controller identity.
    pub fn id(&self) -> &str {
        &self.id
    }

    /// The FMU's FMI version.
    pub fn version(&self) -> FmiVersion {
        self.version
    }

    /// Step the FMU for `state`, within the time bound.
    pub async fn update(&self, state: &PlantState) -> Result<Answer, FmuError> {
        let t = Instant::now();
        let (reply, rx) = tokio::sync::oneshot::channel();
        self.tx
            .send(Request::Update(Box::new(state.clone()), reply))
            .map_err(|_| FmuError::Call("the FMU thread has ended".into()))?;
        let command = self.wait(rx, &format!("{}DoStep", self.version.prefix())).await??;
        Ok(Answer { command, elapsed: t.elapsed() })
    }

    /// Reset the FMU (`Reset`), within the time bound.
    pub async fn reset(&self) -> Result<(), FmuError> {
        let (reply, rx) = tokio::sync::oneshot::channel();
        self.tx.send(Request::Reset(reply)).map_err(|_| FmuError::Call("the FMU thread has ended".into()))?;
        self.wait(rx, &format!("{}Reset", self.version.prefix())).await?
    }

    async fn wait<T>(&self, rx: tokio::sync::oneshot::Receiver<T>, what: &str) -> Result<T, FmuError> {
        match tokio::time::timeout(self.timeout, rx).await {
            Ok(Ok(v)) => Ok(v),
            Ok(Err(_)) => Err(FmuError::Call(format!("the FMU thread ended during {what} (did the FMU crash?)"))),
            Err(_) => Err(FmuError::Timeout(format!(
                "{what} did not return within {:.3} s (controller.fmu_mapping.step_timeout); the FMU is \
                 considered hung",
                self.timeout.as_secs_f64()
            ))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn state_paths_and_command_fields_are_checked() {
        let p = StatePath::parse("measurement.root_position[2]").unwrap();
        let mut s = PlantState::default();
        s.measurement.root_position[2] = 150.25;
        assert_eq!(p.value(&serde_json::to_value(&s).unwrap()), Some(150.25));
        assert!(StatePath::parse("sim_time").is_ok());
        let e = StatePath::parse("measurement.root_position[7]").unwrap_err().to_string();
        assert!(e.contains("no such field"), "{e}");
        let e = StatePath::parse("measurement").unwrap_err().to_string();
        assert!(e.contains("an object"), "{e}");
        assert!(StatePath::parse("measurement.root_position[x]").is_err());
        assert!(StatePath::parse("a..b").is_err());
        assert_eq!(CommandField::parse("xy_table[1]").unwrap(), CommandField::XyTableY);
        let e = CommandField::parse("xy_table.y").unwrap_err().to_string();
        assert!(e.contains("gyro_rate"), "{e}");
        assert_eq!(file_uri(Path::new("/tmp/a b/r")), "file:///tmp/a%20b/r");
    }

    /// Every command field writes the `Command` member of its name, and only that one: the value lands at the
    /// field's path in the `controller/command` payload (docs/messages.md), every other number stays 0.
    #[test]
    fn each_command_field_sets_its_command_member_only() {
        let zero = Command { schema_version: SCHEMA_VERSION, ..Command::default() };
        let numbers = |c: &Command| -> Vec<(String, f64)> {
            let json = serde_json::to_value(c).unwrap();
            let mut out = Vec::new();
            for (k, v) in json.as_object().unwrap() {
                match v {
                    serde_json::Value::Array(a) => {
                        out.extend(a.iter().enumerate().map(|(i, x)| (format!("{k}[{i}]"), x.as_f64().unwrap())))
                    }
                    serde_json::Value::Number(n) if !["schema_version", "seq", "step"].contains(&k.as_str()) => {
                        out.push((k.clone(), n.as_f64().unwrap()))
                    }
                    _ => {}
                }
            }
            out
        };
        // Every actuator reference of Command has a field, each named as in the payload.
        let mut names: Vec<&str> = CommandField::ALL.iter().map(|(n, _)| *n).collect();
        let mut payload: Vec<String> = numbers(&zero).into_iter().map(|(k, _)| k).collect();
        names.sort_unstable();
        payload.sort_unstable();
        assert_eq!(names, payload, "command fields vs the numbers of the Command payload");
        for (i, (name, field)) in CommandField::ALL.iter().enumerate() {
            assert_eq!(CommandField::parse(name).unwrap(), *field);
            let v = 0.125 * (i as f64 + 1.0);
            let mut cmd = zero.clone();
            field.set(&mut cmd, v);
            for (k, x) in numbers(&cmd) {
                assert_eq!(x, if k == *name { v } else { 0.0 }, "{name} sets {k}");
            }
        }
        let mut cmd = zero.clone();
        CommandField::parse("power_swivel_angle").unwrap().set(&mut cmd, -0.3);
        assert_eq!((cmd.power_swivel_angle, cmd.power_swivel_rate), (-0.3, 0.0));
        let e = CommandField::parse("power_swivel").unwrap_err().to_string();
        assert!(e.contains("power_swivel_angle") && e.contains("power_swivel_rate"), "{e}");
    }

    #[test]
    fn a_missing_or_broken_fmu_is_a_clear_error() {
        let mut s = Scenario::default();
        s.controller.fmu = "/nonexistent/controller.fmu".into();
        let e = FmuController::load(&s).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("cannot open") && e.contains("controller.fmu"), "{e}");
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("bad.fmu");
        std::fs::write(&f, b"not a zip").unwrap();
        s.controller.fmu = f.display().to_string();
        let e = FmuController::load(&s).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("not a zip"), "{e}");
    }
}
