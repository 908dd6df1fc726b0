/* adcc_sil.c: the entry points adcc's simulator calls (controller type `exported`: software
 * in the loop). A drive does not need this file. Every argument is a pointer, the inputs and
 * outputs are double whatever adcc_real is:
 *   in  = [q, qdot, q_d, qdot_d, tau_m, dt, stale]
 *   out = [tau, u, z, rho, epsilon, disturbance, status]                                   */
#include "adcc_params.h"
#include "adcc_servo.h"

/* [sizeof params, sizeof state, joints, sizeof adcc_real, sizeof adcc_tune_state] */
int adcc_sil_sizes(long *out)
{
    out[4] = (long)sizeof(adcc_tune_state);
    out[0] = (long)sizeof(adcc_servo_params);
    out[1] = (long)sizeof(adcc_servo_state);
    out[2] = (long)ADCC_N_JOINTS;
    out[3] = (long)sizeof(adcc_real);
    return 0;
}

/* Joint `joint`'s baked parameters (adcc_params.c) copied to dst. */
int adcc_sil_params(int joint, adcc_servo_params *dst)
{
    if (joint < 0 || joint >= ADCC_N_JOINTS)
        return 1;
    *dst = adcc_joint_params[joint];
    return 0;
}

int adcc_sil_init(const adcc_servo_params *p, adcc_servo_state *s)
{
    return adcc_servo_init(p, s);
}

static void unpack(const double *in, adcc_servo_input *x)
{
    x->q = (adcc_real)in[0];
    x->qdot = (adcc_real)in[1];
    x->q_d = (adcc_real)in[2];
    x->qdot_d = (adcc_real)in[3];
    x->tau_m = (adcc_real)in[4];
    x->dt = (adcc_real)in[5];
    x->stale = in[6] != 0.0;
}

static void pack(const adcc_servo_output *o, int status, double *out)
{
    out[0] = (double)o->tau;
    out[1] = (double)o->u;
    out[2] = (double)o->z;
    out[3] = (double)o->rho;
    out[4] = (double)o->epsilon;
    out[5] = (double)o->disturbance;
    out[6] = (double)status;
}

int adcc_sil_step(const adcc_servo_params *p, adcc_servo_state *s, const double *in, double *out)
{
    adcc_servo_input x;
    adcc_servo_output o;
    int status;
    unpack(in, &x);
    status = adcc_servo_step(p, s, &x, &o);
    pack(&o, status, out);
    return status;
}

int adcc_sil_output(const adcc_servo_params *p, adcc_servo_state *s, const double *in,
                    double *out)
{
    adcc_servo_input x;
    adcc_servo_output o;
    int status;
    unpack(in, &x);
    status = adcc_servo_torque(p, s, &x, &o);
    pack(&o, status, out);
    return status;
}

/* Joint `joint`'s pulse experiment (adcc_tune.h) on recorded samples: q_plus, q_minus are its
 * positions after 1 ... steps periods of +A and -A from rest at q_start.
 * out = [m, tau_g, first torque of +A, first torque of -A, steps]; returns adcc_tune_result's. */
int adcc_sil_tune(int joint, const double *q_plus, const double *q_minus, double q_start,
                  double *out)
{
    const adcc_tune_params *p = &adcc_joint_tune[joint];
    adcc_tune_state s;
    adcc_real tau, m = 0, tg = 0;
    long k;
    int status;
    adcc_tune_init(p, &s, (adcc_real)q_start);
    adcc_tune_sample(p, &s, (adcc_real)q_start, &tau);
    out[2] = (double)tau;
    for (k = 0; k < p->steps; k++)
        adcc_tune_sample(p, &s, (adcc_real)q_plus[k], &tau);
    adcc_tune_resume(&s);
    adcc_tune_sample(p, &s, (adcc_real)q_start, &tau);
    out[3] = (double)tau;
    for (k = 0; k < p->steps; k++)
        adcc_tune_sample(p, &s, (adcc_real)q_minus[k], &tau);
    status = adcc_tune_result(p, &s, &m, &tg);
    out[0] = (double)m;
    out[1] = (double)tg;
    out[4] = (double)p->steps;
    return status;
}

/* Joint `joint`'s gain design (adcc_tune_design) from a measured inertia and holding torque,
 * with its ratings and encoder of adcc_joint_design; the parameters into dst. */
int adcc_sil_design(int joint, double inertia, double holding_torque, adcc_servo_params *dst)
{
    return adcc_tune_design(&adcc_joint_tune[joint], &adcc_joint_design[joint],
                            (adcc_real)inertia, (adcc_real)holding_torque, dst);
}

/* The pulse experiment one sample at a time, against a plant the caller steps (the simulator):
 * state is an adcc_tune_state (adcc_sil_sizes' out[4] bytes). Returns the phase; *tau is the
 * torque for the coming period. */
int adcc_sil_tune_begin(int joint, adcc_tune_state *s, double q_start)
{
    adcc_tune_init(&adcc_joint_tune[joint], s, (adcc_real)q_start);
    return s->phase;
}

int adcc_sil_tune_sample(int joint, adcc_tune_state *s, double q, double *tau)
{
    adcc_real t;
    int phase = adcc_tune_sample(&adcc_joint_tune[joint], s, (adcc_real)q, &t);
    *tau = (double)t;
    return phase;
}

int adcc_sil_tune_resume(adcc_tune_state *s)
{
    adcc_tune_resume(s);
    return s->phase;
}

/* out = [m, tau_g]; returns adcc_tune_result's status. */
int adcc_sil_tune_result(int joint, const adcc_tune_state *s, double *out)
{
    adcc_real m = 0, tg = 0;
    int status = adcc_tune_result(&adcc_joint_tune[joint], s, &m, &tg);
    out[0] = (double)m;
    out[1] = (double)tg;
    return status;
}
