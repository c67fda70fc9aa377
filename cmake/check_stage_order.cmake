# Fails when a file of a library stage includes a header of a later stage of the
# same library, when libreduce includes libgen, or when a source or header lies
# outside the stage folders (ARCHITECTURE.md: dependencies run one way, apps ->
# libgen -> libreduce, and inside a library from each stage to the stages before
# it only).
#
# Both include forms are read: <lib/stage/x.h> and "lib/stage/x.h" by their
# stage folder, and a quoted relative path ("x.h", "../io/x.h") by the folder it
# resolves to from the including file. Files: *.h *.hpp *.inl *.cpp *.cc under
# include/<lib>/ and src/.
#
# Run as cmake -DSTAGE_ROOT=<library folder> -DSTAGE_LIB=libgen|libreduce
# -DSTAGE_LIST=<stages in order, comma-separated> -P check_stage_order.cmake: by
# each library's check target on every build (fastbsdf_stage_check in
# cmake/stages.cmake), and by the test that shows wrong includes are caught.
string(REPLACE "," ";" STAGE_LIST "${STAGE_LIST}")
set(_violations "")
set(_exts h hpp inl cpp cc)

# The stage index of a path below STAGE_ROOT (-1 outside every stage folder).
function(_stage_of path out)
  set(idx -1)
  set(i 0)
  foreach(st IN LISTS STAGE_LIST)
    foreach(prefix "${STAGE_ROOT}/include/${STAGE_LIB}/${st}/" "${STAGE_ROOT}/src/${st}/")
      string(FIND "${path}" "${prefix}" pos)
      if(pos EQUAL 0)
        set(idx ${i})
      endif()
    endforeach()
    math(EXPR i "${i} + 1")
  endforeach()
  set(${out} ${idx} PARENT_SCOPE)
endfunction()

set(_globs "")
foreach(ext IN LISTS _exts)
  list(APPEND _globs "${STAGE_ROOT}/include/*.${ext}" "${STAGE_ROOT}/src/*.${ext}")
endforeach()
file(GLOB_RECURSE _files ${_globs})
foreach(_file IN LISTS _files)
  _stage_of("${_file}" _index)
  if(_index LESS 0)
    string(APPEND _violations "\n  ${_file}: outside the stage folders")
    continue()
  endif()
  list(GET STAGE_LIST ${_index} _stage)
  get_filename_component(_dir "${_file}" DIRECTORY)
  file(STRINGS "${_file}" _lines REGEX "^[ \t]*#[ \t]*include[ \t]*[<\"]")
  foreach(_line IN LISTS _lines)
    string(REGEX MATCH "[<\"]([^>\"]+)[>\"]" _m "${_line}")
    set(_inc "${CMAKE_MATCH_1}")
    set(_target_index -2)  # -2: not a project header
    if(_inc MATCHES "^(libgen|libreduce)/")
      string(REGEX MATCH "^(lib[a-z]+)/(.*)$" _m2 "${_inc}")
      set(_lib "${CMAKE_MATCH_1}")
      get_filename_component(_norm "/${CMAKE_MATCH_2}" ABSOLUTE)  # resolves any ".."
      if(NOT _lib STREQUAL STAGE_LIB)
        if(STAGE_LIB STREQUAL "libreduce")
          string(APPEND _violations "\n  ${_file}: ${_line} (libreduce may not use libgen)")
        endif()
        continue()
      endif()
      _stage_of("${STAGE_ROOT}/include/${STAGE_LIB}${_norm}" _target_index)
    elseif(_line MATCHES "\"")
      get_filename_component(_abs "${_dir}/${_inc}" ABSOLUTE)
      if(EXISTS "${_abs}" OR _inc MATCHES "/")
        string(FIND "${_abs}" "${STAGE_ROOT}/" _in_root)
        if(_in_root EQUAL 0)
          _stage_of("${_abs}" _target_index)
        endif()
      endif()
    endif()
    if(_target_index EQUAL -1)
      string(APPEND _violations "\n  ${_file}: ${_line} (not in a stage folder)")
    elseif(_target_index GREATER _index)
      list(GET STAGE_LIST ${_target_index} _target)
      string(APPEND _violations "\n  ${_file}: ${_line} (stage '${_stage}' may not use the later stage '${_target}')")
    endif()
  endforeach()
endforeach()
if(NOT _violations STREQUAL "")
  message(FATAL_ERROR "${STAGE_LIB}: includes against the stage order (${STAGE_LIST}):${_violations}")
endif()
