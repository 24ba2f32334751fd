/* cli_gray_row: the vector path (when this CPU has it) and the portable
 * one give the formula's bytes, for seeded random rows of every width
 * 0..200 and 3, 4 and 5 channels. Exit 0, or 1 naming the first
 * difference. */
#include "cli_gray.h"

#include <stdio.h>

int main(void)
{
    static unsigned char row[200 * 5], d0[200], d1[200];
    unsigned r = 12345u;
    int w, n, x, simd = cli_gray_simd(), checked = 0;
    for (n = 3; n <= 5; n++)
        for (w = 0; w <= 200; w++) {
            for (x = 0; x < w * n; x++) {
                r = r * 1664525u + 1013904223u;
                row[x] = (unsigned char)(w % 7 == 0 ? 255u : r >> 24);   /* saturated rows too */
            }
            cli_gray_row(0, row, d0, w, n);
            cli_gray_row(simd, row, d1, w, n);
            for (x = 0; x < w; x++) {
                const unsigned char *p = row + x * n;
                unsigned want = (77u * p[0] + 151u * p[1] + 28u * p[2] + 128u) >> 8;
                if (d0[x] != want || d1[x] != want) {
                    printf("FAIL: width %d, %d channels, pixel %d: %u %u, want %u\n", w, n, x, d0[x], d1[x], want);
                    return 1;
                }
                checked++;
            }
        }
    printf("gray rows: %d pixels the same on both paths (vector path %s)\n", checked, simd ? "run" : "not available");
    return 0;
}
