// A scene file that uses a reader: against the stage order (tests/stage_order_test.cmake).
#include <libgen/io/mgf_reader.h>
#include <libgen/scene/scene.h>
