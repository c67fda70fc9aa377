// A reader that uses the scene stage: allowed.
#include <libgen/scene/scene.h>
#include <libreduce/core/error.h>
