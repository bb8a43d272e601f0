/* A small FMI 2.0 co-simulation master in C, for Linux (dlopen) and Windows (LoadLibrary): it
 * loads the unpacked plant and controller FMUs, runs the closed loop (controller first, 1 ms,
 * 2 s, a 1 rad/s step, the law given as its Integer value) and prints the time, omega,
 * omega_meas and u_cmd every 50 ms with 17 significant digits. Built with gcc for linux64 and
 * with mingw for win64 (run under wine), the two must print the same text.
 *
 *     closed_loop PLANT_DIR CONTROLLER_DIR LAW */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#ifdef _WIN32
#include <windows.h>
#define LIBRARY(dir, id) "%s/binaries/win64/%s.dll"
typedef HMODULE Library;
static Library open_library(const char *path) { return LoadLibraryA(path); }
static void *symbol(Library lib, const char *name) { return (void *)GetProcAddress(lib, name); }
#else
#include <dlfcn.h>
#define LIBRARY(dir, id) "%s/binaries/linux64/%s.so"
typedef void *Library;
static Library open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *symbol(Library lib, const char *name) { return dlsym(lib, name); }
#endif

typedef void *Component;
typedef int Status;
typedef struct {
    void (*logger)(void *, const char *, Status, const char *, const char *, ...);
    void *(*allocate)(size_t, size_t);
    void (*free)(void *);
    void *step_finished;
    void *environment;
} Callbacks;
typedef Component (*Instantiate)(const char *, int, const char *, const char *, const Callbacks *, int, int);
typedef Status (*Setup)(Component, int, double, double, int, double);
typedef Status (*Mode)(Component);
typedef Status (*Reals)(Component, const unsigned *, size_t, double *);
typedef Status (*Integers)(Component, const unsigned *, size_t, int *);
typedef Status (*Step)(Component, double, double, int);

static void logger(void *env, const char *name, Status status, const char *category, const char *message, ...) {
    (void)env;
    fprintf(stderr, "[%s %d %s] %s\n", name, status, category, message);
}

typedef struct {
    Component c;
    Reals get_real, set_real;
    Integers set_integer;
    Mode exit_initialization;
    Step do_step;
} Fmu;

static void check(Status s, const char *what) {
    if (s != 0) {
        fprintf(stderr, "%s returned %d\n", what, s);
        exit(1);
    }
}

/* Read `guid="..."` of the unpacked FMU's modelDescription.xml. */
static void read_guid(const char *dir, char *guid, size_t size) {
    char path[4096], text[1 << 16];
    snprintf(path, sizeof path, "%s/modelDescription.xml", dir);
    FILE *f = fopen(path, "rb");
    if (!f) { fprintf(stderr, "cannot read %s\n", path); exit(1); }
    size_t n = fread(text, 1, sizeof text - 1, f);
    fclose(f);
    text[n] = 0;
    const char *g = strstr(text, "guid=\"");
    if (!g) { fprintf(stderr, "%s has no guid\n", path); exit(1); }
    g += 6;
    size_t k = 0;
    while (g[k] && g[k] != '"' && k + 1 < size) { guid[k] = g[k]; k++; }
    guid[k] = 0;
}

static Fmu load(const char *dir, const char *id, const Callbacks *callbacks) {
    char path[4096], guid[256], uri[4200];
    snprintf(path, sizeof path, LIBRARY(dir, id), dir, id);
    Library lib = open_library(path);
    if (!lib) { fprintf(stderr, "cannot load %s\n", path); exit(1); }
    read_guid(dir, guid, sizeof guid);
    snprintf(uri, sizeof uri, "file:///%s/resources", dir);
    Fmu fmu = {0};
    fmu.c = ((Instantiate)symbol(lib, "fmi2Instantiate"))(id, 1, guid, uri, callbacks, 0, 0);
    if (!fmu.c) { fprintf(stderr, "fmi2Instantiate of %s failed\n", id); exit(1); }
    fmu.get_real = (Reals)symbol(lib, "fmi2GetReal");
    fmu.set_real = (Reals)symbol(lib, "fmi2SetReal");
    fmu.set_integer = (Integers)symbol(lib, "fmi2SetInteger");
    fmu.do_step = (Step)symbol(lib, "fmi2DoStep");
    fmu.exit_initialization = (Mode)symbol(lib, "fmi2ExitInitializationMode");
    check(((Setup)symbol(lib, "fmi2SetupExperiment"))(fmu.c, 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment");
    check(((Mode)symbol(lib, "fmi2EnterInitializationMode"))(fmu.c), "fmi2EnterInitializationMode");
    return fmu;
}

/* The value reference of variable `name`: its position in the variable table, which is the
 * order of the ScalarVariables in modelDescription.xml. */
static unsigned vr(const char *dir, const char *name) {
    char path[4096], needle[256], text[1 << 18];
    snprintf(path, sizeof path, "%s/modelDescription.xml", dir);
    FILE *f = fopen(path, "rb");
    size_t n = fread(text, 1, sizeof text - 1, f);
    fclose(f);
    text[n] = 0;
    snprintf(needle, sizeof needle, "name=\"%s\"", name);
    const char *at = strstr(text, needle);
    if (!at) { fprintf(stderr, "%s has no variable %s\n", dir, name); exit(1); }
    const char *ref = strstr(at, "valueReference=\"");
    return (unsigned)strtoul(ref + 16, NULL, 10);
}

int main(int argc, char **argv) {
    if (argc != 4) { fprintf(stderr, "usage: closed_loop PLANT_DIR CONTROLLER_DIR LAW\n"); return 2; }
    const char *pd = argv[1], *cd = argv[2];
    Callbacks callbacks = {logger, calloc, free, NULL, NULL};
    Fmu plant = load(pd, "GimbalAzimuthPlant", &callbacks);
    Fmu ctl = load(cd, "GimbalRateController", &callbacks);
    unsigned law = vr(cd, "law");
    int value = atoi(argv[3]);
    check(ctl.set_integer(ctl.c, &law, 1, &value), "fmi2SetInteger(law)");
    check(plant.exit_initialization(plant.c), "fmi2ExitInitializationMode(plant)");
    check(ctl.exit_initialization(ctl.c), "fmi2ExitInitializationMode(controller)");
    unsigned measured[3] = {vr(pd, "omega_meas"), vr(pd, "omega_gyro"), vr(pd, "theta")};
    unsigned inputs[4] = {vr(cd, "rate_cmd"), vr(cd, "omega_meas"), vr(cd, "omega_gyro"), vr(cd, "theta")};
    unsigned u_out = vr(cd, "u_cmd"), u_in = vr(pd, "u_cmd"), omega = vr(pd, "omega");
    const double h = 1e-3;
    for (int k = 0; k <= 2000; k++) {
        double t = k * h, m[4] = {1.0, 0, 0, 0}, u, w;
        check(plant.get_real(plant.c, measured, 3, m + 1), "fmi2GetReal(plant)");
        check(ctl.set_real(ctl.c, inputs, 4, m), "fmi2SetReal(controller)");
        check(ctl.do_step(ctl.c, t, h, 1), "fmi2DoStep(controller)");
        check(ctl.get_real(ctl.c, &u_out, 1, &u), "fmi2GetReal(controller)");
        check(plant.set_real(plant.c, &u_in, 1, &u), "fmi2SetReal(plant)");
        check(plant.get_real(plant.c, &omega, 1, &w), "fmi2GetReal(omega)");
        if (k % 50 == 0) printf("%.3f %.17g %.17g %.17g\n", t, w, m[1], u);
        check(plant.do_step(plant.c, t, h, 1), "fmi2DoStep(plant)");
    }
    return 0;
}
