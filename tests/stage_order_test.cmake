# The stage-order check (cmake/check_stage_order.cmake) passes on libgen and
# libreduce as they are, and catches an include that runs against the order in
# the fixture tests/data/stage_order (a scene file that includes a reader),
# naming the file and the stages.
#   cmake -DROOT=<project folder> -P tests/stage_order_test.cmake
set(check ${ROOT}/cmake/check_stage_order.cmake)
foreach(spec "libgen|scene,io,trace,generate,package" "libreduce|core,basis,tree,xml,bsdf")
  string(REPLACE "|" ";" spec "${spec}")
  list(GET spec 0 lib)
  list(GET spec 1 stages)
  execute_process(COMMAND ${CMAKE_COMMAND} -DSTAGE_ROOT=${ROOT}/${lib} -DSTAGE_LIB=${lib} -DSTAGE_LIST=${stages}
                  -P ${check} RESULT_VARIABLE rc ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "the stage check fails on ${lib} itself:\n${err}")
  endif()
endforeach()
execute_process(COMMAND ${CMAKE_COMMAND} -DSTAGE_ROOT=${ROOT}/tests/data/stage_order/libgen -DSTAGE_LIB=libgen
                -DSTAGE_LIST=scene,io -P ${check} RESULT_VARIABLE rc ERROR_VARIABLE err)
if(rc EQUAL 0)
  message(FATAL_ERROR "a scene file including a reader was not caught")
endif()
if(NOT err MATCHES "scene/bad.cpp: #include <libgen/io/mgf_reader.h> \\(stage 'scene' may not use the later stage 'io'\\)")
  message(FATAL_ERROR "unexpected message:\n${err}")
endif()
if(err MATCHES "good.cpp")
  message(FATAL_ERROR "an allowed include was reported:\n${err}")
endif()
message(STATUS "stage order: 2 libraries clean, the wrong include caught")
