/* A disk whose flushes are slow, for benchmarks (scripts/bench_lib.sh, HORSEBACK_FSYNC_DELAY_MS):
 * preloaded into the server (LD_PRELOAD), it sleeps HORSEBACK_FSYNC_DELAY_MS milliseconds
 * (a decimal number) before each fsync and fdatasync, then makes the real call. The flush
 * latency of a virtual or spinning disk differs from one machine to the next by more than
 * ten times (0.2 to 2.5 ms were measured on the 2-core guest of docs/PERFORMANCE.md on two
 * days), and what a change to the number of flushes is worth depends on it: with the delay
 * set, a run measures that on any machine. Build: cc -shared -fPIC -O2 -o slow_fsync.so
 * slow_fsync.c -ldl */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdlib.h>
#include <time.h>

static void wait_as_a_slow_disk(void) {
    static long ns = -1;
    if (ns < 0) {
        const char *ms = getenv("HORSEBACK_FSYNC_DELAY_MS");
        ns = ms ? (long)(atof(ms) * 1e6) : 0;
    }
    if (ns > 0) {
        struct timespec t = {ns / 1000000000L, ns % 1000000000L};
        while (nanosleep(&t, &t) != 0) {
        }
    }
}

int fsync(int fd) {
    static int (*real)(int);
    if (!real) real = (int (*)(int))dlsym(RTLD_NEXT, "fsync");
    wait_as_a_slow_disk();
    return real(fd);
}

int fdatasync(int fd) {
    static int (*real)(int);
    if (!real) real = (int (*)(int))dlsym(RTLD_NEXT, "fdatasync");
    wait_as_a_slow_disk();
    return real(fd);
}
