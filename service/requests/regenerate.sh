#!/usr/bin/env bash
# Regenerates the movement primitives stored beside the requests: synthetic tutor
# demonstrations (fixed seeds) → motif learn, in the task frame of L2 that its declared symmetry in
# the scene gives (the stack: the blue cup is axially symmetric; the rotate: the box is not). Deterministic: the same build gives the same files.
# Usage: bash service/requests/regenerate.sh [path/to/motif]   (default build/motif)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
motif=${1:-$here/../../build/motif}
scenes=$here/../../model/assets/scenes
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$motif" demos --scene "$scenes/stack_left.json" --task stack --l1 cup_red --l2 cup_blue --count 10 --seed 1 -o "$tmp/stack.csv"
"$motif" learn "$tmp/stack.csv" --l1 cup_red --l2 cup_blue --scene "$scenes/stack_left.json" --name stack -o "$here/stack.primitive.json"
"$motif" demos --scene "$scenes/rotate_box.json" --task rotate --l1 cylinder_green --l2 box_yellow --count 10 --seed 2 -o "$tmp/rotate.csv"
"$motif" learn "$tmp/rotate.csv" --l1 cylinder_green --l2 box_yellow --scene "$scenes/rotate_box.json" --name rotate -o "$here/rotate.primitive.json"
