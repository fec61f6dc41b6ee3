#include "tests/core/alloc_guard.cc"  // the counting operator new for this binary
