#!/usr/bin/env bash
# Runs the same occ render / figure / video / export-mesh command lines with two occ executables
# and compares every output byte for byte: the proof that a refactor of views/ or app/ leaves the
# CLI's files unchanged. Exits 1 when any output differs or a command fails.
#
#   scripts/compare-view-outputs.sh OLD_OCC NEW_OCC WORK_DIR
#
# Small sizes, so it runs in about a minute on two cores. The dataset and forecasts are made once
# with OLD_OCC (WORK_DIR/data, WORK_DIR/warp, WORK_DIR/copy); the real Occ3D frame from
# ../shared/data/occ3d_sample is used when present.
set -uo pipefail
if [ $# -ne 3 ]; then
  echo "usage: $0 OLD_OCC NEW_OCC WORK_DIR" >&2
  exit 2
fi
old="$1" new="$2" work="$3"
root="$(cd "$(dirname "$0")/.." && pwd)"
mkdir -p "$work"
D="$work/data"
if [ ! -f "$work/complete" ]; then
  rm -rf "$D" "$work/warp" "$work/copy"
  "$old" generate --out "$D" --scenes 1 --frames 14 --seed 5 --val-ratio 1 --quiet || exit 1
  "$old" forecast --method warp --data "$D" --out "$work/warp" --quiet || exit 1
  "$old" forecast --method copy --data "$D" --out "$work/copy" --quiet || exit 1
  touch "$work/complete"
fi
scene="$(ls "$D/gts" | head -1)"
S="$D:$scene"
# Forecasts start at frame 4 (5 observed frames); A is one of them.
A=5
fc="$(find "$work/warp" -name 'forecast.npz' | sort | head -1)"
real="$root/../shared/data/occ3d_sample/labels.npz"

failures=0 compared=0
# run NAME OUTPUT_SUFFIX ARGS...: OUT in ARGS is replaced by the output path of each run.
run() {
  local name="$1" suffix="$2"
  shift 2
  local outs=()
  for who in old new; do
    local exe out args=()
    exe="$old"
    [ "$who" = new ] && exe="$new"
    # Each run in its own folder, so side files (.bin, .mtl) are compared too.
    rm -rf "$work/out/$who/$name"
    mkdir -p "$work/out/$who/$name"
    out="$work/out/$who/$name/out$suffix"
    for a in "$@"; do args+=("${a//OUT/$out}"); done
    if ! "$exe" "${args[@]}" >"$work/out/$who/$name.log" 2>&1; then
      echo "FAIL $name: $who exited non-zero ($(tail -1 "$work/out/$who/$name.log"))"
      failures=$((failures + 1))
      return
    fi
    outs+=("$work/out/$who/$name")
  done
  compared=$((compared + 1))
  if diff -r -q "${outs[0]}" "${outs[1]}" >/dev/null && [ -n "$(ls -A "${outs[0]}")" ]; then
    echo "same $name"
  elif [ "$suffix" = .pdf ] && cmp -s <(LC_ALL=C sed 's/CreationDate (D:[0-9]*Z)//' "${outs[0]}/out.pdf") \
                                    <(LC_ALL=C sed 's/CreationDate (D:[0-9]*Z)//' "${outs[1]}/out.pdf"); then
    echo "same $name (but cairo's /CreationDate)"
  else
    echo "DIFF $name: ${outs[0]} ${outs[1]}"
    failures=$((failures + 1))
  fi
}

run render-chase-embree .png render "$S:4" --view chase --size 320x180 --backend embree -o OUT
run render-bev-gl .png render "$S:4" --view bev --size 256x256 --backend gl -o OUT
run render-orbit-gl .png render "$S:4" --view orbit --yaw 35 --pitch 20 --distance 30 --size 320x180 --backend gl -o OUT
run render-custom-gl .png render "$S:4" --view custom --eye -20,4,15 --target 10,0,0 --fov 50 --size 320x180 --backend gl -o OUT
run render-diff-errors .png render "$S:$A" --diff "$S:$((A + 2))" --diff-mode errors --view overview --size 320x180 --backend gl -o OUT
run render-plan .png render "$S:$A" --plan "$fc" --view chase --size 320x180 --backend gl --no-shadows -o OUT
run render-look-embree .png render "$S:6" --view front --size 200x120 --backend embree --ssaa 2 --ao --ao-samples 4 --palette nuscenes --background white --no-edges -o OUT
run render-trajectory-none .png render "$S:4" --trajectory none --view chase --size 320x180 --backend gl -o OUT
if [ -f "$real" ]; then
  run render-real-overview .png render "$real" --view overview --size 320x240 --backend gl --mask dim -o OUT
  run mesh-real .glb export-mesh "$real" -o OUT
fi
run figure-png .png figure "$S:$A" -f "$work/warp" -f "$work/copy" --steps 1,2,4 --backend gl --quality draft --dpi 80 -q -o OUT
run figure-svg .svg figure "$S:$A" -f "$work/warp" --backend gl --dpi 60 --diff-mode errors -q -o OUT
run figure-pdf .pdf figure "$S:$A" -f "$work/warp" --backend gl --dpi 60 --view bev -q -o OUT
run figure-older-spelling .png figure --data "$D" --sample "$scene/$A" -f "$work/warp" --backend gl --quality draft --dpi 60 -q -o OUT
run video-side-by-side .mp4 video "$S" -f "$work/warp" --size 320x180 -q -o OUT
run video-triple-overview .mp4 video "$S" -f "$work/warp" --layout triple --view overview --horizon 1.5 --size 320x180 -q -o OUT
run video-anchor-frames / video "$S:$A" -f "$work/warp" --walk anchor --size 256x144 -q -o OUT
run video-grid-front .mp4 video "$S" -f "$work/warp" -f "$work/copy" --layout grid --view front --size 320x180 -q -o OUT
run video-older-spelling .mp4 video --data "$D" --scene "$scene" --layout single --size 256x144 -q -o OUT
run mesh-glb .glb export-mesh "$S:4" -o OUT
run mesh-gltf-line .gltf export-mesh "$S:4" --trajectory line --palette nuscenes -o OUT
run mesh-ply .ply export-mesh "$S:4" --no-ego -o OUT
run mesh-obj-per-face .obj export-mesh "$scene/4" --data "$D" --per-face -o OUT

echo "compared $compared outputs: $failures differ or failed"
[ "$failures" -eq 0 ]
