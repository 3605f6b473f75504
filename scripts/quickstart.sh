#!/usr/bin/env bash
# The main job of the README: install, build, then run the studio's whole flow on built-in
# defaults, leaving everything in out/quickstart/:
#   generate a town -> forecast it (baselines) -> tokenize + reconstruct with the shipped
#   tokenizer -> score everything -> render a forecast video, a comparison figure and plots.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
out=${OCC_QUICKSTART_OUT:-$root/out/quickstart}
scenes=${OCC_QUICKSTART_SCENES:-5}

step() { printf '\n\033[1m== %s\033[0m\n' "$*"; }

step "install and build"
bash scripts/install-deps.sh
bash scripts/build.sh
occ=$root/build/bin/occ
mkdir -p "$out"

step "generate a procedural town ($scenes scenes x 40 frames, seed 2026)"
"$occ" generate -o "$out/town" -n "$scenes" --frames 40 --seed 2026 --val-ratio 0.4 --force
"$occ" info "$out/town" > "$out/town-summary.txt"
head -8 "$out/town-summary.txt"

step "forecast the val split with the baselines"
"$occ" forecast --method copy --data "$out/town" --split val --out "$out/forecast-copy"
"$occ" forecast --method warp --data "$out/town" --split val --out "$out/forecast-warp"

step "reconstruct the val split with the shipped scene tokenizer"
"$occ" reconstruct "$out/town" --split val -o "$out/recon"

step "score: occupancy forecasting, planning and tokenizer reconstruction"
"$occ" eval --data "$out/town" --forecast "$out/forecast-copy" --out "$out/report" --name copy
"$occ" eval --data "$out/town" --forecast "$out/forecast-warp" --out "$out/report" --name warp
"$occ" eval --data "$out/town" --recon "$out/recon" --out "$out/report" --name recon

scene=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["splits"]["val"][0])' \
        "$out/town/occ_infos.json" 2>/dev/null || true)
[ -n "$scene" ] || scene=$(ls "$out/forecast-warp" | grep -v '\.json$' | head -n 1)

step "forecast video of $scene: ground truth | forecast | diff"
"$occ" video --data "$out/town" --scene "$scene" --forecast "$out/forecast-warp" \
  --layout triple --view chase --size 1920x1080 -o "$out/forecast-$scene.mp4"

step "comparison figure (ground truth, copy, warp, diff x 1/2/3 s)"
"$occ" figure --data "$out/town" --sample "$scene/10" \
  -f "$out/forecast-copy" -f "$out/forecast-warp" --steps 2,4,6 \
  -o "$out/comparison.png" -o "$out/comparison.pdf"
"$occ" plot --eval "$out/report/copy.json" --eval "$out/report/warp.json" -o "$out/horizon.svg"

step "done: $out"
cat <<TXT
  forecast video      $out/forecast-$scene.mp4
  comparison figure   $out/comparison.png (.pdf)
  metrics report      $out/report/warp.md (and copy, recon; .json .csv .tex beside them)
  horizon plot        $out/horizon.svg

  explore it in the browser (prints the URL to open; Ctrl-C to stop):
    $occ studio $out/town -f $out/forecast-copy -f $out/forecast-warp
TXT
cat "$out/report/warp.md"
