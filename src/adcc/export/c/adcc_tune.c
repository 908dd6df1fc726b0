/* adcc_tune.c: the drive's own pulse experiment (see adcc_tune.h): a port of the first pulse
 * pair of adcc.procedures.identification.identify_joints and its fit _fit_acceleration;
 * checked against it by tests/test_export.py. */
#include <math.h>

#include "adcc_tune.h"

#ifdef ADCC_FLOAT
#define ADCC_SQRT sqrtf
#define ADCC_EXPF expf
#define ADCC_HALF 0.5f
#define ADCC_TWO 2.0f
#define ADCC_ZERO 0.0f
#else
#define ADCC_SQRT sqrt
#define ADCC_EXPF exp
#define ADCC_HALF 0.5
#define ADCC_TWO 2.0
#define ADCC_ZERO 0.0
#endif

void adcc_tune_init(const adcc_tune_params *p, adcc_tune_state *s, adcc_real q_start)
{
    (void)p;
    s->phase = ADCC_TUNE_PLUS;
    s->k = 0;
    s->q_start = q_start;
    s->sxq[0] = s->sxq[1] = s->sxx = ADCC_ZERO;
}

int adcc_tune_sample(const adcc_tune_params *p, adcc_tune_state *s, adcc_real q, adcc_real *tau)
{
    int pulse = s->phase == ADCC_TUNE_MINUS ? 1 : 0;
    if (s->phase == ADCC_TUNE_REST || s->phase == ADCC_TUNE_DONE) {
        *tau = ADCC_ZERO;
        return s->phase;
    }
    if (s->k > 0) { /* the sample after k periods under the pulse */
        adcc_real t = (adcc_real)s->k * p->period;
        adcc_real x = ADCC_HALF * t * t;
        s->sxq[pulse] += x * (q - s->q_start);
        if (pulse == 0)
            s->sxx += x * x;
    }
    if (s->k == p->steps) {
        s->phase = pulse == 0 ? ADCC_TUNE_REST : ADCC_TUNE_DONE;
        *tau = ADCC_ZERO;
        return s->phase;
    }
    s->k += 1;
    *tau = pulse == 0 ? p->amplitude : -p->amplitude;
    return s->phase;
}

void adcc_tune_resume(adcc_tune_state *s)
{
    if (s->phase == ADCC_TUNE_REST) {
        s->phase = ADCC_TUNE_MINUS;
        s->k = 0;
    }
}

int adcc_tune_result(const adcc_tune_params *p, const adcc_tune_state *s, adcc_real *inertia,
                     adcc_real *static_torque)
{
    adcc_real a_plus, a_minus, gap, m;
    if (s->phase != ADCC_TUNE_DONE || !(s->sxx > ADCC_ZERO))
        return 1;
    a_plus = s->sxq[0] / s->sxx;
    a_minus = s->sxq[1] / s->sxx;
    gap = a_plus - a_minus;
    if (!(gap > ADCC_ZERO) || gap - gap != ADCC_ZERO)
        return 1;
    /* (T1) */
    m = ADCC_TWO * p->amplitude / gap;
    *inertia = m;
    *static_torque = -(ADCC_TWO * p->amplitude / gap) * ADCC_HALF * (a_plus + a_minus);
    return 0;
}

/* ceil and round-half-even of 0 <= y < 2^52 without libm */
static double ceil_pos(double y)
{
    double t = (double)(long long)y;
    return t < y ? t + 1.0 : t;
}

static double rint_pos(double y)
{
    volatile double big = 4503599627370496.0; /* 2^52: y + 2^52 rounds y to an integer */
    volatile double t = y + big;
    return t - big;
}

/* adcc.controllers.gains.round_up_inertia(m, significant=2): up to two figures, >= 1e-3,
 * then numpy's round(., 12) */
static double round_up_2(double m)
{
    double d = m > 1.0e-3 ? m : 1.0e-3;
    double p = 1.0, scale;
    int e = 0, k;
    /* e = floor(log10(d)) */
    if (d >= 1.0) {
        while (p * 10.0 <= d) {
            p *= 10.0;
            e += 1;
        }
    } else {
        for (k = 1; k < 300; k++) {
            double q = 1.0;
            int j;
            for (j = 0; j < k; j++)
                q *= 10.0;
            if (d >= 1.0 / q) {
                e = -k;
                break;
            }
        }
    }
    /* scale = 10^(e - 1) */
    if (e - 1 >= 0) {
        scale = 1.0;
        for (k = 0; k < e - 1; k++)
            scale *= 10.0;
    } else {
        double q = 1.0;
        for (k = 0; k < 1 - e; k++)
            q *= 10.0;
        scale = 1.0 / q;
    }
    return rint_pos(ceil_pos(d / scale - 1e-9) * scale * 1.0e12) / 1.0e12;
}

int adcc_tune_design(const adcc_tune_params *p, const adcc_design_inputs *d, adcc_real inertia,
                     adcc_real holding_torque, adcc_servo_params *out)
{
    adcc_real T = p->period, tr = d->rated_torque, m, omega, gamma, k_max, sp, sv, dz;
    adcc_real tau = holding_torque, floor_, room, hold, bound;
    int j;
    if (!(inertia > ADCC_ZERO) || !(T > ADCC_ZERO) || !(tr > ADCC_ZERO))
        return 1;
    m = (adcc_real)round_up_2((double)inertia);
    /* default_gains, law "sampled" (GainRules' factors) */
    omega = (adcc_real)0.05 / T;
    gamma = (adcc_real)2.0 / omega;
    k_max = (adcc_real)0.05 * m / (gamma * T);
    out->kp = m * (omega * omega);
    out->kd = (adcc_real)2.0 * m * omega;
    out->gamma = gamma;
    for (j = 0; j < 3; j++) {
        out->gain_beta[j] = (adcc_real)200.0 * tr;
        out->gain_d[j] = (adcc_real)200.0 * tr;
        out->beta0[j] = ADCC_ZERO;
        out->d0[j] = ADCC_ZERO;
        out->upper_beta[j] = tr;
        out->upper_d[j] = tr;
    }
    out->epsilon_decay = (adcc_real)2.0;
    out->epsilon0 = (adcc_real)1.0e-3 * tr;
    out->sigma = (adcc_real)0.05;
    out->gain_limit = k_max;
    out->integral_rate = (adcc_real)0.2 * omega;
    out->integral_limit = tr / k_max;
    out->torque_limit = d->torque_limit;
    out->torque_step_limit = d->torque_step_limit;
    /* noise_dead_zone: Delta = 3 (sigma_p + gamma sigma_v), (S10) */
    sp = ADCC_SQRT(d->noise_std * d->noise_std + d->resolution * d->resolution / (adcc_real)12.0);
    sv = ADCC_ZERO;
    if (d->differenced != ADCC_ZERO) {
        adcc_real a = (adcc_real)1.0;
        if (d->velocity_cutoff > ADCC_ZERO)
            a = (adcc_real)1.0 - ADCC_EXPF(-2 * (adcc_real)3.141592653589793 * d->velocity_cutoff
                                           * T);
        sv = sp * ADCC_SQRT((adcc_real)2.0 * a * a / ((adcc_real)2.0 - a)) / T;
    }
    dz = (adcc_real)3.0 * (sp + gamma * sv);
    out->dead_zone = dz;
    /* bumpless_start: beta_hat_1(t0) and int(e1)(t0) so that the first torque is tau_hold */
    floor_ = ADCC_SQRT(out->epsilon0 * k_max);
    room = tr - (tau < ADCC_ZERO ? -tau : tau);
    room = room > ADCC_ZERO ? room : ADCC_ZERO;
    hold = (tau < ADCC_ZERO ? -tau : tau);
    {
        adcc_real headroom = k_max * dz, half = ADCC_HALF * room;
        hold = hold + (half < headroom ? half : headroom);
    }
    {
        adcc_real b = out->beta0[0];
        b = hold > b ? hold : b;
        b = floor_ > b ? floor_ : b;
        out->beta0[0] = b < tr ? b : tr;
    }
    out->integral0 = -tau / (k_max * out->integral_rate);
    bound = out->integral_limit / out->integral_rate;
    out->integral0 = out->integral0 < -bound ? -bound : (out->integral0 > bound ? bound : out->integral0);
    out->observer_inertia = ADCC_ZERO;
    out->observer_bandwidth = ADCC_ZERO;
    out->disturbance0 = ADCC_ZERO;
    out->dt_max = (adcc_real)3.0 * T;
    return 0;
}
