// A reader that uses the scene stage and its own private header: allowed.
#include <libgen/scene/scene.h>
#include <libreduce/core/error.h>
#include "text_io.h"
#include <vector>
