#!/usr/bin/env bash
# Regenerates the tables and figures of docs/comparison.md (run from the repository root).
set -euo pipefail
ALL=$(python -c "from adcc.controllers import CONTROLLERS; print(','.join(CONTROLLERS))")
for s in ur5-plane-known-stiffness ur5-plane-unknown-stiffness ur5-plane-payload-pickup \
         ur5-plane-long-stroke panda-plane-known-stiffness; do
  adcc compare "scenarios/$s.yaml" --controllers "$ALL" --out "runs/compare-$s" --quiet
done
cp runs/compare-ur5-plane-payload-pickup/compare-force.png docs/figures/compare-pickup-force.png
cp runs/compare-ur5-plane-long-stroke/compare-force.png docs/figures/compare-stroke-force.png
cp runs/compare-ur5-plane-known-stiffness/compare-force.png docs/figures/compare-ur5-force.png
