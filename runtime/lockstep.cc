#include "runtime/lockstep.h"
