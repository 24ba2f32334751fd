/* 8-bit colour rows to 8-bit gray (match's conversion). */
#ifndef EPIRECT_CLI_GRAY_H
#define EPIRECT_CLI_GRAY_H

/* Whether this build and CPU run the vector path (cli_gray.c's switch). */
int cli_gray_simd(void);

/* d[x] = (77 R + 151 G + 28 B + 128) >> 8 for the w pixels of row,
 * channels (>= 3) bytes each, R G B first; simd: cli_gray_simd() or 0
 * (the portable loop). The same bytes either way. */
void cli_gray_row(int simd, const unsigned char *row, unsigned char *d, int w, int channels);

#endif
