/* The master's stepping loop in C (harness.cosim.master): the same FMI calls, in the
 * same order, on the same record array as the Python loop, so every value it writes is the
 * Python loop's bit for bit. No Python API: the library is loaded with ctypes.PyDLL, so the
 * GIL stays held across a call, and a pythonfmu FMU's own PyGILState_Ensure finds it held.
 *
 * The Python side (harness.cosim.native) lays out the structures below from the master's plan
 * and calls arm_run once per block of steps; between blocks it reports progress and checks
 * that the block's rows are finite, as the Python loop does every 1000 steps.
 *
 * A component of factor d steps at base steps k % d == 0 over d h; in the other rows its held
 * columns are copied from the row before, first thing in the step (docs/models.md,
 * "Multi-rate co-simulation").
 */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/* FMI 2.0 */
typedef int (*set_real_fn)(void *, const unsigned int *, size_t, const double *);
typedef int (*get_real_fn)(void *, const unsigned int *, size_t, double *);
typedef int (*do_step_fn)(void *, double, double, int);
typedef int (*get_bool_fn)(void *, const unsigned int *, size_t, int *);
/* FMI 3.0: a value count after each array, C bool Booleans, doStep's out-arguments */
typedef int (*set_float64_fn)(void *, const unsigned int *, size_t, const double *, size_t);
typedef int (*get_float64_fn)(void *, const unsigned int *, size_t, double *, size_t);
typedef int (*do_step3_fn)(void *, double, double, bool, bool *, bool *, bool *, double *);
typedef int (*get_bool3_fn)(void *, const unsigned int *, size_t, bool *, size_t);

/* One component: where its inputs and outputs sit in a record row (offsets in doubles from the
 * row's start; an offset may reach into the row before, for a source that steps later). */
typedef struct {
    void *comp;
    void *set_real;             /* fmi2SetReal / fmi3SetFloat64 */
    void *get_real;             /* fmi2GetReal / fmi3GetFloat64 */
    void *do_step;              /* fmi2DoStep / fmi3DoStep */
    int64_t version;            /* 2 or 3 */
    int64_t n_in;               /* inputs set each step (trailing constant signals left out) */
    const unsigned int *in_vrs;
    int64_t direct;             /* the inputs are one contiguous run of the row, from in_rel */
    int64_t in_rel;
    const int64_t *gather;      /* else: n_in offsets, copied into scratch */
    double *scratch;
    int64_t n_noisy;            /* noisy connections: row[dst] = row[src] + noise[k] */
    const int64_t *noisy_dst;
    const int64_t *noisy_src;
    const double *const *noise;
    int64_t n_out;
    const unsigned int *out_vrs;
    int64_t out_rel;            /* the outputs' first column, plus shift rows */
    int64_t shift;              /* 1: publishes into the next row (a plant); 0: into this one */
    int64_t factor;             /* steps at k % factor == 0 ... */
    double h;                   /* ... over factor base steps [s] */
    int64_t lead;               /* shift * factor: the rows ahead its outputs land in */
    int64_t n_hold;             /* columns copied from the row before where it does not step */
    const int64_t *hold;
    int64_t aligned;            /* some input is read in row k - k % align (Jacobi, non-harmonic) */
    const int64_t *gather_align;
    const int64_t *noisy_align;
} arm_comp;

/* A Boolean output read at stored rows and after a log message. */
typedef struct {
    void *get_bool;             /* fmi2GetBoolean / fmi3GetBoolean */
    void *comp;
    unsigned int vr;
    int64_t column;
    int64_t shift;
    int64_t version;
} arm_bool;

typedef struct {
    arm_comp *comps;
    int64_t n_comps;
    double *rec;                /* (n_steps + 1) x n_cols, C order */
    int64_t n_cols;
    int8_t *brec;               /* (n_steps + 1) x n_bools */
    int64_t n_bools;
    arm_bool *bools;
    const long *const *logs;    /* message counters of the components with Booleans */
    int64_t n_logs;
    double t0, h;
    int64_t n_steps, decimation, jacobi;
    int64_t multirate;          /* some component has factor > 1 */
    int64_t seen;               /* messages counted at the last Boolean read */
    /* a failed call: step, component, which call (0 set, 1 step, 2 get), its status */
    int64_t fail_k, fail_comp, fail_call, fail_status;
} arm_loop;

enum { ARM_DONE = 0, ARM_FAILED = 1, ARM_END = 2 };
enum { CALL_SET = 0, CALL_STEP = 1, CALL_GET = 2 };

static int fail(arm_loop *L, int64_t k, int64_t c, int64_t call, int status)
{
    L->fail_k = k;
    L->fail_comp = c;
    L->fail_call = call;
    L->fail_status = status;
    return ARM_FAILED;
}

static int set_reals(arm_comp *c, const double *values)
{
    size_t n = (size_t)c->n_in;
    if (c->version == 3)
        return ((set_float64_fn)c->set_real)(c->comp, c->in_vrs, n, values, n);
    return ((set_real_fn)c->set_real)(c->comp, c->in_vrs, n, values);
}

static int set_aligned(arm_comp *c, double *row, int64_t k, int64_t n_cols)
{
    for (int64_t i = 0; i < c->n_noisy; i++)
        row[c->noisy_dst[i]] = row[c->noisy_src[i] - (k % c->noisy_align[i]) * n_cols] + c->noise[i][k];
    for (int64_t i = 0; i < c->n_in; i++)
        c->scratch[i] = row[c->gather[i] - (k % c->gather_align[i]) * n_cols];
    return set_reals(c, c->scratch);
}

static int set_inputs(arm_comp *c, double *row, int64_t k, int64_t n_cols)
{
    if (!c->n_in)
        return 0;
    if (c->aligned)
        return set_aligned(c, row, k, n_cols);
    for (int64_t i = 0; i < c->n_noisy; i++)
        row[c->noisy_dst[i]] = row[c->noisy_src[i]] + c->noise[i][k];
    if (c->direct)
        return set_reals(c, row + c->in_rel);
    for (int64_t i = 0; i < c->n_in; i++)
        c->scratch[i] = row[c->gather[i]];
    return set_reals(c, c->scratch);
}

/* Whether c steps at base step k (a factor-1 component steps at every one). */
static int due(const arm_comp *c, int64_t k)
{
    return c->factor == 1 || k % c->factor == 0;
}

/* The held columns of the components not stepping at k, copied from row k - 1. */
static void hold_rows(arm_loop *L, int64_t k, double *row)
{
    for (int64_t c = 0; c < L->n_comps; c++) {
        arm_comp *p = &L->comps[c];
        if (due(p, k))
            continue;
        for (int64_t j = 0; j < p->n_hold; j++)
            row[p->hold[j]] = row[p->hold[j] - L->n_cols];
    }
}

static int step(arm_comp *c, double t, double h)
{
    if (c->version == 3) {
        bool event = false, terminate = false, early = false;
        double last = t;
        return ((do_step3_fn)c->do_step)(c->comp, t, h, true, &event, &terminate, &early, &last);
    }
    return ((do_step_fn)c->do_step)(c->comp, t, h, 1);
}

static int get_outputs(arm_comp *c, double *row, int64_t k, int64_t n_steps)
{
    size_t n = (size_t)c->n_out;
    if (!n || k + c->lead > n_steps)   /* past the stop time: outside the record */
        return 0;
    if (c->version == 3)
        return ((get_float64_fn)c->get_real)(c->comp, c->out_vrs, n, row + c->out_rel, n);
    return ((get_real_fn)c->get_real)(c->comp, c->out_vrs, n, row + c->out_rel);
}

static int get_bool(arm_bool *b, int *value)
{
    if (b->version == 3) {
        bool v = false;
        int st = ((get_bool3_fn)b->get_bool)(b->comp, &b->vr, 1, &v, 1);
        *value = v;
        return st;
    }
    return ((get_bool_fn)b->get_bool)(b->comp, &b->vr, 1, value);
}

static int64_t logged(const arm_loop *L)
{
    int64_t n = 0;
    for (int64_t i = 0; i < L->n_logs; i++)
        n += *L->logs[i];
    return n;
}

static void read_bools(arm_loop *L, int64_t k)
{
    for (int64_t j = 0; j < L->n_bools; j++) {
        arm_bool *b = &L->bools[j];
        int value = 0;
        if (k + b->shift <= L->n_steps && get_bool(b, &value) < 2)
            L->brec[(k + b->shift) * L->n_bools + b->column] = value ? 1 : 0;
    }
}

/* Steps k_from .. k_to - 1 of the master's loop. ARM_DONE, ARM_FAILED (see fail_*) or ARM_END
 * (Jacobi reached the last row, which it does not step). */
int arm_run(arm_loop *L, int64_t k_from, int64_t k_to)
{
    int st;
    for (int64_t k = k_from; k < k_to; k++) {
        double t = L->t0 + (double)k * L->h;
        double *row = L->rec + k * L->n_cols;
        int last = k == L->n_steps;
        int read;
        if (L->multirate)
            hold_rows(L, k, row);
        if (L->jacobi) {
            if (last)
                return ARM_END;
            for (int64_t c = 0; c < L->n_comps; c++)
                if (due(&L->comps[c], k) && (st = set_inputs(&L->comps[c], row, k, L->n_cols)) > 1)
                    return fail(L, k, c, CALL_SET, st);
            for (int64_t c = 0; c < L->n_comps; c++)
                if (due(&L->comps[c], k) && (st = step(&L->comps[c], t, L->comps[c].h)) > 1)
                    return fail(L, k, c, CALL_STEP, st);
            for (int64_t c = 0; c < L->n_comps; c++)
                if (due(&L->comps[c], k) && (st = get_outputs(&L->comps[c], row, k, L->n_steps)) > 1)
                    return fail(L, k, c, CALL_GET, st);
            read = k % L->decimation == 0 || k == L->n_steps - 1;
        } else {
            for (int64_t c = 0; c < L->n_comps; c++) {
                arm_comp *p = &L->comps[c];
                if ((last && p->shift == 1) || !due(p, k))
                    continue;   /* a plant's state at t_N is already in the last row */
                if ((st = set_inputs(p, row, k, L->n_cols)) > 1)
                    return fail(L, k, c, CALL_SET, st);
                if ((st = step(p, t, p->h)) > 1)
                    return fail(L, k, c, CALL_STEP, st);
                if ((st = get_outputs(p, row, k, L->n_steps)) > 1)
                    return fail(L, k, c, CALL_GET, st);
            }
            read = k % L->decimation == 0 || last;
        }
        if (L->n_bools && (read || logged(L) != L->seen)) {
            read_bools(L, k);
            L->seen = logged(L);
        }
    }
    return ARM_DONE;
}

/* The floor: the same set / step / get calls for steps k_from .. k_to - 1 and the Booleans at
 * stored rows, nothing else (no noise, no status checks, no log counts), for `harness bench`. */
int arm_floor(arm_loop *L, int64_t k_from, int64_t k_to)
{
    for (int64_t k = k_from; k < k_to; k++) {
        double t = L->t0 + (double)k * L->h;
        double *row = L->rec + k * L->n_cols;
        for (int64_t c = 0; c < L->n_comps; c++) {
            arm_comp *p = &L->comps[c];
            if (p->n_in && p->direct)
                set_reals(p, row + p->in_rel);
            else if (p->n_in) {
                for (int64_t i = 0; i < p->n_in; i++)
                    p->scratch[i] = row[p->gather[i]];
                set_reals(p, p->scratch);
            }
            step(p, t, L->h);
            get_outputs(p, row, k, L->n_steps);
        }
        if (k % L->decimation == 0)
            for (int64_t j = 0; j < L->n_bools; j++) {
                int value;
                get_bool(&L->bools[j], &value);
            }
    }
    return ARM_DONE;
}
