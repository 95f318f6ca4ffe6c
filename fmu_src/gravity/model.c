/* model.c: the GravitySource's equations in C.
 *
 * The twin of fmu_src/gravity/model.py (the readable reference, whose
 * docstring lists the order of every operation): same expressions, same
 * order, same libm, no fused multiply-add, so both give the same doubles.
 */
#include "fp_exact.h"

#include <math.h>
#include <string.h>

#include "model_vars.h"

static const double TWO_PI = 2.0 * 3.141592653589793; /* 2.0 * math.pi */
static const double DEG = 3.141592653589793 / 180.0;  /* math.pi / 180.0 */
static const double QUADRANTS[4][2] = {{0.0, 1.0}, {1.0, 0.0}, {0.0, -1.0}, {-1.0, 0.0}};

/* No state: everything is a function of the parameters and the time. */
struct Model {
    double g;
    double f[3];
    double amp[3];
    double w;
    int vibrating;
};

size_t model_size(void) { return sizeof(struct Model); }

/* (sin, cos) of an angle in degrees, exact at multiples of 90 degrees. */
static void sincos_deg(double d, double *s, double *c)
{
    if (fmod(d, 90.0) == 0.0) {
        int k = (int)(fmod(d, 360.0) / 90.0) % 4; /* Python: int(...) % 4, never negative */
        if (k < 0)
            k += 4;
        *s = QUADRANTS[k][0];
        *c = QUADRANTS[k][1];
        return;
    }
    const double r = d * DEG;
    *s = sin(r);
    *c = cos(r);
}

void model_configure(Model *m, const double *p)
{
    double s1, c1, s2, c2, sr, cr, sp, cp;
    const double latitude = p[VR_latitude];
    sincos_deg(latitude, &s1, &c1);
    sincos_deg(2.0 * latitude, &s2, &c2);
    m->g = p[VR_gamma_equator] * (1.0 + p[VR_beta1] * (s1 * s1) - p[VR_beta2] * (s2 * s2)) -
           p[VR_free_air_gradient] * p[VR_height];
    sincos_deg(p[VR_roll], &sr, &cr);
    sincos_deg(p[VR_pitch], &sp, &cp);
    const double gc = m->g * cp;
    m->f[0] = 0.0 - m->g * sp;
    m->f[1] = gc * sr;
    m->f[2] = gc * cr;
    m->amp[0] = p[VR_vibration_amplitude_x];
    m->amp[1] = p[VR_vibration_amplitude_y];
    m->amp[2] = p[VR_vibration_amplitude_z];
    m->w = TWO_PI * p[VR_vibration_frequency];
    m->vibrating = m->amp[0] != 0.0 || m->amp[1] != 0.0 || m->amp[2] != 0.0;
}

void model_seed(Model *m, uint64_t seed) { (void)m, (void)seed; }

int model_inputs_ok(const Model *m, const double *v)
{
    (void)m, (void)v;
    return 1; /* no inputs */
}

int model_check_inputs(const Model *m, const double *v, char *why, size_t n)
{
    (void)m, (void)v, (void)why, (void)n;
    return 0;
}

/* (ax, ay, az, g_local) at time t. */
void model_outputs(Model *m, double t, double *v)
{
    if (m->vibrating) {
        const double s = sin(m->w * t);
        v[VR_ax] = m->f[0] + m->amp[0] * s;
        v[VR_ay] = m->f[1] + m->amp[1] * s;
        v[VR_az] = m->f[2] + m->amp[2] * s;
    } else {
        v[VR_ax] = m->f[0];
        v[VR_ay] = m->f[1];
        v[VR_az] = m->f[2];
    }
    v[VR_g_local] = m->g;
}

void model_initialize(Model *m, double t, double *v) { model_outputs(m, t, v); }

void model_step(Model *m, double t, double h, double *v) { model_outputs(m, t + h, v); }
