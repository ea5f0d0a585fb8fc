/*
 * hmc_law.h — the study's HMC controller law, shared by the FMI 2.0 FMU (hmc_pid.c) and the FMI 3.0 FMU
 * (fmi3/hmc_pid.c): the same four loops, discretisation, limits, guard and bumpless start as the built-in
 * controller (controller-node/control/src/hmc.rs and pid.rs), operation for operation, so that run through the
 * controller node either FMU gives the built-in controller's commands to rounding (compile with
 * -ffp-contract=off: Rust never fuses a multiply and an add, and neither may this file).
 *
 * Timing: every DoStep(t, h) reads the inputs set before it (the plant state) and leaves the command answering
 * that state in the outputs, with h the time since the state answered before (the PIDs' dt). The first step
 * after initialisation starts the PIDs bumpless from the measured actuator positions and takes its h as the
 * nominal interval (the anti-windup tracking time is at least that).
 *
 * Variables and value references: the same in both modelDescription.xml files (below). Units SI: m, rad, rad/s.
 * No FMI types here: the two API files wrap an Hmc in their instance.
 */
#ifndef HMC_LAW_H
#define HMC_LAW_H

#include <math.h>
#include <stddef.h>
#include <string.h>

/* Value references. Parameters: loop L (0 xy_table, 1 xy_table_y, 2 gyroscope, 3 cog_shift), field F
 * (0 kp, 1 ti, 2 td, 3 derivative_filter, 4 output_limit, 5 rate_limit, 6 tracking_time) at 7 L + F. */
enum { N_LOOPS = 4, N_PID = 7 };
enum {
    VR_ROOT_LEVER_ARM = 28,
    VR_GYRO_ANGLE_GUARD = 29,
    VR_X_YAW_CORNER = 30,
    VR_COG_SHIFT_INPUT = 31, /* Integer: 0 gyro angle, 1 root height */
    VR_HOOK_FRAME = 32,      /* Boolean */
    VR_GUARD_BRAKING = 33,   /* gyroscope guard braking time T_b [s] (0: hard guard) */
    VR_COG_REF_CORNER = 34,  /* COG-shift reference smoothing 1/(tau s + 1)^2, corner [Hz] (0: off) */
    VR_IN0 = 40,             /* inputs 40..51 */
    VR_OUT0 = 60,            /* outputs 60..63 */
};
enum {
    IN_ROOT_X, IN_ROOT_Y, IN_ROOT_Z, IN_TARGET_X, IN_TARGET_Y, IN_TARGET_Z, IN_BLADE_YAW, IN_GYRO_ANGLE,
    IN_GYRO_RATE, IN_XY_STROKE_X, IN_XY_STROKE_Y, IN_COG_STROKE, N_IN
};
enum { OUT_XY_X, OUT_XY_Y, OUT_GYRO_RATE, OUT_COG_SHIFT, N_OUT };

/* Start values: the built-in defaults (messages/src/scenario/controller.rs) with the output limits clipped to
 * the plant's actuator limits; the controller node sets every one of them from the scenario
 * ([controller.fmu_mapping.parameters]). */
static const double DEFAULT_PID[N_LOOPS][N_PID] = {
    {3.0, 1.0, 0.1, 10.0, 0.5, 0.5, 0.0},
    {1.0, 0.05, 0.15, 10.0, 0.5, 0.5, 0.0},
    {9.5, 0.465, 0.8, 10.0, 1.0, 2.0, 0.0},
    {1.0, 15.0, 0.0, 10.0, 4.0, 0.15, 0.0},
};
static const double DEFAULT_LEVER_ARM = 28.62;
static const double DEFAULT_GUARD = 0.2617993877991494; /* 15° */
static const double DEFAULT_GUARD_BRAKING = 2.0;         /* T_b [s] */
static const double DEFAULT_YAW_CORNER = 0.3;          /* x loop yaw decoupling f_c [Hz] */
static const double DEFAULT_COG_REF_CORNER = 0.5;      /* COG-shift reference smoothing f_s [Hz] */

typedef struct {
    double kp, ti, td, n, limit, rate_limit, tracking_param;
    double tt, h;
    double integral, derivative, e_prev, v_prev;
    int started;
} Pid;

typedef struct {
    double tau, lever_arm, low;
    int has_low;
} Yaw;

typedef struct { /* filters::CriticallyDamped */
    double tau, a, b;
    int started;
} Smooth;

/* The controller's state and variables (no FMI types: hmc_pid.c and fmi3/hmc_pid.c wrap it). */
typedef struct {
    double par[N_LOOPS][N_PID];
    double lever_arm, guard, guard_braking, yaw_corner, cog_ref_corner;
    int cog_input, hook_frame;
    double in[N_IN], out[N_OUT];
    Pid pid[N_LOOPS];
    Yaw yaw;
    Smooth cog_smooth;
    int running; /* a doStep has configured the loops (first step done) */
    double time;
} Hmc;

static double clampd(double x, double lo, double hi) { /* Rust f64::clamp */
    if (x < lo) x = lo;
    if (x > hi) x = hi;
    return x;
}

static void pid_configure(Pid *p, const double *par, double h) { /* Pid::new */
    p->kp = par[0]; p->ti = par[1]; p->td = par[2]; p->n = par[3];
    p->limit = par[4]; p->rate_limit = par[5]; p->tracking_param = par[6];
    double tt;
    if (p->tracking_param > 0.0) tt = p->tracking_param;
    else if (p->td > 0.0 && p->ti > 0.0) tt = sqrt(p->ti * p->td);
    else if (p->ti > 0.0) tt = p->ti;
    else tt = 1.0;
    p->tt = fmax(tt, h);
    p->h = h;
    p->integral = 0.0; p->derivative = 0.0; p->e_prev = 0.0; p->v_prev = 0.0; p->started = 0;
}

static void pid_initialise(Pid *p, double e, double u_now) { /* Pid::initialise */
    double u = clampd(u_now, -p->limit, p->limit);
    p->integral = p->ti > 0.0 ? u - p->kp * e : 0.0;
    p->derivative = 0.0;
    p->e_prev = e;
    p->v_prev = u;
    p->started = 1;
}

static double pid_update(Pid *p, double e, double dt, double lo, double hi) { /* Pid::update_bounded */
    dt = (isfinite(dt) && dt > 0.0) ? dt : p->h;
    if (!p->started) { p->e_prev = e; p->started = 1; }
    double pp = p->kp * e;
    double d = 0.0;
    if (p->td > 0.0) {
        double tau = p->td / p->n;
        d = tau / (tau + dt) * p->derivative + p->kp * p->td / (tau + dt) * (e - p->e_prev);
    }
    double i = p->integral;
    double u = pp + i + d;
    double v = clampd(u, -p->limit, p->limit);
    double step = p->rate_limit * dt;
    v = clampd(v, p->v_prev - step, p->v_prev + step);
    double lo2 = fmax(lo, -p->limit), hi2 = fmin(hi, p->limit);
    if (lo2 <= hi2) v = clampd(v, lo2, hi2);
    if (p->ti > 0.0) p->integral += p->kp * dt / p->ti * e + dt / p->tt * (v - u);
    p->derivative = d;
    p->e_prev = e;
    p->v_prev = v;
    return v;
}

static double yaw_update(Yaw *y, double yaw, double dt) { /* YawDecoupling::update */
    if (y->tau <= 0.0) return 0.0;
    double u = sin(yaw);
    double low = y->has_low ? y->low + dt / (y->tau + dt) * (u - y->low) : u;
    y->low = low;
    y->has_low = 1;
    return y->lever_arm * (u - low);
}

static double smooth_update(Smooth *f, double u, double dt) { /* CriticallyDamped::update */
    if (f->tau <= 0.0) return u;
    if (!f->started) {
        f->a = u;
        f->b = u;
        f->started = 1;
    } else {
        double k = dt / (f->tau + dt);
        f->a = f->a + k * (u - f->a);
        f->b = f->b + k * (f->a - f->b);
    }
    return f->b;
}

static void set_defaults(Hmc *c) {
    memcpy(c->par, DEFAULT_PID, sizeof c->par);
    c->lever_arm = DEFAULT_LEVER_ARM;
    c->guard = DEFAULT_GUARD;
    c->guard_braking = DEFAULT_GUARD_BRAKING;
    c->yaw_corner = DEFAULT_YAW_CORNER;
    c->cog_ref_corner = DEFAULT_COG_REF_CORNER;
    c->cog_input = 0;
    c->hook_frame = 1;
    memset(c->in, 0, sizeof c->in);
    memset(c->out, 0, sizeof c->out);
    c->running = 0;
    c->time = 0.0;
}

/* One update of HmcController::update for the inputs, after dt. */
static void hmc_step(Hmc *c, double dt) {
    const double *m = c->in;
    if (!c->running) {
        for (int l = 0; l < N_LOOPS; l++) pid_configure(&c->pid[l], c->par[l], dt);
        c->yaw.tau = c->yaw_corner > 0.0 ? 1.0 / (2.0 * M_PI * c->yaw_corner) : 0.0;
        c->yaw.lever_arm = c->lever_arm;
        c->yaw.has_low = 0;
        c->yaw.low = 0.0;
        c->cog_smooth.tau = c->cog_ref_corner > 0.0 ? 1.0 / (2.0 * M_PI * c->cog_ref_corner) : 0.0;
        c->cog_smooth.started = 0;
        c->cog_smooth.a = 0.0;
        c->cog_smooth.b = 0.0;
    }
    double e[3] = {m[IN_TARGET_X] - m[IN_ROOT_X], m[IN_TARGET_Y] - m[IN_ROOT_Y], m[IN_TARGET_Z] - m[IN_ROOT_Z]};
    double exy[2];
    if (c->hook_frame) {
        double s = sin(m[IN_BLADE_YAW]), co = cos(m[IN_BLADE_YAW]);
        exy[0] = co * e[0] + s * e[1];
        exy[1] = -s * e[0] + co * e[1];
    } else {
        exy[0] = e[0];
        exy[1] = e[1];
    }
    double e2 = c->cog_input == 0 ? -m[IN_GYRO_ANGLE] : e[2] / c->lever_arm;
    double ephi = -e[2] / c->lever_arm;
    exy[0] += yaw_update(&c->yaw, m[IN_BLADE_YAW], dt);
    if (!c->running) {
        pid_initialise(&c->pid[0], exy[0], m[IN_XY_STROKE_X]);
        pid_initialise(&c->pid[1], exy[1], m[IN_XY_STROKE_Y]);
        pid_initialise(&c->pid[2], ephi, m[IN_GYRO_RATE]);
        pid_initialise(&c->pid[3], e2, m[IN_COG_STROKE]);
        c->running = 1;
    }
    double inf = INFINITY;
    c->out[OUT_XY_X] = pid_update(&c->pid[0], exy[0], dt, -inf, inf);
    c->out[OUT_XY_Y] = pid_update(&c->pid[1], exy[1], dt, -inf, inf);
    /* The angle guard (control/src/angle_guard.rs): braking over T_b, or the hard guard. */
    double lo = -inf, hi = inf;
    if (c->guard_braking > 0.0) {
        double to_neg = c->guard + m[IN_GYRO_ANGLE], to_pos = c->guard - m[IN_GYRO_ANGLE];
        lo = -(to_neg > 0.0 ? to_neg : 0.0) / c->guard_braking;
        hi = (to_pos > 0.0 ? to_pos : 0.0) / c->guard_braking;
    } else if (m[IN_GYRO_ANGLE] >= c->guard) hi = 0.0;
    else if (m[IN_GYRO_ANGLE] <= -c->guard) lo = 0.0;
    c->out[OUT_GYRO_RATE] = pid_update(&c->pid[2], ephi, dt, lo, hi);
    c->out[OUT_COG_SHIFT] = smooth_update(&c->cog_smooth, pid_update(&c->pid[3], e2, dt, -inf, inf), dt);
}

/* The Float64/Real variable of value reference vr (parameters, inputs, outputs), or NULL. */
static double *real_ref(Hmc *c, unsigned vr) {
    if (vr < N_LOOPS * N_PID) return &c->par[vr / N_PID][vr % N_PID];
    if (vr == VR_ROOT_LEVER_ARM) return &c->lever_arm;
    if (vr == VR_GYRO_ANGLE_GUARD) return &c->guard;
    if (vr == VR_GUARD_BRAKING) return &c->guard_braking;
    if (vr == VR_X_YAW_CORNER) return &c->yaw_corner;
    if (vr == VR_COG_REF_CORNER) return &c->cog_ref_corner;
    if (vr >= VR_IN0 && vr < VR_IN0 + N_IN) return &c->in[vr - VR_IN0];
    if (vr >= VR_OUT0 && vr < VR_OUT0 + N_OUT) return &c->out[vr - VR_OUT0];
    return NULL;
}

static int is_output(unsigned vr) { return vr >= VR_OUT0 && vr < VR_OUT0 + N_OUT; }

/* At the end of the initialisation: NULL when the parameters are valid, else what is wrong. Arms the bumpless
 * start of the next step. */
static const char *hmc_initialise(Hmc *c) {
    for (int l = 0; l < N_LOOPS; l++) {
        const double *p = c->par[l];
        if (!(p[1] >= 0.0 && p[2] >= 0.0 && p[3] >= 1.0 && p[4] >= 0.0 && p[5] >= 0.0 && p[6] >= 0.0))
            return "hmc_pid: a PID parameter is out of range (ti, td, limits >= 0, derivative_filter >= 1)";
    }
    if (!(c->lever_arm > 0.0)) return "hmc_pid: root_lever_arm must be > 0";
    if (!(c->cog_ref_corner >= 0.0)) return "hmc_pid: cog_shift_reference_corner must be >= 0";
    c->running = 0;
    return NULL;
}

#endif
