#!/usr/bin/env bash
# `cascade run` under mpirun, end to end (ctest runs it with the binary, the scenes folder and
# mpirun, and Debian's python3 with VTK): 1, 2 and 4 processes end with the same particles, each
# process building only its share of the scene and writing its piece of every frame (.pvtp,
# compared by VTK's reader, id by id, to the one-process .vtp); several processes write
# parallel checkpoints (a piece each and an index), which resume on 1 process to the
# one-process checkpoint byte for byte and on 4 to its frame; a run that blows up stops every
# process with the message and leaves a checkpoint that resumes.
set -euo pipefail
cascade=$1 scenes=$2 mpirun=$3 python=$4
readback=$(dirname "$0")/../io/vtk_readback.py
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mpi() { local np=$1; shift; "$mpirun" --allow-run-as-root --oversubscribe -np "$np" -x OMP_NUM_THREADS=1 "$@"; }
fail() { echo "FAIL: $*" >&2; exit 1; }
# Two frames with the same particles, read by VTK (a .pvtp of N processes against a .vtp of one).
same() { "$python" "$readback" --same "$1" "$2" > /dev/null || fail "$3"; }
# The settling pile with its box named: stats.csv has the box's load columns (box_fx ...).
pile=$work/settling_pile.toml
sed 's/^type = "box"/type = "box"\nname = "box"/' "$scenes/settling_pile.toml" > "$pile"
# A named wall's load columns (from the wall contacts of every process) equal one process's.
loads() { awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i ~ /^box_/) keep[i] = 1 }
                   { line = ""; for (i = 1; i <= NF; i++) if (i in keep) line = line $i ","; print line }' "$1"; }

"$cascade" run "$pile" --steps 3000 --threads 1 --out "$work/one" > /dev/null 2>&1
for np in 2 4; do
  mpi "$np" "$cascade" run "$pile" --steps 3000 --out "$work/np$np" > "$work/np$np.log" 2>&1 || { cat "$work/np$np.log"; fail "$np processes"; }
  same "$work/one/particles_003000.vtp" "$work/np$np/particles_003000.pvtp" "$np processes end in another state"
  [ "$(loads "$work/one/stats.csv")" = "$(loads "$work/np$np/stats.csv")" ] || fail "$np processes: other wall loads"
  "$python" "$readback" "$work/np$np" > /dev/null || fail "$np processes: VTK cannot read the frames"
  for k in $(seq 0 $((np - 1))); do
    [ -s "$work/np$np/checkpoint_003000.bin.p$k" ] || fail "$np processes: piece $k of the checkpoint is missing"
  done
  [ ! -e "$work/np$np/checkpoint_003000.bin.p$np" ] || fail "$np processes: more pieces than processes"
    grep -q "^processes $np " "$work/np$np.log" || fail "no decomposition summary"
done
[ "$(loads "$work/one/stats.csv" | sort -u | wc -l)" -gt 2 ] || fail "the box carried no load: the check would not check"
echo "1, 2 and 4 processes: the same final state and wall loads"

# A staged run ([[events]]: a plane put in and taken out, gravity tilted, friction changed,
# a checkpoint by an event) on 2 processes ends where one process does, and resumes from the
# event's checkpoint on 4.
staged=$work/staged.toml
cat "$pile" > "$staged"
cat >> "$staged" <<'EOF'
[[walls]]
type = "plane"
name = "shelf"
point = [0, 0, -0.001]
normal = [0, 0, 1]
active = false
[[events]]
step = 500
action = "add_wall"
wall = "shelf"
[[events]]
step = 1000
action = "remove_wall"
wall = "shelf"
[[events]]
step = 1500
action = "gravity"
gravity = [3.0, 0, -9.3]
[[events]]
step = 2000
action = "material"
material = "beads"
friction = 0.2
[[events]]
step = 2500
action = "checkpoint"
EOF
"$cascade" run "$staged" --steps 3000 --threads 1 --out "$work/staged1" > /dev/null 2>&1 || fail "the staged run on one process"
mpi 2 "$cascade" run "$staged" --steps 3000 --out "$work/staged2" > "$work/staged2.log" 2>&1 || { cat "$work/staged2.log"; fail "the staged run on 2 processes"; }
same "$work/staged1/particles_003000.vtp" "$work/staged2/particles_003000.pvtp" "events on 2 processes: another state"
mpi 4 "$cascade" run "$staged" --steps 3000 --out "$work/staged4" --resume "$work/staged2/checkpoint_002500.bin" > /dev/null 2>&1 ||
  fail "the staged run resumed on 4 processes"
same "$work/staged1/particles_003000.vtp" "$work/staged4/particles_003000.pvtp" "events resumed on 4 processes: another state"
"$cascade" run "$staged" --steps 3000 --threads 1 --out "$work/staged1r" --resume "$work/staged2/checkpoint_002500.bin" > /dev/null 2>&1 ||
  fail "the staged run resumed on 1 process"
cmp "$work/staged1/checkpoint_003000.bin" "$work/staged1r/checkpoint_003000.bin" || fail "events resumed on 1 process: another state"
echo "a staged run on 2 processes, and resumed on 4 from its event's checkpoint: the one-process state"

# Contacts, stress and coarse-grained fields on 2 processes, every one in pieces: the contacts
# (a .pvtp, and the CSV merged into one process's order), the particles with their stress (each
# process's from its particles' contacts) and the fields (a .pvti: each process's points from the
# particles and contacts within the kernel's reach) — what one process writes, read by VTK.
analysed=$work/analysed.toml
sed 's/^\[output\]/[output]\ncontacts = true\nstress = true\nfields = { cell = 0.005 }/' "$pile" > "$analysed"
"$cascade" run "$analysed" --steps 20000 --threads 1 --out "$work/an1" > /dev/null 2>&1 || fail "the analysed run on one process"
mpi 2 "$cascade" run "$analysed" --steps 20000 --out "$work/an2" > "$work/an2.log" 2>&1 || { cat "$work/an2.log"; fail "the analysed run on 2 processes"; }
cmp "$work/an1/contacts_020000.csv" "$work/an2/contacts_020000.csv" || fail "2 processes write another contacts_020000.csv"
same "$work/an1/particles_020000.vtp" "$work/an2/particles_020000.pvtp" "2 processes write other particles or stress"
grep -q 'Name="stress"' "$work/an2/particles_020000.pvtp" || fail "the 2 processes' frame index declares no stress"
"$python" "$readback" --same-fields "$work/an1/fields_020000.vti" "$work/an2/fields_020000.pvti" > /dev/null ||
  fail "2 processes write other fields"
"$python" "$readback" --same-contacts "$work/an1/contacts_020000.vtp" "$work/an2/contacts_020000.pvtp" > /dev/null ||
  fail "2 processes' contact pieces hold other contacts"
"$python" "$readback" "$work/an2" > /dev/null || fail "VTK cannot read the 2 processes' contacts, frames or fields"
[ ! -e "$work/an2/pieces/contacts_020000_p0.csv" ] || fail "a contacts CSV piece was left behind"
[ ! -e "$work/an2/fields_020000.vti" ] && [ ! -e "$work/an2/particles_020000.vtp" ] || fail "2 processes gathered a frame on the first"
[ "$(wc -l < "$work/an1/contacts_020000.csv")" -gt 300 ] || fail "too few contacts to compare"
echo "contacts, stress and fields on 2 processes, in pieces: the one-process values"

# Insertion and an outlet on 2 and 4 processes: every process places the same batches (the
# particles near the regions from all of them) and keeps its own; the outlet's counters add up
# every process's in id order; a 2-process checkpoint resumes on 1.
flow=$work/flow.toml
cat > "$flow" <<'EOF'
[simulation]
dt = 1e-5
steps = 6000
gravity = [0, 0, -9.81]
[domain]
min = [0, 0, -0.05]
max = [0.06, 0.06, 0.1]
[[materials]]
name = "glass"
density = 2500
youngs_modulus = 5e7
poisson_ratio = 0.25
restitution = 0.5
friction = 0.5
[[insert]]
name = "feed"
material = "glass"
radius_min = 0.0015
radius_max = 0.002
region_min = [0.005, 0.005, 0.0]
region_max = [0.055, 0.055, 0.05]
rate = 8000
stop = 0.04
velocity = [0, 0, -2]
velocity_spread = 0.1
every = 500
[[insert]]
name = "back"
material = "glass"
radius = 0.0018
region_min = [0.005, 0.005, 0.06]
region_max = [0.055, 0.055, 0.09]
refill = "outlet"
every = 200
[[remove]]
name = "outlet"
region_min = [0, 0, -0.05]
region_max = [0.06, 0.06, -0.02]
[[walls]]
type = "box"
min = [0, 0, -0.05]
max = [0.06, 0.06, 0.1]
[output]
every = 1000
checkpoint_every = 3000
EOF
"$cascade" run "$flow" --threads 1 --out "$work/flow1" > /dev/null 2>&1 || fail "the flow run on one process"
for np in 2 4; do
  mpi "$np" "$cascade" run "$flow" --out "$work/flow$np" > "$work/flow$np.log" 2>&1 || { cat "$work/flow$np.log"; fail "the flow run on $np processes"; }
  same "$work/flow1/particles_006000.vtp" "$work/flow$np/particles_006000.pvtp" "insertion and outlets on $np processes: another state"
done
"$cascade" run "$flow" --threads 1 --out "$work/flowr" --resume "$work/flow2/checkpoint_003000.bin" > /dev/null 2>&1 || fail "resuming the 2-process flow on one"
cmp "$work/flow1/checkpoint_006000.bin" "$work/flowr/checkpoint_006000.bin" || fail "the 2-process flow resumed on 1 process: another state"
out=$(tail -n 1 "$work/flow1/stats.csv" | awk -F, '{print $NF}')
awk "BEGIN { exit !($out > 0) }" || fail "nothing left through the outlet: the test would not test it"
echo "insertion, a refill and an outlet on 2 and 4 processes, and resumed on 1: the one-process state"

# The 2-process checkpoint at step 2000 continued on 1 and on 4 processes.
"$cascade" run "$pile" --steps 3000 --threads 1 --out "$work/r1" --resume "$work/np2/checkpoint_002000.bin" > /dev/null 2>&1
mpi 4 "$cascade" run "$pile" --steps 3000 --out "$work/r4" --resume "$work/np2/checkpoint_002000.bin" > /dev/null 2>&1
cmp "$work/one/checkpoint_003000.bin" "$work/r1/checkpoint_003000.bin" || fail "resumed on 1 process: another state"
same "$work/one/particles_003000.vtp" "$work/r4/particles_003000.pvtp" "resumed on 4 processes: another state"
# A piece that is missing or belongs to another checkpoint is named.
cp -r "$work/np2" "$work/broken"
cp "$work/np2/checkpoint_002000.bin.p1" "$work/broken/checkpoint_003000.bin.p1"
if "$cascade" run "$pile" --steps 3100 --threads 1 --out "$work/rb" --resume "$work/broken/checkpoint_003000.bin" > "$work/rb.log" 2>&1; then fail "a foreign piece was read"; fi
grep -q "checkpoint_003000.bin.p1: this piece belongs to another checkpoint" "$work/rb.log" || { cat "$work/rb.log"; fail "the foreign piece is not named"; }
rm "$work/broken/checkpoint_003000.bin.p1"
if "$cascade" run "$pile" --steps 3100 --threads 1 --out "$work/rb" --resume "$work/broken/checkpoint_003000.bin" > "$work/rb.log" 2>&1; then fail "a missing piece was not noticed"; fi
grep -q "checkpoint_003000.bin.p1: cannot open the checkpoint" "$work/rb.log" || { cat "$work/rb.log"; fail "the missing piece is not named"; }
echo "a 2-process checkpoint resumes on 1 and 4 processes to the same state"

# The energy ledger ([output] energy) on 2 processes, resumed on one from their checkpoint: the
# dissipated energy one process counts (each pair's by the process that owns its lower id;
# summed over the processes, so equal to rounding).
ledger=$work/ledger.toml
sed 's/^\[output\]/[output]\nenergy = true/' "$pile" > "$ledger"
last_of() { awk -F, -v name="$1" 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == name) c = i } END { print $c }' "$2"; }
"$cascade" run "$ledger" --steps 3000 --threads 1 --out "$work/e1" > /dev/null 2>&1 || fail "the ledger on one process"
mpi 2 "$cascade" run "$ledger" --steps 2000 --out "$work/e2" > /dev/null 2>&1 || fail "the ledger on 2 processes"
"$cascade" run "$ledger" --steps 3000 --threads 1 --out "$work/e2" --resume "$work/e2/checkpoint_002000.bin" > /dev/null 2>&1 ||
  fail "the ledger's 2-process checkpoint resumed on one"
d1=$(last_of dissipated "$work/e1/stats.csv") d2=$(last_of dissipated "$work/e2/stats.csv")
awk "BEGIN { d = $d1 - $d2; exit !($d1 > 0 && d * d <= 4e-18 * $d1 * $d1) }" || fail "the ledger: $d2 J on 2 processes, $d1 J on one"
echo "the energy ledger on 2 processes and resumed on one: $d2 J dissipated, as one process counts"

# A blow-up (dt forced to 30x the limit): every process names the particle; the last good
# state is on disk and resumes.
sed -e 's/^dt = .*/dt = 5e-4/' -e 's/^\[simulation\]/[simulation]\nforce_dt = true/' "$pile" > "$work/bad.toml"
if mpi 2 "$cascade" run "$work/bad.toml" --steps 3000 --out "$work/bad" > "$work/bad.log" 2>&1; then fail "the blow-up was not detected"; fi
[ "$(grep -c 'cascade: error (process [01]): step [0-9]*: particle [0-9]*' "$work/bad.log")" -eq 2 ] || { cat "$work/bad.log"; fail "not every process said why it stopped"; }
last=$(ls "$work/bad"/checkpoint_*.bin | tail -1)
[ -n "$last" ] || fail "no checkpoint after the blow-up"
mpi 2 "$cascade" run "$pile" --steps 100 --out "$work/after" --resume "$last" > /dev/null 2>&1 || fail "$last does not resume"
echo "a blow-up stops every process with the particle's id and leaves $(basename "$last")"

# A process killed without a word (kill -9, as the out-of-memory killer does): mpirun ends the
# others, and they say which process was lost, at which step, and the newest checkpoint.
sed -e 's/^checkpoint_every = .*/checkpoint_every = 200/' "$pile" > "$work/long.toml"
# (bounded by timeout, and its processes ended on any exit: a failed check must not leave it running)
trap 'pkill -f "$work/long.toml" 2> /dev/null || true; rm -rf "$work"' EXIT
timeout -s TERM 300 "$mpirun" --allow-run-as-root --oversubscribe -np 2 -x OMP_NUM_THREADS=1 \
  "$cascade" run "$work/long.toml" --steps 100000000 --out "$work/lost" > "$work/lost.log" 2>&1 &
runner=$!
written() { compgen -G "$work/lost/checkpoint_*.bin" > /dev/null; }
for _ in $(seq 600); do written && break; sleep 0.1; done
written || { kill "$runner"; fail "the long run wrote no checkpoint"; }
victim=""
for pid in $(pgrep -f "cascade run $work/long.toml"); do
  tr '\0' '\n' < "/proc/$pid/environ" 2>/dev/null | grep -qx "OMPI_COMM_WORLD_RANK=1" && victim=$pid
done
[ -n "$victim" ] || { kill "$runner"; fail "process 1 not found"; }
kill -9 "$victim"
wait "$runner" && fail "the run went on without process 1"
grep -q "cascade: error (process 0): ended by mpirun at step [0-9]*: process 1 was lost (it ended without a message); the newest checkpoint is $work/lost/checkpoint_[0-9]*.bin" "$work/lost.log" ||
  { cat "$work/lost.log"; fail "process 0 did not say that process 1 was lost"; }
echo "a lost process is named by the survivor: $(grep -o 'ended by mpirun at step [0-9]*' "$work/lost.log")"
