/* bench_bvh: BVH parse and write speed on a 60 s synthetic clip with the
 * real GENEA 2023 skeleton (83 joints x 6 channels, 1800 frames, %g text
 * like the real data). Prints MB/s (best of N runs); never asserts. */
#include "check.h"
#include "motion/pg_bvh.h"
#include "synth/pg_bvh_synth.h"
#include "util/pg_file.h"
#include "util/pg_numparse.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(void)
{
    pg_err err = {0};
    pg_bvh skel, clip;
    if (pg_bvh_read(&skel, check_data("samples/genea2023_skeleton.bvh"), NULL, &err) != 0) {
        fprintf(stderr, "bench_bvh: %s\n", err.msg);
        return 1;
    }
    if (pg_bvh_synth_genea(&clip, &skel, 1800, 1, &err) != 0) {
        fprintf(stderr, "bench_bvh: %s\n", err.msg);
        return 1;
    }
    char *text;
    size_t len;
    if (pg_bvh_write_format(&clip, &text, &len, &err) != 0) {
        fprintf(stderr, "bench_bvh: %s\n", err.msg);
        return 1;
    }
    size_t nval = clip.nframes * clip.nchannels;
    printf("clip: %zu joints, %zu channels, %zu frames, %.2f MB of text\n", clip.njoints,
           clip.nchannels, clip.nframes, (double)len / 1e6);

    const int runs = 15;
    double best = 1e30;
    for (int r = 0; r < runs; r++) {
        pg_bvh b;
        double t0 = now();
        int rc = pg_bvh_parse(&b, text, len, "synthetic.bvh", NULL, &err);
        double t = now() - t0;
        if (rc != 0) {
            fprintf(stderr, "bench_bvh: %s\n", err.msg);
            return 1;
        }
        pg_bvh_free(&b);
        if (t < best)
            best = t;
    }
    printf("parse:  %7.2f ms  %7.1f MB/s  (%.1f ns/value, best of %d)\n", best * 1e3,
           (double)len / best / 1e6, best * 1e9 / (double)nval, runs);

    best = 1e30;
    for (int r = 0; r < runs; r++) {
        char *out;
        size_t n;
        double t0 = now();
        pg_bvh_write_format(&clip, &out, &n, &err);
        double t = now() - t0;
        free(out);
        if (t < best)
            best = t;
    }
    printf("write:  %7.2f ms  %7.1f MB/s  (pg_bvh_write_format, best of %d)\n", best * 1e3,
           (double)len / best / 1e6, runs);

    /* For comparison: the same values through snprintf and strtod. */
    char buf[64];
    best = 1e30;
    for (int r = 0; r < 3; r++) {
        size_t total = 0;
        double t0 = now();
        for (size_t i = 0; i < nval; i++)
            total += (size_t)snprintf(buf, sizeof buf, "%.9g", clip.motion[i]);
        double t = now() - t0;
        if (t < best)
            best = t;
        if (total == 0)
            printf("?");
    }
    printf("        %7.2f ms  snprintf(\"%%.9g\") per value, for comparison\n", best * 1e3);
    best = 1e30;
    for (int r = 0; r < 3; r++) {
        double t0 = now();
        size_t total = 0;
        for (size_t i = 0; i < nval; i++)
            total += pg_numparse_fmt(buf, clip.motion[i], 9);
        double t = now() - t0;
        if (t < best)
            best = t;
        if (total == 0)
            printf("?");
    }
    printf("        %7.2f ms  pg_numparse_fmt(9) per value\n", best * 1e3);

    /* Number parsing alone: pg_numparse against strtod over the motion text. */
    const char *motion = strstr(text, "Frame Time:");
    motion = strchr(motion, '\n') + 1;
    const char *end = text + len;
    for (int which = 0; which < 2; which++) {
        best = 1e30;
        for (int r = 0; r < 5; r++) {
            double sum = 0;
            double t0 = now();
            const char *p = motion;
            while (p < end) {
                while (p < end && (*p == ' ' || *p == '\n'))
                    p++;
                if (p >= end)
                    break;
                double v;
                if (which == 0) {
                    p = pg_numparse(p, end, &v);
                } else {
                    char *e;
                    v = strtod(p, &e);
                    p = e;
                }
                sum += v;
            }
            double t = now() - t0;
            if (t < best)
                best = t;
            if (sum == 12345.678)
                printf("?");
        }
        printf("        %7.2f ms  %s over the motion values\n", best * 1e3,
               which == 0 ? "pg_numparse" : "strtod");
    }
    /* The real GENEA parity clip (20 s) for comparison. */
    pg_file pf;
    if (pg_file_read(&pf, check_data("parity-inputs/parity_clip.bvh"), PG_FILE_MAX_BYTES, &err) == 0) {
        best = 1e30;
        for (int r = 0; r < runs; r++) {
            pg_bvh b;
            double t0 = now();
            int rc = pg_bvh_parse(&b, pf.data, pf.size, "parity_clip.bvh", NULL, &err);
            double t = now() - t0;
            if (rc == 0)
                pg_bvh_free(&b);
            if (t < best)
                best = t;
        }
        printf("parse:  %7.2f ms  %7.1f MB/s  (the real parity clip, %.2f MB)\n", best * 1e3,
               (double)pf.size / best / 1e6, (double)pf.size / 1e6);
        pg_file_free(&pf);
    }
    free(text);
    pg_bvh_free(&clip);
    pg_bvh_free(&skel);
    return 0;
}
