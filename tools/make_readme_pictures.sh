#!/bin/sh
# Regenerate the README pictures (docs/images) with the commands the README shows.
# Usage: tools/make_readme_pictures.sh   (after make setup; about two minutes on 2 cores)
set -eu
cd "$(dirname "$0")/.."
GP=.venv/bin/grasp-planner
WORK=out/pictures
IMAGES=docs/images
HORSE=../shared/objects/horse.off
MUG=grasp_planner_ros/resources/objects/mug.obj
mkdir -p "$WORK" "$IMAGES"
for hand in sah_right tri_finger; do
    short=$( [ "$hand" = sah_right ] && echo sah || echo "$hand" )
    $GP plan --hand "$hand" --object "$HORSE" --positions 120 --orientations 42 --workers 2 \
        --no-progress -o "$WORK/horse_$hand.json"
    $GP render "$WORK/horse_$hand.json" --top 4 --size 1000 760 -o "$IMAGES/horse_$short.png"
    $GP plan --hand "$hand" --object "$MUG" --positions 60 --orientations 60 --workers 2 \
        --no-progress -o "$WORK/mug_$hand.json"
    $GP render "$WORK/mug_$hand.json" --top 4 --size 1000 760 -o "$IMAGES/mug_$short.png"
done
$GP export "$WORK/horse_sah_right.json" --grasp 0 -o "$WORK/horse_sah_grasp0.glb"
$GP render-curvature "$HORSE" --size 800 640 -o "$IMAGES/horse_curvature.png"
$GP render-workspace sah_right --size 800 640 -o "$IMAGES/sah_workspace.png"
