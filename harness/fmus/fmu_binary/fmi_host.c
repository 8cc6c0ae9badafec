/*
 * fmi_host: a plain FMI 2.0 / 3.0 co-simulation host in C, for `python -m harness validate`
 * (harness/interop/c_host.py) and tests/interop/test_c_host.py.
 *
 * It loads one or more FMU binaries (each FMI 2.0 or 3.0, told by the symbols it exports),
 * nothing else: no libpython, no PYTHONHOME. It instantiates each, sets parameters in
 * initialization mode, passes connected values twice there (as harness.cosim.master does),
 * and then steps the FMUs in the order given, Gauss-Seidel: each takes its connected
 * inputs from the outputs published before it, steps over [t_k, t_k + h], and publishes.
 * It prints the chosen outputs after initialization and after every step.
 *
 * Build:  cc -std=c99 -O2 -Wall -I <fmpy>/c-code -o fmi_host fmi_host.c -ldl
 *
 * Usage:  fmi_host [options] N H LIB URI TOKEN [LIB URI TOKEN]...
 *   LIB URI TOKEN  an FMU: its binary, its resources as a file: URI (FMI 2.0) or a folder
 *                  path (FMI 3.0), its GUID / instantiation token; FMUs are numbered from 0
 *   -P i:vr=x      a Float64 (Real) set on FMU i in initialization mode
 *   -Q i:vr=n      an Int32 (Integer) likewise;  -B i:vr=0|1 a Boolean;  -S i:vr=text a String
 *   -I i:vr=x      a Float64 input of FMU i, set after initialization and held
 *   -C i:vr=j:vr   before each step of FMU i, its input vr takes FMU j's output vr
 *   -O i:vr        a Float64 printed on each line, in the order given
 *   -r R           run the whole simulation R times in this process (instantiate .. free)
 *   -u             between runs, dlclose and dlopen every library again
 *   -e             end with exit() after freeing, as any program (default: return from main)
 *
 * Output (stdout): a line "run r" before each run, then one line after initialization
 * (k = 0) and one per step: "k t status out...", numbers as %.17g, status the worst
 * doStep status of the step. Log messages go to stderr, prefixed "[fmu]".
 * Exit status: 0 every call returned OK, 1 a call did not, 2 usage, 3 a library could not
 * be loaded or lacks a function.
 */
#define _POSIX_C_SOURCE 200809L
#include <dlfcn.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fmi2FunctionTypes.h"
#include "fmi3FunctionTypes.h"

#define MAXF 8
#define MAXV 128

typedef struct { int fmu; unsigned vr; char kind; double x; const char *text; } Set;
typedef struct { int dst; unsigned dvr; int src; unsigned svr; } Link;
typedef struct { int fmu; unsigned vr; } Out;

typedef struct {
    const char *lib, *uri, *token;
    void *handle;
    int version;
    void *inst;
    /* FMI 2.0 */
    fmi2InstantiateTYPE *i2;
    fmi2FreeInstanceTYPE *free2;
    fmi2SetupExperimentTYPE *setup2;
    fmi2EnterInitializationModeTYPE *enter2;
    fmi2ExitInitializationModeTYPE *exit2;
    fmi2TerminateTYPE *term2;
    fmi2SetRealTYPE *setr2;
    fmi2SetIntegerTYPE *seti2;
    fmi2SetBooleanTYPE *setb2;
    fmi2SetStringTYPE *sets2;
    fmi2GetRealTYPE *getr2;
    fmi2DoStepTYPE *step2;
    /* FMI 3.0 */
    fmi3InstantiateCoSimulationTYPE *i3;
    fmi3FreeInstanceTYPE *free3;
    fmi3EnterInitializationModeTYPE *enter3;
    fmi3ExitInitializationModeTYPE *exit3;
    fmi3TerminateTYPE *term3;
    fmi3SetFloat64TYPE *setr3;
    fmi3SetInt32TYPE *seti3;
    fmi3SetBooleanTYPE *setb3;
    fmi3SetStringTYPE *sets3;
    fmi3GetFloat64TYPE *getr3;
    fmi3DoStepTYPE *step3;
} Fmu;

static Fmu fmus[MAXF];
static int nf;

static void log_fmi2(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                 fmi2String message, ...)
{
    va_list args;
    (void)env;
    fprintf(stderr, "[fmu] %s status %d %s: ", instance ? instance : "?", (int)status, category ? category : "");
    va_start(args, message);
    vfprintf(stderr, message ? message : "", args);
    va_end(args);
    fputc('\n', stderr);
}

static void log_fmi3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message)
{
    fprintf(stderr, "[fmu] %s status %d %s: %s\n", env ? (const char *)env : "?", (int)status,
            category ? category : "", message ? message : "");
}

static void *need(void *lib, const char *name)
{
    void *f = dlsym(lib, name);
    if (!f) {
        fprintf(stderr, "fmi_host: missing %s: %s\n", name, dlerror());
        exit(3);
    }
    return f;
}

static void open_fmu(Fmu *f)
{
    f->handle = dlopen(f->lib, RTLD_NOW | RTLD_LOCAL);
    if (!f->handle) {
        fprintf(stderr, "fmi_host: cannot load %s: %s\n", f->lib, dlerror());
        exit(3);
    }
    void *h = f->handle;
    if (dlsym(h, "fmi3GetVersion")) {
        f->version = 3;
        f->i3 = need(h, "fmi3InstantiateCoSimulation");
        f->free3 = need(h, "fmi3FreeInstance");
        f->enter3 = need(h, "fmi3EnterInitializationMode");
        f->exit3 = need(h, "fmi3ExitInitializationMode");
        f->term3 = need(h, "fmi3Terminate");
        f->setr3 = need(h, "fmi3SetFloat64");
        f->seti3 = need(h, "fmi3SetInt32");
        f->setb3 = need(h, "fmi3SetBoolean");
        f->sets3 = need(h, "fmi3SetString");
        f->getr3 = need(h, "fmi3GetFloat64");
        f->step3 = need(h, "fmi3DoStep");
    } else {
        f->version = 2;
        f->i2 = need(h, "fmi2Instantiate");
        f->free2 = need(h, "fmi2FreeInstance");
        f->setup2 = need(h, "fmi2SetupExperiment");
        f->enter2 = need(h, "fmi2EnterInitializationMode");
        f->exit2 = need(h, "fmi2ExitInitializationMode");
        f->term2 = need(h, "fmi2Terminate");
        f->setr2 = need(h, "fmi2SetReal");
        f->seti2 = need(h, "fmi2SetInteger");
        f->setb2 = need(h, "fmi2SetBoolean");
        f->sets2 = need(h, "fmi2SetString");
        f->getr2 = need(h, "fmi2GetReal");
        f->step2 = need(h, "fmi2DoStep");
    }
}

static int set_real(Fmu *f, unsigned vr, double x)
{
    return f->version == 3 ? f->setr3(f->inst, &vr, 1, &x, 1) : f->setr2(f->inst, &vr, 1, &x);
}

static double get_real(Fmu *f, unsigned vr, int *status)
{
    double x = 0.0;
    int s = f->version == 3 ? f->getr3(f->inst, &vr, 1, &x, 1) : f->getr2(f->inst, &vr, 1, &x);
    if (s > *status) *status = s;
    return x;
}

static int set_one(const Set *p)
{
    Fmu *f = &fmus[p->fmu];
    unsigned vr = p->vr;
    if (p->kind == 'P' || p->kind == 'I') return set_real(f, vr, p->x);
    if (p->kind == 'Q') {
        int v = (int)p->x;
        return f->version == 3 ? f->seti3(f->inst, &vr, 1, &v, 1) : f->seti2(f->inst, &vr, 1, &v);
    }
    if (p->kind == 'B') {
        if (f->version == 3) {
            bool v = p->x != 0.0;
            return f->setb3(f->inst, &vr, 1, &v, 1);
        }
        int v = p->x != 0.0;
        return f->setb2(f->inst, &vr, 1, &v);
    }
    return f->version == 3 ? f->sets3(f->inst, &vr, 1, &p->text, 1) : f->sets2(f->inst, &vr, 1, &p->text);
}

static void usage(void)
{
    fprintf(stderr, "usage: fmi_host [-P|-Q|-B|-S|-I i:vr=value]... [-C i:vr=j:vr]... [-O i:vr]... [-r R] [-u] "
                    "[-e] N H LIB URI TOKEN [LIB URI TOKEN]...\n");
    exit(2);
}

static int parse_ref(const char *s, int *fmu, unsigned *vr, const char **rest)
{
    char *end;
    long i = strtol(s, &end, 10);
    if (end == s || *end != ':' || i < 0 || i >= MAXF) return 0;
    unsigned long v = strtoul(end + 1, &end, 10);
    *fmu = (int)i;
    *vr = (unsigned)v;
    *rest = end;
    return 1;
}

static const char *names[MAXF] = {"fmu0", "fmu1", "fmu2", "fmu3", "fmu4", "fmu5", "fmu6", "fmu7"};

/* One whole run: instantiate, initialize, N steps, terminate, free. 0 if every call was OK. */
static int simulate(long n, double h, Set *sets, int ns, Link *links, int nl, Out *outs, int no)
{
    int failed = 0, s;
    fmi2CallbackFunctions callbacks = {log_fmi2, calloc, free, NULL, NULL};
    for (int i = 0; i < nf; i++) {
        Fmu *f = &fmus[i];
        f->inst = f->version == 3
            ? f->i3(names[i], f->token, f->uri, fmi3False, fmi3True, fmi3False, fmi3False, NULL, 0,
                    (fmi3InstanceEnvironment)names[i], log_fmi3, NULL)
            : f->i2(names[i], fmi2CoSimulation, f->token, f->uri, &callbacks, fmi2False, fmi2True);
        if (!f->inst) {
            fprintf(stderr, "fmi_host: FMU %d (%s) did not instantiate\n", i, f->lib);
            for (int j = 0; j < i; j++)
                fmus[j].version == 3 ? fmus[j].free3(fmus[j].inst) : fmus[j].free2(fmus[j].inst);
            return 1;
        }
        s = f->version == 3 ? f->enter3(f->inst, fmi3False, 0.0, 0.0, fmi3False, 0.0)
                            : (f->setup2(f->inst, fmi2False, 0.0, 0.0, fmi2False, 0.0) | f->enter2(f->inst));
        failed |= s != 0;
    }
    for (int p = 0; p < ns; p++)
        if (sets[p].kind != 'I') failed |= set_one(&sets[p]) != 0;
    for (int pass = 0; pass < 2; pass++)
        for (int l = 0; l < nl; l++) {
            int st = 0;
            double x = get_real(&fmus[links[l].src], links[l].svr, &st);
            failed |= st != 0 || set_real(&fmus[links[l].dst], links[l].dvr, x) != 0;
        }
    for (int i = 0; i < nf; i++)
        failed |= (fmus[i].version == 3 ? fmus[i].exit3(fmus[i].inst) : fmus[i].exit2(fmus[i].inst)) != 0;
    for (int p = 0; p < ns; p++)
        if (sets[p].kind == 'I') failed |= set_one(&sets[p]) != 0;
    for (long k = 0; k <= n; k++) {
        int worst = 0;
        if (k > 0) {
            double t = (k - 1) * h;     /* communication points k h: no accumulated rounding */
            for (int i = 0; i < nf && worst < 2; i++) {
                Fmu *f = &fmus[i];
                for (int l = 0; l < nl; l++)
                    if (links[l].dst == i) {
                        int st = 0;
                        double x = get_real(&fmus[links[l].src], links[l].svr, &st);
                        if (st > worst) worst = st;
                        st = set_real(f, links[l].dvr, x);
                        if (st > worst) worst = st;
                    }
                if (f->version == 3) {
                    bool event = false, stop = false, early = false;
                    double last = 0.0;
                    s = f->step3(f->inst, t, h, fmi3True, &event, &stop, &early, &last);
                } else {
                    s = f->step2(f->inst, t, h, fmi2True);
                }
                if (s > worst) worst = s;
            }
        }
        int st = 0;
        printf("%ld %.17g %d", k, k * h, worst);
        for (int o = 0; o < no; o++) printf(" %.17g", get_real(&fmus[outs[o].fmu], outs[o].vr, &st));
        putchar('\n');
        if (st > worst) worst = st;
        if (worst) {
            fprintf(stderr, "fmi_host: step %ld answered status %d\n", k, worst);
            failed = 1;
            if (worst >= 2) break;
        }
    }
    for (int i = 0; i < nf; i++) {
        Fmu *f = &fmus[i];
        failed |= (f->version == 3 ? f->term3(f->inst) : f->term2(f->inst)) != 0;
        f->version == 3 ? f->free3(f->inst) : f->free2(f->inst);
        f->inst = NULL;
    }
    return failed;
}

int main(int argc, char **argv)
{
    static Set sets[MAXV];
    static Link links[MAXV];
    static Out outs[MAXV];
    int ns = 0, nl = 0, no = 0, opt, repeats = 1, reload = 0, use_exit = 0;
    const char *rest;
    while ((opt = getopt(argc, argv, "P:Q:B:S:I:C:O:r:ue")) != -1) {
        switch (opt) {
        case 'P': case 'Q': case 'B': case 'S': case 'I':
            if (ns == MAXV || !parse_ref(optarg, &sets[ns].fmu, &sets[ns].vr, &rest) || *rest != '=') usage();
            sets[ns].kind = (char)opt;
            sets[ns].text = rest + 1;
            sets[ns].x = strtod(rest + 1, NULL);
            ns++;
            break;
        case 'C':
            if (nl == MAXV || !parse_ref(optarg, &links[nl].dst, &links[nl].dvr, &rest) || *rest != '='
                || !parse_ref(rest + 1, &links[nl].src, &links[nl].svr, &rest) || *rest) usage();
            nl++;
            break;
        case 'O':
            if (no == MAXV || !parse_ref(optarg, &outs[no].fmu, &outs[no].vr, &rest) || *rest) usage();
            no++;
            break;
        case 'r': repeats = atoi(optarg); break;
        case 'u': reload = 1; break;
        case 'e': use_exit = 1; break;
        default: usage();
        }
    }
    int left = argc - optind;
    if (left < 5 || (left - 2) % 3 != 0 || (left - 2) / 3 > MAXF) usage();
    long n = strtol(argv[optind], NULL, 10);
    double h = strtod(argv[optind + 1], NULL);
    nf = (left - 2) / 3;
    for (int i = 0; i < nf; i++) {
        fmus[i].lib = argv[optind + 2 + 3 * i];
        fmus[i].uri = argv[optind + 3 + 3 * i];
        fmus[i].token = argv[optind + 4 + 3 * i];
    }
    for (int p = 0; p < ns; p++) if (sets[p].fmu >= nf) usage();
    for (int l = 0; l < nl; l++) if (links[l].dst >= nf || links[l].src >= nf) usage();
    for (int o = 0; o < no; o++) if (outs[o].fmu >= nf) usage();
    for (int i = 0; i < nf; i++) open_fmu(&fmus[i]);
    int failed = 0;
    for (int r = 0; r < repeats; r++) {
        if (r > 0 && reload)
            for (int i = 0; i < nf; i++) {
                if (dlclose(fmus[i].handle) != 0) {
                    fprintf(stderr, "fmi_host: dlclose %s: %s\n", fmus[i].lib, dlerror());
                    return 3;
                }
                open_fmu(&fmus[i]);
            }
        printf("run %d\n", r);
        failed |= simulate(n, h, sets, ns, links, nl, outs, no);
    }
    fflush(stdout);
    if (use_exit) exit(failed ? 1 : 0);
    return failed ? 1 : 0;
}
