/* The C side that bindgen reads: Debian's Open Dynamics Engine (libode-dev, double precision). */
#include <ode/ode.h>
