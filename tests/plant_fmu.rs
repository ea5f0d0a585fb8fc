//! The plant as an FMU (`hmc export-fmu`, docs/fmi.md "The plant as an FMU"), end to end.
//!
//! 1. `fmpy_validates_the_plant_fmu_and_reproduces_the_cosimulation_from_its_commands`: a 60 s lockstep
//!    co-simulation of the reference scenario (`hmc run`: every node its own process over loopback Zenoh, the
//!    built-in HMC controller, recorded to MCAP); `hmc export-fmu` of the same scenario; FMPy 0.3.32 (from PyPI,
//!    venv under target/) validates the FMU (`fmpy.validation.validate_fmu`: no problems) and simulates it for
//!    60 s (`fmpy.simulate_fmu`, step 0.01 s) with the recorded command sequence as its inputs. Every output
//!    of every one of the 6001 points must equal the recorded plant state (and the recorded wind loads) of
//!    the same step: tolerance 0, bit for bit.
//! 2. `the_fmi_calls_hold_to_the_standard_and_errors_say_what_to_do`: through FMPy's low-level FMI 3.0 API, a
//!    step that is not a multiple of the exchange interval and a NaN input are fmi3Error with a log message
//!    that says why; fmi3SetFMUState restores a saved state after the error, and stepping on from it gives the
//!    states of an uninterrupted instance; fmi3Reset goes back to the equilibrium. `hmc export-fmu` without the
//!    shared library, with a library from other sources (stale), or with an invalid scenario, is an error that
//!    says what to do.

use crate::common;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command as Process;
use std::time::Duration;

use hmc_messages::{Command, WindLoads};
use hmc_plant_fmu::variables::{inputs, outputs, Role};

fn test_dir(tag: &str) -> PathBuf {
    let dir = common::fmpy::target().join("test-recordings").join(format!("plant-fmu-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("test dir");
    dir
}

/// `hmc export-fmu OUT --fmi-version V --set ...`: the FMU path (panics with the log on failure).
fn export(dir: &Path, version: u8, sets: &[&str]) -> PathBuf {
    let fmu = dir.join(format!("plant-fmi{version}.fmu"));
    let mut args =
        vec!["export-fmu".to_string(), fmu.display().to_string(), "--fmi-version".into(), version.to_string()];
    for s in sets {
        args.extend(["--set".to_string(), s.to_string()]);
    }
    let mut p = common::Proc::spawn("hmc-export-fmu", &args);
    let st = p.wait_exit(Duration::from_secs(120)).expect("hmc export-fmu ends");
    assert!(st.success(), "hmc export-fmu failed: {}", p.log());
    assert!(p.log().contains(&format!("FMI {version}.0 co-simulation FMU of the plant")), "{}", p.log());
    fmu
}

/// The command field an input sets.
fn input_value(c: &Command, f: fn(&mut Command) -> &mut f64) -> f64 {
    *f(&mut c.clone())
}

#[test]
fn fmpy_validates_the_plant_fmu_and_reproduces_the_cosimulation_from_its_commands() {
    let dir = test_dir("reference");
    let sets = ["run.duration=60"];

    // The co-simulation: reference scenario, lockstep, built-in HMC, recorded.
    let mcap = dir.join("cosim.mcap");
    let mut args = vec!["run".to_string(), "--no-progress".into(), "-o".into(), mcap.display().to_string()];
    for s in sets {
        args.extend(["--set".to_string(), s.to_string()]);
    }
    let mut p = common::Proc::spawn("hmc-run-plant-fmu", &args);
    let st = p.wait_exit(Duration::from_secs(300)).expect("hmc run finishes");
    assert!(st.success(), "{}", p.log());
    let rec = hmc_recordings::Recording::open(&mcap).unwrap();
    let states = rec.plant_states().unwrap();
    let commands: Vec<Command> = rec.decoded::<Command>("controller/command").collect();
    let loads: HashMap<u64, WindLoads> = rec.decoded::<WindLoads>("wind/loads").map(|l| (l.step, l)).collect();
    assert_eq!(states.len(), 6001, "60 s at 0.01 s");
    assert!(commands.len() >= states.len() - 1, "a command for every step ({})", commands.len());
    for (k, c) in commands.iter().enumerate() {
        assert_eq!(c.step, k as u64, "commands in step order");
    }

    // The inputs: command k at t_k = k·h (FMPy's own communication points, so its table lookup is exact).
    let h = 0.01;
    let mut csv = String::from("time");
    for v in inputs() {
        csv.push(',');
        csv.push_str(v.name);
    }
    csv.push('\n');
    for (k, c) in commands.iter().enumerate() {
        csv.push_str(&format!("{:?}", k as f64 * h));
        for v in inputs() {
            let Role::Input(f) = v.role else { unreachable!() };
            csv.push_str(&format!(",{:?}", input_value(c, f)));
        }
        csv.push('\n');
    }
    let input_file = dir.join("inputs.csv");
    std::fs::write(&input_file, csv).unwrap();
    let names: Vec<&str> = outputs().map(|v| v.name).collect();
    let script = r#"
import sys
import numpy as np
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu
fmu, inputs, out, h, stop, names = sys.argv[1], sys.argv[2], sys.argv[3], float(sys.argv[4]), float(sys.argv[5]), sys.argv[6].split(",")
problems = validate_fmu(fmu)
if problems:
    print("validate_fmu:", *problems, sep="\n  ")
    sys.exit(3)
print("fmpy: validate_fmu found no problems")
data = np.genfromtxt(inputs, delimiter=",", names=True)
r = simulate_fmu(fmu, start_time=0.0, stop_time=stop, step_size=h, output_interval=h, input=data, output=names)
np.savetxt(out, np.column_stack([r[n] for n in r.dtype.names]), delimiter=",", fmt="%.17g")
print("fmpy: simulated", len(r), "points of", len(names), "outputs")
"#;
    for version in [3u8, 2] {
        let fmu = export(&dir, version, &sets);
        let out_file = dir.join(format!("fmpy-fmi{version}.csv"));
        let t = std::time::Instant::now();
        let o = Process::new(common::fmpy::python())
            .arg("-c")
            .arg(script)
            .arg(&fmu)
            .arg(&input_file)
            .arg(&out_file)
            .arg(format!("{h:?}"))
            .arg("60.0")
            .arg(names.join(","))
            .output()
            .expect("python");
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success(), "FMPy: {stdout}\n{}", String::from_utf8_lossy(&o.stderr));
        assert!(stdout.contains("validate_fmu found no problems"), "{stdout}");
        eprintln!("FMI {version}.0: {} ({:.1} s)", stdout.trim().replace('\n', "; "), t.elapsed().as_secs_f64());

        let text = std::fs::read_to_string(&out_file).unwrap();
        let rows: Vec<Vec<f64>> =
            text.lines().map(|l| l.split(',').map(|v| v.parse::<f64>().expect("number")).collect()).collect();
        assert_eq!(rows.len(), states.len(), "one FMPy point per recorded state");
        // Row k (time k·h) is the state after k steps: recorded state k, and the wind loads on it.
        let mut worst = (0.0f64, 0usize, "");
        let mut compared = 0usize;
        for (k, (row, st)) in rows.iter().zip(&states).enumerate() {
            assert_eq!(row.len(), names.len() + 1);
            assert_eq!(row[0], k as f64 * h, "time of row {k}");
            assert_eq!(st.step, k as u64);
            let l = loads.get(&st.step);
            for (v, x) in outputs().zip(&row[1..]) {
                let Role::Output(f) = v.role else { unreachable!() };
                let wind = v.description.starts_with("WindLoads");
                let want = match (wind, l) {
                    (true, Some(l)) => f(st, l),
                    (true, None) => continue, // the wind node's answer to the last state may not be recorded
                    (false, _) => f(st, &WindLoads::default()),
                };
                compared += 1;
                let d = (x - want).abs();
                if !(d <= worst.0) {
                    worst = (if d.is_nan() { f64::INFINITY } else { d }, k, v.name);
                }
            }
        }
        eprintln!(
            "FMI {version}.0 plant FMU under FMPy vs co-simulation: {compared} values ({} outputs × {} points), max |Δ| = {:e}{}",
            names.len(),
            rows.len(),
            worst.0,
            if worst.0 == 0.0 { " (bit for bit)".to_string() } else { format!(" ({} at row {})", worst.2, worst.1) }
        );
        assert_eq!(
            worst.0,
            0.0,
            "FMI {version}.0: FMPy's {} at t = {} s differs from the co-simulation's by {:e}",
            worst.2,
            worst.1 as f64 * h,
            worst.0
        );
    }
    // Not a still plant: the controller moved the table and the root wandered.
    let stroke = states.iter().map(|s| s.actuators.xy_table[0].stroke.abs()).fold(0.0, f64::max);
    let radial = states.iter().map(|s| s.blade_root.radial_error).fold(0.0, f64::max);
    assert!(stroke > 1e-3 && radial > 1e-3, "the run moves (max stroke {stroke} m, max radial error {radial} m)");
}

#[test]
fn the_fmi_calls_hold_to_the_standard_and_errors_say_what_to_do() {
    let dir = test_dir("calls");
    let fmu = export(&dir, 3, &["run.duration=10"]);
    let script = r#"
import math, sys
from fmpy import read_model_description, extract
from fmpy.fmi3 import FMU3Slave
fmu = sys.argv[1]
md = read_model_description(fmu)
vr = {v.name: v.valueReference for v in md.modelVariables}
log = []
def logger(env, status, category, message):
    log.append(message.decode())
def slave(name):
    s = FMU3Slave(guid=md.guid, unzipDirectory=extract(fmu), modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    s.instantiate(logMessage=logger)
    s.enterInitializationMode(startTime=0.0)
    s.exitInitializationMode()
    return s
outs = [vr["root_position_x"], vr["gyro_angle"], vr["xy_stroke_x"]]
a, b = slave("a"), slave("b")
for s in (a, b):
    s.setFloat64([vr["xy_table_x_ref"], vr["gyro_rate_ref"]], [0.05, 0.01])
    s.doStep(0.0, 0.5)
saved = a.getFMUState()
def fails(what, f):
    try:
        f()
    except Exception as e:
        print(what, "->", type(e).__name__, "|", log[-1] if log else "")
        return
    print(what, "-> no error")
    sys.exit(4)
fails("off-grid step", lambda: a.doStep(0.5, 0.015))
a.setFMUState(saved)
fails("NaN input", lambda: a.setFloat64([vr["cog_shift_ref"]], [math.nan]))
a.setFMUState(saved)
a.doStep(0.5, 0.5)
b.doStep(0.5, 0.3)
b.doStep(0.8, 0.2)
ya, yb = a.getFloat64(outs), b.getFloat64(outs)
print("restored", list(ya) == list(yb), list(ya))
a.freeFMUState(saved)
a.reset()
a.enterInitializationMode(startTime=0.0)
a.exitInitializationMode()
print("reset", a.getFloat64([vr["time"], vr["xy_table_x_ref"], vr["xy_stroke_x"]]))
a.terminate(); a.freeInstance(); b.terminate(); b.freeInstance()
"#;
    let o = Process::new(common::fmpy::python()).arg("-c").arg(script).arg(&fmu).output().expect("python");
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "FMPy: {stdout}\n{}", String::from_utf8_lossy(&o.stderr));
    eprintln!("{}", stdout.trim());
    let line =
        |tag: &str| stdout.lines().find(|l| l.starts_with(tag)).unwrap_or_else(|| panic!("no {tag} in {stdout}"));
    let off = line("off-grid step");
    assert!(off.contains("not a whole multiple") && off.contains("h = 0.01 s"), "{off}");
    let nan = line("NaN input");
    assert!(nan.contains("cog_shift_ref = NaN") && nan.contains("not finite"), "{nan}");
    let restored = line("restored");
    assert!(restored.starts_with("restored True"), "SetFMUState and step on = uninterrupted instance: {restored}");
    let reset = line("reset");
    assert!(reset.starts_with("reset [0.0, 0.0, "), "after fmi3Reset: t = 0, inputs 0: {reset}");

    // hmc export-fmu: no library, a stale library, invalid scenario.
    let bad = |name: &str, args: &[&str], expect: &[&str]| {
        let args: Vec<String> = args.iter().map(|s| s.to_string()).collect();
        let mut p = common::Proc::spawn(name, &args);
        let st = p.wait_exit(Duration::from_secs(60)).expect("hmc export-fmu ends");
        let log = p.log();
        assert!(!st.success(), "{name}: succeeded: {log}");
        for e in expect {
            assert!(log.contains(e), "{name}: no \"{e}\" in {log}");
        }
    };
    let out = dir.join("bad.fmu").display().to_string();
    bad(
        "export-fmu-no-library",
        &["export-fmu", &out, "--library", "/nonexistent/libhmc_plant_fmu.so"],
        &["/nonexistent/libhmc_plant_fmu.so does not exist", "cargo build --release --workspace"],
    );
    // A library from other sources (here: a file without this build's fingerprint, as a cdylib cargo did not
    // rebuild after a change to the plant would be) is refused, naming the fix.
    let stale = dir.join("libstale.so");
    std::fs::write(&stale, b"\x7fELF a shared library from other sources").expect("write");
    let stale = stale.display().to_string();
    bad(
        "export-fmu-stale-library",
        &["export-fmu", &out, "--library", &stale],
        &["was not built from the sources this hmc was", "hmc-plant-fmu-sources-", "cargo build --release --workspace"],
    );
    bad(
        "export-fmu-bad-scenario",
        &["export-fmu", &out, "--set", "run.exchange_interval=-1"],
        &["run.exchange_interval"],
    );
    assert!(!Path::new(&out).exists(), "no FMU written on error");
}
