#!/usr/bin/env bash
# The Python reader: installed with pip into a virtual environment that sees Debian's numpy and
# h5py (no network: --no-build-isolation, --no-index), imported from outside the source tree, and
# checked against the run file it reads (tests/python/test_reader.py).
. "$(dirname "$0")/common.sh"
millsim=$1
out=$2/python_reader
rm -rf "$out"
mkdir -p "$out"
"$millsim" run "$src/configs/spex8000.toml" --engine event --duration 0.06 --warmup 0.02 --frames-every 0.01 --quiet -o "$out/run.h5"
if "$py" -m venv --system-site-packages "$out/venv" 2> "$out/venv_err.txt"; then
  cp -r "$src/python" "$out/python_src"  # pip builds in the folder it installs from: not in the source tree
  "$out/venv/bin/pip" install --quiet --no-build-isolation --no-index "$out/python_src"
  reader="$out/venv/bin/python"
  echo "installed with pip into $out/venv"
else  # python3-venv missing (scripts/setup installs it): the reader from the source tree
  echo "no venv ($(head -1 "$out/venv_err.txt")): reading through PYTHONPATH"
  export PYTHONPATH="$src/python"
  reader=$py
fi
cd "$out"
"$reader" "$src/tests/python/test_reader.py" "$out/run.h5" "$out"
