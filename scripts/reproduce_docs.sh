#!/usr/bin/env bash
# Re-measures every figure quoted in docs/: runs the full-length experiments
# and copies their tables and figures to docs/results/. About 5 minutes on
# a 2-core machine, plus about 12 for the reality experiment. Needs the package installed with its sim extras.
# (The closed-loop tables of docs/plant.md come from
# docs/results/plant_tables.py, the campaigns of docs/campaigns.md from the
# commands quoted there.)
# AERMAN may be a command with arguments, e.g.
#   AERMAN="python -m aerman.cli" bash scripts/reproduce_docs.sh
set -euo pipefail
cd "$(dirname "$0")/.."
read -r -a AERMAN_CMD <<< "${AERMAN:-aerman}"
OUT=${OUT:-out/docs}
RES=docs/results
mkdir -p "$RES"
run() { echo "== aerman $*"; "${AERMAN_CMD[@]}" "$@" --no-progress; }
run experiment disturbance --out "$OUT/disturbance"
run experiment disturbance --noise --out "$OUT/disturbance_noisy"
run experiment hover --out "$OUT/hover"
run experiment hover --noise --out "$OUT/hover_noisy"
run experiment faults --out "$OUT/faults"
cp "$OUT/disturbance/table1.md" "$RES/table1.md"
cp "$OUT/disturbance/table1.csv" "$RES/table1.csv"
cp "$OUT/disturbance/fig5_tau_dis.png" "$RES/fig5_tau_dis.png"
cp "$OUT/disturbance_noisy/table1.md" "$RES/table1_noisy.md"
cp "$OUT/disturbance_noisy/table1.csv" "$RES/table1_noisy.csv"
cp "$OUT/disturbance_noisy/fig5_tau_dis.png" "$RES/fig5_tau_dis_noisy.png"
for f in hover.md hover.csv fig9_position_error.png fig10_attitude_error.png \
         fig11_period1_stats.png fig12_period2_stats.png gains.toml; do
  cp "$OUT/hover/$f" "$RES/$f"
done
cp "$OUT/hover_noisy/hover_noisy.md" "$OUT/hover_noisy/hover_noisy.csv" "$RES/"
cp "$OUT/hover_noisy/fig9_position_error.png" "$RES/fig9_position_error_noisy.png"
cp "$OUT/faults/faults.md" "$OUT/faults/faults.csv" "$RES/"
run experiment reality --out "$OUT/reality"
cp "$OUT/reality/reality.md" "$OUT/reality/reality.csv" "$OUT/reality/reality_tau.png" "$RES/"
run experiment grasp --out "$OUT/grasp"
run experiment grasp --realistic --out "$OUT/grasp"
cp "$OUT"/grasp/grasp*.md "$OUT"/grasp/grasp*.csv "$OUT"/grasp/grasp*.png "$RES/"
echo "docs/results updated"
