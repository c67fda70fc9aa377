// libreduce using libgen through a quoted include: against the layering.
#include "libgen/scene/scene.h"
