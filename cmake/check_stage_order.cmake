# Fails when a source or header of a library stage includes a header of a later
# stage of the same library, or when libreduce includes libgen (ARCHITECTURE.md:
# dependencies run one way, apps -> libgen -> libreduce, and inside a library
# from each stage to the stages before it only).
#
# Run as cmake -DSTAGE_ROOT=<library folder> -DSTAGE_LIB=libgen|libreduce
# -DSTAGE_LIST=<stages in order, comma-separated> -P check_stage_order.cmake: by
# each library's check target on every build (fastbsdf_stage_check in
# cmake/stages.cmake), and by the test that shows a wrong include is caught.
string(REPLACE "," ";" STAGE_LIST "${STAGE_LIST}")
set(_violations "")
set(_index 0)
foreach(_stage IN LISTS STAGE_LIST)
  file(GLOB_RECURSE _files
       "${STAGE_ROOT}/include/${STAGE_LIB}/${_stage}/*.h"
       "${STAGE_ROOT}/src/${_stage}/*.h"
       "${STAGE_ROOT}/src/${_stage}/*.cpp")
  foreach(_file IN LISTS _files)
    file(STRINGS "${_file}" _lines REGEX "^[ \t]*#[ \t]*include[ \t]*<lib(gen|reduce)/")
    foreach(_line IN LISTS _lines)
      string(REGEX MATCH "<(lib[a-z]+)/([a-z_]+)/" _m "${_line}")
      set(_lib "${CMAKE_MATCH_1}")
      set(_target "${CMAKE_MATCH_2}")
      if(_lib STREQUAL "")
        string(APPEND _violations "\n  ${_file}: ${_line} (not in a stage folder)")
      elseif(NOT _lib STREQUAL STAGE_LIB)
        if(STAGE_LIB STREQUAL "libreduce")
          string(APPEND _violations "\n  ${_file}: ${_line} (libreduce may not use libgen)")
        endif()
      else()
        list(FIND STAGE_LIST "${_target}" _ti)
        if(_ti LESS 0)
          string(APPEND _violations "\n  ${_file}: ${_line} (no stage '${_target}')")
        elseif(_ti GREATER _index)
          string(APPEND _violations "\n  ${_file}: ${_line} (stage '${_stage}' may not use the later stage '${_target}')")
        endif()
      endif()
    endforeach()
  endforeach()
  math(EXPR _index "${_index} + 1")
endforeach()
if(NOT _violations STREQUAL "")
  message(FATAL_ERROR "${STAGE_LIB}: includes against the stage order (${STAGE_LIST}):${_violations}")
endif()
