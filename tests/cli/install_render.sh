#!/usr/bin/env bash
# An installed copy works on its own: `cmake --install` into a temporary prefix, then the
# installed millsim runs a shipped scene from <prefix>/share/millsim/configs, renders a GIF with
# the installed scripts (found relative to the executable), and lists the installed scenes.
. "$(dirname "$0")/common.sh"
build=$1
out=$2/install_render
rm -rf "$out"
mkdir -p "$out"
cmake --install "$build" --prefix "$out/prefix" > "$out/install.log"
bin=$out/prefix/bin/millsim
test -x "$bin"
share=$out/prefix/share/millsim
test -f "$share/scripts/render.py" && test -f "$share/configs/spex8000.toml"
cd "$out"  # away from the source tree: nothing may come from it
env -u MILLSIM_SCRIPTS "$bin" run "$share/configs/spex8000.toml" --engine event --duration 0.02 --warmup 0.005 \
  --frames-every 0.004 --quiet -o "$out/run.h5"
env -u MILLSIM_SCRIPTS "$bin" render "$out/run.h5" -o "$out/movie.gif"
"$py" -c "
from PIL import Image
im = Image.open('$out/movie.gif')
assert im.n_frames == 6, im.n_frames
print('installed render ok:', im.size, im.n_frames, 'frames')"
"$bin" run --list-scenes | grep -q "in $share/configs"
echo "installed copy ok"
