# Installation (issue 21): cmake --install build --prefix P puts
#   P/bin            every tool under our names
#   P/share/man/man1 a man page per tool, made from its --help text (man_page.cmake)
#   P/lib/fastbsdf/radiance  Radiance's command names for our tools (relative
#                    symlinks): first on PATH, every script and Python package
#                    that runs genBSDF, checkBSDF, pkgBSDF, rttree_reduce or
#                    bsdf2klems by name gets ours, and nothing else of Radiance
#                    is shadowed
# and cpack -G DEB packages the same, its dependencies found by dpkg-shlibdeps.
include(GNUInstallDirs)

# Tool, and the one-line summary of its man page.
set(fastbsdf_tools
  "rttree_reduce|reduce a full-resolution BSDF grid to a tensor tree, as Radiance's rttree_reduce"
  "checkbsdf|report and check a BSDF XML file, as Radiance's checkBSDF"
  "bsdfquery|evaluate a BSDF XML file for directions read from standard input"
  "bsdf2klems|resample a BSDF XML file to a Klems matrix, as Radiance's bsdf2klems"
  "bsdfplot|draw a BSDF XML file's distributions as pictures")
if(FASTBSDF_BUILD_LIBGEN)
  list(APPEND fastbsdf_tools
    "genbsdf|compute the BSDF of a complex fenestration system from its geometry, as Radiance's genBSDF"
    "pkgbsdf|extract the geometry of a BSDF XML file into a Radiance scene, as Radiance's pkgBSDF"
    "genblinds|make venetian blind models as MGF or OBJ"
    "sceneinfo|describe a CFS scene: faces, materials, bounds")
endif()

set(man_pages "")
foreach(entry IN LISTS fastbsdf_tools)
  string(REPLACE "|" ";" parts "${entry}")
  list(GET parts 0 tool)
  list(GET parts 1 summary)
  install(TARGETS ${tool} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  set(page ${CMAKE_BINARY_DIR}/man/${tool}.1)
  add_custom_command(OUTPUT ${page}
    COMMAND ${CMAKE_COMMAND} -DTOOL=$<TARGET_FILE:${tool}> -DNAME=${tool} "-DSUMMARY=${summary}"
            -DVERSION=${PROJECT_VERSION} -DOUT=${page} -P ${PROJECT_SOURCE_DIR}/cmake/man_page.cmake
    DEPENDS ${tool} ${PROJECT_SOURCE_DIR}/cmake/man_page.cmake
    COMMENT "Man page of ${tool}" VERBATIM)
  list(APPEND man_pages ${page})
endforeach()
add_custom_target(man_pages ALL DEPENDS ${man_pages})
install(FILES ${man_pages} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)

# Radiance's names. Relative links, so the tree can be moved (and packaged).
set(radiance_names "checkBSDF|checkbsdf" "rttree_reduce|rttree_reduce" "bsdf2klems|bsdf2klems")
if(FASTBSDF_BUILD_LIBGEN)
  list(APPEND radiance_names "genBSDF|genbsdf" "pkgBSDF|pkgbsdf")
endif()
set(radiance_dir lib/fastbsdf/radiance)  # the same under every prefix (not the multiarch libdir)
foreach(entry IN LISTS radiance_names)
  string(REPLACE "|" ";" parts "${entry}")
  list(GET parts 0 rname)
  list(GET parts 1 tool)
  install(CODE "
    set(dir \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${radiance_dir}\")
    file(MAKE_DIRECTORY \"\${dir}\")
    file(RELATIVE_PATH target \"\${CMAKE_INSTALL_PREFIX}/${radiance_dir}\" \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}/${tool}\")
    file(REMOVE \"\${dir}/${rname}\")
    file(CREATE_LINK \"\${target}\" \"\${dir}/${rname}\" SYMBOLIC)
    message(STATUS \"Installing: \${dir}/${rname} -> \${target}\")")
endforeach()

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME fastbsdf)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "BSDFs of complex fenestration systems, compatible with Radiance and WINDOW")
set(CPACK_PACKAGE_CONTACT "fastbsdf developers <fastbsdf@localhost>")
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "fastbsdf developers <fastbsdf@localhost>")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
# The shared libraries the tools link (Embree, oneTBB, libxml2, Cairo, ...), as
# dpkg-shlibdeps finds them: the package's Depends line.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
include(CPack)
