/* What this machine gives two independent programs at once.
 *
 * A leapfrog-like update over two arrays of `kib` KiB in all, `passes` times,
 * with no data shared with anything. Two copies of it running together
 * should reach 2x one copy's rate on two free cores; on a shared or virtual
 * machine they often do not. A gauge of the machine's state, not a bound for
 * other code: bench/ceiling.py runs it beside granlog's ensembles.
 *
 * usage: ceiling KIB PASSES   prints: seconds updates_per_s
 */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + t.tv_nsec * 1e-9;
}

int main(int argc, char **argv) {
    if (argc != 3) {
        fprintf(stderr, "usage: ceiling KIB PASSES\n");
        return 2;
    }
    size_t kib = strtoul(argv[1], NULL, 10);
    long passes = strtol(argv[2], NULL, 10);
    size_t n = kib * 1024 / sizeof(double) / 2;
    if (n == 0 || passes <= 0) {
        fprintf(stderr, "ceiling: KIB and PASSES must be positive\n");
        return 2;
    }
    double *x = aligned_alloc(64, n * sizeof(double));
    double *v = aligned_alloc(64, n * sizeof(double));
    if (!x || !v) {
        fprintf(stderr, "ceiling: out of memory\n");
        return 1;
    }
    for (size_t i = 0; i < n; i++) {
        x[i] = i * 1e-3;
        v[i] = 1.0 / (i + 1);
    }
    double t0 = now();
    for (long p = 0; p < passes; p++)
        for (size_t i = 0; i < n; i++) {
            double f = -x[i] * 0.999 + v[i] * 1e-3;
            v[i] += f * 1e-4;
            x[i] += v[i] * 1e-4;
        }
    double t = now() - t0;
    double sum = 0;
    for (size_t i = 0; i < n; i++) sum += x[i];
    /* the sum keeps the loop from being optimised away */
    fprintf(stderr, "checksum %g\n", sum);
    printf("%.6f %.6e\n", t, (double)n * passes / t);
    return 0;
}
