// A scene file that uses a reader and a private io header: against the stage order
// (tests/stage_order_test.cmake).
#include <libgen/io/mgf_reader.h>
#include "../io/text_io.h"
#  include "libgen/scene/../io/mgf_reader.h"
#include <libgen/scene/scene.h>
