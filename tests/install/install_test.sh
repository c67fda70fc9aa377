#!/usr/bin/env bash
# Issue 21: the installation. Installs the build into a temporary prefix P and
# checks that P/bin holds every tool, that each man page (man -l) shows every
# option its tool's --help lists, and that a frads-style genBSDF call through
# P/lib/fastbsdf/radiance (with !genblinds | xform in the scene and an @opts
# file, no Radiance on PATH) writes a BSDF that checkBSDF and pkgBSDF read
# under their Radiance names.
#   tests/install/install_test.sh BUILD_DIR
set -euo pipefail
build="$(cd "$1" && pwd)"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
P="$tmp/prefix"
cmake --install "$build" --prefix "$P" > "$tmp/install.log"
fail() { echo "install_test: $*" >&2; exit 1; }

tools=(genbsdf rttree_reduce checkbsdf bsdfquery bsdf2klems pkgbsdf genblinds sceneinfo bsdfplot)
for t in "${tools[@]}"; do
    [[ -x "$P/bin/$t" ]] || fail "$P/bin/$t is not installed"
    page="$P/share/man/man1/$t.1"
    [[ -f $page ]] || fail "no man page $page"
    # Every option word of --help (-x, --long, +x) appears in the rendered page.
    "$P/bin/$t" --help | grep -oE '(^|[][ ,|{(])[-+]{1,2}[A-Za-z][A-Za-z0-9_-]*' | sed 's/^[][ ,|{(]//' | sort -u > "$tmp/help"
    MANWIDTH=200 man -l "$page" 2>/dev/null | col -b | grep -oE '(^|[][ ,|{(])[-+]{1,2}[A-Za-z][A-Za-z0-9_-]*' |
        sed 's/^[][ ,|{(]//' | sort -u > "$tmp/man"
    [[ -s "$tmp/help" ]] || fail "$t --help lists no options"
    missing=$(comm -23 "$tmp/help" "$tmp/man" | tr '\n' ' ')
    [[ -z $missing ]] || fail "man page of $t lacks: $missing"
done
for r in genBSDF checkBSDF pkgBSDF rttree_reduce bsdf2klems; do
    [[ -x "$P/lib/fastbsdf/radiance/$r" ]] || fail "$P/lib/fastbsdf/radiance/$r is missing"
done
[[ $(ls "$P/lib/fastbsdf/radiance" | wc -l) -eq 5 ]] || fail "lib/fastbsdf/radiance holds more than Radiance's five names"

# A frads-style call: its blinds.rad holds a material and a genblinds | xform line.
cd "$tmp"
printf 'void plastic mat\n0\n0\n5 .5 .5 .5 0 0\n!genblinds mat blinds 0.025 1 1 40 45 | xform -rx 90 -t 0 0 -0.01\n' > blinds.rad
printf -- '-ab 5 -ad 700 -lw 3e-6\n' > opts
export PATH="$P/lib/fastbsdf/radiance:/usr/bin:/bin"
! command -v genblinds > /dev/null || fail "Radiance's genblinds is on PATH; the test needs it absent"
genBSDF -n 2 -f +b -r @opts -c 200 -geom meter -dim 0 0.0177 -1.0052 -0.0125 -0.01 0.99 blinds.rad > out.xml 2> err.txt ||
    { cat err.txt >&2; fail "genBSDF failed"; }
grep -q "built-in" err.txt || fail "genBSDF did not use the built-in genblinds"
grep -q "'-ad 700' is rcontrib-only" err.txt || fail "genBSDF did not read the @opts file"
grep -q '<WindowElement' out.xml || fail "genBSDF wrote no BSDF"
checkBSDF out.xml > check.txt || fail "checkBSDF failed"
grep -q "Klems_Full" check.txt || fail "checkBSDF did not read genBSDF's file"
genBSDF -n 2 -c 50 +geom meter blinds.rad > geo.xml 2> /dev/null || fail "genBSDF +geom failed"
pkgBSDF -s geo.xml > scene.rad || fail "pkgBSDF failed"
grep -q "BSDF" scene.rad || fail "pkgBSDF wrote no BSDF proxy"
echo "install_test: ${#tools[@]} tools, man pages and Radiance names in $P: ok"
