/* demo.c: each exported joint servo holds its joint on a rigid load of its own rough inertia
 * (m_bar qddot = tau - tau_hold, tau_hold the torque the drive measured at t0) while its
 * reference moves by 0.01 rad, then one sample with a NaN encoder reading. Prints, per joint,
 * the final error and the statuses seen. */
#include <stdio.h>

#include "adcc_params.h"
#include "adcc_servo.h"

int main(void)
{
    int i, k;
    for (i = 0; i < ADCC_N_JOINTS; i++) {
        const adcc_servo_params *p = &adcc_joint_params[i];
        adcc_servo_state s;
        adcc_servo_input in = {0};
        adcc_servo_output out;
        adcc_real q = 0, v = 0, tau = 0, hold;
        int status = 0, seen = 0;
        adcc_servo_init(p, &s);
        adcc_servo_torque(p, &s, &in, &out);
        hold = out.tau; /* the bumpless start: the drive holds this torque at t0 */
        tau = hold;
        for (k = 0; k < 4000; k++) {
            in.q = q;
            in.qdot = v;
            in.q_d = k < 1000 ? (adcc_real)0 : (adcc_real)0.01;
            in.qdot_d = 0;
            in.tau_m = tau;
            in.dt = (adcc_real)ADCC_CONTROL_PERIOD;
            status = adcc_servo_step(p, &s, &in, &out);
            seen |= status;
            tau = out.tau;
            v += (adcc_real)ADCC_CONTROL_PERIOD * (tau - hold) / adcc_rough_inertia[i];
            q += (adcc_real)ADCC_CONTROL_PERIOD * v;
        }
        in.q = (adcc_real)0.0 / (adcc_real)0.0;
        status = adcc_servo_step(p, &s, &in, &out);
        printf("joint %d (%s): error %.3g rad after 4 s, statuses seen %d, NaN input: status %d,"
               " tau %.6g N*m\n", i + 1, adcc_joint_names[i], (double)(q - (adcc_real)0.01),
               seen, status, (double)out.tau);
    }
    return 0;
}
