/* epirect fuzz targets — the fuzzer's bytes as a file, for the CLI readers
 * that take a path. One private directory per process (mkdtemp). */
#ifndef EPIRECT_FUZZ_FILE_H
#define EPIRECT_FUZZ_FILE_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* Directory of this process's files; made on first use. */
static inline const char *fuzz_dir(void)
{
    static char dir[64];   /* fuzz harness only */
    if (!dir[0]) {
        const char *t = getenv("TMPDIR");
        snprintf(dir, sizeof dir, "%.40s/epr-fuzz-XXXXXX", t && t[0] ? t : "/tmp");
        if (!mkdtemp(dir)) abort();
    }
    return dir;
}

/* dir/name, written with data[size]. */
static inline const char *fuzz_write(const char *name, const uint8_t *data, size_t size,
                                     char *path, size_t len)
{
    FILE *f;
    snprintf(path, len, "%s/%s", fuzz_dir(), name);
    f = fopen(path, "wb");
    if (!f || (size && fwrite(data, 1, size, f) != size) || fclose(f) != 0) abort();
    return path;
}

/* A failure's message: non-empty and one line. */
static inline int fuzz_one_line(const char *err)
{
    return err[0] != '\0' && strchr(err, '\n') == NULL;
}

#endif
