/* adcc_tune.c: the drive's own pulse experiment (see adcc_tune.h): a port of the first pulse
 * pair of adcc.procedures.identification.identify_joints and its fit _fit_acceleration;
 * checked against it by tests/test_export.py. */
#include "adcc_tune.h"

#ifdef ADCC_FLOAT
#define ADCC_HALF 0.5f
#define ADCC_TWO 2.0f
#define ADCC_ZERO 0.0f
#else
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
