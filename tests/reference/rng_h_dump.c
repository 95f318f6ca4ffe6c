/* rng_h_dump.c: prints the table of xoshiro_reference.c, computed with the
 * project's own generator (fmu_src/common/rng.h), so a test can compare them
 * line by line.  Usage: rng_h_dump [SEED [N]]. */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>

#include "rng.h"

int main(int argc, char **argv)
{
    uint64_t seed = argc > 1 ? strtoull(argv[1], NULL, 10) : 1;
    int n = argc > 2 ? atoi(argv[2]) : 8;
    AdxlRng g;
    printf("# xoshiro256** seeded by splitmix64(%" PRIu64 "): splitmix64, raw next(), uniform, normal\n", seed);
    uint64_t x = seed;
    for (int i = 0; i < 4; i++)
        printf("splitmix %d %" PRIu64 "\n", i, adxl_splitmix64(&x));
    adxl_rng_seed(&g, seed);
    for (int i = 0; i < n; i++)
        printf("next %d %" PRIu64 "\n", i, adxl_rng_next(&g));
    adxl_rng_seed(&g, seed);
    for (int i = 0; i < n; i++)
        printf("uniform %d %.17g\n", i, adxl_rng_uniform(&g));
    adxl_rng_seed(&g, seed);
    for (int i = 0; i < n; i++)
        printf("normal %d %.17g\n", i, adxl_rng_normal(&g));
    return 0;
}
