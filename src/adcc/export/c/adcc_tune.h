/* adcc_tune.h: a joint drive measures the inertia it moves and the load it holds, on its own
 * (the first pulse pair of adcc.procedures.identification; docs/derivation.md section 8, (T1)).
 *
 * With every other joint held by its brake, the drive applies +A for `steps` samples from rest
 * at q_start, is brought back to rest at q_start (its brake, or its position loop), applies -A
 * the same way, and fits q(t) = q_start + a t^2 / 2 to its own encoder samples of each pulse:
 *   m = 2 A / (a+ - a-),  tau_g = -m (a+ + a-) / 2.
 * adcc's design then rounds m up to two significant figures (m_bar) and makes the gains from
 * m_bar, the rated torque and the period (adcc.controllers.gains.default_gains). C99, no
 * dynamic memory, no global state, no libm. */
#ifndef ADCC_TUNE_H
#define ADCC_TUNE_H

#include "adcc_servo.h"

#define ADCC_TUNE_PLUS 0  /* applying +A; the next call gives the next sample */
#define ADCC_TUNE_REST 1  /* +A done: bring the joint to rest at q_start, then adcc_tune_resume */
#define ADCC_TUNE_MINUS 2 /* applying -A */
#define ADCC_TUNE_DONE 3  /* both pulses sampled: adcc_tune_result */

typedef struct {
    adcc_real amplitude; /* A [N*m] (adcc: 5 % of the rated torque) */
    adcc_real period;    /* T [s], the drive's sample time */
    long steps;          /* samples per pulse (adcc: 20 ms of them, at least 4) */
} adcc_tune_params;

typedef struct {
    int phase;
    long k;              /* samples of the current pulse so far */
    adcc_real q_start;   /* [rad] */
    adcc_real sxq[2];    /* sum of x_k (q_k - q_start) of each pulse, x_k = (k T)^2 / 2 */
    adcc_real sxx;       /* sum of x_k^2 */
} adcc_tune_state;

/* What the gain design needs of the drive besides its measurement (its ratings and encoder). */
typedef struct {
    adcc_real rated_torque;      /* tau_r [N*m] */
    adcc_real torque_limit;      /* tau_max [N*m] */
    adcc_real torque_step_limit; /* the rate limit times T [N*m]; INFINITY: none */
    adcc_real noise_std;         /* sigma_q of the encoder [rad] */
    adcc_real resolution;        /* its quantization step [rad] */
    adcc_real differenced;       /* 1: q_dot from differenced positions; 0: the drive's own */
    adcc_real velocity_cutoff;   /* low-pass of a differenced q_dot [Hz]; 0: none */
} adcc_design_inputs;

/* Start the experiment at rest at q_start [rad]. */
void adcc_tune_init(const adcc_tune_params *p, adcc_tune_state *s, adcc_real q_start);

/* One sample: q [rad] is the joint's position now (the first call: at rest at q_start);
 * *tau is the torque for the coming period. Returns the phase after the sample. */
int adcc_tune_sample(const adcc_tune_params *p, adcc_tune_state *s, adcc_real q, adcc_real *tau);

/* After ADCC_TUNE_REST, with the joint at rest again at q_start: go on with -A. */
void adcc_tune_resume(adcc_tune_state *s);

/* m [kg*m^2] and tau_g [N*m] once ADCC_TUNE_DONE; returns 0, or 1 if not done or the pulses
 * gave no usable response (a+ - a- not positive). */
int adcc_tune_result(const adcc_tune_params *p, const adcc_tune_state *s, adcc_real *inertia,
                     adcc_real *static_torque);

/* The servo's parameters from the measured inertia m [kg*m^2] and the torque the drive holds
 * when its brake releases [N*m]: adcc's default design of adaptive_decentralized with the
 * sampled-loop law (m_bar = m rounded up to two figures; adcc.controllers.gains.default_gains,
 * noise_dead_zone, bumpless_start). libm: sqrt, exp. Returns 0, or 1 for a bad input. */
int adcc_tune_design(const adcc_tune_params *p, const adcc_design_inputs *d, adcc_real inertia,
                     adcc_real holding_torque, adcc_servo_params *out);

#endif /* ADCC_TUNE_H */
