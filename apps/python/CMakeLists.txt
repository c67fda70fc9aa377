# The Python package fastbsdf (issue 21): the module _fastbsdf (pybind11) and
# its package files, assembled in build/python/fastbsdf so that
# PYTHONPATH=build/python imports it; setup.py installs the same.
# Debian's python3 (which has python3-numpy and python3-pybind11) unless the
# user names another.
if(NOT Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "pybind11 not found: no Python package (apt-get install python3-pybind11)")
  return()
endif()
set(FASTBSDF_PYTHON_DIR ${CMAKE_BINARY_DIR}/python CACHE PATH "Where the Python package is assembled")
pybind11_add_module(_fastbsdf NO_EXTRAS module.cpp generate.cpp)
target_link_libraries(_fastbsdf PRIVATE bsdf::gen)
set_target_properties(_fastbsdf PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${FASTBSDF_PYTHON_DIR}/fastbsdf)
configure_file(fastbsdf/__init__.py ${FASTBSDF_PYTHON_DIR}/fastbsdf/__init__.py COPYONLY)
set(FASTBSDF_PYTHON ${Python_EXECUTABLE} CACHE INTERNAL "The Python the module is built for")
