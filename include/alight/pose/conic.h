#pragma once
// Image conics (paper eqs. 1-3): see core/conic.h, which the pose shares with the detector and
// the renderer.

#include "alight/core/conic.h"
