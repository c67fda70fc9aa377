# fastbsdf_stage_check(<target> <library folder> <libgen|libreduce> <stages...>):
# a target, built with everything, that fails when a file includes a header of a
# later stage (cmake/check_stage_order.cmake). The library's stage targets depend
# on it, so a wrong include stops the build before anything is compiled.
function(fastbsdf_stage_check target root lib)
  string(REPLACE ";" "," stages "${ARGN}")
  add_custom_target(${target} ALL
    COMMAND ${CMAKE_COMMAND} -DSTAGE_ROOT=${root} -DSTAGE_LIB=${lib} -DSTAGE_LIST=${stages}
            -P ${PROJECT_SOURCE_DIR}/cmake/check_stage_order.cmake
    COMMENT "Checking the stage order of ${lib} (${stages})"
    VERBATIM)
endfunction()
