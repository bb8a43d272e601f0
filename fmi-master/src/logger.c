/* The logger callback the master gives every FMU. FMI 2.0 loggers are C-variadic (printf-style
 * messages), which stable Rust cannot define: this formats the message and hands it to
 * fmi_master_log (Rust) with the componentEnvironment, so each message reaches its instance. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

extern void fmi_master_log(void *environment, const char *instance, int status, const char *category,
                           const char *message);

void fmi_master_logger(void *environment, const char *instance, int status, const char *category,
                       const char *message, ...) {
    char local[512];
    va_list args;
    if (message == NULL) return;
    va_start(args, message);
    int length = vsnprintf(local, sizeof local, message, args);
    va_end(args);
    if (length < 0) {
        fmi_master_log(environment, instance, status, category, message);
    } else if ((size_t)length < sizeof local) {
        fmi_master_log(environment, instance, status, category, local);
    } else {
        char *text = malloc((size_t)length + 1);
        if (text == NULL) return;
        va_start(args, message);
        vsnprintf(text, (size_t)length + 1, message, args);
        va_end(args);
        fmi_master_log(environment, instance, status, category, text);
        free(text);
    }
}
