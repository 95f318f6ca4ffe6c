/* model.c: the ArduinoADC's equations in C.
 *
 * The twin of fmu_src/adc/model.py (the readable reference, whose docstring
 * lists the order of every operation): same expressions, same order, same
 * generator (rng.h), so both give the same counts from the same doubles.
 */
#include "fp_exact.h"

#include <math.h>
#include <string.h>

#include "model_vars.h"
#include "rng.h"

struct Model {
    double n[3]; /* the noise of the present sample, in LSB */
    AdxlRng rng;
    double full; /* 2^bits */
    double top;  /* 2^bits - 1 */
    double vref;
    double sigma;
};

static const int IN[3] = {VR_vx_in, VR_vy_in, VR_vz_in};
static const int OUT[3] = {VR_x_counts, VR_y_counts, VR_z_counts};

size_t model_size(void) { return sizeof(struct Model); }

void model_configure(Model *m, const double *p)
{
    int bits = (int)p[VR_bits];
    /* validated to 1..24 before any step; clamped here only so that a state
     * restored from before initialisation cannot ask for an absurd power */
    bits = bits < 1 ? 1 : bits > 52 ? 52 : bits;
    m->full = ldexp(1.0, bits); /* float(1 << bits), exact */
    m->top = m->full - 1.0;     /* (1 << bits) - 1, exact */
    m->vref = p[VR_vref];
    m->sigma = p[VR_noise_lsb];
}

void model_seed(Model *m, uint64_t seed) { adxl_rng_seed(&m->rng, seed); }

/* One conversion: clamp(floor(v 2^bits / vref + n), 0, 2^bits - 1). */
static double counts(double v, double n, double full, double top, double vref, int noisy)
{
    double x = (v * full) / vref;
    if (noisy)
        x = x + n;
    if (!(x >= 0.0))
        return 0.0;
    if (x >= full)
        return top;
    const double c = floor(x);
    return c < top ? c : top;
}

/* The noise of a new sample: x, y, z normals in that order, only if sigma > 0. */
static void draw(Model *m)
{
    const double s = m->sigma;
    if (s > 0.0) {
        for (int i = 0; i < 3; i++)
            m->n[i] = s * adxl_rng_normal(&m->rng);
    } else {
        m->n[0] = m->n[1] = m->n[2] = 0.0;
    }
}

int model_inputs_ok(const Model *m, const double *v)
{
    const double t = v[VR_vx_in] + v[VR_vy_in] + v[VR_vz_in];
    (void)m;
    return t - t == 0.0;
}

int model_check_inputs(const Model *m, const double *v, char *why, size_t n)
{
    (void)m, (void)v, (void)why, (void)n;
    return 0;
}

void model_outputs(Model *m, double t, double *v)
{
    const int noisy = m->sigma > 0.0;
    (void)t;
    for (int i = 0; i < 3; i++)
        v[OUT[i]] = counts(v[IN[i]], m->n[i], m->full, m->top, m->vref, noisy);
}

void model_initialize(Model *m, double t, double *v)
{
    draw(m);
    model_outputs(m, t, v);
}

void model_step(Model *m, double t, double h, double *v)
{
    draw(m);
    model_outputs(m, t + h, v);
}
