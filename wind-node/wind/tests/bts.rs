//! TurbSim .bts files: round trip, a file from an independent writer, and malformed files.

use std::path::PathBuf;
use std::process::Command;

use hmc_messages::scenario::wind::ScaleIec;
use hmc_wind::{bts, generate, BtsBox, TurbulenceSpec, WindError};

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hmc-wind-bts-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join(name)
}

fn small_box() -> BtsBox {
    let spec = TurbulenceSpec {
        mean_speed: 15.0,
        sigma_u: 2.7,
        z_hub: 150.0,
        shear_exponent: 0.2,
        grid_width: 40.0,
        grid_height: 20.0,
        ny: 5,
        nz: 3,
        dt: 0.05,
        duration: 30.0,
        seed: 9,
        coherent_vw: true,
        scale: ScaleIec::Hub,
    };
    BtsBox::from_flow_box(&generate(&spec).expect("generates"), 150.0, "hmc-wind test box")
}

#[test]
fn a_bts_written_and_read_back_is_identical() {
    let original = small_box();
    let path = tmp("roundtrip.bts");
    bts::write(&path, &original).expect("writes");
    let first = bts::read(&path).expect("reads");
    // Header fields are exact.
    assert_eq!((first.nz, first.ny, first.ntwr, first.nt), (original.nz, original.ny, 0, original.nt));
    assert_eq!((first.dz, first.dy, first.dt, first.u_hub), (original.dz, original.dy, original.dt, original.u_hub));
    assert_eq!(first.description, original.description);
    // Velocities within the int16 quantisation: half a step, 0.5/slope, plus f32 rounding.
    let scaling = first.scaling.expect("a read file carries its scaling");
    for (i, (a, b)) in original.grid.iter().zip(&first.grid).enumerate() {
        let tol = 0.5 / scaling[i % 3].0 + 1e-5 * a.abs();
        assert!((a - b).abs() <= tol, "value {i}: {a} vs {b} (tol {tol})");
    }
    // Written again and read again: byte-identical file, identical box.
    let again = tmp("roundtrip2.bts");
    bts::write(&again, &first).expect("writes");
    assert_eq!(std::fs::read(&path).expect("read"), std::fs::read(&again).expect("read"));
    assert_eq!(bts::read(&again).expect("reads"), first);
}

#[test]
fn a_bts_from_an_independent_writer_reads_to_the_same_velocities() {
    let (file, truth) = (tmp("python.bts"), tmp("python.txt"));
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/write_bts.py");
    let status = Command::new("python3").arg(&script).arg(&file).arg(&truth).status().expect("python3 runs");
    assert!(status.success(), "write_bts.py failed");
    let b = bts::read(&file).expect("reads the independent file");
    assert_eq!((b.id, b.nz, b.ny, b.ntwr, b.nt), (7, 4, 5, 2, 60));
    assert_eq!((b.dz, b.dy, b.dt, b.u_hub, b.z_hub, b.z_bottom), (5.0, 8.0, 0.1, 12.0, 150.0, 142.5));
    let text = std::fs::read_to_string(&truth).expect("truth file");
    let mut lines = text.lines();
    let slopes: Vec<f64> =
        lines.next().expect("slopes").split_whitespace().map(|s| s.parse().expect("number")).collect();
    let exact: Vec<f64> = lines.map(|l| l.parse().expect("number")).collect();
    // File order is grid then tower per time step; rebuild it from the box.
    let (g, tw) = (b.nz * b.ny * 3, b.ntwr * 3);
    let mut file_order = Vec::with_capacity(exact.len());
    for it in 0..b.nt {
        file_order.extend_from_slice(&b.grid[it * g..(it + 1) * g]);
        file_order.extend_from_slice(&b.tower[it * tw..(it + 1) * tw]);
    }
    assert_eq!(file_order.len(), exact.len());
    for (i, (got, want)) in file_order.iter().zip(&exact).enumerate() {
        // int16 quantisation: at most half a step 0.5/slope; plus f32 storage of the result (1e-6 relative).
        let tol = 0.5 / slopes[i % 3] + 1e-6 * want.abs();
        assert!((*got as f64 - want).abs() <= tol, "value {i}: {got} vs {want} (tol {tol})");
    }
    // The layout is the documented one: grid value (it = 3, iz = 2, iy = 4, w) is at its formula's value.
    let idx = ((3 * b.nz + 2) * b.ny + 4) * 3 + 2;
    let want = 0.4 * (1.1 * 0.3f64 + 0.1 * (142.5 + 2.0 * 5.0)).sin();
    assert!((b.grid[idx] as f64 - want).abs() <= 0.5 / slopes[2] + 1e-6);
}

fn expect_bts_error(bytes: &[u8], needle: &str) {
    match bts::parse(bytes, "test.bts") {
        Err(WindError::Bts { message, .. }) => assert!(message.contains(needle), "{message} does not mention {needle}"),
        other => panic!("expected a .bts error mentioning {needle}, got {other:?}"),
    }
}

#[test]
fn wrong_or_truncated_files_are_rejected_with_the_reason() {
    let good = bts::to_bytes(&small_box(), "x").expect("encodes");
    expect_bts_error(&good[..good.len() - 1], "truncated");
    expect_bts_error(&good[..40], "shorter than");
    let mut extra = good.clone();
    extra.push(0);
    expect_bts_error(&extra, "trailing");
    let mut id = good.clone();
    id[0] = 3;
    expect_bts_error(&id, "id 3");
    let mut nz = good.clone();
    nz[2..6].copy_from_slice(&(-4i32).to_le_bytes());
    expect_bts_error(&nz, "NZ = -4");
    let mut dt = good.clone();
    dt[26..30].copy_from_slice(&0.0f32.to_le_bytes());
    expect_bts_error(&dt, "dt = 0");
    let mut slope = good.clone();
    slope[42..46].copy_from_slice(&f32::NAN.to_le_bytes());
    expect_bts_error(&slope, "slope");
    let missing = bts::read("/nonexistent/dir/none.bts").unwrap_err().to_string();
    assert!(missing.contains("/nonexistent/dir/none.bts"), "{missing}");
}
