#!/usr/bin/env bash
# Re-measures every figure docs/convergence.md shows and splices the
# generated tables into it. The page's text quotes no number of its own:
# each table between `<!-- generated: FILE -->` and `<!-- end generated -->`
# is FILE, written by the runs below from their CSV. Run from anywhere:
#   bash docs/render-convergence.sh            (all runs, ~15 minutes on 2 cores)
#   bash docs/render-convergence.sh --splice   (only re-splice the tables)
set -euo pipefail
cd "$(dirname "$0")/.."
out=docs/convergence

if [[ "${1:-}" != "--splice" ]]; then
  cargo build --release --quiet --bin rtx --example noise_estimate_accuracy --example early_exit_bias
  rtx=target/release/rtx
  "$rtx" converge scenes/antialiasing.ron --out "$out/antialiasing" --width 240 --height 180 --quiet
  "$rtx" converge scenes/soft_shadow.ron --out "$out/soft_shadow" --width 240 --height 160 --quiet
  "$rtx" converge scenes/aa_00.ron --out "$out/aa_00" --width 240 --height 160 --reference-spp 1024 --quiet
  "$rtx" converge scenes/shadow_soft_02_extreme_ssaa16.ron --out "$out/shadow_soft_02" --width 160 --height 120 --quiet
  target/release/examples/early_exit_bias "$out/early_exit_bias"
  target/release/examples/noise_estimate_accuracy "$out/noise_estimate" 160 120 16
  cargo run --release --quiet --example texture_filter_error scenes/aa_00.ron 1024 > "$out/texture_filter.md"
  {
    echo '```'
    "$rtx" render scenes/aa_00.ron -o "$out/aa_00/adaptive.png" --target-noise 0.004 \
      --spp-map "$out/aa_00/adaptive_spp.png" --noise-map "$out/aa_00/adaptive_noise.png" 2>&1
    echo '```'
  } > "$out/aa_00/adaptive.txt"
  machine="$(nproc) cores, $(lscpu | sed -n 's/^Model name: *//p' | head -n 1)"
  echo "Measured on $machine, release build, $(date -u +%Y-%m-%d), by \`bash docs/render-convergence.sh\`." \
    > "$out/measured.md"
fi

# Replace each generated block's body with the current file, or with one
# section of it: `<!-- generated: FILE -->` or `<!-- generated: FILE ## Heading -->`.
awk -v dir="docs" '
  /^<!-- generated: .* -->$/ {
    print
    spec = $0
    sub(/^<!-- generated: /, "", spec)
    sub(/ -->$/, "", spec)
    file = spec
    section = ""
    if (index(spec, " ## ") > 0) {
      file = substr(spec, 1, index(spec, " ## ") - 1)
      section = "## " substr(spec, index(spec, " ## ") + 4)
    }
    inside = (section == "")
    while ((getline line < (dir "/" file)) > 0) {
      if (section != "") {
        if (line == section) { inside = 1; continue }
        else if (inside && line ~ /^## /) { inside = 0 }
      }
      if (inside) print line
    }
    close(dir "/" file)
    skipping = 1
    next
  }
  /^<!-- end generated -->$/ { skipping = 0 }
  !skipping { print }
' docs/convergence.md > docs/convergence.md.new
mv docs/convergence.md.new docs/convergence.md
