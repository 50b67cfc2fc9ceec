// fuzz_mesh: readMeshFromMemory (assimp's PLY, STL, OFF, glTF/GLB, FBX and Collada
// readers, then trj's scene flattening and checks) on the input after its first
// byte, which picks the format. Failure: see entry_points.hpp; the contract checked
// is trj::fuzz::mesh's.
#include "harness.hpp"

TRJ_FUZZ_HARNESS(trj::fuzz::mesh)
