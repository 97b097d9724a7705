/*
 * Traces the (n + 1)^2 eye rays of a .bsp file's camera through the C API and
 * prints a checksum of the hits:
 *
 *   trace_camera FILE.bsp [N]      (N defaults to 64)
 *
 * The checksum is FNV-1a (64 bits) over each ray's primitive index and the bits
 * of its t, both as 4 little-endian bytes; a miss counts as 0xffffffff twice.
 * capi/examples/trace_camera.rs computes the same through the Rust API.
 */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ropebsp.h"

static uint64_t fnv1a_u32(uint64_t h, uint32_t x) {
    for (int i = 0; i < 4; i++) {
        h ^= (x >> (8 * i)) & 0xff;
        h *= 0x100000001b3ull;
    }
    return h;
}

int main(int argc, char **argv) {
    if (argc < 2 || argc > 3) {
        fprintf(stderr, "usage: %s FILE.bsp [N]\n", argv[0]);
        return 2;
    }
    unsigned long n = 64;
    if (argc == 3) {
        char *end;
        n = strtoul(argv[2], &end, 10);
        if (*argv[2] == '\0' || *end != '\0' || n == 0 || n > 65535) {
            fprintf(stderr, "%s: N must be an integer from 1 to 65535\n", argv[0]);
            return 2;
        }
    }

    rbsp_file file;
    if (rbsp_open(argv[1], &file) != RBSP_OK) {
        fprintf(stderr, "%s\n", rbsp_last_error());
        return 1;
    }
    size_t count = (size_t)(n + 1) * (n + 1);
    rbsp_ray *rays = malloc(count * sizeof *rays);
    rbsp_hit *hits = malloc(count * sizeof *hits);
    int status = 1;
    if (rays == NULL || hits == NULL) {
        fprintf(stderr, "out of memory for %zu rays\n", count);
    } else if (rbsp_eye_rays(file, (uint32_t)n, rays, count) != RBSP_OK ||
               rbsp_closest_many(file, rays, count, hits) != RBSP_OK) {
        fprintf(stderr, "%s\n", rbsp_last_error());
    } else {
        uint64_t h = 0xcbf29ce484222325ull;
        size_t hit_count = 0;
        for (size_t i = 0; i < count; i++) {
            uint32_t prim = 0xffffffffu, tbits = 0xffffffffu;
            if (hits[i].hit) {
                prim = hits[i].prim;
                memcpy(&tbits, &hits[i].t, sizeof tbits);
                hit_count++;
            }
            h = fnv1a_u32(fnv1a_u32(h, prim), tbits);
        }
        printf("rays %zu hits %zu checksum %016" PRIx64 "\n", count, hit_count, h);
        status = 0;
    }
    free(rays);
    free(hits);
    rbsp_close(file);
    return status;
}
