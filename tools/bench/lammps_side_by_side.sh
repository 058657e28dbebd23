#!/bin/bash
# tiledem against LAMMPS GRANULAR on the same granules, timed alternately in one run.
#
# usage: tools/bench/lammps_side_by_side.sh [TILEDEM] [options]
#   TILEDEM              the tiledem binary (default build/src/tiledem)
#   --rounds R           alternated rounds, LAMMPS then tiledem in each (default 3; medians are printed)
#   --bed N              settled-bed size (default 50544, the reference bed; built once and cached by tiledem)
#   --pour N             pour size (default 20000)
#   --bed-steps S        timed steps on the settled bed (default 2000)
#   --pour-steps S       timed steps of the pour (default 5000)
#   --only bed|pour      one of the two cases
#   --work DIR           where the data files, inputs and logs go (default a fresh mktemp -d)
#
# What is compared. tiledem writes each start as a LAMMPS data file (tiledem bench --write-data): the
# settled bed (tiledem's cached bed) and the pour's start (a column of granules at solid fraction 0.15
# falling at 1 m/s, src/engine/bench.cpp). LAMMPS (read_data) and tiledem (tiledem bench --data) both
# read that file, so both codes step the same granules from the same positions and velocities. Each code
# runs 100 untimed steps and then the timed steps; the rate is granules x steps / loop time (LAMMPS's
# "Loop time" of the second run, tiledem's own timer), one MPI rank and one thread for both. The script
# prints the ratio tiledem / LAMMPS of the medians measured in this run, the neighbour-list share of each
# code's loop (LAMMPS: the "Neigh" row of its timing breakdown; tiledem: its neighbour section) and the
# contacts per granule of each code at the start and after the timed steps.
#
# The same physics (SI units, LAMMPS `units si`): linear spring-dashpot with history, k_n = 13548 N/m,
# k_t = 2/7 k_n, Coulomb friction 0.5, no tangential damping (LAMMPS dampflag 0, gamma_t = 0), dt = 1 us,
# skin 0.1 mm, rebuild when a granule moved half the skin (neigh_modify delay 0 every 1 check yes),
# gravity 9.81 m/s^2, frictional planes at the box's four sides and floor (fix wall/gran, the same
# coefficients), open top. Restitution 0.5: tiledem sets the damping of each contact from e; LAMMPS's
# gamma_n is a damping rate (1/s) shared by all pairs, set here for e = 0.5 at the mean pair mass
# (gamma_n = 2 zeta sqrt(k_n / m_eff), zeta = -ln e / sqrt(pi^2 + ln^2 e) = 0.2155) and, for the walls,
# at the granule's mass (gamma_n / sqrt 2): over the +-5 % sizes LAMMPS's e spans about 0.48-0.52.
#
# LAMMPS (Debian package lammps, binary lmp) is needed by this script only, never by the build or tests.
set -euo pipefail
TILEDEM=build/src/tiledem
if [[ $# -gt 0 && $1 != --* ]]; then TILEDEM=$1; shift; fi
ROUNDS=3 BED=50544 POUR=20000 BED_STEPS=2000 POUR_STEPS=5000 ONLY="" WORK=""
while [[ $# -gt 0 ]]; do
  case $1 in
    --rounds) ROUNDS=$2; shift 2 ;;
    --bed) BED=$2; shift 2 ;;
    --pour) POUR=$2; shift 2 ;;
    --bed-steps) BED_STEPS=$2; shift 2 ;;
    --pour-steps) POUR_STEPS=$2; shift 2 ;;
    --only) ONLY=$2; shift 2 ;;
    --work) WORK=$2; shift 2 ;;
    *) echo "lammps_side_by_side.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
LMP=$(command -v lmp || command -v lmp_serial || true)
[[ -n $LMP ]] || { echo "lammps_side_by_side.sh: no LAMMPS binary (apt-get install lammps)" >&2; exit 2; }
[[ -x $TILEDEM ]] || { echo "lammps_side_by_side.sh: no tiledem binary at $TILEDEM" >&2; exit 2; }
[[ -n $WORK ]] || WORK=$(mktemp -d)
mkdir -p "$WORK"
echo "tiledem: $TILEDEM; LAMMPS: $LMP ($($LMP -h | grep -m1 -E 'Large-scale|LAMMPS \(' | tr -s ' ' || true)); work folder $WORK"
echo "machine: $(nproc --all) CPUs, load average $(cut -d' ' -f1-3 /proc/loadavg) at the start"
export OMP_NUM_THREADS=1

median() { sort -g | awk '{a[NR]=$1} END {if (NR%2) print a[(NR+1)/2]; else print (a[NR/2]+a[NR/2+1])/2}'; }

# LAMMPS input for data file $1, timed steps $2
write_input() {
  local data=$1 steps=$2 in=$3
  # gamma_n for e = 0.5 at the mean pair mass of the file (m_eff = m / 2)
  local g
  g=$(awk '/^Atoms/ {a=1; next} /^[A-Z]/ {a=0} a && NF>=7 {m += $4*3.141592653589793/6*$3*$3*$3; n++}
           END {z = 0.6931471805599453/sqrt(9.869604401089358+0.4804530139182014); printf "%.10g %.10g", 2*z*sqrt(13548/(m/n/2)), 2*z*sqrt(13548/(m/n/2))/sqrt(2)}' "$data")
  local gp=${g% *} gw=${g#* }
  read -r xlo xhi < <(awk '$3=="xlo" {print $1, $2}' "$data")
  read -r ylo yhi < <(awk '$3=="ylo" {print $1, $2}' "$data")
  read -r zlo zhi < <(awk '$3=="zlo" {print $1, $2}' "$data")
  cat > "$in" <<EOF
# written by tools/bench/lammps_side_by_side.sh: the tiledem bench's physics on the granules of $data
units           si
atom_style      sphere
atom_modify     map array
boundary        f f f
comm_modify     vel yes
read_data       $data
neighbor        1.0e-4 bin
neigh_modify    delay 0 every 1 check yes
pair_style      gran/hooke/history 13548 NULL $gp 0.0 0.5 0
pair_coeff      * *
timestep        1.0e-6
fix             integ all nve/sphere
fix             grav all gravity 9.81 vector 0 0 -1
fix             wx all wall/gran hooke/history 13548 NULL $gw 0.0 0.5 0 xplane $xlo $xhi
fix             wy all wall/gran hooke/history 13548 NULL $gw 0.0 0.5 0 yplane $ylo $yhi
fix             wz all wall/gran hooke/history 13548 NULL $gw 0.0 0.5 0 zplane $zlo NULL
compute         cn all contact/atom
compute         zbar all reduce ave c_cn
thermo_style    custom step atoms ke c_zbar
thermo_modify   lost ignore norm no
thermo          $steps
run             100
run             $steps
EOF
}

# Prints "rate neigh_share contacts_start contacts_end cpu_rate" of one LAMMPS run (cpu_rate: per
# second of CPU time, from LAMMPS's "% CPU use" of the timed loop)
run_lammps() {
  local in=$1 log=$2
  "$LMP" -in "$in" -log "$log" -screen none
  awk '/^Loop time of/ {loop=$4; steps=$9; atoms=$12; nl++}
       /% CPU use/ && nl==2 {cpu=$1; sub("%","",cpu)}
       /^Neigh +\|/ && nl==2 {neigh=$(NF)}
       /^ *Step +Atoms/ {hdr++; getline; if (hdr==1) z0=$4}
       /^ *[0-9]+ +[0-9]+ +[-0-9.e+]+ +[-0-9.e+]+ *$/ {zl=$4}
       END {printf "%.6g %.4g %.4g %.4g %.6g\n", atoms*steps/loop, neigh/100, z0, zl, atoms*steps/loop/(cpu/100)}' "$log"
}

# Prints "rate neigh_share contacts_start contacts_end cpu_rate" of one tiledem run
run_tiledem() {
  local data=$1 steps=$2 log=$3
  "$TILEDEM" bench --data "$data" --steps "$steps" --repeats 1 --threads 1 > "$log" 2>&1
  awk '/contacts per granule at the start/ {for (i=1;i<=NF;i++) {if ($i=="contacts" && $(i+1)=="per" && !got) {z0=$(i-1); got=1}; if ($i=="after") zl=$(i-1)}}
       $1=="1" && NF==6 {rate=$2; share=$4; cpu=$6}
       END {sub("%","",share); printf "%.6g %.4g %.4g %.4g %.6g\n", rate, share/100, z0, zl, cpu}' "$log"
}

compare() {
  local name=$1 data=$2 steps=$3
  local in=$WORK/in.$name
  write_input "$data" "$steps" "$in"
  local lr=() tr=()
  : > "$WORK/$name.lammps.txt"; : > "$WORK/$name.tiledem.txt"
  for r in $(seq 1 "$ROUNDS"); do
    local l t
    l=$(run_lammps "$in" "$WORK/log.$name.lammps.$r")
    t=$(run_tiledem "$data" "$steps" "$WORK/log.$name.tiledem.$r")
    echo "$l" >> "$WORK/$name.lammps.txt"; echo "$t" >> "$WORK/$name.tiledem.txt"
    echo "  $name round $r: particle-steps/s LAMMPS $(echo "$l" | cut -d' ' -f1), tiledem $(echo "$t" | cut -d' ' -f1); per CPU second LAMMPS $(echo "$l" | cut -d' ' -f5), tiledem $(echo "$t" | cut -d' ' -f5) (load $(cut -d' ' -f1 /proc/loadavg))"
  done
  local n
  n=$(awk '$2=="atoms" {print $1}' "$data")
  local lm tm ln tn lc tc
  lm=$(cut -d' ' -f1 "$WORK/$name.lammps.txt" | median); tm=$(cut -d' ' -f1 "$WORK/$name.tiledem.txt" | median)
  lc=$(cut -d' ' -f5 "$WORK/$name.lammps.txt" | median); tc=$(cut -d' ' -f5 "$WORK/$name.tiledem.txt" | median)
  ln=$(cut -d' ' -f2 "$WORK/$name.lammps.txt" | median); tn=$(cut -d' ' -f2 "$WORK/$name.tiledem.txt" | median)
  local lz0 lz1 tz0 tz1
  read -r lz0 lz1 < <(head -1 "$WORK/$name.lammps.txt" | cut -d' ' -f3,4)
  read -r tz0 tz1 < <(head -1 "$WORK/$name.tiledem.txt" | cut -d' ' -f3,4)
  echo "$name ($n granules, $steps timed steps, median of $ROUNDS alternated rounds, 1 rank, 1 thread):"
  printf "  %-8s %18s %16s %16s %24s\n" code particle-steps/s "per CPU second" "neighbour share" "contacts/granule start,end"
  printf "  %-8s %18.4g %16.4g %15.1f%% %24s\n" LAMMPS "$lm" "$lc" "$(awk -v x="$ln" 'BEGIN {print 100*x}')" "$lz0, $lz1"
  printf "  %-8s %18.4g %16.4g %15.1f%% %24s\n" tiledem "$tm" "$tc" "$(awk -v x="$tn" 'BEGIN {print 100*x}')" "$tz0, $tz1"
  printf "  RATIO tiledem / LAMMPS (%s, measured in this run): %.2f wall-clock, %.2f per CPU second\n" "$name" \
    "$(awk -v a="$tm" -v b="$lm" 'BEGIN {print a/b}')" "$(awk -v a="$tc" -v b="$lc" 'BEGIN {print a/b}')"
}

if [[ $ONLY != pour ]]; then
  "$TILEDEM" bench --granules "$BED" --steps 1 --repeats 1 --threads 1 --write-data "$WORK/bed.data" > "$WORK/write_bed.log" 2>&1
  compare bed "$WORK/bed.data" "$BED_STEPS"
fi
if [[ $ONLY != bed ]]; then
  "$TILEDEM" bench --pour --granules "$POUR" --steps 1 --repeats 1 --threads 1 --write-data "$WORK/pour.data" > "$WORK/write_pour.log" 2>&1
  compare pour "$WORK/pour.data" "$POUR_STEPS"
fi
echo "load average $(cut -d' ' -f1-3 /proc/loadavg) at the end"
