#include "sweep/geometry/types.h"
