/* adcc_servo.c: one joint's servo (see adcc_servo.h). A port, operation for operation, of
 * adcc.controllers.adaptive_law.joint_step (and of the observer of adcc.controllers.dob):
 * the same expressions in the same order, so that in double it gives the simulator's torques
 * to round-off (bit for bit with -ffp-contract=off on this machine: tests/test_export.py). */
#include <math.h>

#include "adcc_servo.h"

#ifdef ADCC_FLOAT
#define ADCC_EXP expf
#define ADCC_ABS fabsf
#define ADCC_ZERO 0.0f
#define ADCC_ONE 1.0f
#else
#define ADCC_EXP exp
#define ADCC_ABS fabs
#define ADCC_ZERO 0.0
#define ADCC_ONE 1.0
#endif

/* Python's max(a, b) and min(a, b) on numbers: the first unless the second is larger
 * (smaller). */
static adcc_real max2(adcc_real a, adcc_real b) { return b > a ? b : a; }
static adcc_real min2(adcc_real a, adcc_real b) { return b < a ? b : a; }
static int finite(adcc_real x) { return x == x && x - x == ADCC_ZERO; }

/* The servo's part at the current state: adaptive_law.joint_output. Returns 1 if the drive
 * will not apply the law's torque (saturated), else 0. */
static int joint_output(const adcc_servo_params *p, const adcc_servo_state *s, adcc_real q,
                        adcc_real v, adcc_real q_d, adcc_real v_d, adcc_real tau_applied,
                        adcc_servo_output *out)
{
    adcc_real e1 = q - q_d;
    adcc_real e2 = v - v_d;
    /* z = e1 + gamma e2 + kappa_I int(e1)  (N6; the integral sliding variable) */
    adcc_real z = e1 + p->gamma * e2 + p->integral_rate * s->integral;
    /* rho_hat = beta_hat' w(xi_d) + d_hat' phi  (3.13) */
    adcc_real rho = ((s->beta_hat[0] + s->d_hat[0])
                     + (s->beta_hat[1] * ADCC_ABS(q_d) + s->d_hat[1] * ADCC_ABS(q)))
                    + (s->beta_hat[2] * ADCC_ABS(v_d) + s->d_hat[2] * ADCC_ABS(v));
    /* epsilon_eff = max(epsilon, rho^2 / k_max)  (the boundary-layer floor) */
    adcc_real eps = max2(s->epsilon, rho * rho / p->gain_limit);
    /* u = -rho^2 z / max(epsilon, rho |z|)  (3.13), sign corrected */
    adcc_real u = -rho * rho * z / max2(eps, rho * ADCC_ABS(z));
    /* tau = u - K_P e1 - K_D e2  (3.5) */
    adcc_real tau = u - p->kp * e1 - p->kd * e2;
    adcc_real limit = p->torque_limit;
    adcc_real held = min2(max2(tau, -limit), limit);
    int step = ADCC_ABS(held - tau_applied) > p->torque_step_limit;
    out->tau = held;
    out->u = u;
    out->z = z;
    out->rho = rho;
    out->epsilon = eps;
    return (ADCC_ABS(tau) > limit || step) ? 1 : 0;
}

/* Projection onto [0, upper]: adaptive_law.compute_projection. */
static adcc_real projection(adcc_real estimate, adcc_real rate, adcc_real upper)
{
    if ((estimate <= ADCC_ZERO && rate < ADCC_ZERO) || (estimate >= upper && rate > ADCC_ZERO))
        return ADCC_ZERO;
    return rate;
}

/* One period's state update: adaptive_law.joint_rates, then joint_step's explicit Euler
 * step, the clip to the bounds, the exact decay of epsilon and the clipped integral. */
static void joint_advance(const adcc_servo_params *p, adcc_servo_state *s, adcc_real q,
                          adcc_real v, adcc_real q_d, adcc_real v_d, adcc_real z,
                          adcc_real rho, int saturated, adcc_real dt)
{
    adcc_real rb[3] = {ADCC_ZERO, ADCC_ZERO, ADCC_ZERO};
    adcc_real rd[3] = {ADCC_ZERO, ADCC_ZERO, ADCC_ZERO};
    adcc_real ri = ADCC_ZERO;
    int j;
    if (!saturated) {
        /* |z|_Phi,Delta = max(|z| - rho / k_max - Delta, 0)  (S9)-(S10) */
        adcc_real az = max2(ADCC_ABS(z) - rho / p->gain_limit - p->dead_zone, ADCC_ZERO);
        adcc_real sigma = p->sigma;
        adcc_real w[3], phi[3];
        adcc_real a, e1;
        w[0] = ADCC_ONE; w[1] = ADCC_ABS(q_d); w[2] = ADCC_ABS(v_d);
        phi[0] = ADCC_ONE; phi[1] = ADCC_ABS(q); phi[2] = ADCC_ABS(v);
        if (az != ADCC_ZERO) {
            for (j = 0; j < 3; j++) {
                /* (3.15), (3.16) with leakage, projected */
                adcc_real b = p->gain_beta[j] * az * w[j]
                              - sigma * (s->beta_hat[j] - p->beta0[j]);
                adcc_real d = p->gain_d[j] * az * phi[j] - sigma * (s->d_hat[j] - p->d0[j]);
                rb[j] = projection(s->beta_hat[j], b, p->upper_beta[j]);
                rd[j] = projection(s->d_hat[j], d, p->upper_d[j]);
            }
        } else {
            /* inside the floored layer and the dead zone (the usual sample): the leakage alone,
             * 0 - x = -x (Gamma az w is a zero, whose sign no result depends on) */
            for (j = 0; j < 3; j++) {
                rb[j] = projection(s->beta_hat[j], -(sigma * (s->beta_hat[j] - p->beta0[j])),
                                   p->upper_beta[j]);
                rd[j] = projection(s->d_hat[j], -(sigma * (s->d_hat[j] - p->d0[j])),
                                   p->upper_d[j]);
            }
        }
        /* d/dt int(e1) with anti-windup */
        e1 = q - q_d;
        a = p->integral_rate * s->integral;
        ri = ((a >= p->integral_limit && e1 > 0) || (a <= -p->integral_limit && e1 < 0))
                 ? ADCC_ZERO : e1;
    }
    for (j = 0; j < 3; j++) {
        s->beta_hat[j] = min2(max2(s->beta_hat[j] + dt * rb[j], ADCC_ZERO), p->upper_beta[j]);
        s->d_hat[j] = min2(max2(s->d_hat[j] + dt * rd[j], ADCC_ZERO), p->upper_d[j]);
    }
    /* epsilon <- epsilon exp(-g dt)  (3.14), exactly; exp only when dt changes */
    if (dt != s->decay_dt) {
        s->decay = ADCC_EXP(-p->epsilon_decay * dt);
        s->decay_dt = dt;
    }
    s->epsilon = s->epsilon * s->decay;
    {
        adcc_real integral = s->integral + dt * ri;
        if (p->integral_rate > ADCC_ZERO) {
            adcc_real bound = p->integral_limit / p->integral_rate;
            integral = min2(max2(integral, -bound), bound);
        }
        s->integral = integral;
    }
}

/* The inputs of this sample, each bad one replaced by its last good value; *held set if any
 * was. */
static void accept_inputs(const adcc_servo_state *s, const adcc_servo_input *in, adcc_real x[5],
                          int *held)
{
    int k;
    x[0] = in->q; x[1] = in->qdot; x[2] = in->q_d; x[3] = in->qdot_d; x[4] = in->tau_m;
    *held = 0;
    if (in->stale) {
        x[0] = s->last[0];
        x[1] = s->last[1];
        *held = 1;
    }
    /* x - x is 0 for a finite x, NaN otherwise: one test for the usual sample */
    if (finite((x[0] - x[0]) + (x[1] - x[1]) + (x[2] - x[2]) + (x[3] - x[3]) + (x[4] - x[4])))
        return;
    for (k = 0; k < 5; k++) {
        if (!finite(x[k])) {
            x[k] = s->last[k];
            *held = 1;
        }
    }
}

/* The servo and its observer on accepted inputs; the state advanced if dt is given (> 0). */
static int servo(const adcc_servo_params *p, adcc_servo_state *s, const adcc_real x[5],
                 adcc_real dt, int advance, adcc_servo_output *out)
{
    adcc_real d_hat = ADCC_ZERO, rate = ADCC_ZERO, tau_applied = x[4];
    int saturated;
    if (p->observer_bandwidth > ADCC_ZERO) {
        /* d_hat = z_obs + L m_bar qdot;  z_obs' = -L z_obs - L (L m_bar qdot + tau_m)  (dob) */
        adcc_real gain = p->observer_bandwidth;
        adcc_real mbar = p->observer_inertia;
        d_hat = s->observer + gain * mbar * x[1];
        rate = -gain * s->observer - gain * (gain * mbar * x[1] + x[4]);
        tau_applied = x[4] + d_hat;
    }
    saturated = joint_output(p, s, x[0], x[1], x[2], x[3], tau_applied, out);
    if (advance)
        joint_advance(p, s, x[0], x[1], x[2], x[3], out->z, out->rho, saturated, dt);
    if (p->observer_bandwidth > ADCC_ZERO) {
        adcc_real limit = p->torque_limit;
        adcc_real total = out->tau - d_hat;
        if (ADCC_ABS(total) > limit)
            saturated = 1;
        out->tau = min2(max2(total, -limit), limit);
        if (advance)
            s->observer += dt * rate;
    }
    out->disturbance = d_hat;
    return saturated ? ADCC_SATURATED : ADCC_OK;
}

int adcc_servo_init(const adcc_servo_params *p, adcc_servo_state *s)
{
    int j;
    for (j = 0; j < 3; j++) {
        s->beta_hat[j] = p->beta0[j];
        s->d_hat[j] = p->d0[j];
    }
    s->epsilon = p->epsilon0;
    s->integral = p->integral0;
    s->observer = p->disturbance0; /* d_hat_obs(t0) with qdot = 0 */
    for (j = 0; j < 5; j++)
        s->last[j] = ADCC_ZERO;
    s->decay_dt = ADCC_ZERO; /* no sample time is 0: the first step computes exp */
    s->decay = ADCC_ONE;
    return 0;
}

int adcc_servo_step(const adcc_servo_params *p, adcc_servo_state *s,
                    const adcc_servo_input *in, adcc_servo_output *out)
{
    adcc_real x[5];
    int held, k, status;
    int dt_ok = finite(in->dt) && in->dt > ADCC_ZERO && in->dt <= p->dt_max;
    accept_inputs(s, in, x, &held);
    status = servo(p, s, x, in->dt, !held && dt_ok, out);
    if (held)
        status |= ADCC_HELD;
    else
        for (k = 0; k < 5; k++)
            s->last[k] = x[k];
    if (!dt_ok)
        status |= ADCC_BAD_DT;
    return status;
}

int adcc_servo_torque(const adcc_servo_params *p, const adcc_servo_state *s,
                      const adcc_servo_input *in, adcc_servo_output *out)
{
    adcc_real x[5];
    adcc_servo_state copy = *s;
    int held;
    accept_inputs(s, in, x, &held);
    return servo(p, &copy, x, ADCC_ZERO, 0, out) | (held ? ADCC_HELD : 0);
}
