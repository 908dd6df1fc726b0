/* adcc_servo.h: one joint's servo of the paper's adaptive decentralized compliant controller,
 * exported by `adcc export` (C99; no dynamic memory, no global state; libm: exp and fabs only).
 *
 * The law is the per-joint law of adcc.controllers.adaptive_law (eqs. (3.5), (3.13)-(3.16) in
 * corrected form, the sampled-loop remedies of docs/derivation.md section 6) and, where the
 * export is of dob_decentralized, its per-joint disturbance observer (adcc.controllers.dob).
 * It is a second copy of that law: adcc's test suite runs it in the simulator's loop and
 * checks every torque against the built-in law (tests/test_export.py).
 *
 * Precision: adcc_real is double, or float when compiled with -DADCC_FLOAT.
 * Compile with -ffp-contract=off (no fused multiply-add) for step-for-step agreement with the
 * simulator in double.
 */
#ifndef ADCC_SERVO_H
#define ADCC_SERVO_H

#ifdef ADCC_FLOAT
typedef float adcc_real;
#else
typedef double adcc_real;
#endif

/* Status bits returned by adcc_servo_step. */
#define ADCC_OK 0
/* The law asked for more than the drive's torque limit, or for a torque further than its rate
 * limit from the one applied: the estimates and the integral were not advanced (conditional
 * integration); tau is limited to +-torque_limit. */
#define ADCC_SATURATED 1
/* An input was not finite, or the encoder sample was stale: its last good value was used and
 * the servo's state was not advanced (a feed hold). */
#define ADCC_HELD 2
/* The sample time was not finite, not positive or longer than dt_max: the state was not
 * advanced. */
#define ADCC_BAD_DT 4

/* One joint's parameters (units: N, m, rad, s); the fields of adcc_law's JOINT layout first,
 * then the disturbance observer's and the input check's. Baked per joint into adcc_params.c
 * by the export (and written as params.json). */
typedef struct {
    adcc_real kp;                /* K_P [N*m/rad] */
    adcc_real kd;                /* K_D [N*m*s/rad] */
    adcc_real gamma;             /* gamma [s] of z = e1 + gamma e2 + kappa_I int(e1) */
    adcc_real gain_beta[3];      /* Gamma (beta_hat) */
    adcc_real gain_d[3];         /* Gamma_bar (d_hat) */
    adcc_real epsilon_decay;     /* g [1/s] of (3.14) */
    adcc_real epsilon0;          /* epsilon(t0) [N*m*rad] */
    adcc_real beta0[3];          /* beta_hat(t0) (the bumpless preset) */
    adcc_real d0[3];             /* d_hat(t0) */
    adcc_real sigma;             /* leakage [1/s] */
    adcc_real upper_beta[3];     /* projection bounds of beta_hat (may be INFINITY) */
    adcc_real upper_d[3];        /* projection bounds of d_hat */
    adcc_real gain_limit;        /* k_max [N*m/rad]: the boundary-layer floor */
    adcc_real integral_rate;     /* kappa_I [1/s] */
    adcc_real integral_limit;    /* anti-windup limit of |kappa_I int(e1)| [rad] */
    adcc_real torque_limit;      /* tau_max [N*m] */
    adcc_real integral0;         /* int(e1)(t0) [rad*s] (the bumpless preset) */
    adcc_real torque_step_limit; /* Delta tau_max [N*m] per period (rate limit) */
    adcc_real dead_zone;         /* Delta [rad]: the adaptation's dead zone */
    adcc_real observer_inertia;  /* m_bar [kg*m^2] of the disturbance observer */
    adcc_real observer_bandwidth;/* L [1/s]; 0: no observer */
    adcc_real disturbance0;      /* d_hat_obs(t0) [N*m] (the bumpless preset: -tau_hold) */
    adcc_real dt_max;            /* the longest sample time accepted [s] */
} adcc_servo_params;

/* One joint's state. */
typedef struct {
    adcc_real beta_hat[3];
    adcc_real d_hat[3];
    adcc_real epsilon;
    adcc_real integral;          /* int(e1) dt [rad*s] */
    adcc_real observer;          /* the observer's state z_obs [N*m] */
    adcc_real last[5];           /* last good q, qdot, q_d, qdot_d, tau_m */
    adcc_real decay_dt;          /* the sample time exp(-g dt) was last computed for [s] */
    adcc_real decay;             /* exp(-g decay_dt): computed again only when dt changes */
} adcc_servo_state;

/* One sample's inputs: the joint's own signals only. */
typedef struct {
    adcc_real q;       /* joint position [rad] */
    adcc_real qdot;    /* joint velocity [rad/s] */
    adcc_real q_d;     /* desired position [rad] */
    adcc_real qdot_d;  /* desired velocity [rad/s] */
    adcc_real tau_m;   /* torque the drive applied over the last period [N*m] */
    adcc_real dt;      /* time since the last step [s] */
    int stale;         /* nonzero: the encoder delivered no new sample (q, qdot are old) */
} adcc_servo_input;

/* One sample's outputs. */
typedef struct {
    adcc_real tau;     /* torque to apply for the coming period [N*m] */
    adcc_real u;       /* the sliding compensation of (3.13) [N*m] */
    adcc_real z;       /* the sliding variable [rad] */
    adcc_real rho;     /* rho_hat [N*m] */
    adcc_real epsilon; /* the boundary layer in use [N*m*rad] */
    adcc_real disturbance; /* the observer's estimate d_hat_obs [N*m] (0 without observer) */
} adcc_servo_output;

/* The state at t0 from the parameters (the bumpless preset). Returns 0. */
int adcc_servo_init(const adcc_servo_params *p, adcc_servo_state *s);

/* One control period: the torque for the coming period (out->tau), then the state advanced
 * by in->dt. Returns the status bits (ADCC_SATURATED | ADCC_HELD | ADCC_BAD_DT). */
int adcc_servo_step(const adcc_servo_params *p, adcc_servo_state *s,
                    const adcc_servo_input *in, adcc_servo_output *out);

/* The torque at the current state, the state unchanged (e.g. the torque at t0 with zero
 * errors: the bumpless start). Returns the status bits of that torque. */
int adcc_servo_torque(const adcc_servo_params *p, const adcc_servo_state *s,
                      const adcc_servo_input *in, adcc_servo_output *out);

#endif /* ADCC_SERVO_H */
