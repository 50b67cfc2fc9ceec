// tinyobjloader's implementation (the header of Debian's libtinyobjloader-dev),
// compiled into the OBJ harness with the fuzzing instrumentation. The double-precision
// build, as trj_base links (TINYOBJLOADER_USE_DOUBLE is set by CMake).
#define TINYOBJLOADER_IMPLEMENTATION
#include <tiny_obj_loader.h>
