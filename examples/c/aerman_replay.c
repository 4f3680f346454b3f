/*
 * aerman_replay: run a recorded measurement sequence through the aerman C ABI.
 *
 *     aerman_replay SEQUENCE.txt > OUTPUT.txt
 *
 * SEQUENCE.txt is written by export_sequence.py (format in its docstring):
 * model, gains, options and one measurement + setpoint per step. For each
 * step one line is printed:
 *
 *     code status error_input error_kind w1 w2 w3 w4 w5 w6 thrust tx ty tz
 *
 * with the rotor speeds (rad/s), the demanded thrust (N) and body torque
 * (N m, from the diagnostics) as %.17g, which
 * reads back to the same double. The controller state is a static object:
 * no heap is used by the controller (this program's stdio aside).
 *
 * Compiled with -DAERMAN_F32 against include/aerman_f32.h and the library
 * of `cargo build --release -p aerman-ffi --features f32`, every real is a
 * float: the numbers read are rounded to float once, on input.
 */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef AERMAN_F32
#include "aerman_f32.h"
#else
#include "aerman.h"
#endif

_Static_assert(sizeof(AermanController) == AERMAN_CONTROLLER_SIZE,
               "AermanController size");
_Static_assert(_Alignof(AermanController) >= AERMAN_CONTROLLER_ALIGN,
               "AermanController alignment");

static AermanController controller; /* caller-owned state, no heap */

static FILE *in;
static const char *in_name;
static long token_no;

static void fail(const char *what)
{
    fprintf(stderr, "aerman_replay: %s: token %ld: %s\n", in_name, token_no, what);
    exit(2);
}

static void expect(const char *word)
{
    char buf[32];
    token_no++;
    if (fscanf(in, "%31s", buf) != 1 || strcmp(buf, word) != 0) {
        char msg[96];
        snprintf(msg, sizeof msg, "expected \"%s\"", word);
        fail(msg);
    }
}

static AermanReal num(void)
{
    double x;
    token_no++;
    if (fscanf(in, "%lf", &x) != 1)
        fail("expected a number");
    return (AermanReal)x;
}

static void nums(AermanReal *dst, size_t n)
{
    for (size_t i = 0; i < n; i++)
        dst[i] = num();
}

static uint32_t count(void)
{
    long v;
    token_no++;
    if (fscanf(in, "%ld", &v) != 1 || v < 0 || v > 100000000L)
        fail("expected a count");
    return (uint32_t)v;
}

static const char *code_name(AermanCode c)
{
    switch (c) {
    case AERMAN_CODE_OK: return "ok";
    case AERMAN_CODE_NULL_POINTER: return "null pointer";
    case AERMAN_CODE_MISALIGNED: return "misaligned";
    case AERMAN_CODE_NOT_INITIALISED: return "not initialised";
    case AERMAN_CODE_INVALID_MODEL: return "invalid model";
    case AERMAN_CODE_INVALID_GAINS: return "invalid gains";
    case AERMAN_CODE_INVALID_CONFIG: return "invalid config";
    case AERMAN_CODE_SAFE_COMMAND: return "safe command";
    default: return "unknown code";
    }
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: %s SEQUENCE.txt\n", argv[0]);
        return 2;
    }
    in_name = argv[1];
    in = fopen(in_name, "r");
    if (!in) {
        perror(in_name);
        return 2;
    }
    expect("aerman-sequence");
    if (count() != 2)
        fail("unsupported format version");

    AermanModelParams model;
    memset(&model, 0, sizeof model);
    expect("model");
    model.gravity = num();
    model.uav_mass = num();
    nums(model.uav_inertia, 9);
    model.rotor_arm_length = num();
    model.rotor_thrust_coeff = num();
    model.rotor_torque_coeff = num();
    model.rotor_min_speed = num();
    model.rotor_max_speed = num();
    model.rotor_time_constant = num();
    model.rotor_slew_rate = num(); /* 0 = no limit */
    nums(model.base_position, 3);
    nums(model.base_rotation, 9);
    model.n_links = count();
    if (model.n_links < 1 || model.n_links > AERMAN_MAX_LINKS)
        fail("n_links out of range");
    for (uint32_t j = 0; j < model.n_links; j++) {
        AermanLink *l = &model.links[j];
        expect("link");
        l->a = num();
        l->alpha = num();
        l->d = num();
        l->theta_offset = num();
        l->mass = num();
        nums(l->com, 3);
        nums(l->inertia, 9);
    }

    AermanGains gains;
    expect("gains");
    nums(gains.k, 72);

    AermanConfig config;
    if (aerman_config_default(&config) != AERMAN_CODE_OK)
        fail("aerman_config_default failed");
    expect("config");
    config.dt = num();
    config.compensate = count();
    config.exact = count();
    config.reject_unmodelled = count();
    config.max_tilt = num();
    config.noise.gyro = num();
    config.noise.accel = num();
    config.noise.position = num();
    config.noise.velocity = num();
    config.noise.encoder = num();
    config.noise.joint_rate = num();
    config.noise.model_omega_dot = num();
    config.noise.model_v_dot = num();
    config.noise.jerk_angular = num();
    config.noise.jerk_linear = num();
    config.noise.jerk_joint = num();
    config.noise.bias_angular = num();
    config.noise.bias_linear = num();
    config.integral_gain = num();
    config.integral_limit = num();

    AermanError err;
    AermanCode code = aerman_controller_init(&controller, &model, &gains, &config, &err);
    if (code != AERMAN_CODE_OK) {
        fprintf(stderr,
                "aerman_replay: init refused (%s): field %d link %d option %d kind %d\n",
                code_name(code), (int)err.field, (int)err.link, (int)err.option,
                (int)err.kind);
        return 1;
    }

    expect("steps");
    uint32_t steps = count();
    const uint32_t n = model.n_links;
    for (uint32_t k = 0; k < steps; k++) {
        AermanMeasurement m;
        AermanSetpoint sp;
        memset(&m, 0, sizeof m);
        memset(&sp, 0, sizeof sp);
        expect("step");
        nums(m.position, 3);
        nums(m.velocity, 3);
        nums(m.euler, 3);
        nums(m.body_rate, 3);
        nums(m.q, n);
        nums(m.qd, n);
        m.has_qdd = count();
        nums(m.qdd, n);
        m.has_specific_force = count();
        nums(m.specific_force, 3);
        m.has_rotor_speeds = count();
        nums(m.rotor_speeds, 6); /* format 2: the eq22 hexarotor */
        m.n_joints = n;
        nums(sp.position, 3);
        sp.yaw = num();

        AermanOutput out;
        code = aerman_controller_step(&controller, &m, &sp, &out);
        if (code != AERMAN_CODE_OK && code != AERMAN_CODE_SAFE_COMMAND) {
            fprintf(stderr, "aerman_replay: step %" PRIu32 ": %s\n", k, code_name(code));
            return 1;
        }
        AermanDiagnostics d;
        if (aerman_controller_diagnostics(&controller, &d) != AERMAN_CODE_OK) {
            fprintf(stderr, "aerman_replay: diagnostics failed\n");
            return 1;
        }
        printf("%d %" PRIu32 " %d %d", (int)code, out.status, (int)out.error_input,
               (int)out.error_kind);
        for (int i = 0; i < (int)out.rotor_count; i++)
            printf(" %.17g", out.rotor_speeds[i]);
        printf(" %.17g %.17g %.17g %.17g\n", d.thrust, d.torque[0], d.torque[1],
               d.torque[2]);
    }
    fclose(in);
    return 0;
}
