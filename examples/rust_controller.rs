//! A minimal external controller in Rust on the contract types, in the style of Zenoh's z_sub/z_pub: the
//! loops of docs/controller-contract.md (same law as its Python controller).
//!
//!     hmc run --external-controller --require rust-controller   # prints HMC_ENDPOINT=… and HMC_RUN=…
//!     cargo run --release --example rust_controller             # reads HMC_ENDPOINT and HMC_RUN
use clap::Parser;
use hmc_messages::{decode, encode, Command, PlantState, RunState, Status, SCHEMA_VERSION};

#[derive(Parser)]
struct Args {
    #[arg(long, env = "HMC_ENDPOINT", default_value = "tcp/127.0.0.1:7447")]
    endpoint: String,
    #[arg(long, env = "HMC_RUN", default_value = "reference")]
    run: String,
    /// Liveliness token alive/<node> (give it to --require) and controller id.
    #[arg(long, default_value = "rust-controller")]
    node: String,
}

const H: f64 = 0.01; // run.exchange_interval [s]
const ARM: f64 = 28.62; // controller.root_lever_arm [m]
const GUARD: f64 = 0.2617993877991494; // controller.gyro_angle_guard, 15° [rad]
const FREE: (f64, f64) = (f64::NEG_INFINITY, f64::INFINITY);

/// Incremental PID: Δu = Kp (Δe + dt/Ti·e + Td·Δė), rate- then output-limited (so it cannot wind up).
struct Pid {
    kp: f64,
    ti: f64,
    td: f64,
    limit: f64,
    rate: f64,
    u: f64,
    e: f64,
    de: f64,
}
fn pid(kp: f64, ti: f64, td: f64, limit: f64, rate: f64) -> Pid {
    Pid { kp, ti, td, limit, rate, u: 0.0, e: 0.0, de: 0.0 }
}
impl Pid {
    fn step(&mut self, (e, de): (f64, f64), dt: f64, (lo, hi): (f64, f64)) -> f64 {
        let du = self.kp * (e - self.e + dt / self.ti * e + self.td * (de - self.de));
        self.u = (self.u + du.clamp(-self.rate * dt, self.rate * dt)).clamp(lo.max(-self.limit), hi.min(self.limit));
        (self.e, self.de) = (e, de);
        self.u
    }
}

fn update(loops: &mut [Pid; 4], last: &Option<Command>, s: &PlantState, id: &str, seq: u64) -> Command {
    let prev = last.as_ref().map(|c| c.step).filter(|&k| k < s.step); // None: first state, or the plant was reset
    let (m, t, v) = (&s.measurement, s.blade_root.target, s.measurement.root_velocity);
    let e = [t[0] - m.root_position[0], t[1] - m.root_position[1], t[2] - m.root_position[2]];
    let (sn, cs) = m.blade_yaw.sin_cos();
    // (error, its rate): XY table in the hook frame, gyroscopes on −e_z/ℓ, COG shift on −θ_gy.
    let errors = [
        (cs * e[0] + sn * e[1], -cs * v[0] - sn * v[1]),
        (cs * e[1] - sn * e[0], sn * v[0] - cs * v[1]),
        (-e[2] / ARM, v[2] / ARM),
        (-m.gyro_angle, -m.gyro_rate),
    ];
    if prev.is_none() {
        // bumpless: start from where the actuators are
        let now = [m.xy_strokes[0], m.xy_strokes[1], m.gyro_rate, m.cog_shift_stroke];
        for ((l, u), (e, de)) in loops.iter_mut().zip(now).zip(errors) {
            (l.u, l.e, l.de) = (u, e, de)
        }
    }
    let dt = prev.map_or(H, |k| (s.step - k) as f64 * H);
    let guard = if m.gyro_angle >= GUARD {
        (f64::NEG_INFINITY, 0.0)
    } else if m.gyro_angle <= -GUARD {
        (0.0, f64::INFINITY)
    } else {
        FREE
    };
    let [x, y, g, c] = loops;
    let (xy_table, gyro_rate, cog_shift) = (
        [x.step(errors[0], dt, FREE), y.step(errors[1], dt, FREE)],
        g.step(errors[2], dt, guard),
        c.step(errors[3], dt, FREE),
    );
    Command {
        schema_version: SCHEMA_VERSION,
        seq,
        step: s.step,
        controller_id: id.into(),
        xy_table,
        gyro_rate,
        cog_shift,
        power_swivel_rate: 0.0,
        wind_vane_angle: 0.0,
        power_swivel_angle: 0.0,
    }
}

#[tokio::main]
async fn main() -> zenoh::Result<()> {
    let args = Args::parse();
    let mut config = zenoh::Config::default();
    config.insert_json5("mode", r#""client""#)?;
    config.insert_json5("connect/endpoints", &format!(r#"["{}"]"#, args.endpoint))?;
    config.insert_json5("scouting/multicast/enabled", "false")?;
    let session = zenoh::open(config).await?;
    let p = format!("hmc/{}", args.run);
    // Subscribers and publisher first, then the token that lets the run start.
    let states = session.declare_subscriber(format!("{p}/plant/state")).await?;
    let status = session.declare_subscriber(format!("{p}/sim/status")).await?;
    let publisher = session.declare_publisher(format!("{p}/controller/command")).express(true).await?;
    let _token = session.liveliness().declare_token(format!("{p}/alive/{}", args.node)).await?;
    // Gains: the scenario's [controller] defaults (x, y, gyroscope, COG shift): Kp, Ti, Td, limit, rate limit.
    let mut loops = [
        pid(3.0, 1.0, 0.1, 0.5, 0.5),
        pid(1.0, 0.05, 0.15, 0.5, 0.5),
        pid(9.5, 0.465, 0.8, 1.0, 2.0),
        pid(1.0, 15.0, 0.0, 4.0, 0.15),
    ];
    let (mut last, mut seq): (Option<Command>, u64) = (None, 0);
    loop {
        tokio::select! {
            s = states.recv_async() => if let Ok(state) = decode::<PlantState>(&s?.payload().to_bytes()) {
                if let Some(c) = last.as_ref().filter(|c| c.step == state.step) { publisher.put(encode(c)).await?; continue } // re-sent: same answer
                let cmd = update(&mut loops, &last, &state, &args.node, seq);
                publisher.put(encode(&cmd)).await?;
                (last, seq) = (Some(cmd), seq + 1);
            },
            s = status.recv_async() => if decode::<Status>(&s?.payload().to_bytes())
                .is_ok_and(|s| matches!(s.state, RunState::Finished | RunState::Stopped | RunState::Failed)) { break },
        }
    }
    session.close().await
}
