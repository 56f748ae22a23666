/* ODE's error, debug and message handlers, formatted here (they receive a va_list, which Rust
 * cannot take) and handed to the Rust side, activepi_ode_report in src/physics/sim.rs
 * (docs/batting-scene.md §3.1 "ranges"). Kinds: 0 error, 1 internal error (debug), 2 message. */
#include <stdarg.h>
#include <stdio.h>
#include <ode/ode.h>

extern void activepi_ode_report(int kind, int num, const char *text);

static void report(int kind, int num, const char *msg, va_list ap) {
    char text[512];
    vsnprintf(text, sizeof text, msg, ap);
    activepi_ode_report(kind, num, text);
}

static void on_error(int num, const char *msg, va_list ap) { report(0, num, msg, ap); }
static void on_debug(int num, const char *msg, va_list ap) { report(1, num, msg, ap); }
static void on_message(int num, const char *msg, va_list ap) { report(2, num, msg, ap); }

void activepi_install_ode_handlers(void) {
    dSetErrorHandler(on_error);
    dSetDebugHandler(on_debug);
    dSetMessageHandler(on_message);
}
