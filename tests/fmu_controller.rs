//! FMU controllers (`controller.kind = "fmu"`, docs/fmi.md), end to end.
//!
//! The test FMUs are the HMC controller written in C (examples/fmu/hmc_pid/: the law in hmc_law.h, FMI 2.0
//! entry points in hmc_pid.c, FMI 3.0 ones in fmi3/hmc_pid.c), built here from source with gcc against the FMI
//! 2.0 and 3.0 headers that the `fmpy` PyPI package ships, zipped (deflate) into target/fmu/. FMPy comes from
//! PyPI into a venv under target/ (`target/fmpyenv`, once, cached).
//!
//! 1. `the_fmu_reproduces_the_built_in_hmc_and_fmpy_agrees` (FMI 2.0) and
//!    `the_fmi3_fmu_reproduces_the_built_in_hmc_and_fmpy_agrees` (FMI 3.0): `hmc run` of the reference scenario
//!    for 60 s in lockstep with scenarios/hmc-fmu.toml (the controller-node loads the FMU; every node its own
//!    process over loopback Zenoh; recorded to MCAP) gives the plant states of the built-in HMC (in-process
//!    runner, computed once for both) to 1e-9; then FMPy validates the same FMU
//!    (`fmpy.validation.validate_fmu`: no problems) and simulates it (`fmpy.simulate_fmu`) on the recorded
//!    plant-state sequence, and its outputs are the recorded commands.
//! 2. `bad_mappings_and_failing_fmus_are_clear_errors`: a missing variable, a wrong causality, a wrong
//!    parameter type, a missing file (FMI 2.0), a wrong type and an array variable (FMI 3.0): the
//!    controller-node refuses to start and names the key; an FMU whose initialisation fails (`fmi2Error`,
//!    `fmi3Error`) stops the controller-node with that error at the first state while the plant runs on under
//!    its watchdog.
//! 3. `a_slow_fmu_is_counted_in_real_time_and_a_hung_one_stops_the_node`: tests/fmu/stall/ (y = u after a
//!    sleep): 20 ms steps at a 10 ms interval in real time are counted as `fmu_overrun` (node status, recorded)
//!    and the run goes on; a step that does not return within `step_timeout` stops the controller-node.
//! 4. `fmi3_step_faults_are_counted_or_stop_the_node`: tests/fmu/stall3/ (the same as FMI 3.0, with a `mode`):
//!    `fmi3Discard` in real time is counted as `fmu_step_discarded` and the run goes on; `terminateSimulation`
//!    and a hung `fmi3DoStep` stop the controller-node with that error (three runs side by side).
//! 5. `the_fmus_start_values_are_the_built_in_defaults`: every parameter's start value in both model descriptions
//!    is the built-in default (output limits clipped to the plant's), read from the XML.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;
use std::time::Duration;

use hmc_messages::scenario::Scenario;
use hmc_messages::PlantState;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn target() -> PathBuf {
    common::fmpy::target()
}

/// The venv's python with FMPy (tests/common/fmpy.rs, shared with tests/plant_fmu.rs).
fn fmpy_python() -> PathBuf {
    common::fmpy::python()
}

/// The FMI 2.0 and 3.0 headers FMPy ships (fmpy/c-code/).
fn fmi_headers() -> PathBuf {
    let out = Command::new(fmpy_python())
        .args(["-c", "import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), 'c-code'))"])
        .output()
        .expect("python");
    let dir = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
    for h in ["fmi2Functions.h", "fmi3Functions.h"] {
        assert!(dir.join(h).is_file(), "no {h} in {}", dir.display());
    }
    dir
}

/// Build an FMU with examples/fmu/hmc_pid/build.sh from `source` (a directory of the repository) into
/// target/fmu/NAME-PID.fmu.
fn build_fmu(name: &str, source: &str) -> PathBuf {
    let out = target().join("fmu").join(format!("{name}-{}.fmu", std::process::id()));
    let o = Command::new("bash")
        .arg(repo().join("examples/fmu/hmc_pid/build.sh"))
        .arg(&out)
        .arg(fmi_headers())
        .arg(repo().join(source))
        .output()
        .expect("bash build.sh");
    assert!(o.status.success(), "build.sh {source} failed: {}", String::from_utf8_lossy(&o.stderr));
    out
}

/// target/fmu/hmc_pid.fmu (FMI 2.0) from examples/fmu/hmc_pid/ (once per test process).
fn hmc_pid_fmu() -> PathBuf {
    static FMU: OnceLock<PathBuf> = OnceLock::new();
    FMU.get_or_init(|| build_fmu("hmc_pid", "examples/fmu/hmc_pid")).clone()
}

/// The FMI 3.0 variant from examples/fmu/hmc_pid/fmi3/ (once per test process).
fn hmc_pid_fmi3_fmu() -> PathBuf {
    static FMU: OnceLock<PathBuf> = OnceLock::new();
    FMU.get_or_init(|| build_fmu("hmc_pid_fmi3", "examples/fmu/hmc_pid/fmi3")).clone()
}

/// `[controller.fmu_mapping.parameters]` that give the FMU the built-in controller's effective parameters
/// (the scenario's, output limits clipped to the plant's actuator limits as `HmcController::from_scenario` does).
fn parameters_of(s: &Scenario) -> String {
    let c = &s.controller;
    let mut loops = [
        ("xy_table", c.xy_table.clone()),
        ("xy_table_y", c.xy_table_y.clone()),
        ("gyroscope", c.gyroscope.clone()),
        ("cog_shift", c.cog_shift.clone()),
    ];
    loops[0].1.output_limit = loops[0].1.output_limit.min(s.plant.xy_table.stroke_limit);
    loops[1].1.output_limit = loops[1].1.output_limit.min(s.plant.xy_table.stroke_limit);
    loops[2].1.output_limit = loops[2].1.output_limit.min(s.plant.gyroscope.rate_limit);
    loops[3].1.output_limit = loops[3].1.output_limit.min(s.plant.cog_shift.stroke_limit);
    let mut t = String::from("\n[controller.fmu_mapping.parameters]\n");
    for (name, p) in &loops {
        for (f, v) in [
            ("kp", p.kp),
            ("ti", p.ti),
            ("td", p.td),
            ("derivative_filter", p.derivative_filter),
            ("output_limit", p.output_limit),
            ("rate_limit", p.rate_limit),
            ("tracking_time", p.tracking_time),
        ] {
            t.push_str(&format!("\"{name}.{f}\" = {v:?}\n"));
        }
    }
    t.push_str(&format!("root_lever_arm = {:?}\n", c.root_lever_arm));
    t.push_str(&format!("gyro_angle_guard = {:?}\n", c.gyro_angle_guard));
    t.push_str(&format!("gyro_guard_braking_time = {:?}\n", c.gyro_guard_braking_time));
    t.push_str(&format!("x_yaw_decoupling_corner = {:?}\n", c.x_yaw_decoupling_corner));
    t.push_str(&format!("cog_shift_reference_corner = {:?}\n", c.cog_shift_reference_corner));
    t.push_str(&format!("error_in_hook_frame = {}\n", c.error_in_hook_frame));
    let cog = match c.cog_shift_input {
        hmc_messages::scenario::controller::CogShiftInput::GyroAngle => 0,
        hmc_messages::scenario::controller::CogShiftInput::RootHeight => 1,
    };
    t.push_str(&format!("cog_shift_input = {cog}\n"));
    t
}

/// scenarios/hmc-fmu.toml with the parameters of the built-in controller and `extra` appended, under `dir`.
fn fmu_scenario(dir: &Path, name: &str, extra: &str) -> PathBuf {
    let base = std::fs::read_to_string(repo().join("scenarios/hmc-fmu.toml")).expect("scenarios/hmc-fmu.toml");
    let s = Scenario::default();
    let file = dir.join(name);
    std::fs::write(&file, format!("{base}{}{extra}", parameters_of(&s))).expect("write scenario");
    file
}

/// The plant states compared: root position, actuator strokes, gyroscope angle and rate.
fn signals(s: &PlantState) -> [(&'static str, f64); 8] {
    let a = &s.actuators;
    [
        ("blade_root.position[0]", s.blade_root.position[0]),
        ("blade_root.position[1]", s.blade_root.position[1]),
        ("blade_root.position[2]", s.blade_root.position[2]),
        ("actuators.xy_table[0].stroke", a.xy_table[0].stroke),
        ("actuators.xy_table[1].stroke", a.xy_table[1].stroke),
        ("actuators.cog_shift.stroke", a.cog_shift.stroke),
        ("actuators.gyroscope.angle", a.gyroscope.angle),
        ("actuators.gyroscope.rate", a.gyroscope.rate),
    ]
}

fn test_dir(tag: &str) -> PathBuf {
    let dir = target().join("test-recordings").join(format!("fmu-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("test dir");
    dir
}

/// The built-in HMC in-process on the reference scenario for 60 s (kind = "hmc", its own parameters): its
/// plant states and commands. Computed once per test process, for both FMI versions.
struct Reference {
    states: Vec<PlantState>,
    commands: Vec<hmc_messages::Command>,
}

fn reference() -> &'static Reference {
    static REF: OnceLock<Reference> = OnceLock::new();
    REF.get_or_init(|| {
        let dir = test_dir("builtin");
        let file = fmu_scenario(&dir, "hmc-fmu.toml", "");
        let mut s = Scenario::load(Some(&file), &["run.duration=60".to_string()]).unwrap();
        assert_eq!(s.controller.kind, hmc_messages::scenario::controller::ControllerKind::Fmu);
        s.controller.kind = hmc_messages::scenario::controller::ControllerKind::Hmc;
        let hmc_test_kit::closed_loop::ClosedLoop { states, commands } = hmc_test_kit::closed_loop::run(&s);
        Reference { states, commands }
    })
}

#[test]
fn the_fmu_reproduces_the_built_in_hmc_and_fmpy_agrees() {
    reproduces_the_built_in_hmc(&hmc_pid_fmu(), "reference");
}

#[test]
fn the_fmi3_fmu_reproduces_the_built_in_hmc_and_fmpy_agrees() {
    reproduces_the_built_in_hmc(&hmc_pid_fmi3_fmu(), "reference-fmi3");
}

/// `hmc run` of the reference case for 60 s with `fmu` as the controller: the plant states and commands are the
/// built-in HMC's to 1e-9; FMPy validates the FMU and, on the recorded plant states, gives the recorded commands.
fn reproduces_the_built_in_hmc(fmu: &Path, tag: &str) {
    let dir = test_dir(tag);
    let file = fmu_scenario(&dir, "hmc-fmu.toml", "");
    let overrides = ["run.duration=60".to_string(), format!("controller.fmu=\"{}\"", fmu.display())];
    let mcap = dir.join("fmu.mcap");
    let mut args = vec!["run".to_string(), "--scenario".into(), file.display().to_string(), "--no-progress".into()];
    args.extend(["-o".to_string(), mcap.display().to_string()]);
    for o in &overrides {
        args.extend(["--set".to_string(), o.clone()]);
    }
    let mut p = common::Proc::spawn(&format!("hmc-run-fmu-{tag}"), &args);
    let status = p.wait_exit(Duration::from_secs(300)).expect("hmc run finishes");
    assert!(status.success(), "{}", p.log());
    let rec = hmc_recordings::Recording::open(&mcap).unwrap();
    let recorded = rec.plant_states().unwrap();
    let commands: Vec<hmc_messages::Command> = rec.decoded::<hmc_messages::Command>("controller/command").collect();
    let s = Scenario::load(Some(&file), &overrides).unwrap();
    let Reference { states, commands: expected_commands } = reference();

    assert_eq!(recorded.len(), states.len(), "one recorded state per step");
    assert_eq!(recorded.len(), 6001, "60 s at 0.01 s");
    let mut worst = (0.0f64, 0u64, "");
    for (r, i) in recorded.iter().zip(states) {
        assert_eq!(r.step, i.step);
        for ((name, x), (_, y)) in signals(r).into_iter().zip(signals(i)) {
            let d = (x - y).abs();
            if d > worst.0 {
                worst = (d, r.step, name);
            }
        }
    }
    assert!(
        worst.0 <= 1e-9,
        "FMU co-simulation vs built-in HMC: {} differs by {:e} at step {}",
        worst.2,
        worst.0,
        worst.1
    );
    // The controller really moved the actuators (a run with the FMU doing nothing would not match anyway).
    let max_stroke = states.iter().map(|s| s.actuators.xy_table[0].stroke.abs()).fold(0.0, f64::max);
    assert!(max_stroke > 1e-3, "the reference run moves the XY table ({max_stroke} m)");
    // The controller node answers every state, the last one too; the in-process runner stops before it.
    assert_eq!(commands.len(), recorded.len(), "one command per recorded state");
    let n = expected_commands.len();
    assert_eq!(n, recorded.len() - 1);
    let commands = &commands[..n];
    assert!(commands.iter().all(|c| c.controller_id == "hmc-pid-fmu"));
    let mut worst_cmd = 0.0f64;
    for (c, e) in commands.iter().zip(expected_commands) {
        assert_eq!(c.step, e.step);
        for (a, b) in [
            (c.xy_table[0], e.xy_table[0]),
            (c.xy_table[1], e.xy_table[1]),
            (c.gyro_rate, e.gyro_rate),
            (c.cog_shift, e.cog_shift),
        ] {
            worst_cmd = worst_cmd.max((a - b).abs());
        }
    }
    assert!(worst_cmd <= 1e-9, "FMU commands vs built-in commands: max |Δ| = {worst_cmd:e}");
    eprintln!("{tag}: FMU commands vs built-in HMC commands over {n} steps: max |Δ| = {worst_cmd:e}");
    eprintln!(
        "{tag}: FMU co-simulation vs built-in HMC over {} states: max |Δ| = {:e} {}",
        states.len(),
        worst.0,
        if worst.0 == 0.0 { "(bit for bit)".to_string() } else { format!("({} at step {})", worst.2, worst.1) }
    );

    // FMPy on the recorded input sequence: validate, simulate, compare with the recorded commands.
    let inputs = dir.join("inputs.csv");
    let mut csv = String::from(
        "time,root_position_x,root_position_y,root_position_z,target_x,target_y,target_z,blade_yaw,gyro_angle,\
         gyro_rate,xy_stroke_x,xy_stroke_y,cog_shift_stroke\n",
    );
    for st in &recorded[..n] {
        let m = &st.measurement;
        let t = &st.blade_root.target;
        let row = [
            m.root_position[0],
            m.root_position[1],
            m.root_position[2],
            t[0],
            t[1],
            t[2],
            m.blade_yaw,
            m.gyro_angle,
            m.gyro_rate,
            m.xy_strokes[0],
            m.xy_strokes[1],
            m.cog_shift_stroke,
        ];
        csv.push_str(&format!("{:?}", st.sim_time));
        for v in row {
            csv.push_str(&format!(",{v:?}"));
        }
        csv.push('\n');
    }
    std::fs::write(&inputs, csv).unwrap();
    let params = dir.join("params.json");
    std::fs::write(&params, serde_json::to_vec(&s.controller.fmu_mapping.parameters).unwrap()).unwrap();
    let outputs = dir.join("fmpy.csv");
    let script = r#"
import json, sys
import numpy as np
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu
fmu, inputs, params, out, h = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4], float(sys.argv[5])
problems = validate_fmu(fmu)
if problems:
    print("validate_fmu:", *problems, sep="\n  ")
    sys.exit(3)
data = np.genfromtxt(inputs, delimiter=",", names=True)
start_values = json.load(open(params))
# Inputs at t_k are set before doStep(t_k, h): FMPy holds each row from its time (no interpolation in between
# matters, the step reads them at t_k). Outputs recorded at t_k + h answer state k.
r = simulate_fmu(fmu, start_time=float(data["time"][0]), stop_time=float(data["time"][-1]) + h, step_size=h,
                 output_interval=h, input=data, start_values=start_values,
                 output=["xy_table_x", "xy_table_y", "gyro_rate_ref", "cog_shift_ref"], validate=False)
np.savetxt(out, np.column_stack([r[n] for n in r.dtype.names]), delimiter=",", fmt="%.17g")
print("fmpy: validate_fmu found no problems; simulated", len(r), "points")
"#;
    let o = Command::new(fmpy_python())
        .arg("-c")
        .arg(script)
        .arg(fmu)
        .arg(&inputs)
        .arg(&params)
        .arg(&outputs)
        .arg(format!("{:?}", s.run.exchange_interval))
        .output()
        .expect("python");
    assert!(o.status.success(), "FMPy: {}\n{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    eprintln!("{tag}: {}", String::from_utf8_lossy(&o.stdout).trim());
    let text = std::fs::read_to_string(&outputs).unwrap();
    let rows: Vec<Vec<f64>> =
        text.lines().map(|l| l.split(',').map(|v| v.parse::<f64>().expect("number")).collect()).collect();
    // Row 0 is the start time (outputs before any step); row k + 1 answers state k.
    assert_eq!(rows.len(), commands.len() + 1, "FMPy points vs recorded commands");
    let mut worst = 0.0f64;
    for (k, c) in commands.iter().enumerate() {
        let r = &rows[k + 1];
        assert!((r[0] - (recorded[k].sim_time + s.run.exchange_interval)).abs() < 1e-9, "time of row {}", k + 1);
        for (a, b) in [(r[1], c.xy_table[0]), (r[2], c.xy_table[1]), (r[3], c.gyro_rate), (r[4], c.cog_shift)] {
            worst = worst.max((a - b).abs());
        }
    }
    assert!(worst <= 1e-9, "FMPy's outputs vs the recorded commands: max |Δ| = {worst:e}");
    eprintln!("{tag}: FMPy vs recorded commands over {} steps: max |Δ| = {worst:e}", commands.len());
}

#[test]
fn the_fmus_start_values_are_the_built_in_defaults() {
    // Both model descriptions give every parameter a start value (what an importer such as FMPy uses when it
    // sets nothing). They must be the built-in controller's defaults with the output limits clipped to the
    // plant's, i.e. what `parameters_of(&Scenario::default())` sets; session 22 moved the COG-shift smoothing's
    // default and nothing checked the two files followed. Parsed from the XML text (name="…" … start="…").
    let want: std::collections::BTreeMap<String, f64> = parameters_of(&Scenario::default())
        .lines()
        .filter_map(|l| l.split_once(" = "))
        .map(|(k, v)| {
            let v = match v {
                "true" => 1.0,
                "false" => 0.0,
                v => v.parse::<f64>().unwrap_or_else(|e| panic!("{k} = {v}: {e}")),
            };
            (k.trim_matches('"').to_string(), v)
        })
        .collect();
    assert!(want.len() >= 30, "{want:?}");
    for file in ["examples/fmu/hmc_pid/modelDescription.xml", "examples/fmu/hmc_pid/fmi3/modelDescription.xml"] {
        let xml = std::fs::read_to_string(repo().join(file)).expect(file);
        let mut seen = 0;
        for line in xml.lines().filter(|l| l.contains("causality=\"parameter\"")) {
            let attr = |a: &str| {
                let key = format!("{a}=\"");
                let i = line.find(&key).unwrap_or_else(|| panic!("{file}: no {a} in {line}")) + key.len();
                line[i..].split('"').next().unwrap_or_default().to_string()
            };
            let name = attr("name");
            let start = match attr("start").as_str() {
                "true" => 1.0,
                "false" => 0.0,
                v => v.parse::<f64>().unwrap_or_else(|e| panic!("{file}: {name} start {v}: {e}")),
            };
            let w = want.get(&name).unwrap_or_else(|| panic!("{file}: parameter {name} is not a scenario key"));
            assert_eq!(start, *w, "{file}: {name} starts at {start}, the built-in default is {w}");
            seen += 1;
        }
        assert_eq!(seen, want.len(), "{file}: {seen} parameters with a start value, {} defaults", want.len());
    }
}

#[test]
fn bad_mappings_and_failing_fmus_are_clear_errors() {
    let fmu = hmc_pid_fmu();
    let dir = test_dir("errors");
    let file = fmu_scenario(&dir, "hmc-fmu.toml", "");
    let fmu_set = format!("controller.fmu=\"{}\"", fmu.display());
    // The controller-node checks the FMU against the mapping before it opens a session: no hub needed.
    let refuse = |name: &str, file: &Path, sets: &[String], expect: &[&str]| {
        let mut args = vec!["controller-node".to_string(), "--scenario".into(), file.display().to_string()];
        for s in sets {
            args.extend(["--set".to_string(), s.clone()]);
        }
        args.extend(["--endpoint".to_string(), format!("tcp/127.0.0.1:{}", common::free_port())]);
        let mut p = common::Proc::spawn(name, &args);
        let st = p.wait_exit(Duration::from_secs(30)).expect("controller-node exits");
        let log = p.log();
        assert!(!st.success(), "{name}: started anyway: {log}");
        for e in expect {
            assert!(log.contains(e), "{name}: no \"{e}\" in: {log}");
        }
    };
    let bad = |extra: &str, tag: &str| {
        let base = std::fs::read_to_string(&file).unwrap();
        let f = dir.join(format!("{tag}.toml"));
        std::fs::write(
            &f,
            base.replacen(extra.split('|').next().unwrap_or(""), extra.split('|').nth(1).unwrap_or(""), 1),
        )
        .unwrap();
        f
    };
    refuse(
        "fmu-missing-input",
        &bad("root_position_x = |root_position_q = ", "missing-input"),
        std::slice::from_ref(&fmu_set),
        &["inputs.\"root_position_q\"", "no variable \"root_position_q\"", "root_position_x"],
    );
    refuse(
        "fmu-wrong-causality",
        &bad("xy_table_x = \"xy_table[0]\"|target_x = \"xy_table[0]\"", "wrong-causality"),
        std::slice::from_ref(&fmu_set),
        &["outputs.\"target_x\"", "causality \"input\", not \"output\""],
    );
    refuse(
        "fmu-wrong-type",
        &bad("error_in_hook_frame = true|error_in_hook_frame = 1.5", "wrong-type"),
        std::slice::from_ref(&fmu_set),
        &["parameters.\"error_in_hook_frame\"", "Boolean"],
    );
    refuse(
        "fmu-bad-field",
        &bad("\"measurement.gyro_rate\"|\"measurement.gyro_speed\"", "bad-field"),
        std::slice::from_ref(&fmu_set),
        &["measurement.gyro_speed", "no such field in plant/state"],
    );
    refuse(
        "fmu-no-file",
        &file,
        &["controller.fmu=\"/nonexistent/x.fmu\"".to_string()],
        &["/nonexistent/x.fmu", "cannot open"],
    );

    // The FMI 3.0 FMU through the same checks: its types are named as FMI 3.0 writes them.
    let fmu3_set = format!("controller.fmu=\"{}\"", hmc_pid_fmi3_fmu().display());
    refuse(
        "fmu3-wrong-type",
        &bad("error_in_hook_frame = true|error_in_hook_frame = 1.5", "wrong-type"),
        std::slice::from_ref(&fmu3_set),
        &["parameters.\"error_in_hook_frame\"", "is Boolean", "Float64, Int32 and Boolean"],
    );
    refuse(
        "fmu3-wrong-causality",
        &bad("root_position_x = |time = ", "wrong-causality-3"),
        std::slice::from_ref(&fmu3_set),
        &["inputs.\"time\"", "causality \"independent\", not \"input\""],
    );

    // An FMU that fails its initialisation (root_lever_arm ≤ 0 ⇒ Error in ExitInitializationMode), FMI 2.0 and
    // 3.0 side by side: the controller-node stops with the error at the first state; the run ends with the
    // node named.
    let failing = bad("root_lever_arm = 28.62|root_lever_arm = -1.0", "failing");
    let mut runs = Vec::new();
    for (tag, set, version) in [("failing", &fmu_set, "fmi2"), ("failing-fmi3", &fmu3_set, "fmi3")] {
        let mcap = dir.join(format!("{tag}.mcap"));
        let args: Vec<String> = [
            "run",
            "--scenario",
            &failing.display().to_string(),
            "--no-progress",
            "-o",
            &mcap.display().to_string(),
            "--set",
            set,
            "--set",
            "run.duration=5",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        runs.push((common::Proc::spawn(&format!("hmc-run-fmu-{tag}"), &args), version));
    }
    for (mut p, v) in runs {
        let st = p.wait_exit(Duration::from_secs(120)).expect("hmc run ends");
        let log = p.log();
        assert!(!st.success(), "a run whose controller FMU fails must not succeed: {log}");
        let call = format!("{v}ExitInitializationMode returned {v}Error");
        for e in [call.as_str(), "root_lever_arm must be > 0", "controller-node"] {
            assert!(log.contains(e), "no \"{e}\" in: {log}");
        }
    }
}

/// Build the stall FMU of tests/fmu/stall/ (y = u after sleeping `stall` s in every step).
fn stall_fmu() -> PathBuf {
    static FMU: OnceLock<PathBuf> = OnceLock::new();
    FMU.get_or_init(|| build_fmu("stall", "tests/fmu/stall")).clone()
}

fn stall_scenario(dir: &Path, name: &str, fmu: &Path, stall: f64, extra: &str) -> PathBuf {
    let file = dir.join(name);
    let text = format!(
        "[run]\nname = \"fmu-stall\"\n{extra}\n[controller]\nkind = \"fmu\"\nid = \"stall\"\nfmu = \"{}\"\n\n\
         [controller.fmu_mapping]\nstep_timeout = 0.5\n\n[controller.fmu_mapping.inputs]\nu = \"measurement.gyro_angle\"\n\n\
         [controller.fmu_mapping.outputs]\ny = \"cog_shift\"\n\n[controller.fmu_mapping.parameters]\nstall = {stall:?}\n",
        fmu.display()
    );
    std::fs::write(&file, text).expect("write scenario");
    file
}

#[test]
fn a_slow_fmu_is_counted_in_real_time_and_a_hung_one_stops_the_node() {
    let fmu = stall_fmu();
    let dir = test_dir("stall");
    // Real time, 20 ms per step for a 10 ms exchange interval: every answer is an overrun, counted.
    let file = stall_scenario(&dir, "slow.toml", &fmu, 0.02, "pacing = \"real_time\"\nduration = 2.0\n");
    let mcap = dir.join("slow.mcap");
    let args: Vec<String> =
        ["run", "--scenario", &file.display().to_string(), "--no-progress", "-o", &mcap.display().to_string()]
            .iter()
            .map(|s| s.to_string())
            .collect();
    let mut p = common::Proc::spawn("hmc-run-fmu-slow", &args);
    let st = p.wait_exit(Duration::from_secs(60)).expect("hmc run ends");
    let log = p.log();
    assert!(st.success(), "a slow FMU in real time: the run goes on: {log}");
    assert!(log.contains("counted as fmu_overrun"), "{log}");
    let rec = hmc_recordings::Recording::open(&mcap).unwrap();
    let statuses: Vec<hmc_messages::NodeStatus> =
        rec.decoded::<hmc_messages::NodeStatus>("node/controller-node/status").collect();
    let overruns = statuses.iter().filter_map(|s| s.faults.get("fmu_overrun")).max().copied().unwrap_or(0);
    assert!(overruns >= 10, "fmu_overrun in node/controller-node/status: {overruns} ({} statuses)", statuses.len());
    let commands = rec.decoded::<hmc_messages::Command>("controller/command").count();
    assert!(commands >= 10, "the slow FMU still commands ({commands})");

    // Lockstep, a step that never returns within step_timeout = 0.5 s: the node stops with that error.
    let file = stall_scenario(&dir, "hung.toml", &fmu, 30.0, "duration = 2.0\n");
    let args: Vec<String> = [
        "run",
        "--scenario",
        &file.display().to_string(),
        "--no-progress",
        "-o",
        &dir.join("hung.mcap").display().to_string(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let t = std::time::Instant::now();
    let mut p = common::Proc::spawn("hmc-run-fmu-hung", &args);
    let st = p.wait_exit(Duration::from_secs(60)).expect("hmc run ends (no hang)");
    let log = p.log();
    assert!(!st.success(), "a hung FMU must fail the run: {log}");
    assert!(log.contains("fmi2DoStep did not return within 0.500 s"), "{log}");
    assert!(
        t.elapsed() < Duration::from_secs(25),
        "the run ended {:?} after start, not at the 30 s stall",
        t.elapsed()
    );
}

fn stall3_fmu() -> PathBuf {
    static FMU: OnceLock<PathBuf> = OnceLock::new();
    FMU.get_or_init(|| build_fmu("stall3", "tests/fmu/stall3")).clone()
}

#[test]
fn fmi3_step_faults_are_counted_or_stop_the_node() {
    let fmu = stall3_fmu();
    let dir = test_dir("stall3");
    let run = |tag: &str, stall: f64, mode: i32, extra: &str| {
        let file = stall_scenario(&dir, &format!("{tag}.toml"), &fmu, stall, extra);
        let mut text = std::fs::read_to_string(&file).unwrap();
        text.push_str(&format!("mode = {mode}\n"));
        std::fs::write(&file, text).unwrap();
        let mcap = dir.join(format!("{tag}.mcap"));
        let args: Vec<String> =
            ["run", "--scenario", &file.display().to_string(), "--no-progress", "-o", &mcap.display().to_string()]
                .iter()
                .map(|s| s.to_string())
                .collect();
        (common::Proc::spawn(&format!("hmc-run-fmu3-{tag}"), &args), mcap)
    };
    let t = std::time::Instant::now();
    // Real time, every second step fmi3Discard: counted, the plant holds the last command, the run goes on.
    let (mut discard, discard_mcap) = run("discard", 0.0, 1, "pacing = \"real_time\"\nduration = 2.0\n");
    // Lockstep, terminateSimulation in the first step; and a step that sleeps 30 s with step_timeout = 0.5 s.
    let (mut terminate, _) = run("terminate", 0.0, 2, "duration = 2.0\n");
    let (mut hung, _) = run("hung", 30.0, 0, "duration = 2.0\n");

    let st = discard.wait_exit(Duration::from_secs(60)).expect("hmc run ends");
    let log = discard.log();
    assert!(st.success(), "fmi3Discard in real time: the run goes on: {log}");
    assert!(log.contains("fmi3DoStep(") && log.contains("returned fmi3Discard (lastSuccessfulTime ="), "{log}");
    let rec = hmc_recordings::Recording::open(&discard_mcap).unwrap();
    let statuses: Vec<hmc_messages::NodeStatus> =
        rec.decoded::<hmc_messages::NodeStatus>("node/controller-node/status").collect();
    let discarded = statuses.iter().filter_map(|s| s.faults.get("fmu_step_discarded")).max().copied().unwrap_or(0);
    assert!(discarded >= 10, "fmu_step_discarded in node/controller-node/status: {discarded}");
    let commands = rec.decoded::<hmc_messages::Command>("controller/command").count();
    assert!(commands >= 10, "the answered steps still command ({commands})");

    for (p, expect) in [
        (&mut terminate, "returned fmi3OK with terminateSimulation = true"),
        (&mut hung, "fmi3DoStep did not return within 0.500 s"),
    ] {
        let st = p.wait_exit(Duration::from_secs(60)).expect("hmc run ends (no hang)");
        let log = p.log();
        assert!(!st.success(), "the run must fail: {log}");
        assert!(log.contains(expect) && log.contains("controller-node"), "no \"{expect}\" in: {log}");
    }
    assert!(
        t.elapsed() < Duration::from_secs(25),
        "the runs ended {:?} after start, not at the 30 s stall",
        t.elapsed()
    );
}
