#!/usr/bin/env bash
# End to end as a user: `millsim run --json` on the validation scene (also with --threads 2: a
# warning, the same summary) and a short SPEX window, then the HDF5 file opened with h5py
# (docs/model.md §7) and checked against the JSON summary.
. "$(dirname "$0")/common.sh"
millsim=$1
out=$2
mkdir -p "$out"
"$millsim" run "$src/configs/binary_head_on.toml" --json -o "$out/head_on.h5" > "$out/head_on.json" 2> "$out/head_on.err"
# Threads on a scene too small for them: a warning, and the same summary (bit for bit for every count).
"$millsim" run "$src/configs/binary_head_on.toml" --json --threads 2 -o "$out/head_on_2.h5" > "$out/head_on_2.json" \
  2> "$out/head_on_2.err"
grep -q "warning: --threads 2 with 2 balls: .* likely slower than with one thread" "$out/head_on_2.err" ||
  { echo "FAIL: no warning for --threads 2 on 2 balls: $(cat "$out/head_on_2.err")"; exit 1; }
if grep -q "warning: --threads" "$out/head_on.err"; then echo "FAIL: a threads warning without --threads"; exit 1; fi
"$millsim" run "$src/configs/spex8000.toml" --duration 0.03 --warmup 0.01 --set balls.diameter_mm=9.52 --json --quiet \
  -o "$out/spex.h5" > "$out/spex.json"
"$py" - "$out" <<'PY'
import json, sys
import h5py
out = sys.argv[1]
need = ["engine", "n_balls", "simulated_s", "measured_s", "E_d_W", "E_d_head_on_W", "E_d_glancing_W",
        "E_d_ball_ball_W", "E_d_ball_wall_W", "impacts", "collision_rate_per_s", "ledger_residual_rel",
        "wall_time_s", "steps", "dt_s", "steps_per_contact"]
for name in ["head_on", "spex"]:
    s = json.load(open(f"{out}/{name}.json"))
    missing = [k for k in need if k not in s]
    assert not missing, f"{name}: JSON summary lacks {missing}"
    with h5py.File(f"{out}/{name}.h5", "r") as f:
        imp = f["impacts"][:]
        assert f.attrs["engine"] in (b"soft", "soft"), f.attrs["engine"]
        assert "scene_toml" in f.attrs and "seed" in f.attrs and "millsim_version" in f.attrs
        win = (imp["t"] >= s["simulated_s"] - s["measured_s"] - 1e-12)
        assert len(imp) >= s["impacts"], (len(imp), s["impacts"])
        ed = imp["dissipated_J"][win].sum() / s["measured_s"]
        assert abs(ed - s["E_d_W"]) <= 1e-9 * max(1.0, abs(ed)), (ed, s["E_d_W"])
        assert abs(f["summary/E_d_W"][()] - s["E_d_W"]) <= 1e-12 * max(1.0, s["E_d_W"])
        for g in ["series/time_s", "series/kinetic_J", "spectra/energy/edges_J", "spectra/angle/fraction_of_dissipation"]:
            assert g in f, g
s = json.load(open(f"{out}/head_on.json"))
assert s["impacts"] == 1 and s["n_balls"] == 2
s2 = json.load(open(f"{out}/head_on_2.json"))
assert s2["E_d_W"] == s["E_d_W"] and s2["impacts"] == s["impacts"], (s2["E_d_W"], s["E_d_W"])
m_eff = 0.5 * 7860 * 4 / 3 * 3.141592653589793 * 0.00238 ** 3
expect = 0.5 * m_eff * 2.0 ** 2 * (1 - 0.7 ** 2)
assert abs(s["E_d_W"] * s["measured_s"] - expect) < 5e-3 * expect, (s["E_d_W"] * s["measured_s"], expect)
print("cli run + h5py read: ok")
PY
