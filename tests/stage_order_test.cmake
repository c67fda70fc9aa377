# The stage-order check (cmake/check_stage_order.cmake) passes on libgen and
# libreduce as they are, and catches every kind of wrong include in the
# fixtures of tests/data/stage_order: a scene file that includes a reader with
# angle brackets, a later stage's private header by a relative quoted path, a
# path that climbs out of its stage with "..", libreduce including libgen with
# quotes, and a source outside every stage folder; allowed includes stay quiet.
#   cmake -DROOT=<project> -DGEN_STAGES=a,b,.. -DREDUCE_STAGES=a,b,.. -P tests/stage_order_test.cmake
set(check ${ROOT}/cmake/check_stage_order.cmake)
function(run_check root lib stages out_rc out_err)
  execute_process(COMMAND ${CMAKE_COMMAND} -DSTAGE_ROOT=${root} -DSTAGE_LIB=${lib} -DSTAGE_LIST=${stages}
                  -P ${check} RESULT_VARIABLE rc ERROR_VARIABLE err)
  set(${out_rc} ${rc} PARENT_SCOPE)
  set(${out_err} "${err}" PARENT_SCOPE)
endfunction()
run_check(${ROOT}/libgen libgen "${GEN_STAGES}" rc err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the stage check fails on libgen itself:\n${err}")
endif()
run_check(${ROOT}/libreduce libreduce "${REDUCE_STAGES}" rc err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the stage check fails on libreduce itself:\n${err}")
endif()

set(fx ${ROOT}/tests/data/stage_order)
run_check(${fx}/libgen libgen "scene,io" rc err)
if(rc EQUAL 0)
  message(FATAL_ERROR "the fixture's wrong includes were not caught")
endif()
foreach(expect
    "scene/bad.cpp: #include <libgen/io/mgf_reader.h> (stage 'scene' may not use the later stage 'io')"
    "scene/bad.cpp: #include \"../io/text_io.h\" (stage 'scene' may not use the later stage 'io')"
    "scene/bad.cpp: #  include \"libgen/scene/../io/mgf_reader.h\" (stage 'scene' may not use the later stage 'io')"
    "src/stray.cc: outside the stage folders")
  string(FIND "${err}" "${expect}" pos)
  if(pos LESS 0)
    message(FATAL_ERROR "not reported: ${expect}\nreport:\n${err}")
  endif()
endforeach()
if(err MATCHES "good.cpp" OR err MATCHES "scene/scene.h>")
  message(FATAL_ERROR "an allowed include was reported:\n${err}")
endif()
run_check(${fx}/libreduce libreduce "core" rc err)
string(FIND "${err}" "core/uses_gen.cpp: #include \"libgen/scene/scene.h\" (libreduce may not use libgen)" pos)
if(rc EQUAL 0 OR pos LESS 0)
  message(FATAL_ERROR "libreduce including libgen was not caught:\n${err}")
endif()
message(STATUS "stage order: both libraries clean, every wrong include of the fixtures caught")
