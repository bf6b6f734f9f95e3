/* A C caller of the suspctl C ABI (include/suspctl.h): loads a table from a
 * file and steps it over measurement rows, printing each command's bits, so
 * a test can compare them with Rust's bit for bit.
 *
 *   example run f32|f64 TABLE Y P   Y: rows of P little-endian doubles; prints
 *                                   "f u_target region status current" per row
 *                                   (f, u_target, current as hex bits; current 0 without a valve map)
 *   example errors TABLE            the error paths: codes and messages
 */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "suspctl.h"

/* The file's bytes in an 8-byte aligned buffer (malloc aligns to at least 8). */
static unsigned char *read_file(const char *path, size_t *len) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    unsigned char *buf = malloc(n > 0 ? (size_t)n : 1);
    if (buf && fread(buf, 1, (size_t)n, f) != (size_t)n) { free(buf); buf = NULL; }
    fclose(f);
    *len = (size_t)n;
    return buf;
}

static int run(const char *type, const char *table_path, const char *y_path, size_t p) {
    size_t len, ylen;
    unsigned char *table = read_file(table_path, &len);
    double *y = (double *)read_file(y_path, &ylen);
    if (!table || !y || p == 0 || p > 4) { fprintf(stderr, "cannot read the inputs\n"); return 2; }
    size_t rows = ylen / (8 * p);
    SuspctlController ctl;
    int f32 = strcmp(type, "f32") == 0;
    int32_t code = f32 ? suspctl_load_f32(table, len, &ctl) : suspctl_load_f64(table, len, &ctl);
    if (code != SUSPCTL_OK) { fprintf(stderr, "load: %s\n", suspctl_error_message(code)); return 1; }
    if (suspctl_measurements(&ctl) != p) { fprintf(stderr, "the table reads %zu measurements\n", suspctl_measurements(&ctl)); return 1; }
    SuspctlStateF32 s32 = {0};
    SuspctlStateF64 s64 = {0};
    for (size_t r = 0; r < rows; r++) {
        if (f32) {
            float yr[4];
            for (size_t i = 0; i < p; i++) yr[i] = (float)y[r * p + i];
            SuspctlCommandF32 c;
            if (suspctl_step_f32(&ctl, &s32, yr, p, &c) != SUSPCTL_OK) return 1;
            uint32_t fb, ub, ib;
            memcpy(&fb, &c.f, 4);
            memcpy(&ub, &c.u_target, 4);
            memcpy(&ib, &c.current, 4);
            printf("%08" PRIx32 " %08" PRIx32 " %" PRIu32 " %" PRIu32 " %08" PRIx32 "\n", fb, ub, (uint32_t)c.region, (uint32_t)c.status, ib);
        } else {
            SuspctlCommandF64 c;
            if (suspctl_step_f64(&ctl, &s64, &y[r * p], p, &c) != SUSPCTL_OK) return 1;
            uint64_t fb, ub, ib;
            memcpy(&fb, &c.f, 8);
            memcpy(&ub, &c.u_target, 8);
            memcpy(&ib, &c.current, 8);
            /* Each 64-bit word as two 32-bit halves: newlib's <inttypes.h> may lack PRIx64. */
            printf("%08" PRIx32 "%08" PRIx32 " %08" PRIx32 "%08" PRIx32 " %" PRIu32 " %" PRIu32 " %08" PRIx32 "%08" PRIx32 "\n",
                   (uint32_t)(fb >> 32), (uint32_t)fb, (uint32_t)(ub >> 32), (uint32_t)ub, (uint32_t)c.region, (uint32_t)c.status,
                   (uint32_t)(ib >> 32), (uint32_t)ib);
        }
    }
    free(table);
    free(y);
    return 0;
}

/* One line per error path: "name code message". */
static int errors(const char *table_path) {
    size_t len;
    unsigned char *table = read_file(table_path, &len);
    if (!table) return 2;
    SuspctlController ctl;
    SuspctlStateF64 s = {0};
    SuspctlCommandF64 c;
    double y[2] = {0.0, 0.0};
    int32_t code;
    code = suspctl_load_f64(NULL, len, &ctl);
    printf("null_table %" PRId32 " %s\n", code, suspctl_error_message(code));
    code = suspctl_load_f64(table, len, NULL);
    printf("null_out %" PRId32 " %s\n", code, suspctl_error_message(code));
    code = suspctl_load_f64(table, len - 1, &ctl);
    printf("truncated %" PRId32 " %s\n", code, suspctl_error_message(code));
    code = suspctl_step_f64(&ctl, &s, y, 2, &c);
    printf("after_failed_load %" PRId32 " %s\n", code, suspctl_error_message(code));
    code = suspctl_load_f32(table, len, &ctl);
    printf("wrong_type %" PRId32 " %s\n", code, suspctl_error_message(code));
    table[len / 2] ^= 1;
    code = suspctl_load_f64(table, len, &ctl);
    printf("corrupted %" PRId32 " %s\n", code, suspctl_error_message(code));
    table[len / 2] ^= 1;
    unsigned char *shifted = malloc(len + 1);
    if (!shifted) return 2;
    memcpy(shifted + 1, table, len);  /* the same bytes, one past an 8-byte boundary */
    code = suspctl_load_f64(shifted + 1, len, &ctl);
    printf("misaligned %" PRId32 " %s\n", code, suspctl_error_message(code));
    free(shifted);
    code = suspctl_load_f64(table, len, &ctl);
    printf("loaded %" PRId32 " %s\n", code, suspctl_error_message(code));
    code = suspctl_step_f32(&ctl, (SuspctlStateF32 *)&s, (const float *)y, 2, (SuspctlCommandF32 *)&c);
    printf("step_as_f32 %" PRId32 " %s\n", code, suspctl_error_message(code));
    code = suspctl_step_f64(&ctl, &s, NULL, 2, &c);
    printf("null_y %" PRId32 " %s\n", code, suspctl_error_message(code));
    code = suspctl_step_f64(&ctl, &s, y, 1, &c);
    printf("short_y %" PRId32 " %" PRIu32 "\n", code, (uint32_t)c.status);
    printf("unknown %d %s\n", 42, suspctl_error_message(42));
    free(table);
    return 0;
}

int main(int argc, char **argv) {
    if (argc == 6 && strcmp(argv[1], "run") == 0) return run(argv[2], argv[3], argv[4], (size_t)strtoul(argv[5], NULL, 10));
    if (argc == 3 && strcmp(argv[1], "errors") == 0) return errors(argv[2]);
    fprintf(stderr, "usage: example run f32|f64 TABLE Y P | example errors TABLE\n");
    return 2;
}
