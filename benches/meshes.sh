#!/usr/bin/env bash
# Mesh benchmark: a rippled icosphere of 1,310,720 triangles on a floor,
# 640x480, hard shadows, at 1 and 16 spp, rendered by rtx and, when it is
# installed, by POV-Ray 3.7 as a mesh2 of the same triangles and normals.
#
#   bash benches/meshes.sh
#
# Prints rtx's load, BVH build and render times, rays/s and RSS, tobj's
# parse time alone on the same file, and POV-Ray's parse and trace times.
# Needs GNU time (/usr/bin/time); POV-Ray is `apt-get install povray`.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ ! -x /usr/bin/time ]; then
  echo "benches/meshes.sh needs GNU time: apt-get install time" >&2
  exit 2
fi
cargo build --release --quiet --bin rtx --example generate_meshes --example obj_parse_time
out=target/bench/meshes
mkdir -p "$out"
[ -f "$out/displaced_sphere.obj" ] || ./target/release/examples/generate_meshes "$out" --big > /dev/null
obj=$out/displaced_sphere.obj

for spp in 1 16; do
  mode="FullPhong, Shadow, Multithread"
  [ "$spp" -gt 1 ] && mode="$mode, SSAA$spp"
  cat > "$out/mesh__spp$spp.ron" <<RON
(
    camera: (eye: (0.0, 1.6, 4.2), look_at: (0.0, 0.9, 0.0), fov: 40.0, width: 640, height: 480),
    render: (mode: [$mode], background: (0.0, 0.0, 0.0), ambient: (0.1, 0.1, 0.1)),
    materials: {
        "floor": (diffuse: (0.56, 0.56, 0.56), ambient: (0.56, 0.56, 0.56), specular: (0.0, 0.0, 0.0), shininess: 1.0),
        "clay": (diffuse: (0.72, 0.36, 0.08), ambient: (0.72, 0.36, 0.08), specular: (0.4, 0.4, 0.4), shininess: 40.0),
    },
    lights: [Point(position: (3.0, 5.0, 4.0), radius: 0.0)],
    objects: [
        Plane(material: "floor"),
        Mesh(path: "displaced_sphere.obj", material: "clay", transform: (translate: (0.0, 1.0, 0.0))),
    ],
)
RON
done

# The POV-Ray twin: the same vertices, normals and faces as a mesh2.
pov=$out/mesh.pov
{
  echo '#version 3.7;'
  echo 'global_settings { assumed_gamma 1.0 max_trace_level 5 adc_bailout 0 ambient_light rgb <1, 1, 1> }'
  echo 'background { rgb <0, 0, 0> }'
  vfov=40
  hfov=$(awk -v v=$vfov 'BEGIN { pi = atan2(0, -1); printf "%.9f", 2 * atan2(sin(v * pi / 360) / cos(v * pi / 360) * 640 / 480, 1) * 180 / pi }')
  echo "camera { perspective location <0, 1.6, 4.2> right -x*image_width/image_height up y angle $hfov look_at <0, 0.9, 0> }"
  echo 'light_source { <3, 5, 4> color rgb <1, 1, 1> }'
  echo 'plane { <0, 1, 0>, 0 texture { pigment { rgb <0.7, 0.7, 0.7> } finish { ambient 0.08 diffuse 0.8 } } }'
  awk '
    /^v /  { v[nv++] = "<" $2 ", " $3 ", " $4 ">" }
    /^vn / { n[nn++] = "<" $2 ", " $3 ", " $4 ">" }
    /^f /  { split($2, a, "/"); split($3, b, "/"); split($4, c, "/"); f[nf++] = "<" a[1]-1 ", " b[1]-1 ", " c[1]-1 ">" }
    END {
      print "mesh2 {"
      printf "vertex_vectors { %d", nv; for (i = 0; i < nv; i++) printf ",\n%s", v[i]; print " }"
      printf "normal_vectors { %d", nn; for (i = 0; i < nn; i++) printf ",\n%s", n[i]; print " }"
      printf "face_indices { %d", nf; for (i = 0; i < nf; i++) printf ",\n%s", f[i]; print " }"
      print "texture { pigment { rgb <0.9, 0.45, 0.1> } finish { ambient 0.08 diffuse 0.8 phong 0.4 phong_size 40 } }"
      print "translate <0, 1, 0> }"
    }' "$obj"
} > "$pov"

echo "Mesh: $(grep -c '^f ' "$obj") triangles, $(du -h "$obj" | cut -f1) OBJ"
./target/release/examples/obj_parse_time "$obj"
echo
echo "| spp | rtx wall s (load+build+render) | rtx BVH build s | rtx render s | rtx Mrays/s | rtx RSS MB | POV-Ray parse s | POV-Ray trace s | POV-Ray RSS MB | POV-Ray / rtx render |"
echo "|---|---|---|---|---|---|---|---|---|---|"
field() { sed -E "s|.*$1.*|\\1|" <<< "$2"; }
for spp in 1 16; do
  result=$(/usr/bin/time -f "TIME %e %M" ./target/release/rtx render "$out/mesh__spp$spp.ron" -o "$out/rtx_$spp.png" 2>&1)
  stats=$(grep -v '^TIME' <<< "$result")
  wall=$(grep '^TIME' <<< "$result" | awk '{print $2}')
  rss=$(grep '^TIME' <<< "$result" | awk '{printf "%.0f", $3 / 1024}')
  render=$(field '; ([0-9.]+) s, [0-9.]+ Mrays/s' "$stats")
  mrays=$(field ' ([0-9.]+) Mrays/s' "$stats")
  build=$(field 'BVH built in ([0-9.]+) s' "$stats")
  pov_parse="-"; pov_trace="-"; pov_rss="-"; ratio="-"
  if command -v povray > /dev/null; then
    aa="-A"; [ "$spp" -gt 1 ] && aa="+A0.0 +AM1 +R4 +J1.0"
    # shellcheck disable=SC2086
    pov_out=$(/usr/bin/time -f "TIME %e %M" povray "+I$pov" "+O$out/povray_$spp.png" +FN +W640 +H480 -D +WT2 File_Gamma=1.0 $aa 2>&1)
    pov_parse=$(grep 'Parse Time' <<< "$pov_out" | sed -E 's/.*\(([0-9.]+) seconds\).*/\1/')
    pov_trace=$(grep 'Trace Time' <<< "$pov_out" | sed -E 's/.*\(([0-9.]+) seconds\).*/\1/')
    pov_rss=$(grep '^TIME' <<< "$pov_out" | awk '{printf "%.0f", $3 / 1024}')
    ratio=$(awk -v p="$pov_trace" -v r="$render" 'BEGIN { printf "%.2f", p / r }')
  fi
  echo "| $spp | $wall | $build | $render | $mrays | $rss | $pov_parse | $pov_trace | $pov_rss | $ratio |"
done
