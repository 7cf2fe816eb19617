// The one translation unit that compiles tinygltf (a header-only library; Debian's shared
// build does not match its own header's class layout). Images are never decoded or
// encoded here, so stb is left out (TINYGLTF_NO_STB_IMAGE* on the codec target).
#define TINYGLTF_IMPLEMENTATION
#include <tiny_gltf.h>
