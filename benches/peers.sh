#!/usr/bin/env bash
# Throughput against POV-Ray 3.7 on the peer scenes (examples/bench_scenes.rs
# writes each as an rtx scene and its POV-Ray twin, casting the same rays),
# both with 2 threads at 640x480, in one run on one machine. Prints render
# seconds and rays/s for each, and POV-Ray's time over rtx's (the speed-up).
# rtx's time is its render (after loading); POV-Ray's is its Trace Time.
# `glass__spp16_filtered` is `glass__spp16` with rtx's default checker
# filter (over the ray footprint, so two differential rays follow every
# bounce); the peers, like `glass__spp16`, sample the checker at the hit.
# Its row shows what that filtering costs; POV-Ray renders the same twin.
# Each is the fastest of 3 runs, rtx's and POV-Ray's taking turns. rtx
# then renders each scene three times on one thread and three times on
# two, taking turns: the fastest one-thread time over the fastest
# two-thread time of those is the scaling column. The last column is
# what the machine gives two independent renders: two
# one-thread rtx processes of the scene run at once, twice, and the
# one-thread time over the slower of the pair, times 2 (the best of the
# two tries). On a machine whose two cores each run as fast with the
# other busy it is 2; a two-thread render cannot scale past it.
#
# Mitsuba 3, when Python can import it, renders the same scenes too
# (benches/mitsuba_whitted.py, a Whitted integrator that counts its rays;
# the fastest of 3 renders after one that compiles its kernels). It follows
# one branch at glass and has no early exit, so it is not run on the
# early-exit soft-shadow scene.
#
#   bash benches/peers.sh
# POV-Ray is `apt-get install povray`; Mitsuba is `pip install mitsuba numpy`
# with an LLVM library (Debian: `apt-get install libllvm19`).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet --bin rtx --example bench_scenes
out=target/bench/peers
mkdir -p "$out"
./target/release/examples/bench_scenes "$out" > /dev/null
have_povray=0
command -v povray > /dev/null && have_povray=1
[ "$have_povray" = 1 ] || echo "POV-Ray is not installed (apt-get install povray)"
have_mitsuba=0
if python3 -c 'import mitsuba, numpy' 2> /dev/null; then
  have_mitsuba=1
  if [ -z "${DRJIT_LIBLLVM_PATH:-}" ]; then
    # Dr.Jit needs LLVM 19 or so; an older one found on its own search path
    # (Debian 12 ships 14 and 15) crashes its code generator.
    for library in /usr/lib/x86_64-linux-gnu/libLLVM-19.so /usr/lib/x86_64-linux-gnu/libLLVM.so.19.1 /usr/lib/x86_64-linux-gnu/libLLVM.so.1; do
      [ -e "$library" ] && export DRJIT_LIBLLVM_PATH="$library" && break
    done
  fi
else
  echo "Mitsuba 3 is not installed (pip install mitsuba numpy; apt-get install libllvm19)"
fi

# The machine the figures come from: Mitsuba compiles its kernels for the
# CPU it runs on (AVX-512 where there is one), so its ratio to rtx depends
# on it (docs/performance.md, thirteenth round).
if [ -r /proc/cpuinfo ]; then
  cpu_name=$(grep -m 1 '^model name' /proc/cpuinfo | sed 's/^[^:]*: *//')
  cpu_family=$(grep -m 1 '^cpu family' /proc/cpuinfo | sed 's/^[^:]*: *//')
  cpu_model=$(grep -m 1 '^model[[:space:]]*:' /proc/cpuinfo | sed 's/^[^:]*: *//')
  avx512=no
  grep -q -m 1 -w avx512f /proc/cpuinfo && avx512=yes
  echo "CPU: $cpu_name (family $cpu_family, model $cpu_model), $(nproc) cores, AVX-512: $avx512"
fi

fastest() { sort -g | head -n 1; }
# The render seconds of rtx's summary line (standard input).
render_seconds() { sed -E 's|.*; ([0-9.]+) s, [0-9.]+ Mrays/s.*|\1|'; }
echo "| scene | rtx render s | rtx Mrays/s | POV-Ray trace s | POV-Ray Mrays/s (its Rays count: no shadow rays) | POV-Ray / rtx | Mitsuba render s | Mitsuba Mrays/s | rtx / Mitsuba Mrays/s | rtx 1 thread s | rtx 1 thread / 2 threads | two 1-thread processes at once: 2 x alone / slower |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|"
for name in spheres_hard__spp16 soft_shadow__spp16_noexit soft_shadow__spp16 glass__spp16 glass__spp16_filtered hyperboloid__spp16; do
  aa=()
  case $name in *spp16*) aa=(+A0.0 +AM1 +R4 +J1.0) ;; esac
  # rtx and POV-Ray take turns, so that both meet the shared machine in
  # the same state (on a busy VM its speed drifts by tens of percent over
  # a minute).
  rtx_s=() rtx_m="" pov_s=()
  for _ in 1 2 3; do
    line=$(./target/release/rtx render "$out/$name.ron" -o "$out/$name.rtx.png" --threads 2)
    rtx_s+=("$(render_seconds <<< "$line")")
    rtx_m=$(sed -E 's|.* ([0-9.]+) Mrays/s.*|\1|' <<< "$line")
    if [ "$have_povray" = 1 ]; then
      log=$(povray "+I$out/$name.pov" "+O$out/$name.pov.png" +FN +W640 +H480 -D +WT2 File_Gamma=1.0 "${aa[@]}" 2>&1)
      pov_s+=("$(grep 'Trace Time' <<< "$log" | sed -E 's/.*\(([0-9.]+) seconds\).*/\1/')")
      pov_rays=$(grep -E '^Rays:' <<< "$log" | awk '{ print $2 }')
    fi
  done
  rtx_best=$(printf '%s\n' "${rtx_s[@]}" | fastest)
  # The scaling column from one-thread and two-thread renders that take
  # turns (the order swapped each time), so that both meet the VM in the
  # same state: the two-thread renders above are minutes apart, between
  # POV-Ray's.
  one_s=() two_s=()
  for turn in 1 2 3; do
    for threads in $([ "$turn" = 2 ] && echo 2 1 || echo 1 2); do
      seconds=$(./target/release/rtx render "$out/$name.ron" -o "$out/$name.rtx$threads.png" --threads "$threads" | render_seconds)
      case $threads in
        1) one_s+=("$seconds") ;;
        2) two_s+=("$seconds") ;;
      esac
    done
  done
  one_best=$(printf '%s\n' "${one_s[@]}" | fastest)
  two_best=$(printf '%s\n' "${two_s[@]}" | fastest)
  pair_slower=()
  for _ in 1 2; do
    ./target/release/rtx render "$out/$name.ron" -o "$out/$name.pair_a.png" --threads 1 > "$out/pair_a.txt" &
    pair_pid=$!
    pair_b=$(./target/release/rtx render "$out/$name.ron" -o "$out/$name.pair_b.png" --threads 1)
    wait "$pair_pid"
    pair_a=$(render_seconds < "$out/pair_a.txt")
    pair_b=$(render_seconds <<< "$pair_b")
    pair_slower+=("$(printf '%s\n%s\n' "$pair_a" "$pair_b" | sort -g | tail -n 1)")
  done
  pair_best=$(printf '%s\n' "${pair_slower[@]}" | fastest)
  machine_scaling=$(awk -v o="$one_best" -v p="$pair_best" 'BEGIN { printf "%.2f", 2 * o / p }')
  scaling=$(awk -v o="$one_best" -v t="$two_best" 'BEGIN { printf "%.2f", o / t }')
  rays=$(awk -v s="${rtx_s[2]}" -v m="$rtx_m" 'BEGIN { print s * m }')
  rtx_rate=$(awk -v r="$rays" -v s="$rtx_best" 'BEGIN { printf "%.2f", r / s }')
  pov_best="-" pov_rate="-" ratio="-"
  if [ "$have_povray" = 1 ]; then
    pov_best=$(printf '%s\n' "${pov_s[@]}" | fastest)
    pov_rate=$(awk -v r="$pov_rays" -v s="$pov_best" 'BEGIN { printf "%.2f", r / s / 1e6 }')
    ratio=$(awk -v p="$pov_best" -v r="$rtx_best" 'BEGIN { printf "%.2f", p / r }')
  fi
  mitsuba_s="-" mitsuba_rate="-" rate_ratio="-"
  # (Mitsuba's twin of the filtered glass is glass__spp16's: not run twice.)
  if [ "$have_mitsuba" = 1 ] && [ "$name" != soft_shadow__spp16 ] && [ "$name" != glass__spp16_filtered ]; then
    # A failing Mitsuba (no LLVM it can use, say) leaves its columns empty
    # instead of ending the table.
    if mitsuba_line=$(python3 benches/mitsuba_whitted.py "$out/$name.json" --threads 2 --repeat 3 | tail -n 1) \
      && [[ $mitsuba_line == mitsuba* ]]; then
      read -r _ mitsuba_s mitsuba_rays <<< "$mitsuba_line"
      mitsuba_rate=$(awk -v r="$mitsuba_rays" -v s="$mitsuba_s" 'BEGIN { printf "%.2f", r / s / 1e6 }')
      rate_ratio=$(awk -v a="$rtx_rate" -v b="$mitsuba_rate" 'BEGIN { printf "%.2f", a / b }')
    else
      echo "Mitsuba failed on $name (its output is above; set DRJIT_LIBLLVM_PATH to an LLVM 19 library)" >&2
    fi
  fi
  echo "| $name | $rtx_best | $rtx_rate | $pov_best | $pov_rate | $ratio | $mitsuba_s | $mitsuba_rate | $rate_ratio | $one_best | $scaling | $machine_scaling |"
done
