/*
 * The test and benchmark harness of an exported controller (tests/core/codegen/test_c_controller.py,
 * benchmarks/bench_controller.py): it steps the controller from recorded inputs, as an autopilot
 * would, and writes what it returned. Compiled with the export: cc -std=c99 -O2 -ffp-contract=off
 * mrtrack_harness.c DIR/mrtrack_controller.c -I DIR -lm.
 *
 *   mrtrack_harness step IN OUT       IN: float64 [n, raw, u_trim(NU)] then per tick
 *                                     [y(NYM), fresh(NYM), ref(12) = p_C, lambda_C, v_C, omega_C];
 *                                     OUT: per tick [status, u(NU), alpha]. raw = 1: y is the
 *                                     measured state (mrtrack_step), 0: error coordinates
 *                                     (mrtrack_step_error).
 *   mrtrack_harness ref IN OUT        IN: float64 [n, t(n)]; OUT: per time [segment, p_C, lambda_C,
 *                                     v_C, omega_C] from mrtrack_mission_reference.
 *   mrtrack_harness bench IN REPEATS  the step input replayed REPEATS times; prints the median and
 *                                     the minimum over the repeats of the mean step time, and the
 *                                     median of the single steps' times (each read with
 *                                     clock_gettime), in ns.
 */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "mrtrack_controller.h"

#define REC (2 * MRTRACK_NYM + 12) /* y, fresh, ref */

static double *read_all(const char *path, long *count)
{
    FILE *f = fopen(path, "rb");
    double *buf;
    long size;
    if (!f) {
        perror(path);
        exit(3);
    }
    fseek(f, 0, SEEK_END);
    size = ftell(f);
    fseek(f, 0, SEEK_SET);
    buf = (double *)malloc((size_t)size);
    if (!buf || fread(buf, 1, (size_t)size, f) != (size_t)size) {
        fprintf(stderr, "cannot read %s\n", path);
        exit(3);
    }
    fclose(f);
    *count = size / (long)sizeof(double);
    return buf;
}

static void unpack(const double *rec, double *y, unsigned char *fresh, mrtrack_reference *ref)
{
    int i;
    for (i = 0; i < MRTRACK_NYM; i++) {
        y[i] = rec[i];
        fresh[i] = (unsigned char)(rec[MRTRACK_NYM + i] != 0.0);
    }
    for (i = 0; i < 3; i++) {
        ref->p_C[i] = rec[2 * MRTRACK_NYM + i];
        ref->lambda_C[i] = rec[2 * MRTRACK_NYM + 3 + i];
        ref->v_C[i] = rec[2 * MRTRACK_NYM + 6 + i];
        ref->omega_C[i] = rec[2 * MRTRACK_NYM + 9 + i];
    }
}

static int step(mrtrack_state *s, int raw, const double *rec, double *u)
{
    double y[MRTRACK_NYM];
    unsigned char fresh[MRTRACK_NYM];
    mrtrack_reference ref;
    unpack(rec, y, fresh, &ref);
    return raw ? mrtrack_step(s, y, fresh, &ref, u) : mrtrack_step_error(s, y, fresh, &ref, u);
}

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv)
{
    long count, n, k;
    double *in;
    mrtrack_state s;
    double u[MRTRACK_NU];
    if (argc != 4) {
        fprintf(stderr, "usage: %s step|ref|bench IN OUT|REPEATS\n", argv[0]);
        return 2;
    }
    in = read_all(argv[2], &count);
    n = (long)in[0];
    if (strcmp(argv[1], "ref") == 0) {
        FILE *out = fopen(argv[3], "wb");
        for (k = 0; k < n; k++) {
            mrtrack_reference ref;
            double row[13];
            int i;
            row[0] = (double)mrtrack_mission_reference(in[1 + k], &ref);
            for (i = 0; i < 3; i++) {
                row[1 + i] = ref.p_C[i];
                row[4 + i] = ref.lambda_C[i];
                row[7 + i] = ref.v_C[i];
                row[10 + i] = ref.omega_C[i];
            }
            fwrite(row, sizeof(double), 13, out);
        }
        fclose(out);
        return 0;
    } else {
        const int raw = in[1] != 0.0;
        const double *u_trim = in + 2;
        const double *recs = in + 2 + MRTRACK_NU;
        if (count != 2 + MRTRACK_NU + n * REC) {
            fprintf(stderr, "the input holds %ld doubles, not %ld\n", count, 2 + MRTRACK_NU + n * REC);
            return 3;
        }
        if (strcmp(argv[1], "step") == 0) {
            FILE *out = fopen(argv[3], "wb");
            mrtrack_init(&s, u_trim);
            for (k = 0; k < n; k++) {
                double row[2 + MRTRACK_NU];
                int i;
                row[0] = (double)step(&s, raw, recs + k * REC, u);
                for (i = 0; i < MRTRACK_NU; i++) {
                    row[1 + i] = u[i];
                }
                row[1 + MRTRACK_NU] = s.alpha;
                fwrite(row, sizeof(double), 2 + MRTRACK_NU, out);
            }
            fclose(out);
            return 0;
        } else if (strcmp(argv[1], "bench") == 0) {
            const long repeats = atol(argv[3]);
            double *means = (double *)malloc(sizeof(double) * (size_t)repeats);
            double *single = (double *)malloc(sizeof(double) * (size_t)n);
            double sink = 0.0;
            long r;
            for (r = 0; r < repeats; r++) {
                double t0 = now_ns();
                mrtrack_init(&s, u_trim);
                for (k = 0; k < n; k++) {
                    step(&s, raw, recs + k * REC, u);
                    sink += u[0];
                }
                means[r] = (now_ns() - t0) / (double)n;
            }
            mrtrack_init(&s, u_trim);
            for (k = 0; k < n; k++) {
                double t0 = now_ns();
                step(&s, raw, recs + k * REC, u);
                single[k] = now_ns() - t0;
                sink += u[0];
            }
            qsort(means, (size_t)repeats, sizeof(double), cmp);
            qsort(single, (size_t)n, sizeof(double), cmp);
            printf("mean_step_ns_median %.3f\nmean_step_ns_min %.3f\nsingle_step_ns_median %.3f\nstate_bytes %lu\n"
                   "sink %g\n", means[repeats / 2], means[0], single[n / 2], (unsigned long)sizeof(mrtrack_state), sink);
            return 0;
        }
    }
    fprintf(stderr, "unknown mode %s\n", argv[1]);
    return 2;
}
