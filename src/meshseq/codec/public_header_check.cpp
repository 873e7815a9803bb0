// Compiled on its own with only include/ on the include path and no library
// linked: the public header must stand alone on the standard library.
#include "meshseq/meshseq.h"

static_assert(sizeof(meshseq::Triangle) == 3 * sizeof(uint32_t));
