# Writes the man page of one tool from its --help text (issue 21): the page is
# made at build time from the same text the tool prints, so the two cannot
# drift apart. Run as
#   cmake -DTOOL=path -DNAME=genbsdf -DSUMMARY="..." -DVERSION=x.y.z -DOUT=genbsdf.1 -P man_page.cmake
execute_process(COMMAND "${TOOL}" --help OUTPUT_VARIABLE text RESULT_VARIABLE rc)
if(NOT rc EQUAL 0 OR text STREQUAL "")
  message(FATAL_ERROR "${NAME} --help failed (${rc}): no man page")
endif()
# roff: a backslash is \e, a minus \- (an ASCII hyphen-minus in every locale,
# so that options can be searched for), and a line must not start with . or '.
string(REPLACE "\\" "\\e" text "${text}")
string(REPLACE "-" "\\-" text "${text}")
string(REPLACE "\n." "\n\\&." text "${text}")
string(REPLACE "\n'" "\n\\&'" text "${text}")
if(text MATCHES "^[.']")
  set(text "\\&${text}")
endif()
string(TOUPPER "${NAME}" upper)
string(REPLACE "-" "\\-" summary "${SUMMARY}")
file(WRITE "${OUT}"
  ".TH ${upper} 1 \"\" \"fastbsdf ${VERSION}\" \"fastbsdf\"\n"
  ".SH NAME\n${NAME} \\- ${summary}\n"
  ".SH DESCRIPTION\n"
  "The text below is what\n.B ${NAME} \\-\\-help\nprints.\n"
  ".PP\n.nf\n${text}.fi\n"
  ".SH RADIANCE NAMES\n"
  "Installed tools are also reachable under Radiance's names (genBSDF, checkBSDF, pkgBSDF,\n"
  "rttree_reduce, bsdf2klems) from the folder lib/fastbsdf/radiance of the installation:\n"
  "put it first on PATH.\n"
  ".SH SEE ALSO\n"
  "genbsdf(1), rttree_reduce(1), checkbsdf(1), bsdfquery(1), bsdf2klems(1), pkgbsdf(1), genblinds(1),\n"
  "sceneinfo(1), bsdfplot(1)\n")
