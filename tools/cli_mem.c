/* Large buffers that a command fills at once (gray images, feature
 * arrays): on Linux mapped with MAP_POPULATE, so that the kernel provides
 * their pages in one call instead of taking a page fault per 4 KiB page
 * on first touch. `epirect match` runs in a fresh process, and on a
 * virtual machine a first touch costs 13-16 us a page, about half as much
 * populated (tools/bench/MATCHER.md). Memory only: no output depends on
 * it. Elsewhere, and under AddressSanitizer (which does not watch mapped
 * memory), malloc. */
#if defined(__linux__)
#define _GNU_SOURCE
#endif
#include "cli.h"

#include <stdlib.h>

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define CLI_MEM_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define CLI_MEM_ASAN 1
#endif

/* The switch: populated mappings on Linux without ASan. */
#if defined(__linux__) && !defined(CLI_MEM_ASAN)
#include <sys/mman.h>
#if defined(MAP_POPULATE)
#define CLI_MEM_MAP 1
#endif
#endif

/* Below this, malloc (its pages are likely touched already). */
#define CLI_MEM_MIN ((size_t)64 << 10)

void *cli_buf_alloc(size_t bytes)
{
#if defined(CLI_MEM_MAP)
    if (bytes >= CLI_MEM_MIN) {
        void *p = mmap(NULL, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_POPULATE, -1, 0);
        return p == MAP_FAILED ? NULL : p;
    }
#endif
    return malloc(bytes ? bytes : 1);
}

void cli_buf_free(void *p, size_t bytes)
{
    if (!p) return;
#if defined(CLI_MEM_MAP)
    if (bytes >= CLI_MEM_MIN) {
        (void)munmap(p, bytes);
        return;
    }
#endif
    (void)bytes;
    free(p);
}
