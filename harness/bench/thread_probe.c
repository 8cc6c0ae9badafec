/* The thread-state probe of harness/bench/probe.py: calls an FMI function n times on the calling
 * thread, or on a new thread the Python interpreter has never seen (as an engine's worker thread is). */
#include <pthread.h>
#include <stddef.h>
#include <time.h>
typedef int (*get_real_t)(void *, const unsigned *, size_t, double *);
struct job { get_real_t f; void *c; unsigned vr; int n; double secs; };
static double now(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t); return t.tv_sec + 1e-9 * t.tv_nsec; }
static void *run(void *p) {
    struct job *j = p; double v, t0 = now();
    for (int i = 0; i < j->n; i++) j->f(j->c, &j->vr, 1, &v);
    j->secs = now() - t0; return NULL;
}
double calls_here(get_real_t f, void *c, unsigned vr, int n) { struct job j = {f, c, vr, n, 0}; run(&j); return j.secs; }
double calls_on_new_thread(get_real_t f, void *c, unsigned vr, int n) {
    struct job j = {f, c, vr, n, 0}; pthread_t t;
    if (pthread_create(&t, NULL, run, &j)) return -1.0;
    pthread_join(t, NULL); return j.secs;
}
