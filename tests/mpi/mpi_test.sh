#!/usr/bin/env bash
# Issue 22: genbsdf over MPI ranks (mpirun, Open MPI). Every file written over
# 1, 2 or 3 ranks must be byte for byte the one-process -n 1 file:
#   - Klems and -t4 5, over 1, 2 and 3 ranks (3 over TCP on loopback: --mca btl
#     tcp,self, the transport between hosts, not shared memory);
#   - a --target-error run and a two-band run over 2 ranks;
#   - a checkpointed run whose rank 1 is killed (mpirun then ends the job),
#     resumed by the same command over 3 ranks;
#   - ranks that read different inputs, or run different builds: refused,
#     naming which, no file;
#   - a --jobs file with one bad line, over 2 ranks: the other jobs' files are
#     written, the bad line is named, the exit status is non-zero.
# CI runs as root, which Open MPI refuses unless told otherwise.
#   tests/mpi/mpi_test.sh GENBSDF MODELS_DIR
set -euo pipefail
G="$1"
M="$2/venetian_blind.mgf"
tmp="$(cd "$(mktemp -d)" && pwd -P)"
trap 'rm -rf "$tmp"' EXIT
cd "$tmp"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
mpi() { local n=$1; shift; mpirun -np "$n" --oversubscribe "$@"; }
fail() { echo "mpi_test: $*" >&2; exit 1; }
same() { cmp -s "$1" "$2" || fail "$2 differs from $1"; }

# Byte identity against -n 1.
klems=(--klems quarter -c 300 +f +b --seed 7)
tree=(-t4 5 -c 100 +f +b --seed 7)
"$G" --quiet -n 1 "${klems[@]}" -o k.xml "$M"
"$G" --quiet -n 1 "${tree[@]}" -o t.xml "$M"
for n in 1 2 3; do
    mca=()
    [[ $n -eq 3 ]] && mca=(--mca btl tcp,self)
    mpi "$n" "${mca[@]}" "$G" --quiet -n 1 "${klems[@]}" -o "k$n.xml" "$M"
    same k.xml "k$n.xml"
    mpi "$n" "${mca[@]}" "$G" --quiet -n 1 "${tree[@]}" -o "t$n.xml" "$M"
    same t.xml "t$n.xml"
done

# A target run and two bands over 2 ranks (2 threads each).
target=(--klems quarter -c 100 --target-error 4 +b --seed 3)
"$G" --quiet -n 1 "${target[@]}" -o e.xml "$M"
mpi 2 "$G" -n 2 "${target[@]}" -o e2.xml "$M" 2> e2.log
same e.xml e2.xml
grep -q "target error 4% met" e2.log || fail "no target line in the summary: $(cat e2.log)"
grep -q "rank 1 (.*photons/s" e2.log || fail "the summary does not name rank 1: $(cat e2.log)"
sed 's/rd 0.7/rd 0.4/' "$M" > solar.mgf
bands=(--klems quarter -c 200 +f +b --band Visible "$M" --band Solar solar.mgf)
"$G" --quiet -n 1 "${bands[@]}" -o b.xml
mpi 2 "$G" --quiet -n 1 "${bands[@]}" -o b2.xml
same b.xml b2.xml

# Kill rank 1 of a checkpointed run, then resume over 3 ranks.
slow=(-t4 5 -c 1500 +b --seed 5)
"$G" --quiet -n 2 "${slow[@]}" -o s.xml "$M"
mpi 2 "$G" --quiet -n 1 "${slow[@]}" --checkpoint ck -o s2.xml "$M" > run.log 2>&1 &
job=$!
for _ in $(seq 600); do
    [[ -d ck/backward ]] && (($(ls ck/backward | wc -l) >= 100)) && break
    sleep 0.05
done
victim=""
for p in $(pgrep -f -- "--checkpoint ck -o s2.xml" || true); do
    [[ $(readlink "/proc/$p/cwd" 2>/dev/null) == "$tmp" ]] || continue
    if tr '\0' '\n' < "/proc/$p/environ" 2>/dev/null | grep -qx 'OMPI_COMM_WORLD_RANK=1'; then victim=$p; fi
done
[[ -n $victim ]] || fail "no rank 1 to kill (did the run end first? $(cat run.log))"
kill -9 "$victim"
status=0
wait "$job" || status=$?
((status != 0)) || fail "mpirun exited 0 after its rank 1 was killed"
[[ ! -e s2.xml ]] || fail "a killed run wrote its output"
done_cells=$(ls ck/backward | wc -l)
((done_cells > 0 && done_cells < 1024)) || fail "the checkpoint holds $done_cells cells"
mpi 3 "$G" -n 1 "${slow[@]}" --checkpoint ck -o s2.xml "$M" 2> resume.log
grep -q "resuming from checkpoint ck: $done_cells of 1024" resume.log || fail "no resume note: $(cat resume.log)"
same s.xml s2.xml
[[ ! -e ck ]] || fail "the checkpoint was kept after the output was written"

# Ranks that read different inputs (Open MPI's MPMD form) are refused with the
# difference, and nothing is written.
status=0
mpirun --oversubscribe -np 1 "$G" --quiet --klems quarter -c 100 -o mixed.xml "$M" : \
    -np 1 "$G" --quiet --klems quarter -c 100 -o mixed.xml solar.mgf > mixed.log 2>&1 || status=$?
((status != 0)) || fail "ranks with different inputs exited 0"
[[ ! -e mixed.xml ]] || fail "ranks with different inputs wrote a file"
grep -q "genbsdf: error: rank 1 (.*) traces another scene than rank 0 (scene checksum" mixed.log ||
    fail "no refusal naming the scene: $(cat mixed.log)"
(($(grep -c "error:" mixed.log) == 1)) || fail "more than one error line: $(cat mixed.log)"
# Another build: the same executable without its GNU build ID.
objcopy --remove-section=.note.gnu.build-id "$G" other-genbsdf
status=0
mpirun --oversubscribe -np 1 "$G" --quiet --klems quarter -c 100 -o mixed.xml "$M" : \
    -np 1 ./other-genbsdf --quiet --klems quarter -c 100 -o mixed.xml "$M" > mixed.log 2>&1 || status=$?
((status != 0)) && [[ ! -e mixed.xml ]] || fail "ranks of different builds were not refused: $(cat mixed.log)"
grep -q "rank 1 (.*) runs another genbsdf build than rank 0" mixed.log || fail "no refusal naming the build: $(cat mixed.log)"

# A task farm over 2 ranks with one bad line.
{
    echo "genbsdf --klems quarter -c 100 -o j1.xml $M"
    echo "genbsdf --klems quarter -c 100 -o j2.xml --no-such-option $M"
    echo "genbsdf --klems quarter -c 100 +f -o j3.xml $M"
} > jobs.txt
status=0
mpi 2 "$G" --jobs jobs.txt 2> jobs.log || status=$?
((status != 0)) || fail "a farm with a bad line exited 0"
[[ -f j1.xml && -f j3.xml && ! -e j2.xml ]] || fail "the farm wrote the wrong files: $(ls)"
grep -q "jobs.txt:2: error:" jobs.log || fail "the bad line is not named: $(cat jobs.log)"
grep -q -- "--jobs jobs.txt: 3 jobs, 1 failed (line 2)" jobs.log || fail "no farm summary: $(cat jobs.log)"
"$G" --quiet --klems quarter -c 100 -o j1ref.xml "$M"
same j1ref.xml j1.xml
echo "mpi_test: all cases passed"
