#!/usr/bin/env python3
"""An HMC controller in Python: the same PID loops as the Rust controller-node (hmc-control), on Zenoh.

This is the example of docs/controller-contract.md. It subscribes ``<prefix>/plant/state``, answers every
state with one ``<prefix>/controller/command`` for the same ``step``, declares the liveliness token
``<prefix>/alive/<node>``, and exits when ``<prefix>/sim/status`` reports finished/stopped/failed.

Run it against a live run (sim-server started with ``controller.kind = "external"``)::

    python3 -m venv .venv && .venv/bin/pip install eclipse-zenoh==1.10.2
    hmc run --external-controller --require python-controller > run.log &   # prints HMC_ENDPOINT=, HMC_RUN=
    export $(grep '^HMC_' run.log)
    .venv/bin/python examples/python/hmc_pid_controller.py                  # reads HMC_ENDPOINT, HMC_RUN

Without Zenoh, ``--stdio`` reads one PlantState JSON per line on stdin and writes one Command JSON per line
on stdout (used by the tests to check this file against the Rust controller).

Loops (MODEL.md section 6; gains default to the scenario defaults of messages/src/scenario/controller.rs):
  XY table   d_ref     = PID(e_h),  e_h = R3(yaw) (p_hub - p_root)_xy        [m -> m]
             (x^h: + lever_arm * HP(sin yaw), the yaw decoupling above f_c = 0.3 Hz)
  gyroscopes theta_dot = PID(e_phi), e_phi = -(p_hub - p_root)_z / lever_arm [rad -> rad/s]
             bounded by the angle guard: -(guard + theta)/T_b <= theta_dot <= (guard - theta)/T_b, T_b = 2 s
  COG shift  s_ref     = LP2(PI(-theta_gy))                                  [rad -> m]
             LP2 = 1/(tau s + 1)^2, tau = 1/(2 pi f_s), f_s = 0.5 Hz: the reference's rate never steps
"""

import argparse
import json
import math
import os
import queue
import sys
import threading
import time

SCHEMA_VERSION = 1


class Pid:
    """C(s) = Kp (1 + 1/(Ti s) + Td s / (1 + Td s / N)), discretised exactly like hmc_control::Pid:
    forward-Euler integral, backward-Euler filtered derivative, output and rate limits, back-calculation
    anti-windup with tracking time Tt = sqrt(Ti Td) (or Ti without D), bumpless start."""

    def __init__(self, kp, ti, td, n, limit, rate_limit, h, tracking_time=0.0):
        self.kp, self.ti, self.td, self.n = kp, ti, td, n
        self.limit, self.rate_limit, self.h = limit, rate_limit, h
        if tracking_time > 0.0:
            tt = tracking_time
        elif td > 0.0 and ti > 0.0:
            tt = math.sqrt(ti * td)
        elif ti > 0.0:
            tt = ti
        else:
            tt = 1.0
        self.tt = max(tt, h)
        self.reset()

    def reset(self):
        self.integral = 0.0
        self.derivative = 0.0
        self.e_prev = 0.0
        self.v_prev = 0.0
        self.started = False

    def initialise(self, e, u_now):
        u = min(max(u_now, -self.limit), self.limit)
        self.integral = u - self.kp * e if self.ti > 0.0 else 0.0
        self.derivative = 0.0
        self.e_prev = e
        self.v_prev = u
        self.started = True

    def update(self, e, dt, lo=-math.inf, hi=math.inf):
        if not (dt > 0.0 and math.isfinite(dt)):
            dt = self.h
        if not self.started:
            self.e_prev = e
            self.started = True
        p = self.kp * e
        if self.td > 0.0:
            tau = self.td / self.n
            d = tau / (tau + dt) * self.derivative + self.kp * self.td / (tau + dt) * (e - self.e_prev)
        else:
            d = 0.0
        u = p + self.integral + d
        v = min(max(u, -self.limit), self.limit)
        step = self.rate_limit * dt
        v = min(max(v, self.v_prev - step), self.v_prev + step)
        lo, hi = max(lo, -self.limit), min(hi, self.limit)
        if lo <= hi:
            v = min(max(v, lo), hi)
        if self.ti > 0.0:
            self.integral += self.kp * dt / self.ti * e + dt / self.tt * (v - u)
        self.derivative = d
        self.e_prev = e
        self.v_prev = v
        return v


class YawDecoupling:
    """The x^h loop's yaw decoupling, as hmc_control's YawDecoupling: lever_arm * HP(sin yaw) with
    HP(s) = s / (s + 2 pi f_c), the low-pass 1 - HP by backward Euler, starting at the first input; added to
    the x^h error so that the x loop follows the yaw-driven root motion only below f_c (0 = off)."""

    def __init__(self, corner_hz, lever_arm):
        self.tau = 1.0 / (2.0 * math.pi * corner_hz) if corner_hz > 0.0 else 0.0
        self.lever_arm = lever_arm
        self.low = None

    def reset(self):
        self.low = None

    def update(self, yaw, dt):
        if self.tau <= 0.0:
            return 0.0
        u = math.sin(yaw)
        low = u if self.low is None else self.low + dt / (self.tau + dt) * (u - self.low)
        self.low = low
        return self.lever_arm * (u - low)


class CriticallyDamped:
    """The COG-shift reference's smoothing, as hmc_control's filters::CriticallyDamped: two first-order
    low-passes of tau = 1/(2 pi f_c), each by backward Euler at the step's interval, starting at rest on the
    first input (0 = off: the input passes)."""

    def __init__(self, corner_hz):
        self.tau = 1.0 / (2.0 * math.pi * corner_hz) if corner_hz > 0.0 else 0.0
        self.state = None

    def reset(self):
        self.state = None

    def update(self, u, dt):
        if self.tau <= 0.0:
            return u
        if self.state is None:
            a, b = u, u
        else:
            a, b = self.state
            k = dt / (self.tau + dt)
            a = a + k * (u - a)
            b = b + k * (a - b)
        self.state = (a, b)
        return b


class HmcController:
    """The study's HMC controller, same behaviour as hmc_control::HmcController."""

    def __init__(self, args):
        h = args.dt
        self.id = args.id
        self.h = h
        self.lever_arm = args.root_lever_arm
        self.guard = math.radians(args.gyro_angle_guard_deg)
        self.guard_braking = args.gyro_guard_braking_time
        self.xy = [
            Pid(args.xy_kp, args.xy_ti, args.xy_td, args.n, args.xy_limit, args.xy_rate_limit, h),
            Pid(args.xy_y_kp, args.xy_y_ti, args.xy_y_td, args.n, args.xy_y_limit, args.xy_y_rate_limit, h),
        ]
        self.gyro = Pid(args.gyro_kp, args.gyro_ti, args.gyro_td, args.n, args.gyro_limit, args.gyro_rate_limit, h)
        self.cog = Pid(args.cog_kp, args.cog_ti, 0.0, args.n, args.cog_limit, args.cog_rate_limit, h)
        self.yaw = YawDecoupling(args.x_yaw_decoupling_corner, args.root_lever_arm)
        self.cog_smoothing = CriticallyDamped(args.cog_shift_reference_corner)
        self.last_step = None
        self.last_command = None
        self.seq = 0

    def reset(self):
        for p in self.xy + [self.gyro, self.cog]:
            p.reset()
        self.yaw.reset()
        self.cog_smoothing.reset()
        self.last_step = None
        self.last_command = None

    def update(self, state):
        step = state["step"]
        if self.last_step is not None and step == self.last_step:
            return self.last_command
        if self.last_step is not None and step < self.last_step:
            self.reset()
        dt = self.h if self.last_step is None else (step - self.last_step) * self.h
        m = state["measurement"]
        target = state["blade_root"]["target"]
        root = m["root_position"]
        e = [target[i] - root[i] for i in range(3)]
        s, c = math.sin(m["blade_yaw"]), math.cos(m["blade_yaw"])
        exy = [c * e[0] + s * e[1], -s * e[0] + c * e[1]]
        exy[0] += self.yaw.update(m["blade_yaw"], dt)
        ephi = -e[2] / self.lever_arm
        e2 = -m["gyro_angle"]
        if self.last_step is None:
            self.xy[0].initialise(exy[0], m["xy_strokes"][0])
            self.xy[1].initialise(exy[1], m["xy_strokes"][1])
            self.gyro.initialise(ephi, m["gyro_rate"])
            self.cog.initialise(e2, m["cog_shift_stroke"])
        dx = self.xy[0].update(exy[0], dt)
        dy = self.xy[1].update(exy[1], dt)
        # Angle guard (control/src/angle_guard.rs): braking over T_b, or the hard guard (T_b = 0).
        lo, hi = -math.inf, math.inf
        if self.guard_braking > 0.0:
            lo = -max(self.guard + m["gyro_angle"], 0.0) / self.guard_braking
            hi = max(self.guard - m["gyro_angle"], 0.0) / self.guard_braking
        elif m["gyro_angle"] >= self.guard:
            hi = 0.0
        elif m["gyro_angle"] <= -self.guard:
            lo = 0.0
        rate = self.gyro.update(ephi, dt, lo, hi)
        shift = self.cog_smoothing.update(self.cog.update(e2, dt), dt)
        cmd = {
            "schema_version": SCHEMA_VERSION,
            "seq": self.seq,
            "step": step,
            "controller_id": self.id,
            "xy_table": [dx, dy],
            "gyro_rate": rate,
            "cog_shift": shift,
            "power_swivel_rate": 0.0,
            "wind_vane_angle": 0.0,
        }
        self.seq += 1
        self.last_step = step
        self.last_command = cmd
        return cmd


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--endpoint", default=os.environ.get("HMC_ENDPOINT", "tcp/127.0.0.1:7447"),
                   help="Zenoh endpoint of sim-server (loopback; default $HMC_ENDPOINT, as `hmc run` prints it)")
    p.add_argument("--prefix", default="hmc/" + os.environ.get("HMC_RUN", "reference"),
                   help="run prefix, hmc/<run> (default hmc/$HMC_RUN)")
    p.add_argument("--id", default="python-pid", help="controller id written into every command")
    p.add_argument("--node", default="python-controller", help="node name for liveliness/heartbeat")
    p.add_argument("--dt", type=float, default=0.01, help="exchange interval [s] (run.exchange_interval)")
    p.add_argument("--stdio", action="store_true", help="no Zenoh: PlantState JSON lines in, Command lines out")
    p.add_argument("--idle-timeout", type=float, default=120.0, help="exit after this long without a state [s]")
    # Gains: the defaults of the [controller] section (table 3.14; XY and COG shift retuned, see docs).
    p.add_argument("--xy-kp", type=float, default=3.0, help="x^h loop")
    p.add_argument("--xy-ti", type=float, default=1.0)
    p.add_argument("--xy-td", type=float, default=0.1)
    p.add_argument("--xy-y-kp", type=float, default=1.0, help="y^h loop")
    p.add_argument("--xy-y-ti", type=float, default=0.05)
    p.add_argument("--xy-y-td", type=float, default=0.15)
    p.add_argument("--xy-y-limit", type=float, default=0.5)
    p.add_argument("--xy-y-rate-limit", type=float, default=0.5)
    p.add_argument("--xy-limit", type=float, default=0.5)
    p.add_argument("--xy-rate-limit", type=float, default=0.5)
    p.add_argument("--gyro-kp", type=float, default=9.5)
    p.add_argument("--gyro-ti", type=float, default=0.465)
    p.add_argument("--gyro-td", type=float, default=0.8)
    p.add_argument("--gyro-limit", type=float, default=1.0)
    p.add_argument("--gyro-rate-limit", type=float, default=2.0)
    p.add_argument("--cog-kp", type=float, default=1.0)
    p.add_argument("--cog-ti", type=float, default=15.0)
    p.add_argument("--cog-limit", type=float, default=4.0)
    p.add_argument("--cog-rate-limit", type=float, default=0.15)
    p.add_argument("--n", type=float, default=10.0, help="derivative filter ratio N")
    p.add_argument("--root-lever-arm", type=float, default=28.62)
    p.add_argument("--gyro-angle-guard-deg", type=float, default=15.0)
    p.add_argument("--gyro-guard-braking-time", type=float, default=2.0,
                   help="guard braking time T_b [s]: |rate| towards a guard at most its distance / T_b (0: hard guard)")
    p.add_argument("--x-yaw-decoupling-corner", type=float, default=0.3, help="x loop yaw decoupling f_c [Hz] (0: off)")
    p.add_argument("--cog-shift-reference-corner", type=float, default=0.5,
                   help="COG-shift reference smoothing 1/(tau s + 1)^2, corner [Hz] (0: off)")
    p.add_argument(
        "--controller-json",
        metavar="FILE",
        help="the scenario's [controller] section as JSON (e.g. from sim/control get_scenario); overrides the gains",
    )
    args = p.parse_args(argv)
    if args.controller_json:
        with open(args.controller_json, encoding="utf-8") as f:
            apply_controller_section(args, json.load(f))
    return args


def apply_controller_section(args, c):
    """Take gains and limits from a [controller] section (ControllerParams as JSON)."""
    if "id" in c:
        args.id = c["id"]
    for loop, prefix in (("xy_table", "xy"), ("xy_table_y", "xy_y"), ("gyroscope", "gyro"), ("cog_shift", "cog")):
        g = c.get(loop, {})
        for key, attr in (("kp", "kp"), ("ti", "ti"), ("td", "td"), ("output_limit", "limit"), ("rate_limit", "rate_limit")):
            if key in g and hasattr(args, f"{prefix}_{attr}"):
                setattr(args, f"{prefix}_{attr}", float(g[key]))
    if "xy_table" in c and "derivative_filter" in c["xy_table"]:
        args.n = float(c["xy_table"]["derivative_filter"])
    if "root_lever_arm" in c:
        args.root_lever_arm = float(c["root_lever_arm"])
    if "gyro_angle_guard" in c:
        args.gyro_angle_guard_deg = math.degrees(float(c["gyro_angle_guard"]))
    if "gyro_guard_braking_time" in c:
        args.gyro_guard_braking_time = float(c["gyro_guard_braking_time"])
    if "x_yaw_decoupling_corner" in c:
        args.x_yaw_decoupling_corner = float(c["x_yaw_decoupling_corner"])
    if "cog_shift_reference_corner" in c:
        args.cog_shift_reference_corner = float(c["cog_shift_reference_corner"])
    if float(c.get("x_yaw_notch_frequency", 0.0)) > 0.0:
        sys.exit("controller.x_yaw_notch_frequency > 0: this example implements the first-order yaw decoupling "
                 "only (docs/controller-design.md section 7.9); set it to 0 or use the built-in controller")


def run_stdio(ctrl):
    for line in sys.stdin:
        line = line.strip()
        if not line:
            continue
        cmd = ctrl.update(json.loads(line))
        sys.stdout.write(json.dumps(cmd) + "\n")
    sys.stdout.flush()


def run_zenoh(ctrl, args):
    import zenoh  # eclipse-zenoh==1.10.2

    config = zenoh.Config.from_json5(
        json.dumps(
            {
                "mode": "client",
                "connect": {"endpoints": [args.endpoint]},
                "scouting": {"multicast": {"enabled": False}},
            }
        )
    )
    prefix = args.prefix.rstrip("/")
    states = queue.Queue()
    finished = threading.Event()

    def on_status(sample):
        try:
            if json.loads(sample.payload.to_bytes()).get("state") in ("finished", "stopped", "failed"):
                finished.set()
        except (ValueError, AttributeError):
            pass

    with zenoh.open(config) as session:
        # Subscribers and publisher first, the liveliness token last: sim-server publishes state 0 as soon
        # as it sees the token (docs/messages.md). Express: a command leaves at once, not batched.
        publisher = session.declare_publisher(f"{prefix}/controller/command", express=True)
        # Callbacks run on Zenoh's threads: hand the payload to the main thread through a queue.
        state_sub = session.declare_subscriber(f"{prefix}/plant/state", lambda s: states.put(s.payload.to_bytes()))
        status_sub = session.declare_subscriber(f"{prefix}/sim/status", on_status)
        token = session.liveliness().declare_token(f"{prefix}/alive/{args.node}")
        print(f"{args.node}: controlling {prefix} as {ctrl.id!r}", file=sys.stderr, flush=True)
        rejected = 0
        last_state = time.monotonic()
        while not finished.is_set():
            try:
                payload = states.get(timeout=0.2)
            except queue.Empty:
                if time.monotonic() - last_state > args.idle_timeout:
                    print(f"{args.node}: no plant state for {args.idle_timeout} s, exiting", file=sys.stderr)
                    break
                continue
            last_state = time.monotonic()
            try:
                cmd = ctrl.update(json.loads(payload))
            except (ValueError, KeyError, TypeError, IndexError) as e:
                rejected += 1
                if rejected <= 3:
                    print(f"{args.node}: rejected a plant state: {e}", file=sys.stderr)
                continue
            publisher.put(json.dumps(cmd))
        print(f"{args.node}: {ctrl.seq} commands sent, {rejected} states rejected", file=sys.stderr, flush=True)
        state_sub.undeclare()
        status_sub.undeclare()
        token.undeclare()


def main(argv=None):
    args = parse_args(argv)
    ctrl = HmcController(args)
    if args.stdio:
        run_stdio(ctrl)
    else:
        run_zenoh(ctrl, args)


if __name__ == "__main__":
    main()
