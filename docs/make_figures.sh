#!/usr/bin/env bash
# Regenerates the figures of README.md and docs/ (run from the repository root, adcc installed).
set -euo pipefail
adcc run scenarios/ur5-plane-known-stiffness.yaml --out runs/readme-ur5 --quiet
adcc run scenarios/ur5-plane-known-stiffness-continuous.yaml --out runs/readme-ur5-continuous --quiet
cp runs/readme-ur5/force.png docs/figures/ur5-plane-sampled-force.png
cp runs/readme-ur5-continuous/force.png docs/figures/ur5-plane-continuous-force.png
python benchmarks/sampled_accuracy.py
adcc run scenarios/ur5-plane-unknown-stiffness.yaml --out runs/readme-ur5-unknown --quiet
cp runs/readme-ur5-unknown/force.png docs/figures/ur5-plane-unknown-stiffness-force.png
adcc study residual scenarios/planar2-line-unknown-stiffness.yaml --duration 6 --out runs/residual-planar2 --quiet && cp runs/residual-planar2/residual.png docs/figures/residual-planar2.png
python benchmarks/docs_pages.py  # docs/figures/page-*.png (headless Chromium)
