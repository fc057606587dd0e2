#!/usr/bin/env bash
# Frames end to end: `millsim run --frames-every` writes /frames and an XDMF file whose every
# HDF5 reference exists with the shape it declares (checked with Python's XML parser and
# h5py), and `millsim render` writes the GIF, the PNG frames and the heat map it promises.
. "$(dirname "$0")/common.sh"
millsim=$1
out=$2/frames
rm -rf "$out"
mkdir -p "$out"
for engine in soft event; do
  "$millsim" run "$src/configs/spex8000.toml" --engine $engine --duration 0.02 --warmup 0.005 \
    --set balls.diameter_mm=9.52 --frames-every 0.002 --quiet -o "$out/$engine.h5"
  test -s "$out/$engine.xmf"
done
"$py" - "$out" <<'PY'
import os, sys
import xml.etree.ElementTree as ET
import h5py
out = sys.argv[1]
for engine in ("soft", "event"):
    root = ET.parse(os.path.join(out, engine + ".xmf")).getroot()   # valid XML or this raises
    assert root.tag == "Xdmf" and root.get("Version") == "3.0"
    grids = root.findall("./Domain/Grid/Grid")
    with h5py.File(os.path.join(out, engine + ".h5"), "r") as f:
        frames = f["frames/time_s"].shape[0]
        assert len(grids) == frames == 11, (len(grids), frames)
        refs = 0
        for item in root.iter("DataItem"):
            if item.get("Format") != "HDF":
                continue
            name, _, dset = item.text.strip().partition(":")
            assert name == engine + ".h5", name
            dims = tuple(int(v) for v in item.get("Dimensions").split())
            assert dset in f, dset
            assert f[dset].shape == dims, (dset, f[dset].shape, dims)
            refs += 1
        assert refs == frames * 6, refs   # position, velocity, spin, diameter, triangles, mesh points
        # each hyperslab selects frame k of its dataset
        for k, g in enumerate(grids):
            slab = g.find("./Grid[@Name='balls']/Geometry/DataItem/DataItem")
            assert slab.text.split()[0] == str(k)
print("XDMF ok")
PY
"$millsim" render "$out/soft.h5" "$out/event.h5" -o "$out/movie.gif" --from 0.004 --to 0.012
test -s "$out/movie.gif"
test -s "$out/movie_heatmap.png"
"$millsim" render "$out/event.h5" -o "$out/frames_png" --color impact_energy --from 0.01 --to 0.014
test "$(ls "$out/frames_png" | wc -l)" -eq 3
for f in "$out"/frames_png/*.png; do test -s "$f"; done
test -s "$out/frames_png_heatmap.png"
# The vial's own frame (the balls seen from the vial), and a frame name that is not one: exit 2.
"$millsim" render "$out/event.h5" -o "$out/vial_png" --frame vial --from 0.01 --to 0.014
test "$(ls "$out/vial_png" | wc -l)" -eq 3
set +e
"$millsim" render "$out/event.h5" -o "$out/x_png" --frame body 2> "$out/err_frame.txt"
rc=$?
set -e
test $rc -eq 2 && grep -q -- "--frame: body not in {lab,vial}" "$out/err_frame.txt"
"$py" - "$out/movie.gif" <<'PY'
import sys
from PIL import Image
im = Image.open(sys.argv[1])
assert im.n_frames == 5, im.n_frames
print("GIF ok:", im.size, im.n_frames, "frames")
PY
# An MP4 with ffmpeg (5 frames of H.264, as the GIF); without it, one line and exit 2.
if command -v ffmpeg > /dev/null && command -v ffprobe > /dev/null; then
  "$millsim" render "$out/soft.h5" "$out/event.h5" -o "$out/movie.mp4" --from 0.004 --to 0.012
  test "$(ffprobe -v error -select_streams v:0 -count_frames -show_entries stream=codec_name,nb_read_frames -of csv=p=0 "$out/movie.mp4")" = "h264,5"
  echo "MP4 ok"
else
  set +e
  "$millsim" render "$out/soft.h5" -o "$out/movie.mp4" 2> "$out/err_mp4.txt"
  rc=$?
  set -e
  test $rc -eq 2
  grep -q "an MP4 needs ffmpeg" "$out/err_mp4.txt"
  test "$(wc -l < "$out/err_mp4.txt")" -eq 1
  echo "no ffmpeg: MP4 refused with exit 2"
fi
# A run without frames cannot be rendered: a clear message, not a traceback.
"$millsim" run "$src/configs/binary_head_on.toml" --quiet -o "$out/plain.h5"
if "$millsim" render "$out/plain.h5" -o "$out/x.gif" 2> "$out/err.txt"; then exit 1; fi
grep -q "has no /frames: run it with" "$out/err.txt"
echo "render ok"
