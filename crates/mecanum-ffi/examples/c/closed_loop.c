/*
 * closed_loop.c: a controller of mecanum against the simulator's plant,
 * both through the C ABI (mecanum.h), in the loop a robot runs:
 *
 *   every sample period Ts:  measure -> mecanum_controller_step -> torques
 *   every plant step dt:     mecanum_plant_step with the torques held
 *
 * A controller that computes in f32 (precision = "f32" in the scenario, as
 * in scenario-a-1khz-f32.toml) is stepped in floats, as a Cortex-M4F's
 * firmware steps it: mecanum_controller_step_f32, the measurements cast to
 * float, the torques widened for the plant.
 *
 * Usage: closed_loop SCENARIO.toml CONTROLLER [TRACE.csv]
 *
 * It prints the RMS tracking error after 10 s and writes one CSV row per
 * controller sample (time, true pose, wheel torques, command, disturbance
 * estimate) with 17 significant digits, which round-trip every double:
 * tests/c_examples.rs compares them with `mecanum run` of the same
 * scenario, bit for bit.
 *
 * Build (from the repository root, after cargo build --release -p mecanum-ffi):
 *   gcc -std=c11 -O2 -Wall -Wextra -Icrates/mecanum-ffi/include \
 *       crates/mecanum-ffi/examples/c/closed_loop.c \
 *       target/release/libmecanum_ffi.a -lpthread -ldl -lm -o closed_loop
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "mecanum.h"

static int fail(const char *what, MecanumStatus status, const char *message) {
    fprintf(stderr, "closed_loop: %s failed (status %d): %s\n", what, (int)status, message);
    return 1;
}

int main(int argc, char **argv) {
    if (argc < 3 || argc > 4) {
        fprintf(stderr, "usage: %s SCENARIO.toml CONTROLLER [TRACE.csv]\n", argv[0]);
        return 2;
    }
    char message[512] = "";
    MecanumScenario *scenario = NULL;
    MecanumStatus status = mecanum_scenario_load(argv[1], NULL, &scenario, message, sizeof message);
    if (status != MECANUM_STATUS_OK) return fail("mecanum_scenario_load", status, message);

    MecanumController *controller = NULL;
    status = mecanum_controller_from_scenario(scenario, argv[2], &controller, message, sizeof message);
    if (status != MECANUM_STATUS_OK) return fail("mecanum_controller_from_scenario", status, message);
    MecanumPlant *plant = NULL;
    status = mecanum_plant_from_scenario(scenario, &plant);
    mecanum_scenario_destroy(scenario); /* the controller and plant keep what they need */
    if (status != MECANUM_STATUS_OK) return fail("mecanum_plant_from_scenario", status, "");

    FILE *trace = NULL;
    if (argc == 4 && !(trace = fopen(argv[3], "w"))) {
        perror(argv[3]);
        return 1;
    }
    if (trace) fprintf(trace, "t,x,y,theta,tau1,tau2,tau3,tau4,taubar1,taubar2,taubar3,dhat1,dhat2,dhat3\n");

    const double period = mecanum_controller_period(controller); /* Ts */
    const double dt = mecanum_plant_dt(plant);
    const long substeps = lround(period / dt); /* plant steps per sample */
    const uint64_t steps = mecanum_plant_steps(plant);
    const int in_floats = mecanum_controller_precision(controller) == MECANUM_PRECISION_F32;
    double torque[4] = {0.0, 0.0, 0.0, 0.0};
    double squared_error = 0.0;
    long scored = 0;

    for (uint64_t k = 0;; ++k) {
        const double t = mecanum_plant_time(plant);
        if (k % (uint64_t)substeps == 0) {
            double pose[3], velocity[3];
            mecanum_plant_measure(plant, pose, velocity); /* a robot reads its sensors here */
            /* NULL applied torque: the drives delivered what the last step asked for.
             * NULL reference: the scenario's lemniscate. */
            if (in_floats) {
                float pose_f[3], velocity_f[3], torque_f[4];
                for (int i = 0; i < 3; ++i) {
                    pose_f[i] = (float)pose[i];
                    velocity_f[i] = (float)velocity[i];
                }
                status = mecanum_controller_step_f32(controller, t, period, pose_f, velocity_f, NULL, NULL,
                                                     torque_f);
                if (status == MECANUM_STATUS_OK)
                    for (int w = 0; w < 4; ++w) torque[w] = torque_f[w];
            } else {
                status = mecanum_controller_step(controller, t, period, pose, velocity, NULL, NULL, torque);
            }
            if (status != MECANUM_STATUS_OK) {
                mecanum_controller_last_error(controller, message, sizeof message);
                return fail("mecanum_controller_step", status, message);
            }
            MecanumOutput out;
            mecanum_controller_output(controller, &out);
            if (t >= 10.0) {
                squared_error += out.error[0] * out.error[0] + out.error[1] * out.error[1];
                ++scored;
            }
            if (trace) {
                fprintf(trace, "%.17g,%.17g,%.17g,%.17g", t, pose[0], pose[1], pose[2]);
                for (int w = 0; w < 4; ++w) fprintf(trace, ",%.17g", torque[w]);
                for (int i = 0; i < 3; ++i) fprintf(trace, ",%.17g", out.command[i]);
                for (int i = 0; i < 3; ++i) fprintf(trace, ",%.17g", out.disturbance_estimate[i]);
                fputc('\n', trace);
            }
        }
        if (k == steps) break;
        status = mecanum_plant_step(plant, torque); /* the drives apply it until the next sample */
        if (status != MECANUM_STATUS_OK) return fail("mecanum_plant_step", status, "the plant diverged");
    }
    printf("%s (%s): %llu plant steps of %g s, controller every %g s; RMS position error after 10 s: %.3e m\n",
           argv[2], in_floats ? "float" : "double", (unsigned long long)steps, dt, period,
           sqrt(squared_error / (scored > 0 ? scored : 1)));
    if (trace) fclose(trace);
    mecanum_plant_destroy(plant);
    mecanum_controller_destroy(controller);
    return 0;
}
