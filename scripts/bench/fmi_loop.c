/* A plain C FMI 2.0 co-simulation loop, for benchmarking an FMU's fmi2DoStep without any master
 * overhead: loads the FMU's shared library, instantiates it, then times `steps` calls of
 * fmi2SetReal(u_cmd) + fmi2DoStep + fmi2GetReal / fmi2GetBoolean(outputs).
 *
 *   fmi_loop LIBRARY GUID STEPS STEP_SIZE AMPLITUDE FREQ_HZ OFFSET VR_INPUT [VR_OUT ...]
 *       [-- VALUE_REFERENCE:VALUE ...]
 *
 * An output written bN is the Boolean of value reference N (read one call per Boolean, the
 * Reals in one call).
 * The input is AMPLITUDE * sin(2 pi FREQ_HZ t) + OFFSET. Parameters after "--" are set as Reals
 * before initialisation (value reference and value). Prints one JSON object: nanoseconds per
 * step and a checksum of the outputs (so that nothing is optimised away and runs can be compared).
 */
#define _POSIX_C_SOURCE 199309L
#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef void *fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef int fmi2Status;
typedef struct {
    void (*logger)(void *, const char *, fmi2Status, const char *, const char *, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, fmi2Status);
    void *componentEnvironment;
} fmi2CallbackFunctions;

static void logger(void *env, const char *name, fmi2Status status, const char *category,
                   const char *message, ...) {
    (void)env;
    if (status >= 2) {
        va_list args;
        va_start(args, message);
        fprintf(stderr, "[%s] %s: ", name, category);
        vfprintf(stderr, message, args);
        fprintf(stderr, "\n");
        va_end(args);
    }
}

static void *symbol(void *lib, const char *name) {
    void *f = dlsym(lib, name);
    if (!f) {
        fprintf(stderr, "error: %s: %s\n", name, dlerror());
        exit(2);
    }
    return f;
}

static void check(fmi2Status status, const char *what) {
    if (status > 1) {
        fprintf(stderr, "error: %s returned status %d\n", what, status);
        exit(2);
    }
}

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

int main(int argc, char **argv) {
    if (argc < 9) {
        fprintf(stderr, "usage: %s LIBRARY GUID STEPS STEP_SIZE AMPLITUDE FREQ_HZ OFFSET VR_INPUT [VR_OUT ...] [-- VR:VALUE ...]\n", argv[0]);
        return 2;
    }
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "error: %s\n", dlerror());
        return 2;
    }
    long steps = atol(argv[3]);
    double h = atof(argv[4]), amplitude = atof(argv[5]), freq = atof(argv[6]), offset = atof(argv[7]);
    fmi2ValueReference input = (fmi2ValueReference)atol(argv[8]);
    fmi2ValueReference outputs[64], booleans[64];
    size_t n_out = 0, n_bool = 0;
    int k = 9;
    for (; k < argc && strcmp(argv[k], "--") != 0 && n_out < 64 && n_bool < 64; k++) {
        if (argv[k][0] == 'b') booleans[n_bool++] = (fmi2ValueReference)atol(argv[k] + 1);
        else outputs[n_out++] = (fmi2ValueReference)atol(argv[k]);
    }

    fmi2Component (*instantiate)(const char *, int, const char *, const char *, const fmi2CallbackFunctions *, int, int) = symbol(lib, "fmi2Instantiate");
    fmi2Status (*setup)(fmi2Component, int, double, double, int, double) = symbol(lib, "fmi2SetupExperiment");
    fmi2Status (*enter)(fmi2Component) = symbol(lib, "fmi2EnterInitializationMode");
    fmi2Status (*exit_init)(fmi2Component) = symbol(lib, "fmi2ExitInitializationMode");
    fmi2Status (*set_real)(fmi2Component, const fmi2ValueReference *, size_t, const double *) = symbol(lib, "fmi2SetReal");
    fmi2Status (*get_real)(fmi2Component, const fmi2ValueReference *, size_t, double *) = symbol(lib, "fmi2GetReal");
    fmi2Status (*get_boolean)(fmi2Component, const fmi2ValueReference *, size_t, int *) = symbol(lib, "fmi2GetBoolean");
    fmi2Status (*do_step)(fmi2Component, double, double, int) = symbol(lib, "fmi2DoStep");
    void (*free_instance)(fmi2Component) = symbol(lib, "fmi2FreeInstance");

    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component c = instantiate("bench", 1, argv[2], "", &callbacks, 0, 0);
    if (!c) {
        fprintf(stderr, "error: fmi2Instantiate failed\n");
        return 2;
    }
    check(setup(c, 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment");
    check(enter(c), "fmi2EnterInitializationMode");
    for (k++; k < argc; k++) {
        fmi2ValueReference vr = (fmi2ValueReference)atol(argv[k]);
        const char *colon = strchr(argv[k], ':');
        double value = colon ? atof(colon + 1) : 0.0;
        check(set_real(c, &vr, 1, &value), argv[k]);
    }
    check(exit_init(c), "fmi2ExitInitializationMode");

    double values[64], checksum = 0.0, w = 6.283185307179586 * freq;
    double start = now();
    for (long i = 0; i < steps; i++) {
        double t = i * h, u = amplitude * sin(w * t) + offset;
        check(set_real(c, &input, 1, &u), "fmi2SetReal");
        check(do_step(c, t, h, 1), "fmi2DoStep");
        if (n_out > 0) {
            check(get_real(c, outputs, n_out, values), "fmi2GetReal");
            checksum += values[0];
        }
        for (size_t b = 0; b < n_bool; b++) {
            int flag;
            check(get_boolean(c, &booleans[b], 1, &flag), "fmi2GetBoolean");
            checksum += flag;
        }
    }
    double elapsed = now() - start;
    printf("{\"ns_per_step\": %.3f, \"steps\": %ld, \"outputs\": %zu, \"checksum\": %.17g}\n",
           1e9 * elapsed / steps, steps, n_out + n_bool, checksum);
    free_instance(c);
    return 0;
}
